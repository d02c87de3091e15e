"""Exact rational linear algebra (obscert.verify.rational): conversion, rank, kernel,
characteristic polynomial.

Known answers cite their source; everything else is checked by exact identities
(``M N = 0``, Cayley-Hamilton) or against an independent floating-point computation on
well-conditioned integer data.
"""

from __future__ import annotations

import fractions
from decimal import Decimal

import numpy as np
import pytest
from flint import fmpq

from obscert import ModelError
from obscert.verify.elimination import charpoly_exact, nullspace_exact, rank_exact, rref_exact
from obscert.verify.rational import (
    common_denominator,
    dyadic_scaling,
    identity,
    is_zero_matrix,
    mat_add,
    mat_mul,
    mat_scale,
    mat_sub,
    to_float_array,
    to_fractions,
    transpose,
)


def F(p: int | float | fmpq, q: int = 1) -> fmpq:
    """Exact rational (``flint.fmpq``); a float is taken at its exact binary64 value."""
    if isinstance(p, float):
        return fmpq(*p.as_integer_ratio())
    return fmpq(p, q) if q != 1 else fmpq(p)


# --------------------------------------------------------------------------- conversion


def test_to_fractions_is_exact_for_binary64() -> None:
    # 0.1 is the dyadic rational 3602879701896397 / 2**55 (IEEE 754 round-to-nearest).
    assert to_fractions([[0.1]])[0][0] == F(3602879701896397, 2**55)
    rng = np.random.default_rng(1)
    x = rng.standard_normal((5, 7)) * 10.0 ** rng.integers(-300, 300, (5, 7))
    fr = to_fractions(x)
    assert all(float(fr[i][j]) == x[i, j] for i in range(5) for j in range(7))
    assert all(F(x[i, j]) == fr[i][j] for i in range(5) for j in range(7))


def test_to_fractions_accepts_ints_fractions_decimals_and_object_arrays() -> None:
    big = 2**80 + 1  # not representable as binary64: must stay exact
    out = to_fractions([[big, F(1, 3)], [Decimal("0.25"), np.int64(-7)]])
    assert out == [[F(big), F(1, 3)], [F(1, 4), F(-7)]]
    obj = np.array([[F(2, 3), F(-1, 5)]], dtype=object)
    assert to_fractions(obj) == [[F(2, 3), F(-1, 5)]]
    assert to_fractions(np.array([[1.5]], dtype=np.float32)) == [[F(3, 2)]]
    # any numbers.Rational is taken exactly (the standard library's fractions included)
    std = to_fractions([[fractions.Fraction(-2, 6), fractions.Fraction(5)]])
    assert std == [[F(-1, 3), F(5)]] and all(isinstance(x, fmpq) for x in std[0])


@pytest.mark.parametrize(
    "bad, fragment",
    [
        ([[1.0, float("nan")]], "finite"),
        ([[float("inf")]], "finite"),
        ([[1.0, 2.0], [3.0]], "rectangular"),
        ([1.0, 2.0], "2-D"),
        (np.zeros((2, 2, 2)), "2-D"),
        (np.array([[1 + 2j]]), "real"),
        ([[True]], "boolean"),
        ([["1"]], "int/float/Fraction"),
        ([[None]], "int/float/Fraction"),
        ("abc", "sequence of rows"),
        (3.0, "sequence of rows"),
    ],
)
def test_bad_entries_raise_model_error_naming_the_matrix(bad: object, fragment: str) -> None:
    with pytest.raises(ModelError, match=fragment) as info:
        to_fractions(bad, "Q")
    assert "Q" in str(info.value)


def test_common_denominator_and_dyadic_scaling() -> None:
    rng = np.random.default_rng(2)
    x = rng.standard_normal((4, 4)) * np.logspace(-7, 1, 4)
    z, d = common_denominator(x)
    assert d & (d - 1) == 0  # a power of two for binary64 data
    assert all(F(z[i][j], d) == F(x[i, j]) for i in range(4) for j in range(4))
    # least: halving the denominator breaks integrality
    assert d == 1 or any(v % 2 for r in z for v in r)
    z2, e = dyadic_scaling(x)
    assert z2 == z and 2**e == d
    z3, d3 = common_denominator([[F(1, 6), F(1, 4)]])
    assert (z3, d3) == ([[2, 3]], 12)
    with pytest.raises(ModelError, match="non-dyadic"):
        dyadic_scaling([[F(1, 3)]], "P")


