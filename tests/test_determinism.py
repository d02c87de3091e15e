"""The same input gives the same answer on every machine, at any load.

* no clock reading feeds a decision: in the analysis packages, no ``if``/``while``/``assert``
  test, conditional expression, comparison or boolean operation contains a call of
  ``time.perf_counter``, ``time.time``, ``time.monotonic`` (or their ``_ns`` forms,
  ``process_time``) or a name assigned from one (tracked through assignments within each
  function); time is measured for reporting only;
* under a clock that runs a thousand times slower than usual, a certificate whose bracket
  needs the covering comes out bit for bit the same.
"""

from __future__ import annotations

import ast
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import obscert as oc

SRC = Path(__file__).resolve().parents[1] / "src" / "obscert"
#: Packages whose results are verdicts, bounds, gains or filters.
ANALYSIS = ("certify", "distance", "verify", "observer", "filters", "structure", "lmi", "export",
            "crosscheck", "models")
CLOCKS = {"perf_counter", "perf_counter_ns", "time", "time_ns", "monotonic", "monotonic_ns",
          "process_time", "process_time_ns"}


def _clock_names(tree: ast.AST) -> set[str]:
    """Names bound by ``from time import perf_counter [as t]`` and the like."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module == "time":
            names |= {a.asname or a.name for a in node.names if a.name in CLOCKS}
    return names


def _reads_clock(node: ast.AST, direct: set[str], tainted: set[str]) -> bool:
    for sub in ast.walk(node):
        if isinstance(sub, ast.Call):
            f = sub.func
            if isinstance(f, ast.Attribute) and f.attr in CLOCKS and isinstance(f.value, ast.Name) \
                    and f.value.id == "time":
                return True
            if isinstance(f, ast.Name) and f.id in direct:
                return True
        if isinstance(sub, ast.Name) and isinstance(sub.ctx, ast.Load) and sub.id in tainted:
            return True
    return False


def _targets(node: ast.AST) -> set[str]:
    out = set()
    for sub in ast.walk(node):
        if isinstance(sub, ast.Name):
            out.add(sub.id)
    return out


def clock_decisions(source: str, filename: str = "<source>") -> list[str]:
    """``file:line`` of every test expression that reads the clock, directly or through a
    name assigned from it (within one function or the module body)."""
    tree = ast.parse(source, filename)
    direct = _clock_names(tree)
    scopes: list[ast.AST] = [tree] + [n for n in ast.walk(tree)
                                      if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                        ast.Lambda))]
    found = []
    for scope in scopes:
        tainted: set[str] = set()
        changed = True
        while changed:  # propagate through assignments to a fixed point
            changed = False
            for node in ast.walk(scope):
                value, targets = None, set()
                if isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign, ast.NamedExpr)):
                    value = node.value
                    tgt = node.targets if isinstance(node, ast.Assign) else [node.target]
                    targets = set().union(*(_targets(t) for t in tgt))
                if value is not None and _reads_clock(value, direct, tainted) \
                        and not targets <= tainted:
                    tainted |= targets
                    changed = True
        for node in ast.walk(scope):
            tests: list[ast.AST] = []
            if isinstance(node, (ast.If, ast.While, ast.IfExp, ast.Assert)):
                tests.append(node.test)
            elif isinstance(node, ast.comprehension):
                tests.extend(node.ifs)
            elif isinstance(node, (ast.Compare, ast.BoolOp)):
                tests.append(node)
            for t in tests:
                if _reads_clock(t, direct, tainted):
                    found.append(f"{filename}:{getattr(t, 'lineno', 0)}")
    return sorted(set(found))


@pytest.mark.slow
def test_no_clock_reading_feeds_a_decision() -> None:
    found = []
    for package in ANALYSIS:
        for path in sorted((SRC / package).rglob("*.py")):
            found += clock_decisions(path.read_text(encoding="utf-8"), str(path.relative_to(SRC)))
    assert found == [], f"a clock reading feeds a decision at {found}"


@pytest.mark.parametrize("source", [
    "import time\nt0 = time.perf_counter()\nwhile True:\n"
    "    if time.perf_counter() - t0 > 1:\n        break\n",
    "import time\ndef f(budget):\n    start = time.monotonic()\n    spent = time.monotonic() - start\n"
    "    return 'stop' if spent >= budget else 'go'\n",
    "from time import perf_counter as clock\ndef f():\n    t = clock()\n    ok = t < 5\n    return ok\n",
    "import time\ndef f(x):\n    deadline = time.time() + 3\n"
    "    return [y for y in x if time.time() < deadline]\n",
])
def test_the_check_finds_clock_decisions(source: str) -> None:
    assert clock_decisions(source) != []


def test_the_check_allows_time_for_reporting() -> None:
    source = ("import time\ndef f(run):\n    t0 = time.perf_counter()\n    out = run()\n"
              "    if out is None:\n        return None\n    return out, time.perf_counter() - t0\n")
    assert clock_decisions(source) == []


def _strip_timing(value: Any) -> Any:
    """The certificate's JSON without its wall-time fields (reporting only)."""
    if isinstance(value, dict):
        return {k: _strip_timing(v) for k, v in value.items()
                if not any(w in k for w in ("seconds", "elapsed", "wall_time", "compile_time",
                                            "solve_time"))}
    if isinstance(value, list):
        return [_strip_timing(v) for v in value]
    return value


def test_a_slow_clock_gives_the_same_certificate_bits(monkeypatch: pytest.MonkeyPatch) -> None:
    """A single-output planted system whose bracket a global bound decides (the level sets;
    the certificate alone proves less than a tenth of the distance): under a clock on which
    every reading is 1000 s after the last, the verdict, the bracket and the evidence are bit
    for bit those of the normal run."""
    from obscert.bench.reliability_cases import make_case

    sys = make_case(2949191466, 4993, 1e-9).system
    normal = oc.certify_detectability(sys)
    assert normal.distance is not None and normal.distance.level_set_lower > 0

    ticks = {"t": 0.0}

    def slow() -> float:
        ticks["t"] += 1000.0
        return ticks["t"]

    for name in ("perf_counter", "time", "monotonic", "process_time"):
        monkeypatch.setattr(time, name, slow)
    slowed = oc.certify_detectability(sys)
    monkeypatch.undo()
    assert ticks["t"] > 0  # the clock was read (for reporting)
    assert slowed.verdict == normal.verdict
    a = _strip_timing(json.loads(normal.to_json()))
    b = _strip_timing(json.loads(slowed.to_json()))
    assert a == b
    assert np.array_equal(np.asarray(slowed.P), np.asarray(normal.P))
