"""The planted families of the distance-bracket measurement (obscert.bench.brackets)."""

from __future__ import annotations

import numpy as np
import pytest

from obscert import certify_detectability
from obscert.bench.brackets import BRACKET_TARGETS, _ratio_stats, bracket_family, bracket_ratios


def test_bracket_family_is_seeded_and_within_its_ranges():
    a, b = bracket_family(None, 5, 3), bracket_family(None, 5, 3)
    assert [s.n for s in a] == [s.n for s in b]
    assert all(np.array_equal(x.A, y.A) and np.array_equal(x.C, y.C) for x, y in zip(a, b))
    for s in a + bracket_family(0.1, 6, 3):
        assert 4 <= s.n <= 40 and 1 <= s.p <= max(2, s.n // 4)
    assert all(s.dt == 0.1 for s in bracket_family(0.1, 6, 3))


def test_bracket_family_is_detectable_by_construction():
    for dt in (None, 0.1):
        for s in bracket_family(dt, 7, 3):
            assert certify_detectability(s, robust=False).verdict == "detectable"


def test_ratio_stats_and_targets():
    st = _ratio_stats([0.9, 0.6, 0.02])
    assert st == {"count": 3, "median": 0.6, "worst": 0.02, "met": True}
    assert _ratio_stats([0.9, 0.4, 0.3])["met"] is False          # median below 0.5
    assert _ratio_stats([0.9, 0.8, 0.005])["met"] is False        # worst below 0.01
    assert BRACKET_TARGETS == {"median": 0.5, "worst": 0.01}


def test_bracket_ratios_on_a_small_family():
    br = bracket_ratios(3, count=2)
    assert br["continuous"]["count"] == br["discrete"]["count"] == 2
    assert br["all"]["count"] == 4
    for key in ("continuous", "discrete", "all"):
        assert 0.0 < br[key]["worst"] <= br[key]["median"] <= 1.0
    assert br["all"]["worst"] == pytest.approx(min(br["continuous"]["worst"],
                                                   br["discrete"]["worst"]))