@pytest.mark.parametrize("span", [0, 8, 40, 300, 1100, 2090])
def test_common_denominator_over_the_whole_binary64_range(span: int) -> None:
    # exponents spread over up to the full range, subnormals and zeros included: the
    # integers times 2**-e are the entries exactly, with the least power of two
    rng = np.random.default_rng(span)
    x = rng.standard_normal((5, 3)) * np.ldexp(1.0, rng.integers(-span // 2, span // 2 + 1, (5, 3)))
    x[0, 0], x[1, 1] = 0.0, -5e-324 if span > 2000 else x[1, 1]
    x = np.where(np.isfinite(x), x, 1.0)
    z, d = common_denominator(x)
    assert all(F(z[i][j], d) == F(float(x[i, j])) for i in range(5) for j in range(3))
    assert d == 1 or any(v % 2 for r in z for v in r)
    zi, di = common_denominator(np.ldexp(np.round(x), 0))
    assert di == 1 and all(zi[i][j] == int(np.round(x)[i, j]) for i in range(5) for j in range(3))


def test_to_float_array_rounds_correctly_and_keeps_shape() -> None:
    arr = to_float_array([[F(1, 3), F(2)]])
    assert arr.tolist() == [[1 / 3, 2.0]]
    assert to_float_array([[], []], 0).shape == (2, 0)


# --------------------------------------------------------------------------- arithmetic


def test_arithmetic_matches_integer_numpy() -> None:
    rng = np.random.default_rng(3)
    a = rng.integers(-9, 10, (3, 4))
    b = rng.integers(-9, 10, (4, 2))
    fa, fb = to_fractions(a), to_fractions(b)
    assert mat_mul(fa, fb) == to_fractions(a @ b)
    assert transpose(fa) == to_fractions(a.T)
    assert mat_add(fa, fa) == mat_scale(2, fa)
    assert is_zero_matrix(mat_sub(fa, fa))
    assert mat_mul(identity(3), fa) == fa
    assert mat_mul(to_fractions(np.zeros((2, 0))), [], ncols=3) == [[F(0)] * 3] * 2
    with pytest.raises(ModelError, match="inner dimensions"):
        mat_mul(fa, fa)
    with pytest.raises(ModelError, match="shapes differ"):
        mat_add(fa, fb)


# --------------------------------------------------------------------------- rank, kernel


def test_rank_nullspace_rref_hand_example() -> None:
    # x + 2y + 3z = 0 and x + z = 0 give the kernel direction (-1, -1, 1).
    m = [[1, 2, 3], [2, 4, 6], [1, 0, 1]]
    assert rank_exact(m) == 2
    assert nullspace_exact(m) == [[F(-1)], [F(-1)], [F(1)]]
    r, piv = rref_exact(m)
    assert piv == (0, 1)
    assert r == [[1, 0, 1], [0, 1, 1]]


def test_rank_nullspace_edge_shapes() -> None:
    assert rank_exact(np.zeros((0, 3))) == 0
    assert nullspace_exact(np.zeros((0, 3))) == identity(3)
    assert nullspace_exact(np.eye(3)) == [[], [], []]
    assert rank_exact([[0.0, 0.0]]) == 0
    assert rank_exact([[1e-300, 0.0], [0.0, 1e300]]) == 2  # exact: tiny is not zero


def _is_rref(r: list[list[fmpq]], piv: tuple[int, ...]) -> bool:
    for i, c in enumerate(piv):
        if r[i][c] != 1 or any(r[k][c] != 0 for k in range(len(r)) if k != i):
            return False
        if any(r[i][j] != 0 for j in range(c)):
            return False
    return list(piv) == sorted(piv)


def test_rank_nullspace_random_planted() -> None:
    rng = np.random.default_rng(6)
    for _ in range(40):
        m, n = (int(v) for v in rng.integers(1, 8, 2))
        r = int(rng.integers(0, min(m, n) + 1))
        mat = rng.integers(-5, 6, (m, r)) @ rng.integers(-5, 6, (r, n))
        rank = rank_exact(mat.tolist())
        assert rank == np.linalg.matrix_rank(mat.astype(float))  # small integers: float is safe
        assert rank <= r
        ker = nullspace_exact(mat.tolist())
        assert len(ker) == n and all(len(row) == n - rank for row in ker)
        assert is_zero_matrix(mat_mul(to_fractions(mat), ker, ncols=n - rank))
        if n - rank:
            assert rank_exact(ker) == n - rank
        red, piv = rref_exact(mat.tolist())
        assert len(piv) == rank and _is_rref(red, piv)
        assert rank_exact(to_fractions(mat) + red) == rank  # same row space


def test_rank_of_scaled_floats() -> None:
    # rows of wildly different scale with an exact dependence: 2 * row0 - row1 = row2
    rng = np.random.default_rng(7)
    a = rng.standard_normal((2, 5)) * np.array([[1e-7], [1.0]])
    row2 = to_fractions(a)
    dep = [[2 * x - y for x, y in zip(row2[0], row2[1])]]
    assert rank_exact(row2 + dep) == 2


# --------------------------------------------------------------------------- charpoly


def test_charpoly_hand_and_companion() -> None:
    assert charpoly_exact([[2, 1], [1, 2]]) == [1, -4, 3]  # (x - 1)(x - 3)
    assert charpoly_exact(np.zeros((0, 0))) == [1]
    assert charpoly_exact([[F(1, 2)]]) == [1, F(-1, 2)]
    # companion matrix of x^4 + c1 x^3 + ... + c4 has exactly that characteristic polynomial
    c = [F(3, 4), F(-2), F(0), F(5, 7)]
    comp = [[F(0)] * 4 for _ in range(4)]
    for i in range(3):
        comp[i + 1][i] = F(1)
    for i in range(4):
        comp[i][3] = -c[3 - i]
    assert charpoly_exact(comp) == [1] + c
    with pytest.raises(ModelError, match="square"):
        charpoly_exact([[1, 2]], "K")


def _poly_of_matrix(coeffs: list[fmpq], k: list[list[fmpq]]) -> list[list[fmpq]]:
    out = [[F(0)] * len(k) for _ in k]
    for c in coeffs:  # Horner: out = out K + c I
        out = mat_add(mat_mul(out, k), mat_scale(c, identity(len(k))))
    return out


def test_charpoly_random_against_numpy_and_cayley_hamilton() -> None:
    rng = np.random.default_rng(8)
    for n in range(1, 8):
        a = rng.integers(-6, 7, (n, n))
        cp = charpoly_exact(a.tolist())
        assert len(cp) == n + 1 and cp[0] == 1
        assert np.allclose([float(c) for c in cp], np.poly(a.astype(float)), rtol=1e-9, atol=1e-6)
        assert cp[1] == -int(np.trace(a))
        k = [[F(int(x), int(d)) for x, d in zip(r, dr)]
             for r, dr in zip(a, rng.integers(1, 5, (n, n)))]
        assert is_zero_matrix(_poly_of_matrix(charpoly_exact(k), k))  # Cayley-Hamilton, exact


def test_charpoly_n30_ill_scaled() -> None:
    rng = np.random.default_rng(9)
    a = rng.standard_normal((30, 30)) * np.logspace(-7, 1, 30)
    cp = charpoly_exact(a)
    assert float(cp[1]) == pytest.approx(-np.trace(a), rel=1e-12)


def test_the_kept_integer_form_of_a_float_matrix_is_exact_and_cannot_be_altered() -> None:
    from flint import fmpq

    from obscert.verify.dyadic import float_fmpz_mat
    from obscert.verify.rational import to_fmpq_mat, to_fmpz_mat

    rng = np.random.default_rng(31)
    a = rng.standard_normal((5, 4)) * np.exp2(rng.integers(-30, 30, (5, 4)))
    z1, d1 = to_fmpz_mat(a)
    z0, e0 = float_fmpz_mat(a, "a")
    assert z1 == z0 and d1 == 1 << e0
    z1[0, 0] = 12345                      # the caller's copy, not the kept one
    z2, d2 = to_fmpz_mat(a.copy())
    assert z2 == z0 and d2 == d1
    q = to_fmpq_mat(np.asfortranarray(a))
    assert all(q[i, j] == fmpq(*float(a[i, j]).as_integer_ratio())
               for i in range(5) for j in range(4))


def test_a_non_finite_matrix_is_still_named_when_converted_twice() -> None:
    from obscert.verify.rational import to_fmpz_mat

    bad = np.array([[1.0, np.inf]])
    for _ in range(2):
        with pytest.raises(ModelError, match="B"):
            to_fmpz_mat(bad, "B")
