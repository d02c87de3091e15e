"""The schema table of problem files and its checks: key types, choices, error lines.

:mod:`obscert.problems.loading` documents the schema (every table and key) and loads files;
this module holds the table it checks against (``SCHEMA``: table -> key -> type tag),
the required keys, the allowed choices (:data:`VERDICTS`, :data:`OBJECTIVES`,
:data:`CERTIFY_METHODS`, :data:`FLIGHT_VERDICTS`, :data:`MANOEUVRES`), the type tests
behind the tags, the short descriptions of a found value used in messages, and the
best-effort search for the line of a dotted key (:func:`find_line`), and the document-wide
checks that the TOML parser leaves to its caller: integers outside the 64-bit range
(:func:`oversized_integer`), builder parameter values (:func:`is_param_value`), and where
a too deeply nested value or an overlong integer sits when the parser gives up without a
position (:func:`_parser_limit_site`).
"""

from __future__ import annotations

import math
import re
import reprlib
import sys
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..errors import ProblemFileError

__all__ = ["VERDICTS", "OBJECTIVES", "CERTIFY_METHODS", "FLIGHT_VERDICTS", "MANOEUVRES",
           "find_line", "kind", "short", "is_param_value", "read_toml", "read_text"]

VERDICTS = ("detectable", "not_detectable", "inconclusive")
OBJECTIVES = ("decay", "region", "h2", "hinf")
CERTIFY_METHODS = ("auto", "lyapunov", "lmi")

#: Verdicts of a ``[flight]`` problem: the rank over its interval (seed eq. 4-7).
FLIGHT_VERDICTS = ("observable", "not_observable", "inconclusive")
#: Named manoeuvres of ``[flight] manoeuvre`` (:mod:`obscert.models.flight`).
MANOEUVRES = ("stationary", "two_position", "accelerate_then_turn")

# type tags of the schema
_STR, _BOOL, _INT, _FLOAT, _MATRIX, _NAMES, _TABLE, _TABLES = (
    "a string", "a boolean", "an integer", "a number", "a matrix (array of equal-length arrays of numbers)",
    "a list of strings", "a table", "an array of tables")
_NUMBERS = "a list of numbers"
#: The type of ``[system]`` ``A`` and ``C``: numbers or expressions of the parameters.
EXPR_MATRIX = "a matrix (array of equal-length arrays of numbers or expression strings)"
#: [system] matrices: dense, or a table of entries by name (obscert.problems.named_matrices)
SYSTEM_MATRIX = ("a matrix (array of equal-length arrays of numbers) or a table of entries "
                 "(row name, then column name = number)")
_SAMPLES = "a list of 3 numbers or an array of such lists (one per sample time)"
_COVARIANCE = "a number, a list of numbers (a diagonal) or a matrix"

