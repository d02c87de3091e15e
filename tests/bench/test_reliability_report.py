"""Writing a reliability run (obscert.bench.reliability_report): the records kept in the
JSON file and the strict JSON of non-finite numbers."""

from __future__ import annotations

import json
import math
from typing import Any

from obscert.bench.reliability_report import NOTABLE_WORST, _json_safe, notable_records


def record(index: int, verdict: str = "detectable", **extra: Any) -> dict[str, Any]:
    rec: dict[str, Any] = {"index": index, "verdict": verdict, "marginal": False,
                           "wrong": False, "reverify_failed": False, "bracket_inverted": False,
                           "bracket_contradicts_truth": False, "lower": 0.5, "upper": 1.0}
    rec.update(extra)
    return rec


def test_notable_records_keep_findings_and_the_worst_ratios():
    recs = [record(i, lower=0.5 + i / 1000) for i in range(NOTABLE_WORST + 10)]
    recs.append(record(100, wrong=True, lower=0.99))
    recs.append(record(101, "inconclusive"))
    kept = {r["index"] for r in notable_records(recs)}
    assert {100, 101} <= kept
    # the NOTABLE_WORST smallest lower/upper among the detectable verdicts, nothing else
    assert kept == {100, 101} | set(range(NOTABLE_WORST))


def test_json_safe_turns_non_finite_floats_into_strings():
    doc = _json_safe({"a": [math.inf, 1.0], "b": (math.nan,)})
    assert json.loads(json.dumps(doc)) == {"a": ["inf", 1.0], "b": ["nan"]}
