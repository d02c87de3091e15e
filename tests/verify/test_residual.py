"""Residuals of obscert.verify.residual: the plain estimate against the exact residual."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from obscert.verify.residual import (
    continuous_residual,
    continuous_residual_exact,
    discrete_residual,
    discrete_residual_exact,
    residual_estimate,
)


@pytest.mark.parametrize("discrete", [False, True])
def test_plain_residual_estimate_is_the_residual_to_rounding(discrete: bool) -> None:
    rng = np.random.default_rng(31 + discrete)
    for _ in range(10):
        n, p = int(rng.integers(2, 9)), int(rng.integers(1, 4))
        A, C = rng.standard_normal((n, n)), rng.standard_normal((p, n))
        L = rng.standard_normal((n, p))
        Q = rng.standard_normal((n, n))
        P = Q @ Q.T + np.eye(n)
        rate = 0.9 if discrete else 0.3
        est = residual_estimate(A, C, P, L, rate, discrete)
        Z = (discrete_residual_exact(A, C, P, L, rate) if discrete
             else continuous_residual_exact(A, C, P, L, rate))
        # Z * 2**-e = R exactly for some e: the factor from the rigorous float residual
        F, _ = (discrete_residual if discrete else continuous_residual)(A, C, P, L, rate)
        k = int(np.argmax(np.abs(F)))
        ratio = Fraction(float(F.flat[k])) / Fraction(int(Z.flat[k]))
        e = round(-np.log2(float(ratio)))
        ratio = Fraction(1, 2**e) if e >= 0 else Fraction(2**-e)
        exact = np.array([[float(Fraction(int(z)) * ratio) for z in row] for row in Z])
        assert np.array_equal(est, est.T)
        scale = np.linalg.norm(exact, 2)
        assert np.max(np.abs(est - exact)) <= 1e-12 * scale