#: Every table of a problem file and its keys, each with the type it must have.
SCHEMA: dict[str, dict[str, str]] = {
    "problem": {"name": _STR, "source": _STR, "description": _STR},
    "model": {"builder": _STR, "params": _TABLE},
    "system": {"A": EXPR_MATRIX, "C": EXPR_MATRIX, "B": SYSTEM_MATRIX, "D": SYSTEM_MATRIX,
               "dt": _FLOAT,
               "state_names": _NAMES, "output_names": _NAMES, "input_names": _NAMES},
    "tolerances": {"rank_rtol": _FLOAT, "stability_rtol": _FLOAT, "stability_atol": _FLOAT,
                   "gap_warn": _FLOAT, "data_rtol": _FLOAT, "covering_evaluations": _INT,
                   "refine_evaluations": _INT, "level_set_evaluations": _INT,
                   "level_set_refine_evaluations": _INT},
    "certify": {"exact": _BOOL, "decay_rate": _FLOAT, "method": _STR, "robust": _BOOL},
    "synthesize": {"objective": _STR, "decay_rate": _FLOAT, "maximize_decay": _BOOL,
                   "Q": _MATRIX, "R": _MATRIX, "G": _MATRIX, "N": _MATRIX, "weight": _MATRIX,
                   "E": _MATRIX, "region": _TABLE, "max_gain_norm": _FLOAT, "vertices": _TABLES},
    "export": {"format": _STR, "dt": _FLOAT, "form": _STR, "dtype": _STR, "output": _STR},
    "flight": {"builder": _STR, "params": _TABLE, "manoeuvre": _STR, "manoeuvre_params": _TABLE,
               "times": _NUMBERS, "attitude": _SAMPLES, "velocity": _SAMPLES,
               "specific_force": _SAMPLES, "interpolation": _STR, "t0": _FLOAT, "tf": _FLOAT,
               "degree": _TABLE},
    "expect": {"rank": _INT, "observable": _BOOL, "verdict": _STR, "unobservable_states": _NAMES,
               "min_decay_rate": _FLOAT, "interval_rank": _INT, "ratio_max": _TABLE,
               "ratio_min": _TABLE, "distance_lower_min": _FLOAT,
               "distance_upper_max": _FLOAT, "paper_claim": _STR, "note": _STR},
    "parametric": {"params": _NAMES, "fixed": _TABLE, "nominal": _TABLE, "generic_rank": _INT,
                   "conditions": _NAMES},
}
#: ``[flight.degree]``: the inputs of :func:`obscert.degree_of_observability`.
FLIGHT_DEGREE = {"P0": _COVARIANCE, "R": _COVARIANCE, "Q": _COVARIANCE, "G": _MATRIX}
#: ``[expect]`` keys that only a ``[flight]`` problem has.
FLIGHT_ONLY = ("interval_rank", "ratio_max", "ratio_min")
#: ``[expect]`` keys that a ``[flight]`` problem cannot have.
TIME_INVARIANT_ONLY = ("rank", "verdict", "min_decay_rate")
#: The LMI region kinds of ``[synthesize.region]`` and how many numbers each takes.
REGION_KINDS = {"half_plane": 1, "sector": 1, "disk": 2, "vertical_strip": 2}
#: The keys each table must have.
REQUIRED = {"problem": ("name",), "model": ("builder",), "system": ("A", "C"), "parametric": ("params",),
            "flight": ("builder",), "flight.degree": ("P0", "R")}
#: The allowed values of the keys that take one of a few strings, by ``(table, key)``.
CHOICES = {("certify", "method"): CERTIFY_METHODS, ("synthesize", "objective"): OBJECTIVES,
           ("export", "format"): ("c", "json"), ("export", "form"): ("filter", "predictor"),
           ("export", "dtype"): ("float32", "float64"),
           ("expect", "verdict"): VERDICTS, ("flight", "builder"): ("ned15", "sins16"),
           ("flight", "manoeuvre"): MANOEUVRES, ("flight", "interpolation"): ("linear", "previous")}


