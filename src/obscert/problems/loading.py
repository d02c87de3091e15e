"""TOML problem files: schema, loading and discovery.

A problem file names one linear system, either through a model builder of
:data:`obscert.models.BUILDERS` or by explicit matrices, plus optional settings for
certification and observer synthesis and optional expectations that turn the file into a
regression test (``obscert check``).  Schema (every table and key; anything else is an
error)::

    [problem]     name (str, required), source (str), description (str)
    [model]       builder (str, required), params (table of builder keywords)
    [system]      A, C (matrices, required), B, D (matrices), dt (float > 0),
                  state_names, output_names, input_names (lists of str)
    [tolerances]  rank_rtol, stability_rtol, stability_atol, gap_warn, data_rtol (floats;
                  data_rtol in [0, 1), default rank_rtol: the data's relative precision)
    [certify]     exact (bool), decay_rate (float), method ("auto" | "lyapunov" | "lmi"),
                  robust (bool, default true; false: the fast verdict about the numbers)
    [synthesize]  objective ("decay" | "region" | "h2" | "hinf"), decay_rate (float),
                  maximize_decay (bool), Q, R, G, N, weight, E (matrices), region (table),
                  max_gain_norm (float), vertices (array of tables of builder keywords)
    [synthesize.region]  half_plane = alpha, sector = theta, disk = [center, radius],
                  vertical_strip = [alpha1, alpha2] (several keys: their intersection;
                  see :mod:`obscert.lmi.regions`)
    [flight]      builder ("ned15" | "sins16", required), params (table), manoeuvre (str),
                  manoeuvre_params (table), times (list of float), attitude, velocity,
                  specific_force (triples or one triple per time), interpolation
                  ("linear" | "previous"), t0, tf (floats), degree (table)
    [flight.degree]  P0, R (required), Q (number, vector or matrix), G (matrix)
    [expect]      rank (int), observable (bool), verdict (str), unobservable_states
                  (list of str, compared as a set), min_decay_rate (float),
                  interval_rank (int), ratio_max, ratio_min (tables of state = number),
                  distance_lower_min, distance_upper_max (floats >= 0: bounds on the proven
                  bracket of the relative distance to non-detectability),
                  paper_claim (str, not checked), note (str, not checked)

Exactly one of ``[model]``, ``[system]`` and ``[flight]`` must be present.  A ``[flight]``
problem (:mod:`obscert.problems.flight`, which documents its keys) has no ``[certify]`` or
``[synthesize]``; its ``[expect]`` takes ``interval_rank``, ``observable``,
``unobservable_states`` (over the interval) and ``ratio_max`` / ``ratio_min`` (with
``[flight.degree]``), not ``rank``, ``verdict`` or ``min_decay_rate``, which only the other
problems take.  A matrix is a TOML array of
arrays of numbers (integers are accepted wherever a float is expected; ``inf`` is valid
TOML).  ``[synthesize]`` holds the keywords of :func:`obscert.observer.synthesize_observer`
(which objective uses which is checked there).  Each ``[[synthesize.vertices]]`` table holds
builder keywords that override the ``[model]`` parameters: one more operating point of a
one-gain design; the ``[model]`` system itself is the nominal operating point and is always
among the vertices.

Values.  Integers must lie in TOML's 64-bit range (TOML 1.0 requires parsers to reject the
others; :mod:`tomllib` does not, so the loader does).  Builder parameters are numbers,
strings, booleans or flat arrays of them; a builder whose arithmetic overflows on them is
refused.  ``decay_rate`` of ``[certify]`` and ``[synthesize]`` obeys the rule of
:func:`obscert.certify_detectability` for the system's time domain, ``max_gain_norm`` is
positive and finite, every ``[synthesize.region]`` part is built once to check it,
``[expect] rank`` lies in ``0..n``, ``min_decay_rate`` is not NaN, ``distance_lower_min``
and ``distance_upper_max`` are finite and ``>= 0``, and ``name`` is not blank.

Distances.  ``[expect] distance_lower_min = x`` requires the certificate's proven lower
bound ``distance.lower >= x``, ``distance_upper_max = y`` its proven upper bound
``distance.upper <= y`` (relative distance of the balanced pair to non-detectability,
:class:`obscert.DistanceBracket`).  The bracket a certificate reports is what decided its
verdict at ``data_rtol``: a bound not needed for the verdict may be loose (``lower = 0``
when the witness decided), so expect what the verdict proves.

Decay rates.  ``[certify] decay_rate`` is passed unchanged to
:func:`obscert.certify_detectability` (continuous time: the rate ``a >= 0``; discrete time:
the factor ``0 < rho <= 1``).  ``[expect] min_decay_rate`` is always a rate per unit time:
the certified rate must be at least this large, and in discrete time the certified factor
``rho`` is compared as ``-ln(rho) / dt``.

Errors.  Every violation raises :class:`~obscert.errors.ProblemFileError` naming the file
and the dotted key.  TOML syntax errors carry the line reported by :mod:`tomllib` (and no
key); nesting too deep for the parser and overlong integer literals are located by
scanning the text; for the other errors the line is found *best effort* by scanning the
text for the key under its table header (inline tables and dotted keys on one line are
found; for an ambiguous key the first plausible occurrence is reported, and when the key
itself is absent the line of its table header).

Package layout.  The schema table, its type tests and the line search are in
:mod:`obscert.problems.schema`; the ``[expect]`` checks and the certify-and-check run in
:mod:`obscert.problems.expectations`.  The package :mod:`obscert.problems.loading` exports the
names of all three, so ``from obscert.problems import evaluate_problem`` keeps working.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._arrays import frozen
from ..errors import ModelError, ProblemFileError
from ..system import LinearSystem, as_real_matrix
from ..tolerances import Tolerances
from .flight import FlightSpec, parse_flight
from .schema import (  # VERDICTS, OBJECTIVES, CERTIFY_METHODS re-exported
    _CHOICES,
    _FLIGHT_ONLY,
    _REGION_KINDS,
    _REQUIRED,
    _SCHEMA,
    _TIME_INVARIANT_ONLY,
    CERTIFY_METHODS,
    OBJECTIVES,
    VERDICTS,
    _has_type,
    _int_text,
    _is_number,
    _oversized_integer,
    _parser_limit_site,
    find_line,
    is_param_value,
    kind,
    short,
)

__all__ = [
    "Problem", "CertifyOptions", "SynthesizeOptions", "Expectation",
    "load_problem", "parse_problem", "discover", "problem_error", "is_sweep_file",
    "VERDICTS", "OBJECTIVES", "CERTIFY_METHODS",
]


# --------------------------------------------------------------------------- result types
@dataclass(frozen=True, eq=False)
class CertifyOptions:
    """``[certify]``: arguments of :func:`obscert.certify_detectability`."""

    exact: bool = False
    decay_rate: float | None = None
    method: str = "auto"
    robust: bool = True


@dataclass(frozen=True, eq=False)
class SynthesizeOptions:
    """``[synthesize]``: arguments of the observer synthesis (read-only arrays).

    ``vertices`` holds the systems built from ``vertex_params`` (empty: a single system);
    the nominal ``[model]`` system is not repeated there.
    """

    objective: str = "decay"
    decay_rate: float | None = None
    maximize_decay: bool = False
    Q: NDArray[np.float64] | None = None
    R: NDArray[np.float64] | None = None
    G: NDArray[np.float64] | None = None
    N: NDArray[np.float64] | None = None
    weight: NDArray[np.float64] | None = None
    E: NDArray[np.float64] | None = None
    region: Mapping[str, float | tuple[float, float]] | None = None
    max_gain_norm: float | None = None
    vertex_params: tuple[Mapping[str, Any], ...] = ()
    vertices: tuple[LinearSystem, ...] = ()


@dataclass(frozen=True, eq=False)
class Expectation:
    """``[expect]``: what must hold (``None`` / absent keys are not checked)."""

    rank: int | None = None
    observable: bool | None = None
    verdict: str | None = None
    unobservable_states: frozenset[str] | None = None
    min_decay_rate: float | None = None
    interval_rank: int | None = None
    ratio_max: Mapping[str, float] | None = None
    ratio_min: Mapping[str, float] | None = None
    distance_lower_min: float | None = None
    distance_upper_max: float | None = None
    paper_claim: str = ""
    note: str = ""

    @property
    def empty(self) -> bool:
        """True when nothing is checked."""
        return all(getattr(self, k) is None for k in _CHECKED)


@dataclass(frozen=True, eq=False)
class ExpectationResult:
    """One checked ``[expect]`` key: ``message`` reads ``"rank: expected 4, found 5"``."""

    key: str
    expected: Any
    found: Any
    ok: bool
    message: str


_CHECKED = ("rank", "observable", "verdict", "unobservable_states", "min_decay_rate",
            "interval_rank", "ratio_max", "ratio_min", "distance_lower_min",
            "distance_upper_max")


@dataclass(frozen=True, eq=False)
class Problem:
    """A loaded problem file.

    Attributes
    ----------
    name, source, description : str
    path : Path or None
    system : LinearSystem
        For a ``[flight]`` problem: the system at the interval start ``t0``.
    builder : str or None
        The ``[model]`` or ``[flight]`` builder (``None`` for an explicit ``[system]``).
    params : Mapping
        The builder keywords (empty for ``[system]``).
    tolerances : Tolerances
    certify : CertifyOptions
    synthesize : SynthesizeOptions
    expect : Expectation
    raw : Mapping
        The parsed TOML document.
    flight : FlightSpec or None
        The ``[flight]`` table (:mod:`obscert.problems.flight`); ``None`` for a
        time-invariant ``[model]`` / ``[system]`` problem.
    """

    name: str
    source: str
    description: str
    path: Path | None
    system: LinearSystem
    builder: str | None
    params: Mapping[str, Any]
    tolerances: Tolerances
    certify: CertifyOptions
    synthesize: SynthesizeOptions
    expect: Expectation
    raw: Mapping[str, Any] = field(repr=False)
    flight: FlightSpec | None = None



# --------------------------------------------------------------------------- loading
def load_problem(path: str | Path) -> Problem:
    """Read and validate a problem file (see the module docstring for the schema).

    Raises
    ------
    ProblemFileError
        For an unreadable file, a TOML syntax error, or any schema violation; the error
        names the file, the dotted key and (where found) the line.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        detail = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ProblemFileError(f"cannot read problem file ({detail})", file=str(p)) from None
    return parse_problem(text, path=p)


