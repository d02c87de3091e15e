"""A ``[flight]`` problem analysed over its interval and its ``[expect]`` table checked.

:func:`evaluate_flight` runs :func:`obscert.interval_observability` (seed eq. 4-7) on the
problem's flight and, with ``[flight.degree]``, :func:`obscert.degree_of_observability`,
and checks the flight keys of ``[expect]`` (:func:`check_flight_expectations`):

* ``interval_rank``: the rank of the square-root Gramian over ``[t0, tf]``;
* ``observable``, ``unobservable_states``: over the interval (eq. 6-7);
* ``ratio_max = { state = b }`` / ``ratio_min``: the ratio of posterior to prior standard
  deviation of the state after the interval is at most / at least ``b`` (1: nothing
  learned, 0: known; Ham and Brown, "Observability, eigenvalues, and Kalman filtering",
  IEEE Trans. AES 19(2), 1983).  One result per state, keyed ``ratio_max.<state>``.

Verdict (:data:`~obscert.problems.schema.FLIGHT_VERDICTS`): ``"observable"`` when the rank
is ``n``, ``"not_observable"`` when it is less, ``"inconclusive"`` when the interval
analysis doubts its own rank (``reason`` not empty: halving the grid changed the rank, the
transition matrix grows beyond what the rank tolerance survives, or a weak singular-value
gap).  ``obscert certify`` exits 0, 1 and 3 for them.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..arrays import json_safe
from ..errors import ModelError, ProblemFileError
from .flight_table import FlightSpec
from .problem import ExpectationResult, Problem
from .schema import find_line

__all__ = ["FlightOutcome", "evaluate_flight", "check_flight_expectations", "rank_steps"]


@dataclass(frozen=True, eq=False)
class FlightOutcome:
    """A flight problem analysed and checked: ``passed`` when every expectation holds.

    Attributes
    ----------
    problem : Problem
    interval : obscert.structure.IntervalObservability
    degree : obscert.structure.DegreeOfObservability or None
        ``None`` without ``[flight.degree]``.
    results : tuple of ExpectationResult
    """

    problem: Problem
    interval: Any
    degree: Any
    results: tuple[ExpectationResult, ...]

    @property
    def passed(self) -> bool:
        return all(r.ok for r in self.results)

    @property
    def verdict(self) -> str:
        """``"observable"``, ``"not_observable"`` or ``"inconclusive"`` (module docstring)."""
        if self.interval.reason:
            return "inconclusive"
        return "observable" if self.interval.observable else "not_observable"

    @property
    def report(self) -> Any:
        """The interval analysis (what ``report`` is for a time-invariant problem)."""
        return self.interval

    @property
    def certificate(self) -> None:
        """A flight has no detectability certificate."""
        return None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record (strict JSON): verdict, interval analysis, ratios, expectations."""
        p = self.problem
        spec = flight_spec(p)
        return json_safe({
            "problem": p.name, "file": None if p.path is None else str(p.path), "kind": "flight",
            "verdict": self.verdict, "reason": self.interval.reason,
            "flight": {"builder": spec.builder, "manoeuvre": spec.manoeuvre,
                       "t0": spec.t0, "tf": spec.tf},
            "interval_observability": self.interval.to_dict(),
            "rank_steps": [{"time": t, "rank": r} for t, r in rank_steps(self.interval, spec)],
            "degree_of_observability": None if self.degree is None else self.degree.to_dict(),
            "expectations": [{"key": r.key, "ok": r.ok, "message": r.message} for r in self.results],
            "passed": self.passed,
        })

    def summary(self) -> str:
        """Readable multi-line summary (``obscert certify``); no rounding-level digits."""
        p, iv, spec = self.problem, self.interval, flight_spec(self.problem)
        lines = [f"problem:      {p.name}" + (f"  ({p.path})" if p.path else "")]
        if p.source:
            lines.append(f"source:       {p.source}")
        if spec.manoeuvre:
            what = f"manoeuvre {spec.manoeuvre}"
        else:
            what = f"{spec.profile.times.size} profile samples"
        lines.append(f"flight:       {spec.builder}, {what}, interval [{spec.t0:g}, {spec.tf:g}] s")
        s0 = p.system
        lines.append(f"system:       {s0.n} states, {s0.p} output{'' if s0.p == 1 else 's'}, "
                     "continuous time, time-varying")
        lines.append(f"verdict:      {self.verdict}")
        lines.append(f"rank:         {iv.rank} of {iv.n} over the interval")
        if iv.unobservable_states:
            lines.append("unobservable states: " + ", ".join(iv.unobservable_states))
        steps = ", ".join(f"{r} by t = {t:g}" for t, r in rank_steps(iv, spec))
        lines.append(f"rank growth:  {steps} (at the profile sample times)")
        if iv.reason:
            lines.append(f"reason:       {iv.reason}")
        if self.degree is not None:
            lines.append("posterior / prior standard deviation at tf (prior std: P0 propagated "
                         f"to tf = {spec.tf:g} without measurements; posterior std: with them):")
            lines.extend("    " + row for row in self.degree.table().splitlines())
        for r in self.results:
            lines.append(f"expect:       {'ok    ' if r.ok else 'FAILED'} {r.message}")
        return "\n".join(lines)


