"""Exact positive definiteness (obscert.verify.exact_definiteness): known answers, the
exact boundary of Hilbert matrices, cases floating point cannot separate, every stage
against Sylvester's criterion (FLINT determinants), and the integer dominance test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from flint import fmpq, fmpz_mat

from obscert import ModelError
from obscert.verify.dyadic import shifted_fmpz_mat
from obscert.verify.exact_definiteness import (
    _congruence_proves_pd,
    _descartes_pd,
    _dominant_scaled,
    _dominant_uniform,
    _leading_minors_pd,
    _symmetric_integer,
    integer_pd,
    is_negative_definite_exact,
    is_positive_definite_exact,
)
from obscert.verify.rational import common_denominator


def F(p: int, q: int = 1) -> fmpq:
    """Exact rational (``flint.fmpq``)."""
    return fmpq(p, q)


def _hilbert(n: int) -> list[list[fmpq]]:
    return [[F(1, i + j + 1) for j in range(n)] for i in range(n)]


def _hilbert_det(n: int) -> fmpq:
    """det H_n = c_n**4 / c_(2n), c_n = prod_(i<n) i!  (Choi, Amer. Math. Monthly 90, 1983)."""
    def c(m: int) -> int:
        return math.prod(math.factorial(i) for i in range(1, m))
    return F(c(n) ** 4, c(2 * n))


def test_pd_known_answers() -> None:
    assert is_positive_definite_exact([[2.0, -1.0], [-1.0, 2.0]])
    assert not is_positive_definite_exact([[1.0, 2.0], [2.0, 1.0]])  # eigenvalues 3, -1
    assert not is_positive_definite_exact([[1.0, 1.0], [1.0, 1.0]])  # singular PSD
    assert not is_positive_definite_exact(np.zeros((3, 3)))
    assert not is_positive_definite_exact([[-1.0]])
    assert is_positive_definite_exact(np.zeros((0, 0)))  # vacuous
    v = np.array([[1.0], [2.0], [-3.0]])
    assert not is_positive_definite_exact(v @ v.T)  # rank one PSD
    assert is_negative_definite_exact([[-2.0, 1.0], [1.0, -2.0]])
    assert not is_negative_definite_exact([[-1.0, 1.0], [1.0, -1.0]])


def test_pd_hilbert_matrix_exact_boundary() -> None:
    # The Schur complement of H_(n-1) in H_n is det H_n / det H_(n-1): lowering the last
    # diagonal entry by exactly that makes H_n singular (PSD, not PD).
    n = 12
    h = _hilbert(n)
    assert is_positive_definite_exact(h)
    s = _hilbert_det(n) / _hilbert_det(n - 1)
    singular = [r[:] for r in h]
    singular[-1][-1] -= s
    assert not is_positive_definite_exact(singular)
    almost = [r[:] for r in h]
    almost[-1][-1] -= s * F(999999, 1000000)
    assert is_positive_definite_exact(almost)


def test_pd_decides_where_float_cholesky_is_borderline() -> None:
    # J + eps I (J = all ones) has eigenvalues eps (n - 1 times) and n + eps: PD for
    # eps = 2**-52 and indefinite for eps = -2**-53; both are exactly representable.
    n = 12
    pd = np.ones((n, n)) + 2.0**-52 * np.eye(n)
    indef = np.ones((n, n)) - 2.0**-53 * np.eye(n)
    assert is_positive_definite_exact(pd)
    assert not is_positive_definite_exact(indef)
    # floating point cannot tell these two apart reliably: their eigenvalues computed in
    # binary64 are both within rounding of zero
    for m in (pd, indef):
        assert abs(np.linalg.eigvalsh(m)[0]) < 1e-13


def test_pd_against_eigenvalues_on_clear_cases() -> None:
    rng = np.random.default_rng(4)
    checked = 0
    for _ in range(60):
        n = int(rng.integers(1, 7))
        x = rng.integers(-4, 5, (n, n))
        m = x + x.T + int(rng.integers(-3, 8)) * np.eye(n, dtype=int)
        lam = np.linalg.eigvalsh(m.astype(float))[0]
        if abs(lam) > 1e-6:
            assert is_positive_definite_exact(m.tolist()) == (lam > 0)
            checked += 1
    assert checked > 40


def test_pd_rejects_bad_input() -> None:
    with pytest.raises(ModelError, match="square"):
        is_positive_definite_exact(np.ones((2, 3)), "P")
    with pytest.raises(ModelError, match=r"exactly symmetric.*\(0, 1\)"):
        is_positive_definite_exact([[1.0, 0.5], [0.5 + 2.0**-40, 1.0]], "P")
    with pytest.raises(ModelError, match="finite"):
        is_positive_definite_exact([[float("nan")]], "P")


def test_pd_ill_scaled_sizes() -> None:
    rng = np.random.default_rng(5)
    for n in (16, 32):
        x = rng.standard_normal((n, n)) * np.logspace(-7, 1, n)
        p = x @ x.T + 1e-9 * np.eye(n)
        p = (p + p.T) / 2
        assert is_positive_definite_exact(p)




def _sylvester_pd(m: np.ndarray) -> bool:
    """All leading principal minors positive (FLINT determinants of the exact integers)."""
    z, _ = common_denominator(m)
    return all(fmpz_mat([r[:k] for r in z[:k]]).det() > 0 for k in range(1, len(z) + 1))


@pytest.mark.parametrize("n", [5, 12, 30])
def test_pd_stages_agree_with_sylvester_near_the_boundary(n: int) -> None:
    # X X' + s I with s at, just above and just below -lambda_min of the float matrix:
    # every stage (congruence, negative direction, characteristic polynomial) is reached
    rng = np.random.default_rng(40 + n)
    x = rng.standard_normal((n, n)) * np.logspace(-3, 1, n)[:, None]
    base = x @ x.T
    lam = float(np.linalg.eigvalsh(base)[0])
    for shift in (0.0, -0.5 * lam, -lam, -lam * (1 - 1e-9), -2.0 * lam, 1e-3):
        m = base + shift * np.eye(n)
        m = (m + m.T) / 2
        want = _sylvester_pd(m)
        assert is_positive_definite_exact(m) == want
        assert _descartes_pd(_symmetric_integer(m, "M")) == want


def test_pd_exact_at_n100_ill_scaled() -> None:
    rng = np.random.default_rng(41)
    x = rng.standard_normal((100, 100)) * np.logspace(-7, 1, 100)[:, None]
    p = x @ x.T + 1e-12 * np.eye(100)
    p = (p + p.T) / 2
    assert is_positive_definite_exact(p)
    v = rng.standard_normal(100)
    q = p - 1e3 * np.outer(v, v)          # v' q v < 0: indefinite
    assert not is_positive_definite_exact((q + q.T) / 2)


def _l1_dominant(y: fmpz_mat) -> bool:
    """Strict diagonal dominance of Y by exact l1 row sums."""
    n = y.nrows()
    return all(int(y[i, i]) > sum(abs(int(y[i, j])) for j in range(n) if j != i)
               for i in range(n))


def test_dominance_tests_are_sound_and_accept_clear_dominance() -> None:
    # the unscaled test is exactly l1 dominance, the scaled one accepts nothing it rejects
    # (checked on uniformly scaled matrices here), and the unscaled test accepts whenever
    # the diagonal beats (n - 1) times the largest off-diagonal entry
    rng = np.random.default_rng(8)
    accepted = 0
    for _ in range(300):
        n = int(rng.integers(1, 7))
        y = [[0] * n for _ in range(n)]
        for i in range(n):
            for j in range(i + 1, n):
                y[i][j] = y[j][i] = int(rng.integers(-2**20, 2**20)) << 60
            y[i][i] = int(rng.integers(1, 2**23)) << 60
        ym = fmpz_mat(y)
        ok = _dominant_uniform(ym, n)
        assert ok == _l1_dominant(ym)
        accepted += ok
        if _dominant_scaled(ym, n):
            assert ok
        big = max((abs(y[i][j]) for i in range(n) for j in range(n) if i != j), default=0)
        if all(y[i][i] > (n - 1) * big for i in range(n)):
            assert ok
    assert accepted > 30


def test_shifted_limbs_equal_the_integers() -> None:
    rng = np.random.default_rng(10)
    for top in (0, 9, 30, 70, 200):
        m = rng.integers(-2**52, 2**52, (5, 4))
        s = rng.integers(0, top + 1, (5, 4))
        want = fmpz_mat([[int(a) << int(b) for a, b in zip(r, q)] for r, q in zip(m, s)])
        assert shifted_fmpz_mat(m, s) == want
    with pytest.raises(ModelError, match="shifts >= 0"):
        shifted_fmpz_mat(np.ones((2, 2), dtype=np.int64), -np.ones((2, 2), dtype=np.int64))


def test_congruence_stage_on_an_ill_scaled_certificate_size() -> None:
    # rows spread over 16 decades: the row-exact preconditioner proves it at once
    rng = np.random.default_rng(9)
    x = rng.standard_normal((16, 16)) * np.logspace(-8, 8, 16)[:, None]
    p = x @ x.T
    p = (p + p.T) / 2
    z = _symmetric_integer(p, "P")
    assert _congruence_proves_pd(z, p)
    assert not _congruence_proves_pd(-z, -p)


def test_leading_minors_agree_with_the_characteristic_polynomial() -> None:
    # definite, semidefinite (singular), indefinite and zero-leading-minor matrices
    rng = np.random.default_rng(14)
    decided = {True: 0, False: 0}
    for _ in range(200):
        n = int(rng.integers(1, 7))
        g = rng.integers(-50, 51, (n, int(rng.integers(1, n + 2))))
        z = g @ g.T - int(rng.integers(0, 3)) * np.eye(n, dtype=np.int64)
        zm = fmpz_mat(z.tolist())
        got = _leading_minors_pd(zm, n)
        if got is not None:
            assert got == _descartes_pd(zm)
            decided[got] += 1
        assert integer_pd(zm) == _descartes_pd(zm)
    assert decided[True] > 20 and decided[False] > 20
    # a vanishing leading minor (a row exchange) is left undecided
    assert _leading_minors_pd(fmpz_mat([[0, 1], [1, 0]]), 2) is None
