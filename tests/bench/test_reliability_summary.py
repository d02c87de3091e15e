"""Summary of reliability records (obscert.bench.reliability_summary), on hand-built records."""

from __future__ import annotations

from typing import Any

import pytest

from obscert.bench.reliability_summary import INCONCLUSIVE_SHARE_TARGET, summarise


def record(index: int, verdict: str = "detectable", **extra: Any) -> dict[str, Any]:
    rec: dict[str, Any] = {"index": index, "verdict": verdict, "family": "stable", "k": 0,
                           "marginal": False, "fault": None, "wrong": False,
                           "expected": "detectable", "reverify_failed": False,
                           "bracket_inverted": False, "bracket_contradicts_truth": False,
                           "far": False, "lower": 0.5, "upper": 1.0, "seconds": 0.1}
    rec.update(extra)
    return rec


def test_counts_findings_by_index():
    recs = [record(0), record(1, wrong=True), record(2, "inconclusive", far=True),
            record(3, lower=0.01, upper=1.0), record(4, error="boom")]
    s = summarise(recs, 1e-3)
    assert s["total"] == 5 and s["data_rtol"] == 1e-3
    assert s["wrong"] == [1] and s["errors"] == [4] and s["inconclusive_far"] == [2]
    assert s["inconclusive"] == 1 and s["inconclusive_share"] == pytest.approx(0.2)
    assert s["ratio_detectable"]["worst"] == pytest.approx(0.01)
    assert s["by_family"]["stable"]["count"] == 5 and s["by_family"]["stable"]["error"] == 1
    t = s["targets"]
    assert t["zero wrong verdicts"] is False and t["no exception"] is False
    assert t[f"inconclusive share <= {INCONCLUSIVE_SHARE_TARGET:.0%}"] is False


def test_clean_records_meet_every_target():
    s = summarise([record(i, lower=0.8) for i in range(10)], 1e-3)
    assert all(s["targets"].values())
    assert s["ratio_detectable"]["median"] == pytest.approx(0.8)


def test_marginal_modes_need_a_verified_witness():
    ok = record(0, "not_detectable", marginal=True, witness=True, verify_ok=True, json_ok=True)
    bad = record(1, "detectable", marginal=True)
    s = summarise([ok, bad], 1e-3)
    assert s["marginal"] == 2 and s["marginal_not_detectable_verified"] == 1
    assert s["marginal_failed"] == [1]
