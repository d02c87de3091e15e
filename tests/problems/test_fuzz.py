"""Problem files under fuzzing: hostile TOML ends in a ProblemFileError, never a crash.

Property-based (hypothesis): documents are built from two small valid problems (an explicit
2-state system and a ``sins16`` builder model) by one hostile change each: a value of the
wrong type, a ragged, empty or non-finite matrix, an integer beyond 64 bits, an unknown
key or table, deep nesting, a very long line, a duplicate table, broken syntax, undecodable
bytes, a wrong builder or builder parameter, a bad ``[expect]``/``[certify]`` value.  Each
must raise :class:`~obscert.errors.ProblemFileError` naming the file and (except for
syntax and encoding errors, which name the line or nothing inside the file) the key; and
the command line must answer exit code 4 with that message and no traceback.  Random
corruptions that may or may not leave a valid file must either load or raise the same way.

Runs are bounded and deterministic (``derandomize``); set ``OBSCERT_FUZZ_EXAMPLES=N`` for a
longer randomised campaign.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import timedelta
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from obscert.cli import run
from obscert.errors import ProblemFileError
from obscert.models import BUILDERS
from obscert.problems import CERTIFY_METHODS, VERDICTS, load_problem, parse_problem

_RUNS = int(os.environ.get("OBSCERT_FUZZ_EXAMPLES", "0"))
FUZZ = settings(max_examples=_RUNS or 60, deadline=timedelta(seconds=10), derandomize=not _RUNS,
                database=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
CLI_FUZZ = settings(FUZZ, max_examples=_RUNS or 25)


# --------------------------------------------------------------------------- TOML text
@dataclass(frozen=True)
class Raw:
    """Text written into the TOML document as it is (literals a value cannot express)."""

    text: str


def toml_key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def toml_value(v: Any) -> str:
    if isinstance(v, Raw):
        return v.text
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string for the printable text used here
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(type(v))


def toml_text(doc: dict[str, dict[str, Any]]) -> str:
    out = []
    for table, body in doc.items():
        out.append(f"[{table}]")
        out.extend(f"{toml_key(k)} = {toml_value(v)}" for k, v in body.items())
    return "\n".join(out) + "\n"


def explicit() -> dict[str, dict[str, Any]]:
    return {"problem": {"name": "fuzz", "source": "tests/problems/test_fuzz.py"},
            "system": {"A": [[-1.0, 0.0], [1.0, -2.0]], "C": [[1.0, 0.0]]},
            "certify": {"exact": False}, "expect": {"rank": 1, "verdict": "detectable"}}


def builder() -> dict[str, dict[str, Any]]:
    return {"problem": {"name": "fuzz-model"},
            "model": {"builder": "sins16", "params": {"angles": [0.1, 0.2, 0.1]}},
            "expect": {"rank": 14}}


def flight() -> dict[str, dict[str, Any]]:
    return {"problem": {"name": "fuzz-flight"},
            "flight": {"builder": "ned15", "params": {"latitude": 0.7}, "manoeuvre": "stationary",
                       "manoeuvre_params": {"duration": 10.0}, "degree": {"P0": 1.0, "R": 1.0}},
            "expect": {"interval_rank": 12, "ratio_min": {"ba_x": 0.5}}}


def sampled_flight() -> dict[str, dict[str, Any]]:
    return {"problem": {"name": "fuzz-samples"},
            "flight": {"builder": "ned15", "params": {"latitude": 0.7}, "times": [0.0, 5.0, 10.0],
                       "attitude": [[0.0, 0.0, 0.0], [0.0, 0.0, 0.5], [0.0, 0.0, 1.0]],
                       "velocity": [0.0, 0.0, 0.0], "t0": 0.0, "tf": 10.0,
                       "degree": {"P0": [1.0] * 15, "R": [1.0, 1.0, 1.0]}},
            "expect": {"ratio_max": {"dr_N": 0.5}}}


@dataclass(frozen=True)
class Case:
    """A hostile file: its bytes, the key the error must name (``None``: no key, only the
    file or a line) and whether it must be invalid (``False``: loading may succeed)."""

    data: bytes
    key: str | None
    invalid: bool = True
    label: str = ""


def case(doc: dict[str, dict[str, Any]], key: str | None, label: str, invalid: bool = True) -> Case:
    return Case(toml_text(doc).encode("utf-8"), key, invalid, label)


# --------------------------------------------------------------------------- strategies
names = st.text("abcdefghijklmnopqrstuvwxyz_-0123456789", min_size=1, max_size=12)
finite = st.floats(-1e3, 1e3, allow_nan=False)
huge_ints = st.one_of(st.integers(2**63, 10**400), st.integers(-(10**400), -(2**63) - 1))
non_finite = st.sampled_from([math.nan, math.inf, -math.inf, Raw("1e400"), Raw("-1e400"),
                              Raw("+nan"), Raw("-inf")])
dates = st.sampled_from([Raw("1979-05-27"), Raw("1979-05-27T07:32:00Z"), Raw("07:32:00")])
nested = st.integers(2, 3000).map(lambda d: Raw("[" * d + "]" * d))
scalars = {
    "str": names, "bool": st.booleans(), "int": st.integers(-5, 5), "float": finite,
    "list": st.lists(finite, max_size=3), "table": st.dictionaries(names, st.integers(), max_size=2),
    "date": dates, "nested": nested,
}
# which kinds each schema type rejects (a float is a number; an int is also a number)
WRONG = {"a string": ["bool", "int", "float", "list", "table", "date", "nested"],
         "a boolean": ["str", "int", "float", "list", "table", "date", "nested"],
         "an integer": ["str", "bool", "float", "list", "table", "date", "nested"],
         "a number": ["str", "bool", "list", "table", "date", "nested"],
         "a matrix": ["str", "bool", "int", "float", "table", "date", "nested"],
         "a list of strings": ["str", "bool", "int", "float", "table", "date", "nested"],
         "a table": ["str", "bool", "int", "float", "list", "date", "nested"],
         "an array of tables": ["str", "bool", "int", "float", "table", "date", "nested"],
         "a list of numbers": ["str", "bool", "int", "float", "table", "date", "nested"],
         "samples": ["str", "bool", "int", "float", "table", "date"],
         "a covariance": ["str", "bool", "table", "date"]}
SCHEMA_TYPES = {  # the documented schema of obscert.problems, key -> type
    "problem": {"name": "a string", "source": "a string", "description": "a string"},
    "model": {"builder": "a string", "params": "a table"},
    "system": {"A": "a matrix", "C": "a matrix", "B": "a matrix", "D": "a matrix", "dt": "a number",
               "state_names": "a list of strings", "output_names": "a list of strings",
               "input_names": "a list of strings"},
    "tolerances": {k: "a number" for k in ("rank_rtol", "stability_rtol", "stability_atol", "gap_warn")},
    "certify": {"exact": "a boolean", "decay_rate": "a number", "method": "a string"},
    "synthesize": {"objective": "a string", "decay_rate": "a number", "maximize_decay": "a boolean",
                   **{k: "a matrix" for k in ("Q", "R", "G", "N", "weight", "E")},
                   "region": "a table", "max_gain_norm": "a number", "vertices": "an array of tables"},
    "flight": {"builder": "a string", "params": "a table", "manoeuvre": "a string",
               "manoeuvre_params": "a table", "times": "a list of numbers", "attitude": "samples",
               "velocity": "samples", "specific_force": "samples", "interpolation": "a string",
               "t0": "a number", "tf": "a number", "degree": "a table"},
    "flight.degree": {"P0": "a covariance", "R": "a covariance", "Q": "a covariance", "G": "a matrix"},
    "expect": {"rank": "an integer", "observable": "a boolean", "verdict": "a string",
               "unobservable_states": "a list of strings", "min_decay_rate": "a number",
               "interval_rank": "an integer", "ratio_max": "a table", "ratio_min": "a table",
               "paper_claim": "a string", "note": "a string"},
}
FLIGHT_EXPECT = ("interval_rank", "ratio_max", "ratio_min")
TABLE_KEYS = [(t, k) for t, keys in SCHEMA_TYPES.items() for k in keys]


def base_for(table: str, key: str) -> dict[str, dict[str, Any]]:
    if table.startswith("flight") or (table == "expect" and key in FLIGHT_EXPECT):
        return flight()
    return builder() if table == "model" or key == "vertices" else explicit()


def put(doc: dict[str, dict[str, Any]], table: str, key: str, value: Any) -> None:
    """``doc[table][key] = value`` for a top-level table or ``flight.degree``."""
    if table == "flight.degree":
        doc["flight"].setdefault("degree", {})[key] = value
    else:
        doc.setdefault(table, {})[key] = value


@st.composite
def wrong_types(draw: st.DrawFn) -> Case:
    table, key = draw(st.sampled_from(TABLE_KEYS))
    kind = draw(st.sampled_from(WRONG[SCHEMA_TYPES[table][key]]))
    value = draw(scalars[kind])
    if SCHEMA_TYPES[table][key] == "a list of strings" and kind == "list" and not value:
        value = [1.0]
    doc = base_for(table, key)
    put(doc, table, key, value)
    return case(doc, f"{table}.{key}", f"{table}.{key} = {kind}")


bad_matrices = st.one_of(
    st.just([]), st.just([[]]), st.just([[], []]),                                   # empty
    st.lists(st.lists(finite, min_size=1, max_size=4), min_size=2, max_size=4)       # ragged
    .filter(lambda m: len({len(r) for r in m}) > 1),
    st.lists(finite, min_size=1, max_size=3),                                        # 1-D
    st.just([[[1.0]]]), st.just([[1.0, "2"]]), st.just([[True]]),                    # 3-D, text, bool
    st.tuples(st.integers(0, 1), st.integers(0, 1), non_finite)                      # NaN, inf, 1e400
    .map(lambda t: [[t[2] if (i, j) == t[:2] else 0.5 for j in range(2)] for i in range(2)]),
    st.integers(10**3, 2 * 10**4).map(lambda n: [[0.25] * n, [0.5] * (n - 1)]),     # long ragged row
)


@st.composite
def hostile_matrices(draw: st.DrawFn) -> Case:
    table, key = draw(st.sampled_from([("system", k) for k in "ACBD"] +
                                      [("synthesize", k) for k in ("Q", "R", "G", "N", "weight", "E")]))
    doc = explicit()
    value = draw(bad_matrices)
    doc.setdefault(table, {})[key] = value
    # without inputs, B (n x 0) and D (p x 0) are legitimately empty
    valid_empty = key in "BD" and value in ([[]], [[], []])
    return case(doc, f"{table}.{key}", f"{table}.{key} bad matrix", invalid=not valid_empty)


@st.composite
def wrong_shapes(draw: st.DrawFn) -> Case:
    key, shape = draw(st.sampled_from([("A", (2, 3)), ("A", (1, 1)), ("C", (1, 3)), ("C", (2, 1)),
                                       ("B", (3, 1)), ("D", (2, 2))]))
    doc = explicit()
    if key == "D":
        doc["system"]["B"] = [[1.0], [0.0]]
    doc["system"][key] = [[draw(finite) for _ in range(shape[1])] for _ in range(shape[0])]
    # which of two mismatched matrices is named is a choice: any key of [system]
    return case(doc, "system", f"system.{key} shape {shape}")


@st.composite
def huge_integers(draw: st.DrawFn) -> Case:
    table, key = draw(st.sampled_from([("system", "dt"), ("tolerances", "rank_rtol"),
                                       ("certify", "decay_rate"), ("expect", "rank"),
                                       ("expect", "min_decay_rate"), ("synthesize", "max_gain_norm"),
                                       ("system", "A"), ("model", "params"), ("flight", "tf"),
                                       ("expect", "interval_rank")]))
    big = draw(huge_ints)
    doc = base_for(table, key)
    if key == "A":
        doc["system"]["A"] = [[-1.0, 0.0], [big, -2.0]]
    elif key == "params":
        doc["model"]["params"]["angles"] = [0.1, big, 0.1]
        key = "params.angles"
    else:
        doc.setdefault(table, {})[key] = big
    return case(doc, f"{table}.{key}", f"{table}.{key} = huge int")


@st.composite
def non_finite_numbers(draw: st.DrawFn) -> Case:
    table, key = draw(st.sampled_from([("system", "dt"), ("tolerances", "rank_rtol"),
                                       ("tolerances", "gap_warn"), ("certify", "decay_rate"),
                                       ("synthesize", "decay_rate"), ("synthesize", "max_gain_norm"),
                                       ("model", "params.angles"), ("model", "params.g"),
                                       ("flight", "t0"), ("flight", "tf")]))
    bad = draw(non_finite)
    doc = base_for(table, key)
    if key.startswith("params."):
        doc["model"]["params"][key[7:]] = [0.1, bad, 0.1] if key.endswith("angles") else bad
    else:
        doc.setdefault(table, {})[key] = bad
    return case(doc, f"{table}.{key}", f"{table}.{key} = {bad}")


@st.composite
def unknown_keys(draw: st.DrawFn) -> Case:
    name = draw(names)
    where = draw(st.sampled_from(["top", *SCHEMA_TYPES, "params", "region"]))
    doc = (builder() if where in ("model", "params") else
           flight() if where.startswith("flight") else explicit())
    if where == "top":
        if name in SCHEMA_TYPES:
            name += "_x"
        doc[name] = {"a": 1}
        return case(doc, name, f"table [{name}]")
    if where == "params":
        doc["model"]["params"][name + "_zz"] = 1.0
        return case(doc, f"model.params.{name}_zz", "unknown builder parameter")
    if where == "region":
        doc["synthesize"] = {"region": {name + "_zz": 1.0}}
        return case(doc, f"synthesize.region.{name}_zz", "unknown region")
    if name in SCHEMA_TYPES[where]:
        name += "_zz"
    put(doc, where, name, draw(scalars[draw(st.sampled_from(sorted(scalars)))]))
    return case(doc, f"{where}.{name}", f"unknown key {where}.{name}")


@st.composite
def deep_nesting(draw: st.DrawFn) -> Case:
    depth = draw(st.integers(2, 5000))
    inline = draw(st.booleans())
    value = Raw("{a = " * depth + "1" + "}" * depth) if inline else Raw("[" * depth + "]" * depth)
    table, key = draw(st.sampled_from([("expect", "note"), ("system", "A"), ("model", "params"),
                                       ("certify", "decay_rate"), ("problem", "name")]))
    doc = base_for(table, key)
    doc.setdefault(table, {})[key] = value
    return case(doc, f"{table}.{key}", f"depth {depth} at {table}.{key}")


@st.composite
def long_lines(draw: st.DrawFn) -> Case:
    n = draw(st.integers(10**4, 3 * 10**5))
    table, key = draw(st.sampled_from([("expect", "rank"), ("system", "dt"), ("certify", "method"),
                                       ("model", "builder")]))
    doc = base_for(table, key)
    doc.setdefault(table, {})[key] = Raw(json.dumps("x" * n))
    return case(doc, f"{table}.{key}", f"{n}-character string at {table}.{key}")


@st.composite
def bad_choices(draw: st.DrawFn) -> Case:
    which = draw(st.sampled_from(["builder", "param", "verdict", "method", "objective", "rank",
                                  "states", "min_rate", "ct_rate", "dt_rate", "region", "gain"]))
    doc = builder() if which in ("builder", "param") else explicit()
    word = draw(names)
    if which == "builder":
        doc["model"]["builder"] = word if word not in BUILDERS else word + "_x"
        return case(doc, "model.builder", "builder name")
    if which == "param":
        key = draw(st.sampled_from(["angles", "alpha_gyro", "specific_force", "sequence", "measure",
                                    "include", "g", "earth_radius"]))
        value = draw(st.one_of(st.just("no-such-choice"), st.lists(names, min_size=1, max_size=2),
                               st.lists(finite, min_size=4, max_size=5), st.floats(-1e3, 0.0),
                               dates, st.dictionaries(names, st.integers(), min_size=1, max_size=2)))
        doc["model"]["params"][key] = value
        return case(doc, f"model.params.{key}", f"builder parameter {key} = {value!r}", invalid=False)
    if which in ("verdict", "method", "objective"):
        table, choices = {"verdict": ("expect", VERDICTS), "method": ("certify", CERTIFY_METHODS),
                          "objective": ("synthesize", ("decay", "region", "h2", "hinf"))}[which]
        doc.setdefault(table, {})[which] = word if word not in choices else word + "_x"
        return case(doc, f"{table}.{which}", f"{which} = {word}")
    if which == "rank":
        doc["expect"]["rank"] = draw(st.one_of(st.integers(-(2**63), -1), st.integers(3, 2**63 - 1)))
        return case(doc, "expect.rank", "rank out of range")
    if which == "states":
        doc["expect"]["unobservable_states"] = ["x1", "not_a_state_" + word]
        return case(doc, "expect.unobservable_states", "unknown state")
    if which == "min_rate":
        doc["expect"]["min_decay_rate"] = draw(st.sampled_from([math.nan, Raw("-nan")]))
        return case(doc, "expect.min_decay_rate", "min_decay_rate nan")
    if which == "ct_rate":
        doc["certify"]["decay_rate"] = draw(st.one_of(st.floats(max_value=-1e-300), non_finite))
        return case(doc, "certify.decay_rate", "continuous-time decay_rate")
    if which == "dt_rate":
        doc["system"]["dt"] = 0.1
        doc["certify"]["decay_rate"] = draw(st.one_of(st.floats(max_value=0.0),
                                                      st.floats(min_value=1.0 + 1e-15), non_finite))
        return case(doc, "certify.decay_rate", "discrete-time decay factor")
    if which == "region":
        kind, value = draw(st.sampled_from([("disk", [0.0, -1.0]), ("disk", [0.0, 0.0]), ("sector", 2.0),
                                            ("sector", -0.1), ("vertical_strip", [2.0, 1.0]),
                                            ("half_plane", math.inf), ("disk", [1.0]), ("sector", "x")]))
        doc["synthesize"] = {"region": {kind: value}}
        return case(doc, f"synthesize.region.{kind}", f"region {kind} = {value!r}")
    doc["synthesize"] = {"max_gain_norm": draw(st.one_of(st.floats(max_value=0.0), non_finite))}
    return case(doc, "synthesize.max_gain_norm", "max_gain_norm")


@st.composite
def duplicates(draw: st.DrawFn) -> Case:
    text = toml_text(explicit())
    dup = draw(st.sampled_from(['[expect]\nnote = "again"\n', '[problem]\nname = "again"\n',
                                '[system]\ndt = 0.1\n', "[expect]\nrank = 2\n"]))
    if draw(st.booleans()):  # a duplicate key instead of a duplicate table
        dup, text = "", text.replace('name = "fuzz"\n', 'name = "fuzz"\nname = "b"\n')
    return Case((text + dup).encode(), None, True, "duplicate")


@st.composite
def undecodable(draw: st.DrawFn) -> Case:
    data = toml_text(explicit()).encode()
    pos = draw(st.integers(0, len(data)))
    bad = draw(st.sampled_from([b"\xff", b"\xfe\xfe", b"\xc3\x28", b"\xed\xa0\x80", b"\x80",
                                b"\xf0\x28\x8c\x28", b"\xe9"]))
    return Case(data[:pos] + bad + data[pos:], None, True, "bytes")


@st.composite
def corrupted(draw: st.DrawFn) -> Case:
    """Random edits of the text: the result may be valid, a schema error or a syntax error."""
    text = toml_text(draw(st.sampled_from([explicit(), builder()])))
    for _ in range(draw(st.integers(1, 3))):
        pos = draw(st.integers(0, len(text)))
        op = draw(st.sampled_from(["insert", "delete", "truncate"]))
        if op == "insert":
            pieces = list("=[]{}\"'\\#.,\n\t") + ["\x00", "\x7f", "\ufeff", "[[", "]]", "=="]
            text = text[:pos] + draw(st.sampled_from(pieces)) + text[pos:]
        elif op == "delete":
            text = text[:pos] + text[pos + 1:]
        else:
            text = text[:pos]
    return Case(text.encode("utf-8"), None, False, "corrupted")


@st.composite
def bad_flights(draw: st.DrawFn) -> Case:
    """A hostile value in a valid [flight] problem (named manoeuvre or sampled profile)."""
    which = draw(st.sampled_from(["times", "attitude", "interval", "prior", "noise", "ratio",
                                  "state", "duration", "builder_param", "both", "tables"]))
    doc = sampled_flight() if which in ("times", "attitude", "interval", "both") else flight()
    fl = doc["flight"]
    if which == "times":
        t = draw(st.lists(finite, min_size=3, max_size=3).filter(lambda v: not v[0] < v[1] < v[2]))
        fl["times"] = t
        return case(doc, "flight.times", f"times {t}")
    if which == "attitude":
        row, col, bad = draw(st.integers(0, 2)), draw(st.integers(0, 2)), draw(non_finite)
        fl["attitude"][row][col] = bad
        if draw(st.booleans()):  # or a wrong number of rows / columns
            fl["attitude"] = fl["attitude"][: draw(st.integers(0, 1))] or [[0.0, 0.0]]
        return case(doc, "flight.attitude", f"attitude {fl['attitude']}")
    if which == "interval":
        key = draw(st.sampled_from(["t0", "tf"]))
        fl[key] = draw(st.one_of(st.floats(-1e3, -1e-3), st.floats(10.001, 1e3)))
        if draw(st.booleans()):
            fl["t0"], fl["tf"] = 6.0, draw(st.floats(0.0, 6.0))
            key = "tf"
        return case(doc, f"flight.{key}", f"interval {fl['t0']}, {fl['tf']}")
    if which == "prior":
        key = draw(st.sampled_from(["P0", "R"]))
        fl["degree"][key] = draw(st.one_of(st.floats(max_value=0.0), st.lists(finite, min_size=1, max_size=2),
                                           st.just([[1.0, 2.0], [3.0, 4.0]]), non_finite))
        return case(doc, f"flight.degree.{key}", f"{key} = {fl['degree'][key]!r}")
    if which == "noise":
        key = draw(st.sampled_from(["Q", "G"]))
        fl["degree"][key] = [[1.0, 0.0], [0.0, 1.0]]
        if key == "G" and draw(st.booleans()):
            fl["degree"]["Q"] = 1.0
        return case(doc, f"flight.degree.{key}", f"{key} of the wrong size")
    if which == "ratio":
        key = draw(st.sampled_from(["ratio_max", "ratio_min"]))
        doc["expect"][key] = {"ba_y": draw(st.one_of(st.floats(1.0 + 1e-9, 1e3), st.floats(-1e3, -1e-9),
                                                     st.just(math.nan), names, st.booleans()))}
        return case(doc, f"expect.{key}.ba_y", f"{key} = {doc['expect'][key]!r}")
    if which == "state":
        doc["expect"]["ratio_max"] = {"not_a_state_" + draw(names): 0.5}
        return case(doc, "expect.ratio_max", "unknown state in ratio_max")
    if which == "duration":
        fl["manoeuvre_params"]["duration"] = draw(st.one_of(st.floats(max_value=0.0), non_finite))
        return case(doc, "flight.manoeuvre_params.duration", "duration")
    if which == "builder_param":
        key = draw(st.sampled_from(["attitude", "velocity", "specific_force_body", "heading_zz"]))
        fl["params"][key] = [0.0, 0.0, 0.0]
        return case(doc, f"flight.params.{key}", f"params.{key}")
    if which == "both":
        fl["manoeuvre"] = "stationary"
        return case(doc, "flight.times", "manoeuvre and samples")
    extra = draw(st.sampled_from(["certify", "synthesize", "model"]))
    doc[extra] = {"builder": "sins16"} if extra == "model" else {"decay_rate": 0.1}
    return case(doc, extra, f"[flight] with [{extra}]")


ALWAYS_INVALID = st.one_of(wrong_types(), hostile_matrices(), wrong_shapes(), huge_integers(),
                           non_finite_numbers(), unknown_keys(), deep_nesting(), long_lines(),
                           bad_choices(), duplicates(), undecodable(), bad_flights()
                           ).filter(lambda c: c.invalid)


# --------------------------------------------------------------------------- helpers
@contextlib.contextmanager
def written(c: Case) -> Iterator[Path]:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "hostile.toml"
        path.write_bytes(c.data)
        yield path


def check_error(exc: ProblemFileError, path: Path, c: Case) -> None:
    assert exc.file == str(path), c.label
    assert str(exc).startswith(str(path)), c.label
    syntax = str(exc.detail).startswith("TOML syntax error")
    unreadable = str(exc.detail).startswith("cannot read problem file")
    if syntax:
        assert exc.line is not None and exc.key is None, c.label
    elif not unreadable:
        assert exc.key is not None, c.label
        assert f"key '{exc.key}'" in str(exc)
        if c.key is not None and c.invalid:
            # the key, an enclosing one (a builder's problem) or one inside its value
            assert (exc.key == c.key or c.key.startswith(exc.key + ".")
                    or exc.key.startswith(c.key + ".")), (c.label, exc.key)
        elif c.key is not None:
            assert exc.key.split(".")[0] == c.key.split(".")[0], (c.label, exc.key)
    if exc.line is not None:
        assert str(exc).startswith(f"{path}:{exc.line}")
        assert 1 <= exc.line <= c.data.count(b"\n") + 1
    assert len(str(exc)) < 2000, c.label  # values are shortened in messages


def call(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = run(argv)
    return code, out.getvalue(), err.getvalue()


# --------------------------------------------------------------------------- properties
def test_base_documents_are_valid() -> None:
    """Otherwise every mutation below would be invalid for the wrong reason."""
    assert parse_problem(toml_text(explicit())).system.n == 2
    assert parse_problem(toml_text(builder())).system.n == 16
    assert parse_problem(toml_text(flight())).flight.manoeuvre == "stationary"
    assert parse_problem(toml_text(sampled_flight())).flight.profile.times.size == 3
    doc = explicit()
    doc["system"]["dt"] = 0.1
    doc["certify"]["decay_rate"] = 1.0
    doc["synthesize"] = {"max_gain_norm": 1e3, "region": {"disk": [0.0, 0.5]}}
    assert parse_problem(toml_text(doc)).synthesize.max_gain_norm == 1e3


@pytest.mark.slow
@FUZZ
@given(ALWAYS_INVALID)
def test_hostile_files_raise_problem_file_error(c: Case) -> None:
    with written(c) as path:
        with pytest.raises(ProblemFileError) as info:
            load_problem(path)
        check_error(info.value, path, c)


@FUZZ
@given(st.one_of(corrupted(), bad_choices(), hostile_matrices()))
def test_random_edits_load_or_raise_problem_file_error(c: Case) -> None:
    with written(c) as path:
        try:
            problem = load_problem(path)
        except ProblemFileError as exc:
            check_error(exc, path, c)
        else:
            assert problem.name.strip() and problem.system.n >= 1


@pytest.mark.slow
@CLI_FUZZ
@given(ALWAYS_INVALID)
def test_cli_answers_exit_4_with_file_and_key(c: Case) -> None:
    with written(c) as path:
        with pytest.raises(ProblemFileError) as info:
            load_problem(path)
        message = str(info.value)
        for command in ("certify", "synthesize"):
            code, out, err = call([command, str(path)])
            assert code == 4, (command, c.label, err)
            assert err == f"obscert: error: {message}\n" and out == ""
        code, out, err = call(["check", str(path)])
        assert code == 4 and "Traceback" not in err, c.label
        assert f"INVALID {message}\n" in out
        assert out.endswith("1 problem file(s): 0 passed, 0 failed, 1 invalid, 0 internal error(s)\n")


# --------------------------------------------------------------------------- directories
GOOD = {
    "good-explicit.toml": toml_text(explicit()),
    "good-builder.toml": toml_text({"problem": {"name": "good-builder"},
                                    "model": {"builder": "single_channel"},
                                    "expect": {"rank": 3, "observable": True}}),
}
BAD = {
    "bad-nested.toml": toml_text({**explicit(), "expect": {"note": Raw("[" * 4000 + "]" * 4000)}}),
    "bad-integer.toml": toml_text({**explicit(), "tolerances": {"rank_rtol": 10**400}}),
    "bad-bytes.toml": None,
}


def _folder(tmp_path: Path, bad: str) -> Path:
    for name, text in GOOD.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    sub = tmp_path / "sub"
    sub.mkdir()
    target = sub / bad
    if BAD[bad] is None:
        target.write_bytes(b'[problem]\nname = "caf\xe9"\n')
    else:
        target.write_text(BAD[bad], encoding="utf-8")
    return target


@pytest.mark.parametrize("bad", sorted(BAD))
def test_check_directory_reports_every_file_despite_a_bad_one(tmp_path: Path, bad: str) -> None:
    target = _folder(tmp_path, bad)
    code, out, err = call(["check", str(tmp_path)])
    assert code == 4, err  # exit codes: an invalid file (and no failed expectation) -> 4
    assert "Traceback" not in err
    lines = out.splitlines()
    assert sum(line.startswith("PASS    ") for line in lines) == 2
    assert any(line.startswith("PASS    fuzz [detectable] (rank, verdict)") for line in lines)
    assert any(line.startswith("PASS    good-builder [") for line in lines)
    [invalid] = [line for line in lines if line.startswith("INVALID ")]
    assert invalid.startswith(f"INVALID {target}")
    assert lines[-1] == "check: 3 problem file(s): 2 passed, 0 failed, 1 invalid, 0 internal error(s)"


def test_check_directory_failure_outranks_invalid(tmp_path: Path) -> None:
    _folder(tmp_path, "bad-integer.toml")
    failing = explicit()
    failing["problem"]["name"] = "fails"
    failing["expect"]["rank"] = 2
    (tmp_path / "failing.toml").write_text(toml_text(failing), encoding="utf-8")
    code, out, _ = call(["check", str(tmp_path)])
    assert code == 1  # an expectation failed: 1 > 4 > 5 > 0
    assert out.splitlines()[-1] == ("check: 4 problem file(s): 2 passed, 1 failed, 1 invalid, "
                                    "0 internal error(s)")
    assert "FAIL    fails [detectable]" in out and "rank: expected 2, found 1" in out


@pytest.mark.slow
def test_subprocess_stderr_names_file_and_key_without_traceback(tmp_path: Path) -> None:
    path = tmp_path / "deep.toml"
    text = toml_text({**explicit(), "expect": {"note": Raw("[" * 5000 + "]" * 5000)}})
    path.write_text(text, encoding="utf-8")
    line = 1 + [row.startswith("note = ") for row in text.splitlines()].index(True)
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2] / "src")}
    proc = subprocess.run([sys.executable, "-m", "obscert", "certify", str(path)], capture_output=True,
                          text=True, env=env, timeout=120)
    assert proc.returncode == 4
    assert proc.stdout == ""
    assert proc.stderr == (f"obscert: error: {path}:{line}, key 'expect.note': arrays or inline tables "
                           "nested too deeply for the TOML parser (problem files need at most 3 levels)\n")


def test_synthesize_refusal_names_file_and_key(tmp_path: Path) -> None:
    # a [synthesize] key the objective does not use was reported without file or key
    path = tmp_path / "unused.toml"
    doc = explicit()
    doc["synthesize"] = {"objective": "decay", "Q": [[1.0, 0.0], [0.0, 1.0]]}
    path.write_text(toml_text(doc), encoding="utf-8")
    code, out, err = call(["synthesize", str(path)])
    assert code == 4 and out == ""
    assert err.startswith(f"obscert: error: {path}:13, key 'synthesize.objective': objective 'decay' "
                          "does not use Q")
