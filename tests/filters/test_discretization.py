"""Tests of obscert.discretize: zero-order hold and Van Loan's process-noise integral."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import quad_vec

from obscert.errors import ModelError
from obscert.filters.discretization import as_covariance, discretize, noise_input_matrix
from obscert.filters.riccati import kalman_filter
from obscert.system import LinearSystem


def random_continuous(seed: int, n: int = 4, m: int = 2, g: int = 3, p: int = 2):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))
    C = rng.normal(size=(p, n))
    D = rng.normal(size=(p, m))
    G = rng.normal(size=(n, g))
    F = rng.normal(size=(g, g))
    sys = LinearSystem(A, C, B=B, D=D, state_names=[f"s{i}" for i in range(n)],
                       output_names=[f"o{i}" for i in range(p)],
                       input_names=[f"i{i}" for i in range(m)])
    return sys, G, F @ F.T


def rel(a, b) -> float:
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b))


@pytest.mark.parametrize("seed,dt", [(0, 0.1), (1, 0.5), (2, 1.0)])
def test_zero_order_hold(seed, dt):
    sys, _, _ = random_continuous(seed)
    sys_d, Qd = discretize(sys, dt)
    assert Qd is None
    assert sys_d.dt == dt
    assert rel(sys_d.A, sla.expm(sys.A * dt)) < 1e-13
    # Bd = int_0^dt e^{A s} ds B, by adaptive quadrature
    Bd, err = quad_vec(lambda s: sla.expm(sys.A * s) @ sys.B, 0.0, dt, epsabs=1e-14,
                       epsrel=1e-12)
    assert err < 1e-10
    assert rel(sys_d.B, Bd) < 1e-10
    assert np.array_equal(sys_d.C, sys.C) and np.array_equal(sys_d.D, sys.D)
    assert sys_d.state_names == sys.state_names
    assert sys_d.output_names == sys.output_names
    assert sys_d.input_names == sys.input_names


@pytest.mark.parametrize("seed,dt", [(3, 0.05), (4, 0.3), (5, 1.0)])
def test_van_loan_matches_quadrature(seed, dt):
    sys, G, Q = random_continuous(seed)
    _, Qd = discretize(sys, dt, Q, G=G)
    W = G @ Q @ G.T

    def integrand(s):
        E = sla.expm(sys.A * s)
        return E @ W @ E.T

    ref, err = quad_vec(integrand, 0.0, dt, epsabs=1e-14, epsrel=1e-12)
    assert err < 1e-10 * np.linalg.norm(ref)
    assert rel(Qd, ref) < 1e-10
    assert np.array_equal(Qd, Qd.T)
    assert np.min(np.linalg.eigvalsh(Qd)) > 0
    assert not Qd.flags.writeable


def test_small_step_first_order():
    """Qd = W dt + (A W + W A') dt^2 / 2 + O(dt^3), so the first-order approximation
    G Q G' dt has relative error of order ||A|| dt."""
    sys, G, Q = random_continuous(6)
    W = G @ Q @ G.T
    norm_a = np.linalg.norm(sys.A, 2)
    previous = None
    for dt in (1e-2, 1e-3, 1e-4):
        _, Qd = discretize(sys, dt, Q, G=G)
        err1 = rel(Qd, W * dt)
        assert err1 <= norm_a * dt
        second = W * dt + (sys.A @ W + W @ sys.A.T) * dt**2 / 2
        assert rel(Qd, second) <= (norm_a * dt) ** 2
        if previous is not None:
            assert err1 < previous / 5  # first-order convergence
        previous = err1


def test_noise_over_two_steps():
    """Qd(2h) = Ad(h) Qd(h) Ad(h)' + Qd(h): the integral splits at h."""
    sys, G, Q = random_continuous(7)
    h = 0.2
    sys_h, Qh = discretize(sys, h, Q, G=G)
    _, Q2h = discretize(sys, 2 * h, Q, G=G)
    assert rel(Q2h, sys_h.A @ Qh @ sys_h.A.T + Qh) < 1e-12


def test_defaults_and_no_inputs():
    sys, G, Q = random_continuous(8, m=3, g=3)
    _, Qd_b = discretize(sys.replace(B=G, D=np.zeros((sys.p, 3))), 0.1, Q)
    _, Qd_g = discretize(sys, 0.1, Q, G=G)
    assert rel(Qd_b, Qd_g) < 1e-14  # G defaults to B
    bare = LinearSystem(sys.A, sys.C, state_names=sys.state_names)
    bare_d, Qd_i = discretize(bare, 0.1, np.eye(sys.n))
    assert bare_d.m == 0 and bare_d.state_names == sys.state_names
    _, Qd_ref = discretize(bare, 0.1, np.eye(sys.n), G=np.eye(sys.n))
    assert np.array_equal(Qd_i, Qd_ref)  # G defaults to I without inputs


def test_discrete_filter_approaches_continuous_filter():
    """With Qd from Van Loan and R_d = R / dt, the a-priori covariance of the discrete
    filter converges to the continuous steady-state covariance as dt -> 0."""
    rng = np.random.default_rng(9)
    A = rng.normal(size=(3, 3)) + 0.3 * np.eye(3)
    C = rng.normal(size=(1, 3))
    sys = LinearSystem(A, C)
    Q, R = np.eye(3), np.array([[0.2]])
    X = kalman_filter(sys, Q, R).X
    errors = []
    for dt in (1e-2, 1e-3):
        sys_d, Qd = discretize(sys, dt, Q)
        P = kalman_filter(sys_d, Qd, R / dt, G=np.eye(3)).X
        errors.append(rel(P, X))
    assert errors[1] < errors[0] / 5 and errors[1] < 1e-2


def test_rejects_bad_input():
    sys, G, Q = random_continuous(10)
    with pytest.raises(ModelError, match="expects a continuous-time system, found one with dt=0.1"):
        discretize(LinearSystem(sys.A, sys.C, dt=0.1), 0.1)
    for bad in (0.0, -1.0, float("nan"), float("inf"), True, "0.1", None):
        with pytest.raises(ModelError, match="dt must be a finite positive number"):
            discretize(sys, bad)  # type: ignore[arg-type]
    with pytest.raises(ModelError, match=r"matrix Q must have shape \(3, 3\), found \(2, 2\)"):
        discretize(sys, 0.1, np.eye(2), G=G)
    with pytest.raises(ModelError, match=r"matrix Q .* positive semidefinite"):
        discretize(sys, 0.1, -np.eye(3), G=G)
    with pytest.raises(ModelError, match=r"matrix G must have shape \(4, \*\)"):
        discretize(sys, 0.1, Q, G=np.ones((2, 3)))
    with pytest.raises(ModelError, match="G was given without Q"):
        discretize(sys, 0.1, G=G)
    with pytest.raises(ModelError, match="expects a LinearSystem"):
        discretize(sys.A, 0.1)  # type: ignore[arg-type]


def test_covariance_validation_helpers():
    sys, G, _ = random_continuous(11)
    assert np.array_equal(noise_input_matrix(sys, None), sys.B)
    assert np.array_equal(noise_input_matrix(LinearSystem(sys.A, sys.C), None), np.eye(4))
    M = as_covariance("Q", [[2.0, 1.0], [1.0 + 1e-14, 2.0]], 2)
    assert np.array_equal(M, M.T)  # tiny asymmetry accepted and removed
    with pytest.raises(ModelError, match="matrix S .* positive definite"):
        as_covariance("S", [[1.0, 1.0], [1.0, 1.0]], 2, definite=True)