def parse_problem(text: str, path: str | Path | None = None) -> Problem:
    """Validate the TOML ``text`` of a problem file; ``path`` is used in messages.

    Besides :mod:`tomllib`'s syntax errors, three limits of the parser are turned into
    :class:`~obscert.errors.ProblemFileError`: nesting too deep for its recursion, integer
    literals longer than Python converts (``ValueError``), and integers outside TOML's
    64-bit range, which :mod:`tomllib` accepts although TOML 1.0 requires their rejection.
    """
    where = None if path is None else str(path)
    line: int | None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"at line (\d+)", str(exc))
        # "(at end of document)": the last line that has text
        line = int(m.group(1)) if m else (len(text.splitlines()) or 1)
        raise ProblemFileError(f"TOML syntax error: {exc}", file=where, line=line) from None
    except RecursionError:
        line, key = _parser_limit_site(text, nesting=True)
        raise ProblemFileError("arrays or inline tables nested too deeply for the TOML parser "
                               "(problem files need at most 3 levels)",
                               file=where, key=key, line=line) from None
    except ValueError as exc:  # an integer literal beyond Python's text-to-int limit
        line, key = _parser_limit_site(text, nesting=False)
        raise ProblemFileError(f"TOML value cannot be read ({exc})", file=where, key=key,
                               line=line) from None
    loader = _Loader(doc, text, where, None if path is None else Path(path))
    big = _oversized_integer(doc)
    if big is not None:
        key, index, value = big
        entry = f" (entry {index})" if index else ""
        raise loader.fail(key, f"integer{entry} {_int_text(value)} is outside the 64-bit range "
                          "TOML allows (-2**63 .. 2**63 - 1); write large values as floats")
    return loader.problem()


