"""TOML problem files: schema, loading and discovery.

A problem file names one linear system, either through a model builder of
:data:`obscert.models.BUILDERS` or by explicit matrices, plus optional settings for
certification and observer synthesis and optional expectations that turn the file into a
regression test (``obscert check``).  Schema (every table and key; anything else is an
error)::

    [problem]     name (str, required), source (str), description (str)
    [model]       builder (str, required: a registry name, or "package.module:function",
                  :mod:`obscert.problems.imported_builder`), params (table of builder keywords)
    [system]      A, C (matrices, required), B, D (matrices), dt (float > 0),
                  state_names, output_names, input_names (lists of str); a matrix is
                  dense or a table of its entries by name, ``A.dv_N.phi_E = -9.81``
                  (:mod:`obscert.problems.named_matrices`)
    [tolerances]  rank_rtol, stability_rtol, stability_atol, gap_warn, data_rtol (floats;
                  data_rtol in [0, 1), default rank_rtol: the data's relative precision)
    [certify]     exact (bool), decay_rate (float), method ("auto" | "lyapunov" | "lmi"),
                  robust (bool, default true; false: the fast verdict about the numbers)
    [synthesize]  objective ("decay" | "region" | "h2" | "hinf"), decay_rate (float),
                  maximize_decay (bool), Q, R, G, N, weight, E (matrices), region (table),
                  max_gain_norm (float), vertices (array of tables of builder keywords)
    [export]      format ("c" | "json"), dt (float > 0), form ("filter" | "predictor"),
                  dtype ("float32" | "float64"), output (str, a path relative to the
                  working directory): what ``obscert synthesize`` exports
    [synthesize.region]  half_plane = alpha, sector = theta, disk = [center, radius],
                  vertical_strip = [alpha1, alpha2] (several keys: their intersection;
                  see :mod:`obscert.lmi.regions`)
    [flight]      builder ("ned15" | "sins16", required), params (table), manoeuvre (str),
                  manoeuvre_params (table), times (list of float), attitude, velocity,
                  specific_force (triples or one triple per time), interpolation
                  ("linear" | "previous"), t0, tf (floats), degree (table)
    [flight.degree]  P0, R (required), Q (number, vector or matrix), G (matrix)
    [parametric]  params (list of str, required), fixed, nominal (tables), generic_rank
                  (int), conditions (list of str): see :mod:`obscert.problems.parametric_table`
                  ([system] A and C may then hold expression strings)
    [expect]      rank (int), observable (bool), verdict (str), unobservable_states
                  (list of str, compared as a set), min_decay_rate (float),
                  interval_rank (int), ratio_max, ratio_min (tables of state = number),
                  distance_lower_min, distance_upper_max (floats >= 0: bounds on the proven
                  bracket of the relative distance to non-detectability),
                  paper_claim (str, not checked), note (str, not checked)

Exactly one of ``[model]``, ``[system]`` and ``[flight]`` must be present.  A ``[flight]``
problem (:mod:`obscert.problems.flight_table`, which documents its keys) has no ``[certify]`` or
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

Package layout.  This module parses and checks the document (:func:`parse_problem`); the
loaded :class:`~obscert.problems.problem.Problem` and its tables are in
:mod:`obscert.problems.problem`, the ``[certify]``, ``[synthesize]`` and ``[expect]`` values in
:mod:`obscert.problems.options`, reading and finding files in :mod:`obscert.problems.files`, the
schema table, its type tests and the line search in :mod:`obscert.problems.schema`, and the
``[expect]`` checks and the certify-and-check run in :mod:`obscert.problems.expectations`.  The
package :mod:`obscert.problems` exports their public names.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from ..errors import ModelError, ProblemFileError
from ..system import LinearSystem
from ..tolerances import Tolerances
from .flight_table import parse_flight
from .imported_builder import import_builder, is_import_reference
from .named_matrices import resolve_named_matrices
from .options import parse_certify, parse_expect, parse_synthesize
from .parametric_table import has_expressions, nominal_system_table, parse_parametric
from .problem import CertifyOptions, ExportOptions, Problem, SynthesizeOptions
from .schema import (
    CHOICES,
    EXPR_MATRIX,
    REQUIRED,
    SCHEMA,
    SYSTEM_MATRIX,
    find_line,
    has_type,
    int_text,
    is_param_value,
    kind,
    oversized_integer,
    read_toml,
    short,
)

__all__ = ["parse_problem"]


def parse_problem(text: str, path: str | Path | None = None, *,
                  allow_imports: bool = True) -> Problem:
    """Validate the TOML ``text`` of a problem file; ``path`` is used in messages.

    A ``builder = "package.module:function"`` imports that module (from the file's
    directory first, :mod:`obscert.problems.imported_builder`) and runs the function:
    ``allow_imports=False`` refuses such a file instead (files from someone else).

    Besides :mod:`tomllib`'s syntax errors, three limits of the parser are turned into
    :class:`~obscert.errors.ProblemFileError`: nesting too deep for its recursion, integer
    literals longer than Python converts (``ValueError``), and integers outside TOML's
    64-bit range, which :mod:`tomllib` accepts although TOML 1.0 requires their rejection.
    """
    where = None if path is None else str(path)
    doc = read_toml(text, where)
    loader = _Loader(doc, text, where, None if path is None else Path(path), allow_imports)
    big = oversized_integer(doc)
    if big is not None:
        key, index, value = big
        entry = f" (entry {index})" if index else ""
        raise loader.fail(key, f"integer{entry} {int_text(value)} is outside the 64-bit range "
                          "TOML allows (-2**63 .. 2**63 - 1); write large values as floats")
    return loader.problem()


class _Loader:
    """Schema checks with error positions; one instance per file."""

    def __init__(self, doc: dict[str, Any], text: str, file: str | None, path: Path | None,
                 allow_imports: bool = True):
        self.doc, self.text, self.file, self.path = doc, text, file, path
        self.allow_imports = allow_imports

    def fail(self, key: str, message: str) -> ProblemFileError:
        return ProblemFileError(message, file=self.file, key=key, line=find_line(self.text, key))

    def problem(self) -> Problem:
        for table, value in self.doc.items():
            if table not in SCHEMA:
                raise self.fail(table, f"unknown table [{table}]; known tables: {sorted(SCHEMA)}")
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
            system_table = self.doc["system"]
            if has_expressions(system_table):
                system_table = nominal_system_table(system_table, self.doc["parametric"], self.fail)
            system = self.explicit_system(system_table)
        return Problem(
            name=meta["name"], source=meta.get("source", ""),
            description=meta.get("description", ""), path=self.path, system=system,
            builder=builder, params=params, tolerances=self.tolerances(),
            certify=parse_certify(self.doc, system, self.fail),
            synthesize=parse_synthesize(self.doc, system, builder, dict(params), self.fail,
                                        self.build),
            expect=parse_expect(self.doc, system, self.fail), raw=MappingProxyType(self.doc),
            export=self.export_options(),
            parametric=parse_parametric(self.doc, self.fail),
        )

    def export_options(self) -> ExportOptions:
        """``[export]`` (type-checked and its choices checked): ``dt`` finite and positive."""
        table = dict(self.doc.get("export", {}))
        if "dt" in table:
            table["dt"] = float(table["dt"])
            if not (math.isfinite(table["dt"]) and table["dt"] > 0):
                raise self.fail("export.dt", f"must be a finite positive number, found {table['dt']!r}")
        return ExportOptions(**table)

    def flight_problem(self, meta: Mapping[str, Any]) -> Problem:
        """A ``[flight]`` problem: no ``[certify]`` or ``[synthesize]`` (they are about a
        time-invariant system); the system at ``t0`` gives names and dimensions."""
        for table in ("certify", "synthesize", "export", "parametric"):
            if table in self.doc:
                raise self.fail(table, f"[{table}] applies to a time-invariant [model] or [system]; "
                                "a [flight] problem is analysed over its interval (remove the table)")
        spec, system = parse_flight(self.doc["flight"], self.fail)
        return Problem(
            name=meta["name"], source=meta.get("source", ""),
            description=meta.get("description", ""), path=self.path, system=system,
            builder=spec.builder, params=spec.params, tolerances=self.tolerances(),
            certify=CertifyOptions(), synthesize=SynthesizeOptions(),
            expect=parse_expect(self.doc, system, self.fail, spec), raw=MappingProxyType(self.doc),
            flight=spec,
        )

    def check_table(self, table: str, values: dict[str, Any]) -> None:
        spec = SCHEMA[table]
        for key, value in values.items():
            dotted = f"{table}.{key}"
            if key not in spec:
                raise self.fail(dotted, f"unknown key '{key}' in [{table}]; known keys: {sorted(spec)}")
            want = spec[key]
            if want == EXPR_MATRIX and "parametric" not in self.doc:
                # expression entries only with a [parametric] table; without one a matrix is
                # dense numbers or a table of entries by name (obscert.problems.named_matrices)
                want = SYSTEM_MATRIX
            if not has_type(value, want):
                raise self.fail(dotted, f"must be {want}, found {kind(value)} {short(value)}")
            choices = CHOICES.get((table, key))
            if choices is not None and value not in choices:
                raise self.fail(dotted, f"must be one of {list(choices)}, found {short(value)}")
        for key in REQUIRED.get(table, ()):
            if key not in values:
                raise self.fail(table, f"[{table}] needs the key '{key}'")

    def build(self, builder: str, params: dict[str, Any], where: str) -> LinearSystem:
        from ..models import BUILDERS, builder_parameters

        function: Callable[..., LinearSystem]
        if is_import_reference(builder):
            try:
                imported = import_builder(builder, None if self.path is None else self.path.parent,
                                          allow_imports=self.allow_imports)
            except ModelError as exc:
                raise self.fail("model.builder", str(exc)) from None
            names, required = imported.parameters(), imported.required()
            function = imported
        elif builder not in BUILDERS:
            raise self.fail("model.builder", f"unknown builder {short(builder)}; known builders: "
                            f"{sorted(BUILDERS)} or \"package.module:function\" (your own)")
        else:
            sig = builder_parameters(builder).parameters
            names = list(sig)
            required = [k for k, prm in sig.items() if prm.default is prm.empty]
            function = BUILDERS[builder]
        for key, value in params.items():
            if names is not None and key not in names:
                raise self.fail(f"{where}.{key}", f"builder {builder!r} has no parameter '{key}'; "
                                f"accepted: {names}")
            if not is_param_value(value):
                raise self.fail(f"{where}.{key}", "a builder parameter must be a number, a string, "
                                f"a boolean or a flat array of them, found {kind(value)} {short(value)}")
        missing = [k for k in required if k not in params]
        if missing:
            raise self.fail(where, f"builder {builder!r} needs parameter(s) {missing}")
        try:
            # overflow or NaN while building means values beyond binary64, not a model
            with np.errstate(over="raise", invalid="raise", divide="raise"):
                return function(**params)
        except ArithmeticError as exc:  # FloatingPointError, OverflowError
            raise self.fail(where, f"builder {builder!r} cannot evaluate these parameter values in "
                            f"binary64 arithmetic ({exc})") from None
        except (ModelError, TypeError, ValueError) as exc:  # bad values from the file
            if is_import_reference(builder) and not isinstance(exc, ModelError):
                raise self.fail("model.builder", f"builder {builder!r} raised "
                                f"{type(exc).__name__}: {exc}") from None
            m = re.search(r"parameter (\w+)", str(exc))
            key = f"{where}.{m.group(1)}" if m and m.group(1) in params else where
            if is_import_reference(builder) and str(exc).startswith("builder"):
                key = "model.builder"
            raise self.fail(key, str(exc)) from None
        except Exception as exc:
            if not is_import_reference(builder):
                raise
            # your own builder: whatever else it raises is reported against the file
            raise self.fail("model.builder", f"builder {builder!r} raised "
                            f"{type(exc).__name__}: {exc}") from None

    def explicit_system(self, table: dict[str, Any]) -> LinearSystem:
        table = resolve_named_matrices(table, self.fail)
        try:
            return LinearSystem(**table)
        except ModelError as exc:
            m = re.match(r"(?:matrix |tolerance )?(\w+)", str(exc))
            key = f"system.{m.group(1)}" if m and m.group(1) in table else "system"
            raise self.fail(key, str(exc)) from None

    def tolerances(self) -> Tolerances:
        budgets = ("covering_evaluations", "refine_evaluations", "level_set_evaluations",
                   "level_set_refine_evaluations")  # counts, kept integers
        given: dict[str, Any] = {k: (v if k in budgets else float(v))
                                 for k, v in self.doc.get("tolerances", {}).items()}
        try:
            return Tolerances(**given)
        except ModelError as exc:
            m = re.search(r"tolerance (\w+)", str(exc))
            raise self.fail(f"tolerances.{m.group(1)}" if m else "tolerances", str(exc)) from None
