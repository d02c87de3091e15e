"""Tests of obscert.lmi.h2: the H2 observer LMI and its Kleinman polishing.

Known answer: the steady-state Kalman filter is the H2-optimal observer, its Riccati
covariance the least achievable error covariance (Anderson & Moore, "Optimal Filtering",
1979, ch. 4-5; discrete time in predictor form).  The reference is
:func:`obscert.filters.riccati.kalman_filter` (SciPy's CARE/DARE); the bound must agree to 1e-6
and the gain to 1e-4 (relative), on planted systems n = 4..16, with and without a noise
cross covariance, and on the seed paper's 16-state SINS model with stable (negative)
Markov rates (seed notes: the paper's conclusions hold for negative rates) and with the
positive rates as printed (the pair is observable, so the Kalman filter exists).  The
covariance-rescaled solves (:mod:`obscert.lmi.h2_solve`) and the Kleinman polishing
(:mod:`obscert.lmi.h2_polish`) are tested here through their results; the scaled
coordinates in tests/lmi/test_h2_scaling.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from obscert.errors import ModelError
from obscert.filters.discretization import discretize
from obscert.filters.h2_norm import h2_norm_observer
from obscert.filters.riccati import kalman_filter
from obscert.lmi import ClarabelSettings, SolveStatus
from obscert.lmi.h2 import H2Result, h2_observer_lmi
from obscert.models import single_channel_augmented, sins16
from obscert.system import LinearSystem
from obscert.testing.planted import planted_system
from obscert.verify import verify_lyapunov

BOUND_RTOL = 1e-6
GAIN_RTOL = 1e-4


def rel(a, b):
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b))


def check_against_kalman(sys: LinearSystem, res: H2Result, Q, R, G, N=None, W=None):
    kf = kalman_filter(sys, Q, R, G, N)
    W = np.eye(sys.n) if W is None else W
    reference = float(np.trace(W @ kf.X))
    assert res.ok, res.reason
    assert abs(res.bound - reference) <= BOUND_RTOL * reference
    assert rel(res.L, kf.L) <= GAIN_RTOL
    # the bound is the cost of the returned gain, evaluated independently
    cov = h2_norm_observer(sys.A, sys.C, res.L, G, Q, R, N, sys.dt, W)
    assert res.bound == pytest.approx(cov.value, rel=1e-12)
    # the LMI gain was already stabilising and no better than the polished one
    assert res.lmi_bound >= res.bound * (1 - 1e-12)
    # P is a stability certificate of A - L C, verified without the solver
    chk = verify_lyapunov(sys.A, sys.C, res.P, res.L, dt=sys.dt)
    assert chk.ok, chk.reason
    return kf


def planted_noise(rng, sys, correlated):
    n, p = sys.n, sys.p
    g = max(2, n // 2)
    G = rng.standard_normal((n, g))
    if correlated:
        J = rng.standard_normal((g + p, g + p))
        S = J @ J.T + 0.1 * np.eye(g + p)
        return G, S[:g, :g], S[g:, g:], S[:g, g:]
    return G, np.diag(rng.uniform(0.5, 2.0, g)), np.diag(rng.uniform(0.1, 1.0, p)), None


@pytest.mark.slow
@pytest.mark.parametrize("n", [4, 8, 12, 16])
@pytest.mark.parametrize("discrete", [False, True])
def test_planted_matches_kalman(n, discrete):
    rng = np.random.default_rng(10 * n + discrete)
    eigs = [0.5, -0.3] if discrete else [-0.5, -1.0]
    ps = planted_system(n, eigs, dt=0.1 if discrete else None, rng=rng, spread=1e3)
    G, Q, R, _ = planted_noise(rng, ps.system, False)
    res = h2_observer_lmi(ps.system.A, ps.system.C, G, Q, R, discrete=discrete)
    assert res.outcome.status.solved_like
    check_against_kalman(ps.system, res, Q, R, G)


@pytest.mark.slow
@pytest.mark.parametrize("n", [4, 16])
@pytest.mark.parametrize("discrete", [False, True])
def test_cross_covariance_and_weight(n, discrete):
    rng = np.random.default_rng(500 + n + discrete)
    ps = planted_system(n, [0.6] if discrete else [-0.5], dt=0.1 if discrete else None,
                        rng=rng, spread=1e2)
    G, Q, R, N = planted_noise(rng, ps.system, True)
    W = np.diag(rng.uniform(0.1, 10.0, n))
    res = h2_observer_lmi(ps.system.A, ps.system.C, G, Q, R, N, discrete=discrete, weight=W)
    check_against_kalman(ps.system, res, Q, R, G, N, W)


def test_weight_changes_bound_not_gain():
    rng = np.random.default_rng(3)
    ps = planted_system(6, [-0.4], rng=rng)
    G, Q, R, _ = planted_noise(rng, ps.system, False)
    W = np.diag([1e-3, 1.0, 10.0, 1.0, 0.0, 5.0])             # singular weights are allowed
    a = h2_observer_lmi(ps.system.A, ps.system.C, G, Q, R)
    b = h2_observer_lmi(ps.system.A, ps.system.C, G, Q, R, weight=W)
    assert rel(b.L, a.L) < 1e-9
    assert b.bound == pytest.approx(float(np.sum(W * a.X)), rel=1e-9)


def sins16_noise(sys):
    """Markov driving noise (B), gyro and accelerometer white noise, no position noise."""
    n = sys.n
    white = np.zeros((n, 7))
    white[0:4, 0:4] = np.eye(4)                               # quaternion (gyro noise)
    white[4:7, 4:7] = np.eye(3)                               # velocity (accel. noise)
    G = np.hstack([sys.B, white])
    Q = np.diag([1e-8] * 3 + [1e-6] * 3 + [1e-8] * 4 + [1e-4] * 3)
    R = np.diag([1e-2] * 3 + [1.0] * 3)
    return G, Q, R


@pytest.mark.slow
def test_sins16_negative_markov_rates_continuous():
    sys = sins16(alpha_gyro=(-0.001, -0.04, -0.025), alpha_accel=(-0.001, -0.04, -0.025))
    G, Q, R = sins16_noise(sys)
    res = h2_observer_lmi(sys.A, sys.C, G, Q, R)
    check_against_kalman(sys, res, Q, R, G)


@pytest.mark.slow
@pytest.mark.parametrize("noise", ["instrument", "identity"])
def test_sins16_positive_markov_rates_as_printed(noise):
    # unstable Markov modes and a Kalman covariance spanning ~1e-9 .. 1e3 in the balanced
    # coordinates: the first LMI solve there is ill-conditioned (identity noise: Clarabel
    # 'PrimalInfeasible'); the covariance-rescaled solve must find the Kalman gain
    sys = sins16()
    assert np.max(np.linalg.eigvals(sys.A).real) > 0
    if noise == "instrument":
        G, Q, R = sins16_noise(sys)
    else:
        G, Q, R = np.eye(16), np.eye(16), np.eye(6)
    res = h2_observer_lmi(sys.A, sys.C, G, Q, R)
    kf = check_against_kalman(sys, res, Q, R, G)
    assert res.outcome.status is SolveStatus.SOLVED
    assert "covariance-rescaled" in res.rescale_note and "polished: solve" in res.rescale_note
    # the LMI's own gain, before polishing, is already close to the Kalman gain
    assert rel(res.lmi_L, kf.L) <= 1e-3


@pytest.mark.slow
def test_sins16_negative_markov_rates_discrete():
    sys = sins16(alpha_gyro=(-0.01, -0.04, -0.025), alpha_accel=(-0.01, -0.04, -0.025))
    G, Q, R = sins16_noise(sys)
    sys_d, Qd = discretize(sys, 0.1, Q, G=G)
    Gd = np.eye(sys.n)
    res = h2_observer_lmi(sys_d.A, sys_d.C, Gd, Qd, R, discrete=True)
    check_against_kalman(sys_d, res, Qd, R, Gd)


def test_single_channel_augmented_detectable():
    # seed claim C2: rank 4 < 5, detectable for stable Markov rates
    sys = single_channel_augmented(-0.01, -0.02)
    G = np.hstack([sys.B, np.eye(5)[:, :3]])
    Q = np.diag([1e-6, 1e-6, 1e-8, 1e-6, 1e-6])
    R = np.diag([1e-2, 1.0])
    res = h2_observer_lmi(sys.A, sys.C, G, Q, R)
    check_against_kalman(sys, res, Q, R, G)


def test_polishing_is_reported():
    rng = np.random.default_rng(21)
    ps = planted_system(8, [-0.5], rng=rng, spread=1e2)
    G, Q, R, _ = planted_noise(rng, ps.system, False)
    res = h2_observer_lmi(ps.system.A, ps.system.C, G, Q, R)
    assert res.polished and res.iterations >= 1
    assert "Kleinman" in res.polish_note
    # the LMI gain is flat-optimal: its cost is near the optimum, its gain much less so
    kf = kalman_filter(ps.system, Q, R, G)
    assert (res.lmi_bound - res.bound) <= 1e-5 * res.bound
    assert rel(res.lmi_L, kf.L) > rel(res.L, kf.L)


def test_not_detectable_pair_is_a_result():
    rng = np.random.default_rng(5)
    ps = planted_system(6, [0.5], rng=rng)
    G, Q, R, _ = planted_noise(rng, ps.system, False)
    res = h2_observer_lmi(ps.system.A, ps.system.C, G, Q, R)
    assert not res.ok and res.L is None and res.bound == math.inf
    assert res.outcome.status.infeasible_like or res.outcome.status.failed
    # the reason carries the raw solver status and what to try
    raw = res.outcome.attempts[-1].raw_status
    assert f"Clarabel status '{raw}'" in res.reason and "try: check detectability" in res.reason


def test_iteration_limit_is_a_result():
    rng = np.random.default_rng(6)
    ps = planted_system(8, [-0.5], rng=rng)
    G, Q, R, _ = planted_noise(rng, ps.system, False)
    res = h2_observer_lmi(ps.system.A, ps.system.C, G, Q, R,
                          settings=ClarabelSettings(max_iter=2))
    assert res.outcome.status is SolveStatus.ITERATION_LIMIT
    # a point is left, but it is not a stabilising gain yet: no result is claimed
    assert not res.ok and res.L is None and "stabilise" in res.reason


def test_result_is_frozen():
    res = h2_observer_lmi([[-1.0]], [[1.0]], [[1.0]], [[1.0]], [[1.0]])
    assert res.L.flags.writeable is False and res.X.flags.writeable is False
    with pytest.raises(AttributeError):
        res.bound = 0.0  # type: ignore[misc]
    # scalar known answer: the CARE -2 X - X^2 + 1 = 0 gives X = L = sqrt(2) - 1
    assert res.bound == pytest.approx(math.sqrt(2) - 1, rel=1e-12)
    assert res.L[0, 0] == pytest.approx(math.sqrt(2) - 1, rel=1e-12)


@pytest.mark.parametrize("kwargs, match", [
    (dict(R=[[0.0]]), "R"),
    (dict(Q=[[-1.0]]), "Q"),
    (dict(N=[[5.0]]), "N"),
    (dict(G=np.ones((2, 1))), "G"),
    (dict(C=np.ones((1, 2))), "C"),
    (dict(weight=[[1.0, 0.0]]), "weight"),
])
def test_bad_input_raises(kwargs, match):
    args = dict(A=[[-1.0]], C=[[1.0]], G=[[1.0]], Q=[[1.0]], R=[[1.0]], N=None)
    args.update({k: v for k, v in kwargs.items() if k != "weight"})
    with pytest.raises(ModelError, match=match):
        h2_observer_lmi(args["A"], args["C"], args["G"], args["Q"], args["R"], args["N"],
                        weight=kwargs.get("weight"))


def test_scaling_names_are_re_exported_from_h2():
    import obscert.lmi.h2 as h2
    import obscert.lmi.h2_scaling as h2_scaling

    for name in ("ObserverScaling", "observer_scaling"):
        assert getattr(h2, name) is getattr(h2_scaling, name)