def is_number(v: Any) -> bool:
    """Whether ``v`` is a TOML number (an integer or a float, not a boolean)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool)


_TYPE_TESTS: dict[str, Callable[[Any], bool]] = {
    _STR: lambda v: isinstance(v, str),
    _BOOL: lambda v: isinstance(v, bool),
    _INT: lambda v: isinstance(v, int) and not isinstance(v, bool),
    _FLOAT: is_number,
    _NAMES: lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v),
    _TABLE: lambda v: isinstance(v, dict),
    _TABLES: lambda v: isinstance(v, list) and all(isinstance(x, dict) for x in v),
    _NUMBERS: lambda v: isinstance(v, list) and all(is_number(x) for x in v),
    # shapes against the sample times and finiteness are checked by FlightProfile
    _SAMPLES: lambda v: isinstance(v, list) and (all(is_number(x) for x in v) or all(
        isinstance(row, list) and all(is_number(x) for x in row) for row in v)),
    _COVARIANCE: lambda v: is_number(v) or (isinstance(v, list) and (
        all(is_number(x) for x in v) or _TYPE_TESTS[_MATRIX](v))),
    EXPR_MATRIX: lambda v: isinstance(v, list) and all(
        isinstance(row, list) and len(row) == len(v[0]) and all(is_number(x) or isinstance(x, str)
                                                                for x in row) for row in v),
    # shapes against the other matrices and finiteness are checked by as_real_matrix
    _MATRIX: lambda v: isinstance(v, list) and all(
        isinstance(row, list) and len(row) == len(v[0]) and all(is_number(x) for x in row)
        for row in v),
    # the entries of a table are checked by obscert.problems.named_matrices
    SYSTEM_MATRIX: lambda v: isinstance(v, dict) or _TYPE_TESTS[_MATRIX](v),
}


#: TOML 1.0, "Integer": 64-bit signed integers must be handled losslessly and a parser must
#: reject any other; :mod:`tomllib` accepts integers of any size, so the loader checks.
_INT64_MIN, _INT64_MAX = -(2**63), 2**63 - 1


def _is_scalar(v: Any) -> bool:
    return isinstance(v, (str, bool, int, float))


def is_param_value(v: Any) -> bool:
    """A builder keyword value: a number, string or boolean, or a flat array of them
    (every builder of :data:`obscert.models.BUILDERS` takes nothing else)."""
    return _is_scalar(v) or (isinstance(v, list) and all(_is_scalar(x) for x in v))


def oversized_integer(doc: dict[str, Any]) -> tuple[str, str, int] | None:
    """The first integer of ``doc`` (document order) outside ``[-2**63, 2**63 - 1]``.

    Returns ``(dotted key, entry index inside the key's array or "", value)`` or ``None``.
    The walk is iterative: the depth of ``doc`` is whatever the parser accepted.
    """
    stack: list[tuple[str, str, Any]] = [("", "", doc)]
    while stack:
        key, index, value = stack.pop()
        if isinstance(value, dict):
            prefix = key + index
            stack.extend((f"{prefix}.{k}" if prefix else str(k), "", v)
                         for k, v in reversed(list(value.items())))
        elif isinstance(value, list):  # floats cannot be oversized: skip them (long rows)
            stack.extend((key, f"{index}[{i}]", v) for i, v in reversed(list(enumerate(value)))
                         if type(v) is not float)
        elif (isinstance(value, int) and not isinstance(value, bool)
              and not _INT64_MIN <= value <= _INT64_MAX):
            return key, index, value
    return None


def int_text(value: int) -> str:
    """A (possibly huge) integer for messages: its digits up to 30 of them, else their
    count (never converted to text in full, which Python limits)."""
    if -(10**30) < value < 10**30:
        return str(value)
    digits = math.floor(math.log10(abs(value))) + 1  # log10 may round either way near 10**k
    digits += (10**digits <= abs(value)) - (10 ** (digits - 1) > abs(value))
    return f"with {digits} digits"


def has_type(value: Any, want: str) -> bool:
    """Whether ``value`` has the schema type ``want`` (one of the type tags of :data:`SCHEMA`)."""
    return bool(_TYPE_TESTS[want](value))


def kind(value: Any) -> str:
    """The TOML kind of ``value`` for messages ("a number", "a table", ...)."""
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    return type(value).__name__


_SHORT_REPR = reprlib.Repr()
_SHORT_REPR.maxlevel = 4


def short(value: Any) -> str:
    """``repr(value)`` cut to 40 characters for messages (huge integers by their size)."""
    if isinstance(value, int) and not isinstance(value, bool) and not -(10**30) < value < 10**30:
        return f"<an integer {int_text(value)}>"
    try:
        text = repr(value)
    except RecursionError:  # nested deeper than the interpreter's stack allows
        text = _SHORT_REPR.repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def find_line(text: str, key: str) -> int | None:
    """Best-effort 1-based line of dotted ``key`` (see the module docstring).

    Table headers are recognised only outside multi-line arrays; a key is found at the
    start of a line under its own table, or inside an inline table / dotted key under an
    enclosing one.  Falls back to the header line of the key's top-level table.
    """
    parts = [re.sub(r"\[\d+\]$", "", p) for p in key.split(".")]
    last = re.escape(parts[-1])
    own = re.compile(rf"^\s*[\"']?{last}[\"']?\s*=")
    nested = re.compile(rf"[{{,.]\s*[\"']?{last}[\"']?\s*=")
    header = re.compile(r"^\s*\[\[?\s*([^\]]+?)\s*\]\]?\s*$")
    current: list[str] = []
    fallback: int | None = None
    depth = 0
    for number, raw in enumerate(text.splitlines(), start=1):
        line = re.sub(r"\"(?:[^\"\\]++|\\.)*+\"|'[^']*'", '""', raw).split("#")[0]
        m = header.match(line) if depth == 0 else None
        if m:
            current = [s.strip().strip("\"'") for s in m.group(1).split(".")]
            if current == parts:
                return number
            if current == parts[:1] and fallback is None:
                fallback = number
            continue
        depth = max(depth + line.count("[") - line.count("]"), 0)
        if current == parts[:-1] and own.search(line):
            return number
        if len(current) < len(parts) - 1 and current == parts[: len(current)] and nested.search(line):
            return number
    return fallback


def _parser_limit_site(text: str, *, nesting: bool) -> tuple[int | None, str | None]:
    """Line and dotted key of a value the parser gave up on without saying where.

    ``nesting=True``: the first line where the brackets/braces (outside strings and
    comments) reach their deepest level; ``nesting=False``: the first line with an integer
    literal longer than Python converts to ``int`` (:func:`sys.get_int_max_str_digits`).
    The key is that of the last assignment at the top nesting level on or before the line,
    under its table header.  ``(None, None)`` when there is no such line.
    """
    most = sys.get_int_max_str_digits()
    long_int = re.compile(rf"\d{{{most + 1},}}" if most else r"(?!)")
    header = re.compile(r"^\s*\[\[?\s*([^\]]+?)\s*\]\]?\s*$")
    assign = re.compile(r"^\s*([A-Za-z0-9_\-\"'.]+?)\s*=")
    table: list[str] = []
    key: str | None = None
    depth = deepest = 0
    site: tuple[int | None, str | None] = (None, None)
    for number, raw in enumerate(text.splitlines(), start=1):
        line = re.sub(r"\"(?:[^\"\\]++|\\.)*+\"|'[^']*'", '""', raw).split("#")[0]
        m = header.match(line) if depth == 0 else None
        if m:
            table = [s.strip().strip("\"'") for s in m.group(1).split(".")]
            continue
        if depth == 0 and (a := assign.match(line)):
            key = ".".join([*table, *(s.strip().strip("\"'") for s in a.group(1).split("."))])
        if not nesting:
            if long_int.search(raw):
                return number, key
            continue
        for ch in line:
            if ch in "[{":
                depth += 1
                if depth > deepest:
                    deepest, site = depth, (number, key)
            elif ch in "]}":
                depth = max(depth - 1, 0)
    return site


def read_text(path: Path, file_kind: str) -> str:
    """The UTF-8 text of a ``file_kind`` file (``"problem"``, ``"sweep"``), or a
    :class:`~obscert.errors.ProblemFileError` naming the file and why it cannot be read."""
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        detail = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ProblemFileError(f"cannot read {file_kind} file ({detail})",
                               file=str(path)) from None


def read_toml(text: str, file: str | None, *, file_kind: str = "problem") -> dict[str, Any]:
    """Parse ``text`` with :mod:`tomllib`, turning every parser failure into a
    :class:`~obscert.errors.ProblemFileError` that names the file and, where it can be
    found, the line and key.

    Syntax errors carry the line :mod:`tomllib` reports (the last line with text for "at
    end of document"); nesting too deep for the parser's recursion and integer literals
    longer than Python converts (``ValueError``) are located by :func:`_parser_limit_site`.
    ``file_kind`` names the file type in the nesting message (``"problem"``, ``"sweep"``).
    """
    line: int | None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"at line (\d+)", str(exc))
        line = int(m.group(1)) if m else (len(text.splitlines()) or 1)
        raise ProblemFileError(f"TOML syntax error: {exc}", file=file, line=line) from None
    except RecursionError:
        line, key = _parser_limit_site(text, nesting=True)
        raise ProblemFileError("arrays or inline tables nested too deeply for the TOML parser "
                               f"({file_kind} files need at most 3 levels)",
                               file=file, key=key, line=line) from None
    except ValueError as exc:  # an integer literal beyond Python's text-to-int limit
        line, key = _parser_limit_site(text, nesting=False)
        raise ProblemFileError(f"TOML value cannot be read ({exc})", file=file, key=key,
                               line=line) from None