class _Loader:
    """Schema checks with error positions; one instance per file."""

    def __init__(self, doc: dict[str, Any], text: str, file: str | None, path: Path | None):
        self.doc, self.text, self.file, self.path = doc, text, file, path

    def fail(self, key: str, message: str) -> ProblemFileError:
        return ProblemFileError(message, file=self.file, key=key, line=find_line(self.text, key))

    def problem(self) -> Problem:
        for table, value in self.doc.items():
            if table not in _SCHEMA:
                raise self.fail(table, f"unknown table [{table}]; known tables: {sorted(_SCHEMA)}")
            if not isinstance(value, dict):
                raise self.fail(table, f"[{table}] must be a table, found {kind(value)}")
            self.check_table(table, value)
        if "problem" not in self.doc:
            raise self.fail("problem", "missing table [problem] (with at least name = \"...\")")
        present = [t for t in ("model", "system", "flight") if t in self.doc]
        if len(present) != 1:
            what = " and ".join(f"[{t}]" for t in present) if present else "none"
            raise self.fail(present[0] if present else "problem",
                            "exactly one of [model] (a builder), [system] (explicit matrices) and "
                            f"[flight] (a flight profile) is required, found {what}")
        meta = self.doc["problem"]
        if not meta["name"].strip():
            raise self.fail("problem.name", "must be a non-empty string (it names the problem in "
                            "reports and check output)")
        if "flight" in self.doc:
            return self.flight_problem(meta)
        builder = None
        params: Mapping[str, Any] = MappingProxyType({})
        if "model" in self.doc:
            builder = self.doc["model"]["builder"]
            params = MappingProxyType(dict(self.doc["model"].get("params", {})))
            system = self.build(builder, dict(params), "model.params")
        else:
            system = self.explicit_system(self.doc["system"])
        return Problem(
            name=meta["name"], source=meta.get("source", ""),
            description=meta.get("description", ""), path=self.path, system=system,
            builder=builder, params=params, tolerances=self.tolerances(),
            certify=self.certify_options(system),
            synthesize=self.synthesize(system, builder, dict(params)),
            expect=self.expectation(system), raw=MappingProxyType(self.doc),
        )

    def flight_problem(self, meta: Mapping[str, Any]) -> Problem:
        """A ``[flight]`` problem: no ``[certify]`` or ``[synthesize]`` (they are about a
        time-invariant system); the system at ``t0`` gives names and dimensions."""
        for table in ("certify", "synthesize"):
            if table in self.doc:
                raise self.fail(table, f"[{table}] applies to a time-invariant [model] or [system]; "
                                "a [flight] problem is analysed over its interval (remove the table)")
        spec, system = parse_flight(self.doc["flight"], self.fail)
        return Problem(
            name=meta["name"], source=meta.get("source", ""),
            description=meta.get("description", ""), path=self.path, system=system,
            builder=spec.builder, params=spec.params, tolerances=self.tolerances(),
            certify=CertifyOptions(), synthesize=SynthesizeOptions(),
            expect=self.expectation(system, spec), raw=MappingProxyType(self.doc), flight=spec,
        )

    def check_table(self, table: str, values: dict[str, Any]) -> None:
        spec = _SCHEMA[table]
        for key, value in values.items():
            dotted = f"{table}.{key}"
            if key not in spec:
                raise self.fail(dotted, f"unknown key '{key}' in [{table}]; known keys: {sorted(spec)}")
            want = spec[key]
            if not _has_type(value, want):
                raise self.fail(dotted, f"must be {want}, found {kind(value)} {short(value)}")
            choices = _CHOICES.get((table, key))
            if choices is not None and value not in choices:
                raise self.fail(dotted, f"must be one of {list(choices)}, found {short(value)}")
        for key in _REQUIRED.get(table, ()):
            if key not in values:
                raise self.fail(table, f"[{table}] needs the key '{key}'")

    def build(self, builder: str, params: dict[str, Any], where: str) -> LinearSystem:
        from ..models import BUILDERS, builder_parameters

        if builder not in BUILDERS:
            raise self.fail("model.builder", f"unknown builder {short(builder)}; known builders: "
                            f"{sorted(BUILDERS)}")
        accepted = builder_parameters(builder).parameters
        for key, value in params.items():
            if key not in accepted:
                raise self.fail(f"{where}.{key}", f"builder {builder!r} has no parameter '{key}'; "
                                f"accepted: {list(accepted)}")
            if not is_param_value(value):
                raise self.fail(f"{where}.{key}", "a builder parameter must be a number, a string, "
                                f"a boolean or a flat array of them, found {kind(value)} {short(value)}")
        missing = [k for k, prm in accepted.items()
                   if prm.default is prm.empty and k not in params]
        if missing:
            raise self.fail(where, f"builder {builder!r} needs parameter(s) {missing}")
        try:
            # overflow or NaN while building means values beyond binary64, not a model
            with np.errstate(over="raise", invalid="raise", divide="raise"):
                return BUILDERS[builder](**params)
        except (ModelError, TypeError, ValueError) as exc:  # bad values from the file
            m = re.search(r"parameter (\w+)", str(exc))
            key = f"{where}.{m.group(1)}" if m and m.group(1) in params else where
            raise self.fail(key, str(exc)) from None
        except ArithmeticError as exc:  # FloatingPointError, OverflowError
            raise self.fail(where, f"builder {builder!r} cannot evaluate these parameter values in "
                            f"binary64 arithmetic ({exc})") from None

    def explicit_system(self, table: dict[str, Any]) -> LinearSystem:
        try:
            return LinearSystem(**table)
        except ModelError as exc:
            m = re.match(r"(?:matrix |tolerance )?(\w+)", str(exc))
            key = f"system.{m.group(1)}" if m and m.group(1) in table else "system"
            raise self.fail(key, str(exc)) from None

    def tolerances(self) -> Tolerances:
        given = {k: float(v) for k, v in self.doc.get("tolerances", {}).items()}
        try:
            return Tolerances(**given)
        except ModelError as exc:
            m = re.search(r"tolerance (\w+)", str(exc))
            raise self.fail(f"tolerances.{m.group(1)}" if m else "tolerances", str(exc)) from None

    def synthesize(self, system: LinearSystem, builder: str | None,
                   base: dict[str, Any]) -> SynthesizeOptions:
        from ..verify.inputs import time_domain  # the rule the observer designs apply

        table = dict(self.doc.get("synthesize", {}))
        out: dict[str, Any] = {}
        for key in ("Q", "R", "G", "N", "weight", "E"):
            if key in table:
                try:
                    out[key] = frozen(as_real_matrix(key, table.pop(key)))
                except ModelError as exc:
                    raise self.fail(f"synthesize.{key}", str(exc)) from None
        region = table.pop("region", None)
        if region is not None:
            out["region"] = MappingProxyType({k: self.region_part(k, v) for k, v in region.items()})
            self.check_region(out["region"])
        vertices = table.pop("vertices", [])
        if vertices and builder is None:
            raise self.fail("synthesize.vertices", "vertices need a [model] builder (their tables "
                            "are builder parameters); an explicit [system] has none")
        out["vertex_params"] = tuple(MappingProxyType(dict(v)) for v in vertices)
        out["vertices"] = tuple(self.build(builder, {**base, **v}, f"synthesize.vertices[{i}]")
                                for i, v in enumerate(vertices)) if builder else ()
        for key in ("decay_rate", "max_gain_norm"):
            if key in table:
                table[key] = float(table[key])
        if "decay_rate" in table:
            try:
                time_domain(system.dt, table["decay_rate"])
            except ModelError as exc:
                raise self.fail("synthesize.decay_rate", str(exc)) from None
        bound = table.get("max_gain_norm")
        if bound is not None and not (math.isfinite(bound) and bound > 0.0):
            raise self.fail("synthesize.max_gain_norm", f"must be a positive finite number, found {bound!r}")
        return SynthesizeOptions(**table, **out)

    def region_part(self, kind: str, value: Any) -> float | tuple[float, float]:
        key = f"synthesize.region.{kind}"
        if kind not in _REGION_KINDS:
            raise self.fail(key, f"unknown region '{kind}'; known: {list(_REGION_KINDS)}")
        pair = _REGION_KINDS[kind] == 2
        ok = (_is_number(value) if not pair else
              isinstance(value, list) and len(value) == 2 and all(_is_number(v) for v in value))
        if not ok:
            expected = "a list of 2 numbers" if pair else "a number"
            raise self.fail(key, f"must be {expected}, found {short(value)}")
        return (float(value[0]), float(value[1])) if pair else float(value)

    def check_region(self, parts: Mapping[str, float | tuple[float, float]]) -> None:
        """Build each region part with :mod:`obscert.lmi.regions`, which owns their rules."""
        from ..lmi import regions

        for region, value in parts.items():
            try:
                getattr(regions, region)(*(value if isinstance(value, tuple) else (value,)))
            except ModelError as exc:
                raise self.fail(f"synthesize.region.{region}", str(exc)) from None

    def certify_options(self, system: LinearSystem) -> CertifyOptions:
        from ..certify.detectability import _requested_rate  # the rule certify_detectability applies

        table = dict(self.doc.get("certify", {}))
        if "decay_rate" in table:
            table["decay_rate"] = float(table["decay_rate"])
            try:
                _requested_rate(table["decay_rate"], system.discrete)
            except ModelError as exc:
                raise self.fail("certify.decay_rate", str(exc)) from None
        return CertifyOptions(**table)

    def expectation(self, system: LinearSystem, flight: FlightSpec | None = None) -> Expectation:
        table = dict(self.doc.get("expect", {}))
        wrong = _TIME_INVARIANT_ONLY if flight is not None else _FLIGHT_ONLY
        for key in wrong:
            if key in table:
                raise self.fail(f"expect.{key}", (
                    f"a [flight] problem has no '{key}' (it is about a time-invariant system); "
                    "over the interval use interval_rank, observable, unobservable_states, "
                    "ratio_max, ratio_min") if flight is not None else (
                    f"'{key}' needs a [flight] table (it is about the flight's interval)"))
        rank = table.get("interval_rank")
        if rank is not None and not 0 <= rank <= system.n:
            raise self.fail("expect.interval_rank", f"must be between 0 and n = {system.n} (the "
                            f"number of states), found {rank}")
        for key in ("ratio_max", "ratio_min"):
            if key in table:
                table[key] = self.ratio_bounds(key, table[key], system, flight)
        if "unobservable_states" in table:
            names = table["unobservable_states"]
            unknown = sorted(set(names) - set(system.state_names))
            if unknown:
                raise self.fail("expect.unobservable_states",
                                f"{unknown} are not state names of the system; states: "
                                f"{list(system.state_names)}")
            table["unobservable_states"] = frozenset(names)
        rank = table.get("rank")
        if rank is not None and not 0 <= rank <= system.n:
            raise self.fail("expect.rank", f"must be between 0 and n = {system.n} (the number of "
                            f"states), found {rank}")
        if "min_decay_rate" in table:
            table["min_decay_rate"] = float(table["min_decay_rate"])
            if math.isnan(table["min_decay_rate"]):
                raise self.fail("expect.min_decay_rate", "must be a number, found nan (a comparison "
                                "with nan never holds)")
        for key in ("distance_lower_min", "distance_upper_max"):
            if key in table:
                value = table[key] = float(table[key])
                if not (math.isfinite(value) and value >= 0.0):
                    raise self.fail(f"expect.{key}", f"must be a finite number >= 0 (a relative "
                                    f"distance), found {value!r}")
        return Expectation(**table)

    def ratio_bounds(self, key: str, bounds: Mapping[str, Any], system: LinearSystem,
                     flight: FlightSpec | None) -> Mapping[str, float]:
        """``ratio_max`` / ``ratio_min``: state name -> a number in [0, 1]."""
        if flight is None or flight.degree is None:
            raise self.fail(f"expect.{key}", f"'{key}' needs [flight.degree] (P0 and R) to compute "
                            "the posterior-to-prior ratios")
        if not bounds:
            raise self.fail(f"expect.{key}", "must name at least one state, e.g. "
                            f"{key} = {{ {system.state_names[0]} = 0.5 }}")
        out: dict[str, float] = {}
        for name, value in bounds.items():
            if name not in system.state_names:
                raise self.fail(f"expect.{key}.{name}", f"'{name}' is not a state name of the "
                                f"system; states: {list(system.state_names)}")
            if not _is_number(value) or not 0.0 <= float(value) <= 1.0:
                raise self.fail(f"expect.{key}.{name}", "a ratio of posterior to prior standard "
                                f"deviation lies in [0, 1], found {kind(value)} {short(value)}")
            out[name] = float(value)
        return MappingProxyType(out)



