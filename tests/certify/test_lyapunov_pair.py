"""Tests of obscert.certify.lyapunov_pair: candidates, the finder, verification, margins.

Closed-form candidate certificates from the Kalman decomposition.

The Lyapunov (P, L) helpers: a failing LMI backend is reported, never passed on.

One candidate finder for both routes: the fast route reaches a verified (P, L) without the
SDP where the structural candidate fails, and the SDP runs only after every other candidate.
"""

from __future__ import annotations

import numpy as np
import pytest

import obscert as oc
import obscert.lmi.detectability as lmi_detectability
from obscert import verify
from obscert.certify.lyapunov_pair import (
    ROUTES,
    closed_loop_candidate,
    decay_headroom,
    find_verified_pair,
    lyapunov_candidate,
)
from obscert.errors import ModelError, SolverError
from obscert.structure import observability
from obscert.testing.planted import planted_system

__all__ = []


@pytest.mark.parametrize("discrete", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_candidate_satisfies_the_inequality_it_was_built_for(discrete, seed):
    rng = np.random.default_rng(seed)
    eigs = rng.uniform(0.2, 0.6, 3) if discrete else -rng.uniform(0.2, 0.6, 3)
    pl = planted_system(10, eigs, spread=1e5, dt=0.1 if discrete else None, rng=rng)
    rep = observability(pl.system)
    rate = 0.9 if discrete else 0.1
    cand = lyapunov_candidate(rep, rate)
    s = pl.system
    F = s.A - cand.L @ s.C
    # independent numpy check, in balanced coordinates where the numbers are O(1)
    d = rep.balancing.state_scale
    Fb = (F * d[None, :]) / d[:, None]
    Pb = cand.P * d[:, None] * d[None, :]
    R = rate**2 * Pb - Fb.T @ Pb @ Fb if discrete else -(Fb.T @ Pb + Pb @ Fb + 2 * rate * Pb)
    assert np.min(np.linalg.eigvalsh(0.5 * (Pb + Pb.T))) > 0
    assert np.min(np.linalg.eigvalsh(0.5 * (R + R.T))) > 0
    chk = verify.verify_lyapunov(s.A, s.C, cand.P, cand.L, decay_rate=rate, dt=s.dt)
    assert chk.ok, chk.reason
    # the unobservable block is left alone: its eigenvalues are eigenvalues of A - L C
    cl = np.linalg.eigvals(F)
    for z in eigs:
        assert np.min(np.abs(cl - z)) < 1e-8


def test_candidate_cannot_beat_the_unobservable_mode():
    rng = np.random.default_rng(4)
    pl = planted_system(8, [-0.3], rng=rng)
    rep = observability(pl.system)
    assert decay_headroom(rep) == pytest.approx(0.3)
    cand = lyapunov_candidate(rep, 0.5)  # A22 + 0.5 I is not Hurwitz
    s = pl.system
    assert cand.P is None or not verify.verify_lyapunov(s.A, s.C, cand.P, cand.L, decay_rate=0.5).ok


def test_headroom_of_observable_pairs():
    rng = np.random.default_rng(5)
    rep = observability(planted_system(6, [], rng=rng).system)
    assert decay_headroom(rep) == float("inf")
    rep = observability(planted_system(6, [], dt=1.0, rng=rng).system)
    assert decay_headroom(rep) == 0.0


@pytest.mark.parametrize("discrete", [False, True])
@pytest.mark.parametrize("seed", [0, 1])
def test_closed_loop_candidate_solves_the_lyapunov_equation_of_the_given_gain(discrete, seed):
    rng = np.random.default_rng(seed)
    eigs = rng.uniform(0.2, 0.6, 3) if discrete else -rng.uniform(0.2, 0.6, 3)
    pl = planted_system(10, eigs, spread=1e5, dt=0.1 if discrete else None, rng=rng)
    s = pl.system
    rep = observability(s)
    rate = 0.9 if discrete else 0.1
    gain = lyapunov_candidate(rep, rate).L
    cand = closed_loop_candidate(rep, rate, gain)
    assert cand.note == "structure-gain+lyapunov"
    assert np.array_equal(cand.L, gain)   # balancing scales are powers of two: exact round trip
    # in balanced coordinates the residual is the identity
    d = rep.balancing.state_scale
    Fb = ((s.A - cand.L @ s.C) * d[None, :]) / d[:, None]
    Pb = cand.P * d[:, None] * d[None, :]
    if discrete:
        R = Pb - (Fb / rate).T @ Pb @ (Fb / rate)
    else:
        R = -((Fb + rate * np.eye(10)).T @ Pb + Pb @ (Fb + rate * np.eye(10)))
    assert np.allclose(R, np.eye(10), atol=1e-9 * np.linalg.norm(Pb))
    chk = verify.verify_lyapunov(s.A, s.C, cand.P, cand.L, decay_rate=rate, dt=s.dt)
    assert chk.ok, chk.reason


def test_closed_loop_candidate_of_a_gain_too_slow_for_the_rate_does_not_verify():
    """The unobservable mode at -0.2 bounds every closed loop: at rate 0.3 the Lyapunov
    matrix of the shifted, unstable closed loop is not positive definite."""
    pl = planted_system(8, [-0.2], rng=np.random.default_rng(3))
    s = pl.system
    rep = observability(s)
    gain = lyapunov_candidate(rep, 0.1).L
    cand = closed_loop_candidate(rep, 0.3, gain)
    assert cand.P is not None
    assert not verify.verify_lyapunov(s.A, s.C, cand.P, cand.L, decay_rate=0.3, dt=s.dt).ok


def _pair() -> oc.LinearSystem:
    # an unobservable stable mode (-2) and an observable unstable one (+1): detectable
    A = np.array([[1.0, 0.0, 0.0], [0.0, -2.0, 0.0], [1.0, 0.0, -1.0]])
    C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    return oc.LinearSystem(A, C)


@pytest.fixture
def failing_backend(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    calls = [0]

    def boom(*args: object, **kwargs: object) -> None:
        calls[0] += 1
        raise SolverError("injected fault: the LMI backend failed")

    monkeypatch.setattr(lmi_detectability, "detectability_lmi", boom)
    return calls


def test_robust_lmi_route_survives_a_backend_failure(failing_backend: list[int]) -> None:
    cert = oc.certify_detectability(_pair(), method="lmi")
    assert failing_backend[0] == 1  # the fault was reached
    # the verdict rests on the verified robust evidence, and says the LMI gave nothing
    assert cert.verdict == "detectable"
    assert cert.robust is not None and cert.distance.lower > cert.data_rtol
    assert cert.P is None and cert.L is None
    assert any("SolverError" in a for a in cert.solver.attempts)
    assert cert.verify()


def test_fast_lmi_route_is_inconclusive_with_the_reason(failing_backend: list[int]) -> None:
    cert = oc.certify_detectability(_pair(), method="lmi", robust=False)
    assert failing_backend[0] == 1
    assert cert.verdict == "inconclusive"
    assert "LMI backend failed (SolverError: injected fault" in cert.reason


def test_auto_route_falls_back_to_the_lmi_and_survives(failing_backend: list[int],
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    import obscert.certify.lyapunov_pair as finder

    # no structural, Kalman or bounded-real candidate: the fast route must reach the LMI,
    # whose backend fails
    _without_candidates(monkeypatch)
    cert = oc.certify_detectability(_pair(), robust=False)
    assert failing_backend[0] == 1
    assert [a.split(":")[0] for a in cert.solver.attempts] == list(finder.ROUTES)
    assert cert.verdict == "inconclusive" and "SolverError" in cert.reason



def _without_candidates(monkeypatch: pytest.MonkeyPatch) -> None:
    import obscert.certify.lyapunov_pair as finder

    monkeypatch.setattr(finder, "lyapunov_candidate", lambda rep, rate: None)
    monkeypatch.setattr(finder, "kalman_candidate", lambda pair, rate: (None, None))
    monkeypatch.setattr(finder, "bounded_real_candidate", lambda cert, rate, discrete: (None, None))


def test_auto_route_does_not_start_a_large_lmi_and_says_so(failing_backend: list[int],
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    import obscert.certify.pipeline as pipeline

    _without_candidates(monkeypatch)
    monkeypatch.setattr(pipeline, "LARGE_SDP_FLOPS", 1.0)   # every LMI counts as large
    cert = oc.certify_detectability(_pair(), robust=False)
    assert failing_backend[0] == 0                          # the SDP never started
    assert cert.verdict == "inconclusive"
    assert cert.solver.attempts[-1].startswith("lmi: not run: a large SDP")
    assert "lmi: not run: a large SDP" in cert.reason and "try method='lmi'" in cert.reason
    # asked for, it runs whatever its size
    asked = oc.certify_detectability(_pair(), robust=False, method="lmi")
    assert failing_backend[0] == 1 and asked.verdict == "inconclusive"
    assert "SolverError" in asked.reason and "method='lmi'" not in asked.reason
    # below the size of a large SDP the fallback runs as before
    monkeypatch.setattr(pipeline, "LARGE_SDP_FLOPS", 1e11)
    oc.certify_detectability(_pair(), robust=False)
    assert failing_backend[0] == 2


def test_a_large_lmi_changes_nothing_when_a_candidate_verifies(monkeypatch: pytest.MonkeyPatch
                                                               ) -> None:
    import obscert.certify.pipeline as pipeline

    monkeypatch.setattr(pipeline, "LARGE_SDP_FLOPS", 1.0)
    cert = oc.certify_detectability(_pair(), robust=False)
    assert cert.verdict == "detectable"
    assert not any(a.startswith("lmi") for a in cert.solver.attempts)

def _no_sdp(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("the SDP was called")

    monkeypatch.setattr(lmi_detectability, "detectability_lmi", refuse)


def _n100():
    # 4 stable unobservable modes, 10 outputs: the structural P is definite only on paper
    rng = np.random.default_rng(100)
    return planted_system(100, -rng.uniform(0.05, 1.0, 4), p=10, spread=10 ** rng.uniform(0, 3),
                          rng=rng).system


def test_fast_route_at_n100_needs_no_sdp(monkeypatch):
    _no_sdp(monkeypatch)
    sys = _n100()
    cert = oc.certify_detectability(sys, robust=False)
    assert cert.verdict == "detectable" and cert.verify()
    assert cert.solver.method == "structure-gain"
    assert cert.solver.attempts[0].startswith("structure+riccati: P > 0 not proven")
    assert not any(a.startswith("lmi") for a in cert.solver.attempts)


def test_the_sdp_comes_last(monkeypatch):
    sys = planted_system(8, [-0.5], p=2, rng=np.random.default_rng(3)).system
    rep = observability(sys)
    _no_sdp(monkeypatch)
    got = find_verified_pair(sys, rep, 0.0, "rigorous-float", ROUTES)
    assert got.pair is not None and got.pair.route == "structure+riccati"
    assert [str(a) for a in got.attempts] == ["structure+riccati: verified"]


def test_each_route_is_tried_in_order_until_one_verifies(monkeypatch):
    sys = planted_system(8, [-0.5], p=2, rng=np.random.default_rng(3)).system
    rep = observability(sys)
    import obscert.certify.lyapunov_pair as finder

    # no Kalman or bounded-real candidate: those routes are tried and the LMI verifies
    monkeypatch.setattr(finder, "kalman_candidate", lambda pair, rate: (None, None))
    monkeypatch.setattr(finder, "bounded_real_candidate", lambda cert, rate, discrete: (None, None))
    got = find_verified_pair(sys, rep, 0.0, "rigorous-float", ("kalman", "robust", "lmi"))
    assert [str(a.route) for a in got.attempts] == ["kalman", "robust", "lmi"]
    assert got.pair is not None and got.pair.route == "lmi" and got.raw_status


def test_unknown_route_is_named():
    sys = planted_system(5, [-0.5], p=1, rng=np.random.default_rng(1)).system
    with pytest.raises(ModelError, match="unknown candidate route 'sdp'"):
        find_verified_pair(sys, observability(sys), 0.0, "rigorous-float", ("sdp",))
