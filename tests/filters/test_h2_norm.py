"""Tests of obscert.filters.h2_norm: solver-free H2 error covariance and the observer error system.

References: python-control 0.10 (``control.norm``, its own Lyapunov solves) on random
stable systems; textbook closed form: ``1 / (s + a)`` has H2 norm ``1 / sqrt(2 a)``.
The H-infinity tests are in tests/filters/test_hinf.py.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from obscert.errors import ModelError
from obscert.filters.h2_norm import error_system, h2_norm_observer


def test_error_system_matrices():
    rng = np.random.default_rng(3)
    A, C, L = rng.standard_normal((4, 4)), rng.standard_normal((2, 4)), rng.standard_normal((4, 2))
    Bw, Dw, E = rng.standard_normal((4, 3)), rng.standard_normal((2, 3)), np.eye(4)
    F, B, Cz, Dz = error_system(A, C, L, Bw, Dw, E)
    assert np.allclose(F, A - L @ C) and np.allclose(B, Bw - L @ Dw)
    assert np.array_equal(Cz, E) and not np.any(Dz)


# --------------------------------------------------------------------------- H2
def observer_case(rng, n, p, g, discrete):
    A = rng.standard_normal((n, n)) / math.sqrt(n)
    C = rng.standard_normal((p, n))
    # a stabilising gain by pole placement on the dual
    poles = rng.uniform(0.1, 0.6, n) if discrete else -rng.uniform(0.5, 2.0, n)
    L = control.place(A.T, C.T, poles).T
    G = rng.standard_normal((n, g))
    J = rng.standard_normal((g + p, g + p))
    S = J @ J.T + 0.1 * np.eye(g + p)
    return A, C, L, G, S[:g, :g], S[g:, g:], S[:g, g:]


@pytest.mark.parametrize("seed", range(4))
def test_h2_matches_python_control(seed):
    rng = np.random.default_rng(200 + seed)
    n, p, g = 5, 2, 3
    A, C, L, G, Q, R, N = observer_case(rng, n, p, g, False)
    W = np.diag(rng.uniform(0.5, 2.0, n))
    cov = h2_norm_observer(A, C, L, G, Q, R, N, weight=W)
    # error system e' = F e + [G, -L] [w; v] with [w; v] = K xi, K K' = [[Q, N], [N', R]]
    K = np.linalg.cholesky(np.block([[Q, N], [N.T, R]]))
    ref = control.norm(control.ss(A - L @ C, np.hstack([G, -L]) @ K, np.sqrt(W), 0),
                       2, print_warning=False, method="scipy")
    assert cov.stable and cov.norm == pytest.approx(ref, rel=1e-10)
    assert cov.residual < 1e-13
    assert np.all(np.linalg.eigvalsh(cov.X) > 0)


def test_h2_discrete_matches_series():
    rng = np.random.default_rng(9)
    A, C, L, G, Q, R, N = observer_case(rng, 4, 2, 2, True)
    cov = h2_norm_observer(A, C, L, G, Q, R, N, dt=0.5)
    F = A - L @ C
    B = np.hstack([G, -L])
    M = B @ np.block([[Q, N], [N.T, R]]) @ B.T
    X, term = np.zeros_like(M), M.copy()
    for _ in range(400):                              # rho(F) <= 0.6: 0.6^800 ~ 0
        X, term = X + term, F @ term @ F.T
    assert np.allclose(cov.X, X, rtol=1e-12, atol=1e-12 * np.abs(X).max())
    assert cov.value == pytest.approx(np.trace(X), rel=1e-12)


def test_h2_first_order_known_answer():
    # e' = -(a + l) e + w - l v with unit noises: X = (1 + l^2) / (2 (a + l))
    a, l_ = -0.5, 2.0
    cov = h2_norm_observer([[a]], [[1.0]], [[l_]], [[1.0]], [[1.0]], [[1.0]])
    assert cov.value == pytest.approx((1 + l_**2) / (2 * (l_ - a)), rel=1e-14)


def test_h2_unstable_gain_gives_infinite_cost():
    cov = h2_norm_observer([[1.0]], [[1.0]], [[0.5]], [[1.0]], [[1.0]], [[1.0]])
    assert not cov.stable and cov.X is None and cov.value == math.inf
    assert cov.spectral_bound == pytest.approx(0.5)


def test_h2_rejects_bad_noise():
    args = ([[-1.0]], [[1.0]], [[0.5]], [[1.0]])
    with pytest.raises(ModelError, match="Q"):
        h2_norm_observer(*args, [[-1.0]], [[1.0]])
    with pytest.raises(ModelError, match="N"):
        h2_norm_observer(*args, [[1.0]], [[1.0]], N=[[2.0]])   # [[1, 2], [2, 1]] indefinite
    with pytest.raises(ModelError, match="L"):
        h2_norm_observer([[-1.0]], [[1.0]], [[0.5, 1.0]], [[1.0]], [[1.0]], [[1.0]])
    with pytest.raises(ModelError, match="weight"):
        h2_norm_observer(*args, [[1.0]], [[1.0]], weight=[[-1.0]])

