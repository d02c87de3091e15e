"""Norm bounds of obscert.verify.norms: exact sums of squares and directed bounds."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from obscert.errors import ModelError
from obscert.verify.norms import (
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


def _exact_norm_matrix(rng: np.random.Generator, m: int, n: int) -> tuple[np.ndarray, Fraction]:
    """``X = x y'`` with dyadic ``x, y``: ``||X||_2^2 = ||x||^2 ||y||^2`` exactly, every product
    ``x_i y_j`` exact in binary64 (16-bit mantissas)."""
    x = rng.integers(-2**15, 2**15, m).astype(float) * 2.0 ** rng.integers(-30, 30)
    y = rng.integers(-2**15, 2**15, n).astype(float) * 2.0 ** rng.integers(-30, 30)
    x[0] = y[0] = 1.0
    return np.outer(x, y), _reference(x) * _reference(y)


@pytest.mark.parametrize("shape", [(1, 1), (6, 1), (1, 9), (12, 5), (5, 12), (40, 40)])
def test_spectral_norm_upper_bound_is_never_below_an_exactly_known_norm(shape) -> None:
    rng = np.random.default_rng(sum(shape))
    for _ in range(20):
        X, norm_sq = _exact_norm_matrix(rng, *shape)
        hi = norm2_upper(X)
        assert Fraction(hi) ** 2 >= norm_sq
        assert hi <= float(np.linalg.norm(X, 2)) * (1 + 1e-8)


def test_spectral_norm_upper_bound_on_ill_scaled_matrices_is_tight() -> None:
    rng = np.random.default_rng(10)
    for _ in range(100):
        m, n = (int(v) for v in rng.integers(1, 40, 2))
        X = (rng.standard_normal((m, n)) * np.exp(rng.uniform(-20, 20, (m, 1)))
             * np.exp(rng.uniform(-5, 5, (1, n))))
        s = float(np.linalg.norm(X, 2))
        assert s <= norm2_upper(X) <= s * (1 + 2e-9)


def test_spectral_norm_falls_back_when_the_scalar_bound_cannot_prove(monkeypatch) -> None:
    import obscert.verify.norms as norms

    rng = np.random.default_rng(11)
    X = rng.standard_normal((9, 7)) * 10.0 ** rng.integers(-3, 3, (9, 1))
    s = float(np.linalg.norm(X, 2))
    monkeypatch.setattr(norms, "_gram_upper", lambda a: None)
    hi = norm2_upper(X)                              # the entrywise (scaled) proof
    assert s <= hi <= s * (1 + 1e-8)
    monkeypatch.setattr(norms, "_entrywise_upper", lambda a, absa: float("inf"))
    crude = norm2_upper(X)                           # sqrt(||X||_1 ||X||_inf)
    assert crude >= hi
    assert crude == pytest.approx(np.sqrt(np.abs(X).sum(0).max() * np.abs(X).sum(1).max()),
                                  rel=1e-12)


def test_spectral_norm_of_zero_empty_and_overflowing_matrices() -> None:
    assert norm2_upper(np.zeros((3, 4))) == 0.0
    assert norm2_upper(np.zeros((0, 4))) == 0.0
    assert norm2_upper(np.full((3, 3), 1e300)) == np.inf


def test_spectral_norm_is_numpys_two_norm_bit_for_bit() -> None:
    from obscert.verify.norms import spectral_norm

    rng = np.random.default_rng(17)
    for shape in [(1, 1), (3, 5), (16, 16), (22, 16), (16, 6)]:
        X = rng.standard_normal(shape) * np.exp2(rng.integers(-20, 20, shape))
        assert spectral_norm(X) == float(np.linalg.norm(X, 2))
        assert spectral_norm(X.T) == float(np.linalg.norm(X.T, 2))
    Z = rng.standard_normal((4, 4)) + 1j * rng.standard_normal((4, 4))
    assert spectral_norm(Z) == float(np.linalg.norm(Z, 2))
    assert spectral_norm(np.array([[3, 4]])) == 5.0                  # integers are converted
    assert spectral_norm(np.zeros((0, 4))) == 0.0
