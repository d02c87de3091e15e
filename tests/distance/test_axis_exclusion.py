"""Tests of obscert.distance.axis_exclusion: no imaginary eigenvalue of H(x, s^2), proven.

The rigorous exclusion of imaginary eigenvalues of the level-set Hamiltonian H(x, s^2),
against singular values computed independently on a dense line; the Frobenius bounds and
the Hamiltonian's assembly and rounding bound.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from obscert.distance.axis_exclusion import (
    exclude_imaginary_axis,
    frobenius_from_squares,
    frobenius_upper,
    gram_enclosure,
    hamiltonian,
    hamiltonian_template,
)
from obscert.errors import ModelError

__all__ = []


def _random_pair(seed: int, n: int = 7, p: int = 2):
    rng = np.random.default_rng(seed)
    return rng.standard_normal((n, n)) / math.sqrt(n), rng.standard_normal((p, n))


def _line_min(A, C, x, ys):
    n = A.shape[0]
    M = np.broadcast_to(np.vstack([A, C]).astype(complex), (ys.size, n + C.shape[0], n)).copy()
    M[:, np.arange(n), np.arange(n)] -= (x + 1j * ys)[:, None]
    s = np.linalg.svd(M, compute_uv=False)[:, -1]
    k = int(np.argmin(s))
    return float(s[k]), float(ys[k])


def test_frobenius_upper_bounds_the_norm():
    rng = np.random.default_rng(1)
    a, b = rng.standard_normal((5, 4)), 1e-300 * rng.standard_normal(3)
    exact = math.sqrt(float(np.sum(a * a)) + float(np.sum(b * b)))
    assert exact <= frobenius_upper(a, b) <= exact * (1 + 1e-12)
    assert 0.0 <= frobenius_upper(np.zeros(3)) < 1e-140  # the underflow allowance only


def test_scalar_sum_of_squares_is_the_matrix_products_bound_bit_for_bit():
    from obscert.verify.floating import abs_matmul_upper, sum_squares_upper

    rng = np.random.default_rng(4)
    for k in (1, 7, 64, 300):
        for scale in (1.0, 1e-160, 1e150):
            x = np.abs(scale * rng.standard_normal(k))
            want = float(abs_matmul_upper(x[None, :], x[:, None])[0, 0])
            assert sum_squares_upper(x) == want
            assert sum_squares_upper(x) >= math.fsum(float(v) * float(v) for v in x)
    assert sum_squares_upper(np.zeros(0)) == 0.0


def test_hamiltonian_blocks():
    A, C = _random_pair(5, n=4)
    gram = gram_enclosure(C)
    H, err = hamiltonian(A, gram, 0.25, 0.5)
    n = 4
    assert np.array_equal(H[:n, :n], A - 0.25 * np.eye(n))
    assert np.array_equal(H[:n, n:], -np.eye(n)) and np.array_equal(H[n:, n:], -H[:n, :n].T)
    low = -gram.G.copy()
    low[np.arange(n), np.arange(n)] += 0.5
    assert np.array_equal(H[n:, :n], low) and err > 0


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("x", [0.0, 0.3])
def test_exclusion_below_the_line_minimum_and_none_above(seed, x):
    A, C = _random_pair(seed)
    gram = gram_enclosure(C)
    ys = np.linspace(-4, 4, 40001)
    m, y_min = _line_min(A, C, x, ys)
    below = hamiltonian(A, gram, x, (0.99 * m) ** 2)
    assert exclude_imaginary_axis(*below).ok
    # above the minimum the level is crossed: no proof, and a crossing near the minimiser
    above = exclude_imaginary_axis(*hamiltonian(A, gram, x, (1.05 * m) ** 2))
    assert not above.ok
    assert above.near_axis.size >= 2
    assert np.min(np.abs(np.abs(above.near_axis) - abs(y_min))) < 0.5


def test_crossings_are_singular_values():
    A, C = _random_pair(5)
    gram = gram_enclosure(C)
    s = 1.2 * _line_min(A, C, 0.1, np.linspace(-4, 4, 8001))[0]
    exc = exclude_imaginary_axis(*hamiltonian(A, gram, 0.1, s * s))
    n = A.shape[0]
    for y in exc.near_axis:
        M = np.vstack([A - (0.1 + 1j * y) * np.eye(n), C])
        sv = np.linalg.svd(M, compute_uv=False)
        assert np.min(np.abs(sv - s)) < 1e-8


def test_hamiltonian_error_covers_its_rounding():
    A, C = _random_pair(3)
    x, q = 0.1, 0.37
    H, err = hamiltonian(A, gram_enclosure(C), x, q)
    n = A.shape[0]
    exact = np.block([[A - x * np.eye(n), -np.eye(n)],
                      [q * np.eye(n) - C.T @ C, -(A - x * np.eye(n)).T]])
    assert np.linalg.norm(H - exact) <= err + 1e-15
    assert err < 1e-14


def test_axis_exclusion_bad_input_is_named():
    with pytest.raises(ModelError, match="square"):
        exclude_imaginary_axis(np.zeros((2, 3)), 0.0)
    with pytest.raises(ModelError, match="h_error"):
        exclude_imaginary_axis(np.eye(2), -1.0)


def test_exclusion_radius_covers_the_eigenvalues_of_a_nearby_matrix():
    # every eigenvalue of any matrix within h_error of H lies within the proven radius of
    # a computed one (Bauer-Fike): checked on random perturbations of that size
    A, C = _random_pair(7, n=6, p=2)
    H, err = hamiltonian(A, gram_enclosure(C), 0.3, 0.2)
    h_error = 1e-6
    exc = exclude_imaginary_axis(H, h_error)
    mu = np.linalg.eigvals(H)
    rng = np.random.default_rng(8)
    for _ in range(20):
        E = rng.standard_normal(H.shape)
        E *= h_error / np.linalg.norm(E)
        lam = np.linalg.eigvals(H + E)
        assert np.max(np.min(np.abs(lam[:, None] - mu[None, :]), axis=1)) <= exc.radius
    assert exc.radius < 1e-3


def test_frobenius_from_squares_is_frobenius_upper_bit_for_bit():
    from obscert.verify.floating import entry_squares_upper

    rng = np.random.default_rng(8)
    for _ in range(200):
        parts = [10.0 ** rng.uniform(-200, 150) * rng.standard_normal(tuple(rng.integers(0, 6, 2)))
                 for _ in range(int(rng.integers(1, 5)))]
        got = frobenius_from_squares(*(entry_squares_upper(p) for p in parts))
        assert got == frobenius_upper(*parts)
        exact = sum((Fraction(float(v)) ** 2 for p in parts for v in p.ravel()), Fraction(0))
        assert Fraction(got) ** 2 >= exact
    assert frobenius_from_squares() == 0.0 == frobenius_upper(np.zeros((2, 0)))


def test_frobenius_upper_of_a_nan_entry_is_infinite():
    assert frobenius_upper(np.ones(3), np.array([1.0, math.nan])) == math.inf
    assert frobenius_upper(np.array([math.inf, 0.0])) == math.inf


def test_hamiltonian_template_is_the_matrix_assembled_from_scratch_bit_for_bit():
    from obscert.verify.floating import add_up, rounding_error

    for seed in range(4):
        A, C = _random_pair(seed, n=3 + seed, p=seed % 3)
        gram = gram_enclosure(C)
        tpl = hamiltonian_template(A, gram)
        n = A.shape[0]
        idx = np.arange(n)
        for x, q in ((0.0, 1.0), (0.37, 1e-6), (2.5, 3.0)):
            H, err = tpl.at(x, q)
            Ax = A - x * np.eye(n)
            Ax[idx, idx] = A[idx, idx] - x
            low = -gram.G
            low[idx, idx] = q - gram.G[idx, idx]
            want = np.block([[Ax, -np.eye(n)], [low, -Ax.T]])
            assert np.array_equal(H, want)
            e_low = gram.E.copy()
            e_low[idx, idx] = add_up(gram.E[idx, idx], rounding_error(low[idx, idx]))
            e_diag = rounding_error(Ax[idx, idx])
            bound = frobenius_upper(e_diag, e_diag, e_low)
            assert err == math.nextafter(bound * (1.0 + 1e-12), math.inf)
            H2, err2 = hamiltonian(A, gram, x, q)
            assert np.array_equal(H, H2) and err == err2
        # the template is not changed by use
        H_a, _ = tpl.at(0.1, 0.2)
        tpl.at(5.0, 7.0)
        assert np.array_equal(tpl.at(0.1, 0.2)[0], H_a)
