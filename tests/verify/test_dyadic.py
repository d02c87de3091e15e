"""Tests of obscert.verify.dyadic: binary64 and shifted-mantissa matrices to fmpz_mat."""

from __future__ import annotations

import numpy as np
import pytest
from flint import fmpz_mat

from obscert import ModelError
from obscert.verify.dyadic import float_fmpz_mat, shifted_fmpz_mat
from obscert.verify.rational import to_fmpz_mat

TINY, HUGE = 5e-324, float(np.finfo(float).max)
SPECIAL = [0.0, -0.0, TINY, -TINY, 2.2250738585072014e-308, HUGE, -HUGE, 1.0, -3.0,
           2.0**1000, 2.0**-1074 * 12345, 0.1, -1.0 / 3.0]


def _reference_integer(a: np.ndarray) -> tuple[fmpz_mat, int]:
    """``(Z, e)`` from ``float.as_integer_ratio`` entry by entry (the plain route)."""
    ratios = [[float(x).as_integer_ratio() for x in r] for r in a]
    e = max(q.bit_length() - 1 for r in ratios for _, q in r)
    return fmpz_mat([[p << (e - (q.bit_length() - 1)) for p, q in r] for r in ratios]), e


def test_float_conversion_over_the_whole_binary64_range() -> None:
    # subnormals, the largest finite numbers, both zeros, exact integers and dense
    # mantissas, through every route (one word, wide entries only, limbs)
    rng = np.random.default_rng(12)
    checked = 0
    for trial in range(80):
        rows, cols = int(rng.integers(1, 7)), int(rng.integers(1, 7))
        span = (4, 60, 300, 2098)[trial % 4]
        with np.errstate(over="ignore", under="ignore"):    # infinities are skipped below
            scale = np.ldexp(1.0, rng.integers(-span // 2, span // 2 + 1, (rows, cols)))
            a = rng.standard_normal((rows, cols)) * scale
        a[rng.random((rows, cols)) < 0.3] = 0.0
        picks = rng.random((rows, cols)) < 0.3
        a[picks] = rng.choice(SPECIAL, size=int(picks.sum()))
        if not np.all(np.isfinite(a)):
            continue
        z, e = float_fmpz_mat(a)
        if not a.any():
            assert e == 0 and z == fmpz_mat(rows, cols)
            continue
        assert (z, e) == _reference_integer(a)
        zr, den = to_fmpz_mat(a)
        assert zr == z and den == 1 << e
        checked += 1
    assert checked > 50


def test_float_conversion_edge_cases() -> None:
    z, e = float_fmpz_mat(np.array([[-0.0, 0.0]]))
    assert e == 0 and z == fmpz_mat(1, 2)
    z, e = float_fmpz_mat(np.array([[TINY, -HUGE]]))
    assert e == 1074 and z == fmpz_mat([[1, -(int(HUGE) << 1074)]])
    z, e = float_fmpz_mat(np.array([[2.0**60, -(2.0**1023)], [3.0, 0.0]]))
    assert e == 0 and z == fmpz_mat([[1 << 60, -(1 << 1023)], [3, 0]])
    # a dense matrix of wide entries (the limb route) and a sparse one (wide entries only)
    dense = np.ldexp(np.full((8, 8), 0.7), np.arange(64).reshape(8, 8) * 3)
    sparse = np.eye(8)
    sparse[0, 7] = 2.0**-200
    for a in (dense, -dense, sparse):
        assert float_fmpz_mat(a) == _reference_integer(a)
    with pytest.raises(ModelError, match=r"matrix X must be finite, found inf at index \(0, 1\)"):
        float_fmpz_mat(np.array([[1.0, np.inf]]), "X")
    with pytest.raises(ModelError, match="matrix X must be 2-D"):
        float_fmpz_mat(np.zeros(3), "X")


def test_shifted_routes_equal_the_integers() -> None:
    rng = np.random.default_rng(13)
    for top in (0, 9, 30, 70, 200, 1500):
        for density in (1.0, 0.1):
            m = rng.integers(-2**52, 2**52, (9, 7))
            m[rng.random(m.shape) > density] = 0
            s = rng.integers(0, top + 1, m.shape)
            want = fmpz_mat([[int(a) << int(b) for a, b in zip(r, q)] for r, q in zip(m, s)])
            assert shifted_fmpz_mat(m, s) == want
    assert shifted_fmpz_mat(np.zeros((0, 3), dtype=np.int64),
                            np.zeros((0, 3), dtype=np.int64)) == fmpz_mat(0, 3)
