"""Tests of obscert.observer.riccati_designs: structured candidates against the SDP.

The structured route must give the design the SDP gives (to tolerance), verified by the
same checks; when its candidate fails, the SDP must still run; and it must design the
120-state CD player benchmark.
"""

from __future__ import annotations

import numpy as np
import pytest

import obscert.certify.lyapunov_pair as candidates
import obscert.observer.riccati_designs as rd
from obscert.filters.h2_norm import error_system
from obscert.filters.hinf import verify_gamma
from obscert.models.cdplayer import cd_player
from obscert.observer.riccati_designs import RiccatiCandidate, hinf_filter_gain
from obscert.observer.synthesis import synthesize_observer
from obscert.testing.planted import planted_system


def _system(dt, objective="decay"):
    """Five states, one stable unobservable mode, two outputs, two noise inputs; for
    ``"hinf"`` the four-state system on which the SDP confirms a level (on the five-state
    one it ends inconclusive: no level of its gain is confirmed by verify_gamma)."""
    if objective == "hinf":
        ps = planted_system(4, [-0.4] if dt is None else [0.6], dt=dt,
                            rng=np.random.default_rng(10))
        return ps.system.replace(B=np.random.default_rng(11).standard_normal((4, 1)))
    rng = np.random.default_rng(41 if dt is None else 42)
    ps = planted_system(5, [-0.4] if dt is None else [0.6], p=2, dt=dt, rng=rng)
    return ps.system.replace(B=rng.standard_normal((5, 2)))


KWARGS = {
    "decay": lambda dt: {"decay_rate": 0.2 if dt is None else 0.9},
    "h2": lambda dt: {"Q": np.eye(2), "R": 0.5 * np.eye(2)},
    "hinf": lambda dt: {},
}


def _absent(objective):
    empty = RiccatiCandidate(objective, "none", None, None, None, 0, (), "switched off")
    if objective == "decay":
        return lambda sys, report, rate: (empty, None)
    return lambda sys, **kw: empty


def _sdp_design(monkeypatch, sys, objective):
    """The design with its structured candidate switched off: the SDP's."""
    with monkeypatch.context() as m:
        m.setattr(rd, f"{objective}_candidate", _absent(objective))
        return synthesize_observer(sys, objective, **KWARGS[objective](sys.dt))


def _used_structured(design):
    return design.outcome is None and "failed" not in design.verification["structured"]


@pytest.mark.parametrize("dt", [None, 0.1])
@pytest.mark.parametrize("objective", ["decay", "h2", "hinf"])
def test_structured_design_equals_the_sdp_design(monkeypatch, objective, dt):
    sys = _system(dt, objective)
    fast = synthesize_observer(sys, objective, **KWARGS[objective](dt))
    assert fast.verdict == "designed", fast.reason
    assert fast.verify() and _used_structured(fast)
    slow = _sdp_design(monkeypatch, sys, objective)
    assert slow.verdict == "designed", slow.reason
    assert slow.verify() and slow.outcome is not None
    if objective == "decay":
        assert fast.bound == slow.bound == KWARGS["decay"](dt)["decay_rate"]
    elif objective == "h2":  # the H2 LMI's optimum is the Kalman gain, for every weight
        assert fast.bound == pytest.approx(slow.bound, rel=1e-7)
        assert fast.bound <= slow.bound * (1 + 1e-12)
        assert np.linalg.norm(fast.L - slow.L) <= 1e-3 * np.linalg.norm(fast.L)
    else:  # both confirmed levels near the optimum (each route backs off a little)
        assert fast.bound == pytest.approx(slow.bound, rel=2e-2)


@pytest.mark.parametrize("dt", [None, 0.1])
def test_hinf_filter_gain_reaches_its_level_and_fails_below_the_optimum(dt):
    sys = _system(dt, "hinf")
    G, E = np.asarray(sys.B), np.eye(sys.n)
    Bw = np.hstack([G, np.zeros((sys.n, sys.p))])
    Dw = np.hstack([np.zeros((sys.p, G.shape[1])), np.eye(sys.p)])
    design = synthesize_observer(sys, "hinf")
    for factor in (1.2, 3.0):
        L = hinf_filter_gain(sys, G, E, factor * design.bound)
        assert L is not None
        assert verify_gamma(*error_system(sys.A, sys.C, L, Bw, Dw, E), factor * design.bound, sys.dt)
    # below the least level of any gain (the design's level is within 2 % of it)
    assert hinf_filter_gain(sys, G, E, 0.9 * design.bound) is None
    levels = design.details.levels
    assert any(not ok for _g, ok in levels) and any(ok for _g, ok in levels)


@pytest.mark.parametrize("objective", ["h2", "hinf"])
def test_a_failing_norm_candidate_hands_over_to_the_sdp(monkeypatch, objective):
    sys = _system(None, objective)
    real = getattr(rd, f"{objective}_candidate")

    def spoiled(sys_, **kw):
        cand = real(sys_, **kw)
        return RiccatiCandidate(cand.objective, cand.method, -100.0 * cand.L, None, cand.bound,
                                cand.solves, cand.levels, cand.note)

    monkeypatch.setattr(rd, f"{objective}_candidate", spoiled)
    d = synthesize_observer(sys, objective, **KWARGS[objective](None))
    assert d.verdict == "designed" and d.verify()
    assert d.outcome is not None                          # the SDP ran
    failed = d.verification["structured"]["failed"]
    # h2: the candidate fails the design check; hinf: no level is proven for its closed loop
    assert ("failed verification" in failed) if objective == "h2" else ("not stable" in failed)


def test_a_failing_decay_candidate_hands_over_to_the_sdp(monkeypatch):
    sys = _system(None)
    real = candidates.lyapunov_candidate

    def spoiled(report, rate):
        cand = real(report, rate)
        return candidates.Candidate(cand.P, -100.0 * cand.L, cand.note)

    monkeypatch.setattr(candidates, "lyapunov_candidate", spoiled)
    d = synthesize_observer(sys, "decay", decay_rate=0.2)
    assert d.verdict == "designed" and d.verify()
    assert d.outcome is not None
    assert "failed verification" in d.verification["structured"]["note"]


def test_regions_vertices_and_gain_bounds_go_to_the_sdp():
    from obscert.lmi.regions import half_plane

    sys = _system(None)
    for kw in ({"max_gain_norm": 1e6}, {"vertices": [sys, sys.replace(A=1.01 * sys.A)]}):
        d = synthesize_observer(sys, "decay", decay_rate=0.2, **kw)
        assert d.verdict == "designed" and d.outcome is not None
        assert "structured" not in d.verification
    d = synthesize_observer(sys, "region", region=half_plane(0.2))
    assert d.verdict == "designed" and d.outcome is not None


@pytest.mark.slow
@pytest.mark.parametrize("objective, kwargs", [
    ("decay", {"decay_rate": 0.05}),
    ("h2", {"Q": np.eye(2), "R": np.eye(2)}),
    ("hinf", {}),
])
@pytest.mark.slow
def test_cd_player_designs_complete_verified(objective, kwargs):
    from threadpoolctl import threadpool_limits

    sys = cd_player()
    # one BLAS thread: threads spinning on a shared 2-core machine made this 50x slower
    with threadpool_limits(1):
        d = synthesize_observer(sys, objective, **kwargs)
        assert d.verdict == "designed", d.reason
        assert d.verify() and _used_structured(d)
    assert d.distance is not None and d.distance.lower > 0.0
    assert np.max(np.asarray(d.closed_loop_eigenvalues).real) < (
        -kwargs["decay_rate"] if objective == "decay" else 0.0)