def problem_error(problem: Problem, table: str, exc: Exception) -> ProblemFileError:
    """A :class:`~obscert.errors.ModelError` raised while running a loaded problem (its
    ``[certify]`` or ``[synthesize]`` settings), as a :class:`ProblemFileError` that names
    the problem's file and the key of ``table`` that the message mentions first (the table
    itself when it mentions none), with the line where found."""
    message = str(exc)
    spots = [(m.start(), key) for key in _SCHEMA[table]
             if (m := re.search(rf"\b{re.escape(key)}\b", message))]
    key = f"{table}.{min(spots)[1]}" if spots else table
    line = None
    if problem.path is not None:
        try:
            line = find_line(problem.path.read_text(encoding="utf-8"), key)
        except (OSError, UnicodeDecodeError):
            line = None
    file = None if problem.path is None else str(problem.path)
    return ProblemFileError(message, file=file, key=key, line=line)


# --------------------------------------------------------------------------- discovery
def discover(paths: Iterable[str | Path]) -> list[Path]:
    """Problem files among ``paths``, in the order the paths are given: a file as given, a
    folder as its ``*.toml`` files found recursively and sorted, skipping sweep files (a
    top-level ``[sweep]`` table, see :mod:`obscert.sweep.spec`, :func:`is_sweep_file`).
    A file met twice (by any spelling of its path) is kept at its first place, as first spelt.

    The order depends only on the arguments and the names inside each folder, never on
    where the folders are, so a run reads the same from any working directory.

    Raises
    ------
    ProblemFileError
        For a path that does not exist.
    """
    found: dict[Path, Path] = {}  # resolved path -> the path as first given
    for item in paths:
        p = Path(item)
        if p.is_dir():
            inside = sorted(q for q in p.rglob("*.toml") if q.is_file() and not is_sweep_file(q))
        elif p.is_file():
            inside = [p]
        else:
            raise ProblemFileError("no such file or directory", file=str(p))
        for q in inside:
            found.setdefault(q.resolve(), q)
    return list(found.values())


def is_sweep_file(path: str | Path) -> bool:
    """True when ``path`` parses as TOML with a top-level ``[sweep]`` table (a sweep file
    of :mod:`obscert.sweep`, not a problem file)."""
    try:
        doc = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError, ValueError):
        return False
    return isinstance(doc.get("sweep"), dict)
