"""balance: power-of-two factors, exact similarity, maps back to original coordinates."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from obscert.structure.balance import balance_pair
from obscert.testing.planted import planted_system


def _is_pow2(x: np.ndarray) -> bool:
    mant, _ = np.frexp(np.asarray(x, dtype=float))
    return bool(np.all(mant == 0.5))


def _ill_scaled(rng, n=6, p=2, decades=8):
    A = rng.standard_normal((n, n))
    C = rng.standard_normal((p, n))
    s = 10.0 ** rng.uniform(-decades / 2, decades / 2, n)
    return A * s[None, :] / s[:, None], C * s[None, :] * 10.0 ** rng.uniform(-3, 3, p)[:, None]


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 8), p=st.integers(1, 4),
       decades=st.floats(0.0, 12.0))
def test_factors_are_powers_of_two_and_the_similarity_is_exact(seed, n, p, decades):
    A, C = _ill_scaled(np.random.default_rng(seed), n, p, decades)
    bal = balance_pair(A, C)
    d, e = np.asarray(bal.state_scale), np.asarray(bal.output_scale)
    assert d.shape == (n,) and e.shape == (p,)
    assert _is_pow2(d) and _is_pow2(e)
    # exact: undoing the scaling gives back the data bit for bit
    assert np.array_equal(bal.A * d[:, None] / d[None, :], A)
    assert np.array_equal(bal.C * e[:, None] / d[None, :], C)
    # and the balanced data are exactly D^-1 A D, E^-1 C D
    assert np.array_equal(bal.A, (A / d[:, None]) * d[None, :])
    assert np.array_equal(bal.C, (C / e[:, None]) * d[None, :])
    assert bal.spread == d.max() / d.min() >= 1.0
    # the kept norms are those of the balanced data
    assert bal.norm_A == pytest.approx(np.linalg.norm(bal.A, 2), rel=1e-14)
    assert bal.norm_C == pytest.approx(np.linalg.norm(bal.C, 2), rel=1e-14)


def test_zero_pattern_and_spectrum_unchanged():
    rng = np.random.default_rng(1)
    A, C = _ill_scaled(rng)
    A[0, 3] = A[2, 1] = 0.0
    bal = balance_pair(A, C)
    assert np.array_equal(bal.A == 0, A == 0) and np.array_equal(bal.C == 0, C == 0)
    ev = np.sort_complex(np.linalg.eigvals(A))
    evb = np.sort_complex(np.linalg.eigvals(np.asarray(bal.A)))
    assert np.allclose(ev, evb, rtol=1e-6)


def test_balancing_equalises_an_ill_scaled_pair():
    pl = planted_system(20, [-0.5, -0.2, 0.3], spread=1e8, rng=np.random.default_rng(5))
    A, C = np.array(pl.system.A), np.array(pl.system.C)
    bal = balance_pair(A, C)
    assert np.linalg.norm(bal.A, 2) < 1e-3 * np.linalg.norm(A, 2)
    assert bal.spread > 1e3


def test_maps_back_to_original_coordinates():
    rng = np.random.default_rng(2)
    A, C = _ill_scaled(rng, n=5, p=2, decades=6)
    bal = balance_pair(A, C)
    d, e = np.asarray(bal.state_scale), np.asarray(bal.output_scale)
    # states: x = D z, columns and single vectors
    Z = rng.standard_normal((5, 3))
    assert np.array_equal(bal.states_to_original(Z), d[:, None] * Z)
    assert np.array_equal(bal.states_to_original(Z[:, 0]), d * Z[:, 0])
    # a balanced eigenvector maps to an eigenvector of A
    w, V = np.linalg.eig(np.asarray(bal.A))
    X = bal.states_to_original(V)
    assert np.linalg.norm(A @ X - X * w[None, :]) <= 1e-10 * np.linalg.norm(A) * np.linalg.norm(X)
    # gains: A - L C = D (A_s - L_s C_s) D^-1
    L_s = rng.standard_normal((5, 2))
    L = bal.gain_to_original(L_s)
    assert np.array_equal(L, d[:, None] * L_s / e[None, :])
    lhs = A - L @ C
    rhs = d[:, None] * (bal.A - L_s @ bal.C) / d[None, :]
    assert np.linalg.norm(lhs - rhs) <= 1e-12 * (np.linalg.norm(A) + np.linalg.norm(L) * np.linalg.norm(C))
    # Lyapunov matrices: x' P x = z' P_s z
    M = rng.standard_normal((5, 5))
    P_s = M @ M.T + np.eye(5)
    P = bal.gram_to_original(P_s)
    assert np.allclose(d[:, None] * P * d[None, :], P_s, rtol=1e-15, atol=0)
    z = rng.standard_normal(5)
    x = bal.states_to_original(z)
    assert x @ P @ x == pytest.approx(z @ P_s @ z, rel=1e-12)


def test_disabled_is_the_identity():
    rng = np.random.default_rng(3)
    A, C = _ill_scaled(rng)
    bal = balance_pair(A, C, enabled=False)
    assert np.array_equal(bal.state_scale, np.ones(6)) and np.array_equal(bal.output_scale, np.ones(2))
    assert np.array_equal(bal.A, A) and np.array_equal(bal.C, C) and bal.spread == 1.0
    assert bal.norm_A == np.linalg.norm(A, 2) and bal.norm_C == np.linalg.norm(C, 2)


def test_zero_output_rows_and_zero_matrix():
    A = np.array([[0.0, 1e6], [1e-6, 0.0]])
    C = np.array([[0.0, 0.0], [1.0, 0.0]])
    bal = balance_pair(A, C)
    d, e = np.asarray(bal.state_scale), np.asarray(bal.output_scale)
    assert _is_pow2(d) and _is_pow2(e) and np.all(np.isfinite(bal.A))
    assert np.array_equal(bal.C * e[:, None] / d[None, :], C)
    z = balance_pair(np.zeros((3, 3)), np.zeros((1, 3)))
    assert np.array_equal(z.A, np.zeros((3, 3))) and _is_pow2(z.state_scale)


def test_results_are_read_only():
    bal = balance_pair(np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([[1.0, 0.0]]))
    for arr in (bal.state_scale, bal.output_scale, bal.A, bal.C):
        assert not arr.flags.writeable


def test_nearest_power_of_two():
    from obscert.structure.balance import nearest_power_of_two

    assert nearest_power_of_two(1.0) == 1.0
    assert nearest_power_of_two(3.0) == 4.0 and nearest_power_of_two(2.5) == 2.0
    assert nearest_power_of_two(1e-7) == 2.0 ** -23
    for bad in (0.0, -4.0, float("inf"), float("nan")):
        assert nearest_power_of_two(bad) == 1.0
