"""The filter CARE by Laub's ordered-Schur method: SciPy's solution where one exists, None where none does."""

from __future__ import annotations

import numpy as np
import pytest

from obscert.filters.care_schur import filter_care_schur


# --------------------------------------------------------------------------- Schur CARE
@pytest.mark.parametrize("seed", range(4))
def test_schur_care_matches_scipy_on_observable_pairs(seed):
    import scipy.linalg as sla

    rng = np.random.default_rng(seed)
    n, p = 12, 2
    A = rng.standard_normal((n, n))
    C = rng.standard_normal((p, n))
    X = filter_care_schur(A, C)
    assert X is not None
    ref = sla.solve_continuous_are(A.T, C.T, np.eye(n), np.eye(p))
    assert np.linalg.norm(X - ref) <= 1e-9 * np.linalg.norm(ref)
    res = A @ X + X @ A.T - X @ C.T @ C @ X + np.eye(n)
    assert np.linalg.norm(res) <= 1e-10 * (1 + np.linalg.norm(X) ** 2 * np.linalg.norm(C) ** 2)
    assert np.all(np.linalg.eigvals(A - X @ C.T @ C).real < 0)   # stabilising


def test_schur_care_declines_when_there_is_no_stabilising_solution():
    # an unobservable mode on the imaginary axis: the Hamiltonian has eigenvalues on it,
    # so the stable subspace has the wrong dimension and the fallback must take over
    A = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    C = np.array([[0.0, 0.0, 1.0]])
    assert filter_care_schur(A, C) is None
    assert filter_care_schur(np.zeros((0, 0)), np.zeros((1, 0))).shape == (0, 0)


def test_the_factor_variant_returns_the_same_solution_and_its_cholesky_factor() -> None:
    from obscert.filters.care_schur import filter_care_schur_factor

    rng = np.random.default_rng(23)
    for _ in range(10):
        A = rng.standard_normal((6, 6))
        C = rng.standard_normal((2, 6))
        X = filter_care_schur(A, C)
        found = filter_care_schur_factor(A, C)
        assert (X is None) == (found is None)
        if found is not None:
            assert np.array_equal(found[0], X)
            assert np.array_equal(found[1], np.linalg.cholesky(X))
    X0, G0 = filter_care_schur_factor(np.zeros((0, 0)), np.zeros((1, 0)))
    assert X0.shape == G0.shape == (0, 0)
