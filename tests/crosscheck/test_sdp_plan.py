"""The size-based decision whether the cross-check's SDP item runs (no clock involved)."""

from __future__ import annotations

import numpy as np
import pytest

from obscert import LinearSystem
from obscert.crosscheck import sdp_plan
from obscert.crosscheck.sdp_plan import (
    SDP_SKIP_FACTOR,
    SdpPolicy,
    other_items_flops,
    plan_sdp_item,
)
from obscert.errors import ModelError
from obscert.lmi.detectability import detectability_lmi_cost
from obscert.models import sins16
from obscert.models.cdplayer import cd_player


def _sized(n: int, p: int, dt: float | None = None) -> LinearSystem:
    return LinearSystem(-np.eye(n), np.ones((p, n)), dt=dt)


def test_small_systems_run_the_sdp_and_the_cd_player_size_skips_it() -> None:
    for small in (sins16(), _sized(8, 2), _sized(32, 10)):
        plan = plan_sdp_item(small)
        assert plan.run and plan.policy is SdpPolicy.AUTO
        assert plan.factor <= SDP_SKIP_FACTOR
    cd = cd_player()
    plan = plan_sdp_item(cd)
    assert not plan.run
    assert plan.factor > SDP_SKIP_FACTOR
    assert plan.estimate == detectability_lmi_cost(120, 2)
    assert plan.estimate.psd_sizes == (120, 120) and plan.estimate.variables == 120 * 121 // 2 + 240


def test_the_decision_depends_on_the_size_only() -> None:
    a, b = _sized(120, 2), cd_player()
    assert plan_sdp_item(a) == plan_sdp_item(b)
    # discrete time: the Stein LMI's larger cone makes the SDP dearer at the same size
    assert plan_sdp_item(_sized(40, 4, dt=0.1)).estimate.flops > plan_sdp_item(_sized(40, 4)).estimate.flops


def test_the_policy_overrides_the_size() -> None:
    cd = cd_player()
    assert plan_sdp_item(cd, "always").run and plan_sdp_item(cd, SdpPolicy.ALWAYS).run
    assert not plan_sdp_item(sins16(), "never").run
    with pytest.raises(ModelError, match="sdp must be one of"):
        plan_sdp_item(cd, "sometimes")


def test_the_limit_is_read_at_call_time(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sdp_plan, "SDP_SKIP_FACTOR", 0.0)
    plan = plan_sdp_item(sins16())
    assert not plan.run and plan.limit == 0.0


def test_other_items_grow_as_n3_and_the_sdp_as_n6() -> None:
    r_other = other_items_flops(200, 20) / other_items_flops(100, 10)
    r_sdp = detectability_lmi_cost(200, 20).flops / detectability_lmi_cost(100, 10).flops
    assert r_other == pytest.approx(8.0)
    assert 50 < r_sdp < 70


def test_the_plan_is_json_ready_and_states_both_estimates() -> None:
    plan = plan_sdp_item(cd_player())
    d = plan.to_dict()
    assert d["run"] is False and d["policy"] == "auto" and d["limit"] == SDP_SKIP_FACTOR
    assert d["estimate"]["flops"] == pytest.approx(plan.estimate.flops)
    assert d["others_flops"] == pytest.approx(other_items_flops(120, 2))
    assert d["factor"] == pytest.approx(plan.estimate.flops / d["others_flops"])
    assert "7500 variables" in plan.describe()
