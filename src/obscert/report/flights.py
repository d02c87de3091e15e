"""The flights section of a report: rank growth along the interval and per-state ratios.

A ``[flight]`` problem (:mod:`obscert.problems.flight_table`) has no detectability certificate:
its evidence is the rank of the square-root Gramian over ``[t0, tf]`` (seed eq. 4-7,
:func:`obscert.interval_observability`) and, with ``[flight.degree]``, the ratio of
posterior to prior standard deviation of every state (:func:`obscert.degree_of_observability`;
Ham and Brown, IEEE Trans. AES 19(2), 1983).  :func:`flight_case` evaluates one problem
and draws its figure (the rank over ``[t0, t]`` against ``t`` and the ratio of every state
against time, :mod:`obscert.report.plots`); :func:`flights_md` writes the section
"Flights" of a folder's report; :func:`flight_record` is its JSON record.

Shown numbers avoid digits that depend on rounding or on the adaptive grid: the rank
growth is read at the profile's sample times (:func:`obscert.problems.rank_steps`), ratios
have two decimals and standard deviations two significant digits.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..problems import FlightOutcome, Problem, evaluate_problem, rank_steps
from ..problems.flight_check import flight_spec
from .text import compress_names, display_path, fmt_value, md_anchor, md_table

__all__ = ["FlightCase", "flight_case", "flights_md", "flight_record"]


@dataclass(frozen=True, eq=False)
class FlightCase:
    """One evaluated flight problem: outcome, figure (relative to the report) and wall time."""

    problem: Problem
    outcome: FlightOutcome
    figure: str
    seconds: float


def flight_case(problem: Problem, out_dir: Path, figure: str, started: float | None = None) -> FlightCase:
    """Evaluate a flight problem and draw ``out_dir / figure``.

    Parameters
    ----------
    problem
        With a ``[flight]`` table.
    out_dir, figure
        The report folder and the figure path relative to it.
    started
        :func:`time.perf_counter` when loading began (default: now).
    """
    t0 = time.perf_counter() if started is None else started
    outcome = evaluate_problem(problem)
    seconds = time.perf_counter() - t0
    from .plots import plot_degree_of_observability, plot_rank_growth

    if outcome.degree is not None:
        plot_degree_of_observability(outcome.degree, out_dir / figure, interval=outcome.interval,
                                     title=problem.name)
    else:
        plot_rank_growth(outcome.interval, out_dir / figure, title=problem.name)
    return FlightCase(problem, outcome, figure, seconds)


def _profile_text(problem: Problem) -> str:
    spec = flight_spec(problem)
    if spec.manoeuvre:
        given = ", ".join(f"{k} = {fmt_value(v)}" for k, v in spec.manoeuvre_params.items())
        return f"manoeuvre `{spec.manoeuvre}`" + (f" ({given})" if given else "")
    return f"{spec.profile.times.size} profile samples ({spec.profile.interpolation} interpolation)"


def _expectations(outcome: FlightOutcome) -> str:
    failed = [r.message for r in outcome.results if not r.ok]
    if failed:
        return "FAILED: " + "; ".join(failed)
    checked = ", ".join(r.key for r in outcome.results)
    return f"{checked}: all hold" if checked else "none"


def flights_md(cases: Sequence[FlightCase]) -> list[str]:
    """The Markdown section "Flights" (empty list when there are none).

    Parameters
    ----------
    cases : sequence of FlightCase

    Returns
    -------
    list of str
    """
    if not cases:
        return []
    out = ["## Flights", "",
           "Time-varying error models along a flight profile, analysed over an interval [t0, tf] "
           "(seed eq. 4-7): an initial error is invisible when the output of its transition "
           "S(t, t0) x0 vanishes on the whole interval. The rank is that of a square-root Gramian "
           "(quadrature-weighted stack of S(t_k, t0) in balanced coordinates, checked on a grid "
           "with every step halved). Verdict *observable* (rank n), *not observable* (rank below "
           "n) or *inconclusive* (the analysis doubts its rank). The ratio of a state is its "
           "posterior over its prior standard deviation after the interval for the file's P0 and R "
           "(1: nothing learned, 0: known).", ""]
    rows = []
    for c in cases:
        p, o, spec = c.problem, c.outcome, flight_spec(c.problem)
        rows.append((f"[{p.name}](#{md_anchor(p.name)})", spec.builder, _profile_text(p),
                     f"[{spec.t0:g}, {spec.tf:g}]", f"{o.interval.rank} of {o.interval.n}",
                     o.verdict.replace("_", " "), "all hold" if o.passed else "FAILED"))
    out += md_table(("problem", "model", "profile", "interval (s)", "rank", "verdict", "expectations"), rows)
    for c in cases:
        out += _flight_md(c)
    return out


def _flight_md(c: FlightCase) -> list[str]:
    p, o = c.problem, c.outcome
    iv, spec = o.interval, flight_spec(p)
    file = display_path(p.path) if p.path is not None else p.name
    out = [f"### {p.name}", "", f"File `{file}`; {p.source}." if p.source else f"File `{file}`.", ""]
    if p.description:
        out += [" ".join(p.description.split()), ""]
    params = ", ".join(f"{k} = {fmt_value(v)}" for k, v in spec.params.items()) or "default parameters"
    out += [f"- **Model:** `{spec.builder}` with {params}; {p.system.n} states, {p.system.p} outputs, "
            f"driven by the {_profile_text(p)}.",
            f"- **Rank over [{spec.t0:g}, {spec.tf:g}] s:** {iv.rank} of {iv.n} "
            f"({o.verdict.replace('_', ' ')}); the same rank on the grid with every step halved: "
            f"{'yes' if iv.refinement_consistent else 'no'}."]
    if iv.unobservable_states:
        out.append(f"- **Unobservable states:** {compress_names(iv.unobservable_states)}.")
    if iv.reason:
        out.append(f"- **Doubt:** {iv.reason}.")
    out.append(f"- **Expectations:** {_expectations(o)}")
    if p.expect.note:
        out.append(f"- **Note (problem file):** {' '.join(p.expect.note.split())}")
    out += ["", "Rank of the Gramian over [t0, t], at the profile's sample times where it grows:", ""]
    out += md_table(("t (s)", "rank"), [(f"{t:g}", r) for t, r in rank_steps(iv, spec)])
    d = o.degree
    if d is not None:
        out += ["Posterior over prior standard deviation at tf (prior std: the prior P0 "
                f"propagated to tf = {spec.tf:g} s without measurements; posterior std: with "
                "them):", ""]
        out += md_table(("state", "prior std", "posterior std", "ratio"),
                        [(nm, f"{a:.2g}", f"{b:.2g}", f"{r:.2f}") for nm, a, b, r in
                         zip(d.states, d.prior_std, d.posterior_std, d.ratio)])
    what = "(a) rank over [t0, t], (b) ratio per state against time" if d is not None else "rank over [t0, t]"
    return out + [f"![{p.name}: {what}]({c.figure})", ""]


def flight_record(c: FlightCase) -> dict[str, Any]:
    """The JSON record of one flight (the outcome's record, its figure and wall time)."""
    record = c.outcome.to_dict()
    record.update(file=display_path(c.problem.path) if c.problem.path is not None else None,
                  figure=c.figure, seconds=c.seconds)
    return record
