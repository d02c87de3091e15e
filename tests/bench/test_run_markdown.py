"""Markdown rendering of benchmark results (obscert.bench.run_markdown), on hand-built data."""

from __future__ import annotations

from pathlib import Path

from obscert.bench.run_markdown import render_markdown
from obscert.bench.runner import BenchResult, BenchRow, BenchTarget


def _result() -> BenchResult:
    rows = (
        BenchRow("scipy_care", "bare CARE", "sys-a", 4, 1, True, outcome="X | computed",
                 repeats=3, number=10, times=(1e-3, 1e-3, 1e-3), median_seconds=1e-3,
                 ratio_care=1.0),
        BenchRow("certify_auto", "certify", "sys-a", 4, 1, True, outcome="detectable",
                 repeats=3, number=5, times=(2e-3,) * 3, median_seconds=2e-3, ratio_care=2.0,
                 target="<= 3x CARE", met=True),
        BenchRow("plain_sdp", "plain SDP", "sys-a", 4, 1, False, outcome="skipped",
                 error="n > sdp_max_n = 2"),
    )
    targets = (BenchTarget("certified in <= 3x CARE", "certify_auto", "sys-a", "ratio_care",
                           3.0, 1.9, True, "paired"),
               BenchTarget("exact under 50 ms", "verify_exact", "sys-a", "median_seconds",
                           0.05, None, None, ""))
    machine = {"platform": "test-os", "machine": "x86_64", "processor": "cpu",
               "python": "3.11", "cpu_count": 2, "cpus_usable": 2,
               "load_average": [0.5, 0.4, 0.3], "load_average_end": [0.6, 0.5, 0.4],
               "versions": {"numpy": "9.9"}, "blas": [], "blas_threads_during_run": "1"}
    config = {"quick": True, "repeats": 3, "min_batch_seconds": 0.02, "long_seconds": 2.0,
              "sdp_max_n": 2, "paired_rounds": 15, "created": "2026-01-01T00:00:00+00:00",
              "systems": {"sys-a": "a test system"}}
    return BenchResult(rows, targets, machine, config, 1.0, Path("b.md"), Path("b.json"))


def test_targets_say_how_they_were_measured_and_unmeasured_ones_say_so():
    text = render_markdown(_result())
    assert "| certified in <= 3x CARE | 1.9x | paired | 3x | yes |" in text
    assert "| exact under 50 ms | - | - | 0.05 s | not measured |" in text
    assert "in each of 15 rounds" in text and "`obscert bench --quick`" in text


def test_one_row_per_case_with_escaped_pipes_and_skip_reasons():
    text = render_markdown(_result())
    table = [ln for ln in text.splitlines() if ln.startswith("| ") and " | sys-a | " in ln]
    assert len(table) == 3
    assert all(ln.count(" | ") == 10 for ln in table)
    assert "X \\| computed" in table[0]
    assert "| 3 x 10 |" in table[0] and "| 2 |" in table[1] and "| yes |" in table[1]
    assert "skipped: n > sdp_max_n = 2" in table[2]
    assert "- `sys-a`: a test system" in text and "numpy 9.9" in text
