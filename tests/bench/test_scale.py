"""The scale benchmark (obscert.bench.scale) on a tiny model: child processes, rows, merge,
report."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from obscert.bench import scale as scale_module
from obscert.bench.scale import SCALE_CASES, ScaleCase, ScaleRow, run_scale, select_cases


def test_cases_state_their_targets_and_keys_select_them():
    keys = [c.key for c in SCALE_CASES]
    assert len(set(keys)) == len(keys)
    big = [c for c in SCALE_CASES if c.n == 1000]
    assert big and all(c.target_ratio == 5.0 and c.memory_limit_mb == 4000.0 for c in big)
    assert any(c.n == 2000 for c in SCALE_CASES)
    assert {c.dt is None for c in big} == {True, False}  # continuous and discrete time
    assert select_cases([keys[1]]) == (SCALE_CASES[1],)
    with pytest.raises(ValueError, match="unknown scale case"):
        select_cases(["scale-n3"])


def test_tiny_cases_run_in_children_and_merge_into_the_report(tmp_path):
    seen: list[str] = []
    ct = ScaleCase(24, 3, 2, target_ratio=1e6, memory_limit_mb=1e6)
    md, js = run_scale([ct], tmp_path, progress=seen.append)
    doc = json.loads(js.read_text())
    (row,) = [ScaleRow.from_dict(r) for r in doc["rows"]]
    assert row.key == ct.key == ct.bench_system().key
    assert row.verdict == "detectable" and row.decided and row.met
    assert 0 < row.lower <= row.upper
    assert row.seconds > 0 and row.baseline_seconds > 0 and row.ratio is not None
    # the source commit it was measured on, when imported from a checkout's src/
    package = Path(scale_module.__file__).resolve().parents[1]
    checkout = package.parents[1]
    if (checkout / ".git").exists() and (checkout / "src" / "obscert").resolve() == package:
        head = subprocess.run(["git", "-C", str(checkout), "rev-parse", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
        assert row.commit and head.startswith(row.commit.removesuffix("+changes"))
    else:
        assert row.commit == ""  # an installed copy: its commit is not known
    assert row.peak_mb >= row.start_mb > 0  # the child's own high-water mark
    assert any("witness search" in name for _, name in row.phases)
    assert any("certify:" in s and "Riccati solve" in s for s in seen)  # shown live
    # a second case merges; the first row is kept; a failed baseline is stated
    dt = ScaleCase(20, 2, 2, dt=0.1, baseline=False)
    run_scale([dt], tmp_path)
    keys = [r["key"] for r in json.loads(js.read_text())["rows"]]
    assert sorted(keys) == sorted([ct.key, dt.key])
    text = md.read_text()
    assert ct.key in text and dt.key in text and "not timed" in text
    assert "Progress shown while" in text
    assert SCALE_CASES[0].key in text.split("not measured in this report")[1]  # listed as missing


def test_a_row_outside_its_limits_is_not_met():
    base = dict(key="k", description="d", case={"n": 4, "p": 1, "modes": 1, "target_ratio": 5.0,
                                                "memory_limit_mb": 100.0},
                seconds=6.0, peak_mb=50.0, start_mb=40.0, verdict="detectable", lower=0.1,
                upper=0.2, lower_method="covering", attempts=(), phases=(),
                baseline_name="care", baseline_seconds=1.0, baseline_error="",
                baseline_peak_mb=45.0)
    assert ScaleRow(**base).met is False  # 6x > 5x
    assert ScaleRow(**{**base, "seconds": 4.0}).met is True
    assert ScaleRow(**{**base, "seconds": 4.0, "peak_mb": 200.0}).met is False
    assert ScaleRow(**{**base, "seconds": 4.0, "lower": 0.0}).met is False  # not decided
    assert ScaleRow.from_dict(ScaleRow(**base).to_dict()) == ScaleRow(**base)
