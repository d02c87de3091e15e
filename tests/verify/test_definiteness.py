"""The shifted-Cholesky test's building blocks against their plain formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest

from obscert.verify.definiteness import (
    _best_lower_bound,
    _underflow_level,
    certify_validated,
    cholesky_error_factor,
    cholesky_lower_bound,
    row_sum_norm_upper,
)
from obscert.verify.floating import ETA, U, add_up, down, up


def _loss_reference(S: np.ndarray, s: float) -> float | None:
    """The loss of ``cholesky_lower_bound`` written out with the array and scalar helpers."""
    n = S.shape[0]
    H = np.array(S, dtype=float)
    idx = np.arange(n)
    H[idx, idx] = S[idx, idx] - s
    d = H[idx, idx]
    if not (np.isfinite(H).all() and (d > 0).all()):
        return None
    try:
        G = np.linalg.cholesky(H)
    except np.linalg.LinAlgError:
        return None
    if not np.isfinite(G).all():
        return None
    trace_up = float(up(math.fsum(d.tolist())))
    dmax = float(d.max())
    return float(add_up(up(cholesky_error_factor(n) * trace_up),
                        up(n * (n + 3) * ETA * up(1.0 + dmax)), up(U * dmax), ETA))


def _spd(rng: np.random.Generator, n: int, spread: float) -> np.ndarray:
    X = rng.standard_normal((n, n))
    d = np.exp2(rng.integers(-int(spread), int(spread) + 1, n))
    M = d[:, None] * (X @ X.T + 0.1 * np.eye(n)) * d[None, :]
    return 0.5 * (M + M.T)


@pytest.mark.parametrize("n", [1, 3, 16])
def test_cholesky_loss_matches_the_plain_formula(n: int) -> None:
    rng = np.random.default_rng(11 + n)
    for _ in range(20):
        S = _spd(rng, n, 4)
        est = float(np.linalg.eigvalsh(S)[0])
        for s in (0.0, 0.5 * est, est * (1 - 1e-9), 2.0 * est):
            ref = _loss_reference(S, s)
            assert cholesky_lower_bound(S, s) == ref
            assert cholesky_lower_bound(S, s, finite=True) == ref
            # a transposed (Fortran-ordered) view gives the same answer
            assert cholesky_lower_bound(np.asfortranarray(S), s) == ref


def test_cholesky_loss_rejects_an_overflowing_shift_and_leaves_its_input_alone() -> None:
    S = np.array([[2.0, 1.0], [1.0, 2.0]])
    keep = S.copy()
    assert cholesky_lower_bound(S, 3.0) is None                         # S - 3 I is indefinite
    big = np.array([[1.7e308, 0.0], [0.0, 1.7e308]])
    with np.errstate(over="ignore"):
        assert cholesky_lower_bound(big, -1.7e308, finite=True) is None  # the diagonal overflows
    assert np.array_equal(S, keep)


@pytest.mark.parametrize("n", [1, 2, 7, 16, 40])
def test_underflow_level_is_the_row_sum_bound_of_the_scaled_zero_error(n: int) -> None:
    G = add_up(np.ldexp(np.zeros((n, n)), np.zeros((n, n), dtype=int)), 2.0 * ETA)
    assert _underflow_level(n) == row_sum_norm_upper(np.maximum(G, G.T))
    assert _underflow_level(n) >= n * 2.0 * ETA


def test_certify_without_an_error_matrix_equals_it_with_a_zero_error_matrix() -> None:
    rng = np.random.default_rng(5)
    for n in (2, 9, 16):
        M = _spd(rng, n, 6)
        a, b = certify_validated(M, None), certify_validated(M, np.zeros((n, n)))
        assert a.ok and b.ok
        assert a.scaled_lower_bound == b.scaled_lower_bound
        assert a.error_bound == b.error_bound
        assert a.rounding_bound == b.rounding_bound
        found = _best_lower_bound(M, 0.0)
        assert found is not None and a.lower_bound >= float(down(found[0]))
