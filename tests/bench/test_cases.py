"""The export_filter benchmark case runs on the 16-state model and has its target."""

from __future__ import annotations

import pytest

from obscert.bench.cases import (
    CASES,
    DESIGN_CASES,
    FEW_MODES_CASES,
    SINS16_CASES,
    BenchmarkError,
    planted_bench_system,
    sins16_bench_system,
)
from obscert.bench.timing_targets import TARGETS


def test_export_filter_case_exports_the_16_state_filter() -> None:
    case = next(c for c in SINS16_CASES if c.name == "export_filter")
    outcome = case.prepare(sins16_bench_system())()
    assert outcome.startswith("C header, ")
    assert int(outcome.split()[2]) > 16      # one line per state at least
    assert any(t[0] == "export_filter" and t[1] == "sins16" and t[3] == 0.05 for t in TARGETS)


def test_fast_route_case_states_the_robust_routes_verdict() -> None:
    case = next(c for c in CASES if c.name == "certify_fast")
    outcome = case.prepare(planted_bench_system(8, seed=1))()
    assert outcome.startswith("detectable, rigorous-float") and outcome.endswith(
        "the robust route: detectable")


def test_cross_check_case_runs_against_the_default_certificate() -> None:
    case = next(c for c in DESIGN_CASES if c.name == "cross_check")
    assert case.baseline == "certify_auto" and any(c.name == "certify_auto" for c in DESIGN_CASES)
    outcome = case.prepare(sins16_bench_system())()
    assert outcome.startswith("detectable, consistent") and outcome.endswith("LMI item detectable")
    targets = {(t[0], t[1]): (t[2], t[3]) for t in TARGETS}
    assert targets[("cross_check", "cdplayer")] == ("ratio_baseline", 10.0)
    assert targets[("certify_fast", "fewmodes-n200-p20")] == ("ratio_care", 5.0)
    assert targets[("certify_fast", "fewmodes-n300-p30")] == ("ratio_care", 5.0)
    assert targets[("cross_check", "fewmodes-n300-p30")] == ("ratio_baseline", 10.0)
    assert targets[("certify_auto", "planted-*")] == ("ratio_sdp", 1.0)
    # the few-modes models run the same cross_check case as the CD player
    assert case in FEW_MODES_CASES and any(c.name == "certify_auto" for c in FEW_MODES_CASES)


def test_cross_check_case_refuses_an_inconsistent_or_undetectable_result() -> None:
    import numpy as np

    from obscert import LinearSystem
    from obscert.bench.cases import BenchSystem

    case = next(c for c in DESIGN_CASES if c.name == "cross_check")
    bad = BenchSystem("unstable", LinearSystem(np.diag([1.0, -1.0]), [[0.0, 1.0]]), "not detectable")
    with pytest.raises(BenchmarkError, match="cross_check is not_detectable"):
        case.prepare(bad)()
