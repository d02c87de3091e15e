"""Closed-form candidate certificates from the Kalman decomposition."""

from __future__ import annotations

import numpy as np
import pytest

from obscert import verify
from obscert.certify.candidates import closed_loop_candidate, decay_headroom, lyapunov_candidate
from obscert.structure import observability
from obscert.testing.planted import planted_system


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