def flight_spec(problem: Problem) -> FlightSpec:
    """The ``[flight]`` table of a flight problem.

    Parameters
    ----------
    problem : Problem

    Returns
    -------
    FlightSpec

    Raises
    ------
    ValueError
        Naming the problem, when it has no ``[flight]`` table (a ``[model]`` or
        ``[system]`` problem).
    """
    spec = problem.flight
    if spec is None:
        raise ValueError(f"problem {problem.name!r} has no [flight] table")
    return spec


def rank_steps(interval: Any, spec: Any) -> list[tuple[float, int]]:
    """``(t, rank over [t0, t])`` at the profile's sample times inside the interval (and at
    ``t0``, ``tf``) where the rank differs from the previous one: the growth of the rank
    without the adaptive grid's own nodes (which depend on the error control)."""
    times = np.asarray(interval.rank_times)
    ranks = np.asarray(interval.rank_growth)
    marks = [spec.t0, *(t for t in spec.profile.times if spec.t0 < t < spec.tf), spec.tf]
    out: list[tuple[float, int]] = []
    for t in marks:
        k = int(np.searchsorted(times, t, side="right")) - 1
        r = int(ranks[max(k, 0)])
        if not out or r != out[-1][1]:
            out.append((float(t), r))
    return out


def check_flight_expectations(problem: Problem, interval: Any, degree: Any = None
                              ) -> list[ExpectationResult]:
    """Compare the flight keys of ``[expect]`` with the interval analysis and the ratios.

    Returns
    -------
    list of ExpectationResult
        One per checked key (one per state of ``ratio_max`` / ``ratio_min``), in schema order.
    """
    exp = problem.expect
    out: list[ExpectationResult] = []
    span = f"over [{interval.t0:g}, {interval.tf:g}]"
    if exp.interval_rank is not None:
        out.append(ExpectationResult(
            "interval_rank", exp.interval_rank, interval.rank, interval.rank == exp.interval_rank,
            f"interval_rank: expected {exp.interval_rank}, found {interval.rank} (n = {interval.n}, {span})"))
    if exp.observable is not None:
        out.append(ExpectationResult(
            "observable", exp.observable, interval.observable, interval.observable == exp.observable,
            f"observable: expected {exp.observable}, found {interval.observable} ({span})"))
    if exp.unobservable_states is not None:
        found = frozenset(interval.unobservable_states)
        out.append(ExpectationResult(
            "unobservable_states", exp.unobservable_states, found, found == exp.unobservable_states,
            f"unobservable_states: expected {sorted(exp.unobservable_states)}, "
            f"found {sorted(found)} ({span})"))
    for key, word, holds in (("ratio_max", "at most", np.less_equal),
                             ("ratio_min", "at least", np.greater_equal)):
        bounds = getattr(exp, key)
        for name, bound in (bounds or {}).items():
            value = float(degree.ratio[degree.states.index(name)])
            ok = bool(holds(value, bound))
            out.append(ExpectationResult(
                f"{key}.{name}", bound, value, ok,
                f"{key}.{name}: expected {word} {bound:g}, found {value:.2g} (posterior / prior "
                f"standard deviation of {name} after [{interval.t0:g}, {interval.tf:g}])"))
    return out


def evaluate_flight(problem: Problem) -> FlightOutcome:
    """Analyse ``problem.flight`` with the file's ``[tolerances]`` and check ``[expect]``.

    Raises
    ------
    ProblemFileError
        When the model cannot be evaluated along the flight or the noise inputs do not fit
        it (a :class:`~obscert.errors.ModelError` of the analysis, named against the
        ``[flight]`` key its message mentions).
    """
    from ..structure import degree_of_observability, interval_observability

    spec = flight_spec(problem)
    try:
        interval = interval_observability(spec.system_at, spec.t0, spec.tf, tol=problem.tolerances)
        degree = None
        if spec.degree is not None:
            d = spec.degree
            degree = degree_of_observability(spec.system_at, spec.t0, spec.tf, P0=d.P0, R=d.R, Q=d.Q,
                                             G=d.G, tol=problem.tolerances)
    except ModelError as exc:
        raise _flight_error(problem, exc) from None
    results = check_flight_expectations(problem, interval, degree)
    return FlightOutcome(problem, interval, degree, tuple(results))


def _flight_error(problem: Problem, exc: ModelError) -> ProblemFileError:
    m = re.match(r"(?:matrix )?(P0|R|Q|G)\b", str(exc))
    key = f"flight.degree.{m.group(1)}" if m else "flight"
    line = None
    if problem.path is not None:
        try:
            line = find_line(problem.path.read_text(encoding="utf-8"), key)
        except (OSError, UnicodeDecodeError):
            line = None
    return ProblemFileError(str(exc), file=None if problem.path is None else str(problem.path),
                            key=key, line=line)
