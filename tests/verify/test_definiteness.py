"""Norm bounds of obscert.verify.definiteness: exact sums of squares and directed bounds."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from obscert.errors import ModelError
from obscert.verify.definiteness import (
    _exact_sum_squares,
    norm2_lower,
    norm2_upper,
    vector_norm_lower,
    vector_norm_upper,
)


def _reference(x: np.ndarray) -> Fraction:
    return sum((Fraction(float(v)) ** 2 for v in np.ravel(x)), Fraction(0))


def test_exact_sum_squares_is_exact_over_wide_exponent_ranges() -> None:
    rng = np.random.default_rng(7)
    for trial in range(300):
        n = int(rng.integers(1, 30))
        x = rng.standard_normal(n) * 10.0 ** rng.integers(-300, 300, n)
        x[rng.random(n) < 0.2] = 0.0
        if trial % 10 == 0:
            x = x * 5e-324 / max(float(np.max(np.abs(x))), 1e-300)   # subnormals
        num, den = _exact_sum_squares(x)
        assert den > 0 and den & (den - 1) == 0                        # a power of two
        assert Fraction(num, den) == _reference(x)


def test_exact_sum_squares_of_zeros_and_non_finite() -> None:
    assert _exact_sum_squares(np.zeros(4)) == (0, 1)
    with pytest.raises(ModelError):
        _exact_sum_squares(np.array([1.0, np.inf]))


def test_vector_norm_bounds_enclose_the_norm() -> None:
    rng = np.random.default_rng(8)
    for _ in range(100):
        x = rng.standard_normal(12) + 1j * rng.standard_normal(12)
        exact = _reference(x.real) + _reference(x.imag)
        lo, hi = vector_norm_lower(x), vector_norm_upper(x)
        assert Fraction(lo) ** 2 <= exact <= Fraction(hi) ** 2
        assert hi - lo <= 1e-14 * hi


def test_spectral_norm_bounds_enclose_the_computed_norm() -> None:
    rng = np.random.default_rng(9)
    for _ in range(30):
        X = rng.standard_normal((7, 5)) * 10.0 ** rng.integers(-3, 3, (7, 1))
        s = float(np.linalg.norm(X, 2))
        lo, hi = norm2_lower(X), norm2_upper(X)
        assert lo <= s <= hi
        assert hi <= s * (1 + 1e-8)
