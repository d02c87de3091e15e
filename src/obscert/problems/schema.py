"""The schema table of problem files and its checks: key types, choices, error lines.

:mod:`obscert.problems.loading` documents the schema (every table and key) and loads files;
this module holds the table it checks against (``_SCHEMA``: table -> key -> type tag),
the required keys, the allowed choices (:data:`VERDICTS`, :data:`OBJECTIVES`,
:data:`CERTIFY_METHODS`), the type tests behind the tags, the short descriptions of a
found value used in messages, and the best-effort search for the line of a dotted key
(:func:`_find_line`).
"""

from __future__ import annotations

import re
from typing import Any

__all__ = ["VERDICTS", "OBJECTIVES", "CERTIFY_METHODS"]

VERDICTS = ("detectable", "not_detectable", "inconclusive")
OBJECTIVES = ("decay", "region", "h2", "hinf")
CERTIFY_METHODS = ("auto", "lyapunov", "lmi")

# type tags of the schema
_STR, _BOOL, _INT, _FLOAT, _MATRIX, _NAMES, _TABLE, _TABLES = (
    "a string", "a boolean", "an integer", "a number", "a matrix (array of equal-length arrays of numbers)",
    "a list of strings", "a table", "an array of tables")

_SCHEMA: dict[str, dict[str, str]] = {
    "problem": {"name": _STR, "source": _STR, "description": _STR},
    "model": {"builder": _STR, "params": _TABLE},
    "system": {"A": _MATRIX, "C": _MATRIX, "B": _MATRIX, "D": _MATRIX, "dt": _FLOAT,
               "state_names": _NAMES, "output_names": _NAMES, "input_names": _NAMES},
    "tolerances": {"rank_rtol": _FLOAT, "stability_rtol": _FLOAT, "stability_atol": _FLOAT,
                   "gap_warn": _FLOAT},
    "certify": {"exact": _BOOL, "decay_rate": _FLOAT, "method": _STR},
    "synthesize": {"objective": _STR, "decay_rate": _FLOAT, "maximize_decay": _BOOL,
                   "Q": _MATRIX, "R": _MATRIX, "G": _MATRIX, "N": _MATRIX, "weight": _MATRIX,
                   "E": _MATRIX, "region": _TABLE, "max_gain_norm": _FLOAT, "vertices": _TABLES},
    "expect": {"rank": _INT, "observable": _BOOL, "verdict": _STR, "unobservable_states": _NAMES,
               "min_decay_rate": _FLOAT, "paper_claim": _STR, "note": _STR},
}
_REGION_KINDS = {"half_plane": 1, "sector": 1, "disk": 2, "vertical_strip": 2}
_REQUIRED = {"problem": ("name",), "model": ("builder",), "system": ("A", "C")}
_CHOICES = {("certify", "method"): CERTIFY_METHODS, ("synthesize", "objective"): OBJECTIVES,
            ("expect", "verdict"): VERDICTS}


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


_TYPE_TESTS = {
    _STR: lambda v: isinstance(v, str),
    _BOOL: lambda v: isinstance(v, bool),
    _INT: lambda v: isinstance(v, int) and not isinstance(v, bool),
    _FLOAT: _is_number,
    _NAMES: lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v),
    _TABLE: lambda v: isinstance(v, dict),
    _TABLES: lambda v: isinstance(v, list) and all(isinstance(x, dict) for x in v),
    # shapes against the other matrices and finiteness are checked by as_real_matrix
    _MATRIX: lambda v: isinstance(v, list) and all(
        isinstance(row, list) and len(row) == len(v[0]) and all(_is_number(x) for x in row)
        for row in v),
}


def _has_type(value: Any, want: str) -> bool:
    return bool(_TYPE_TESTS[want](value))


def _kind(value: Any) -> str:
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


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _find_line(text: str, key: str) -> int | None:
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
        line = re.sub(r"\"(?:[^\"\\]|\\.)*\"|'[^']*'", '""', raw).split("#")[0]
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
