"""The filter CARE by Laub's ordered-Schur method: SciPy's solution where one exists, a named
refusal where none does or where no candidate built from it could be verified."""

from __future__ import annotations

import numpy as np
import pytest

from obscert.filters.care_schur import (
    SCHUR_CARE_MAX_COND,
    SCHUR_CARE_SINGULAR_COND,
    SchurRefusal,
    schur_care,
)


# --------------------------------------------------------------------------- Schur CARE
@pytest.mark.parametrize("seed", range(4))
def test_schur_care_matches_scipy_on_observable_pairs(seed):
    import scipy.linalg as sla

    rng = np.random.default_rng(seed)
    n, p = 12, 2
    A = rng.standard_normal((n, n))
    C = rng.standard_normal((p, n))
    out = schur_care(A, C)
    X = out.X
    assert X is not None and out.refusal is None and not out.other_solver_useful
    assert 1.0 <= out.basis_cond < SCHUR_CARE_MAX_COND
    ref = sla.solve_continuous_are(A.T, C.T, np.eye(n), np.eye(p))
    assert np.linalg.norm(X - ref) <= 1e-9 * np.linalg.norm(ref)
    res = A @ X + X @ A.T - X @ C.T @ C @ X + np.eye(n)
    assert np.linalg.norm(res) <= 1e-10 * (1 + np.linalg.norm(X) ** 2 * np.linalg.norm(C) ** 2)
    assert np.all(np.linalg.eigvals(A - X @ C.T @ C).real < 0)   # stabilising
    assert np.array_equal(out.G, np.linalg.cholesky(X))


def test_schur_care_declines_when_there_is_no_stabilising_solution():
    # an unobservable mode on the imaginary axis: the Hamiltonian has eigenvalues on it,
    # so the stable subspace has the wrong dimension and the fallback must take over
    A = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    C = np.array([[0.0, 0.0, 1.0]])
    out = schur_care(A, C)
    assert out.X is None and out.G is None
    assert out.refusal in (SchurRefusal.EMPTY_SPLIT, SchurRefusal.NEAR_AXIS)
    assert out.other_solver_useful
    empty = schur_care(np.zeros((0, 0)), np.zeros((1, 0)))
    assert empty.X.shape == empty.G.shape == (0, 0) and empty.refusal is None


def _weakly_observable(eps: float, mixed: bool):
    """Two states: a stable mode, seen, and an unstable one, seen only through ``eps``;
    ``mixed``: the two modes along the diagonals (no diagonal scaling separates them), else
    along the axes (a diagonal scaling does)."""
    if not mixed:
        return np.array([[-1.0, eps], [0.0, 0.5]]), np.array([[1.0, 0.0]])
    V = np.array([[1.0, 1.0], [1.0, -1.0]]) / np.sqrt(2.0)
    return V @ np.diag([-1.0, 0.5]) @ V.T, np.array([[1.0 + eps, 1.0 - eps]]) / np.sqrt(2.0)


def test_balancing_rescues_a_basis_ill_conditioned_by_the_scaling_alone():
    import scipy.linalg as sla

    for eps in (1e-5, 1e-6, 1e-7):
        A, C = _weakly_observable(eps, mixed=False)
        out = schur_care(A, C)
        assert out.refusal is None and out.X is not None
        ref = sla.solve_continuous_are(A.T, C.T, np.eye(2), np.eye(1))
        assert np.linalg.norm(out.X - ref) <= 1e-8 * np.linalg.norm(ref)
        assert np.array_equal(out.G, np.linalg.cholesky(out.X))


def test_a_singular_basis_is_named_and_no_other_solver_is_worth_trying():
    # the weaker the coupling, the larger the filter covariance of the unstable mode (about
    # 1 / eps^2) and the worse conditioned the basis U1 of the stable subspace, balanced or not
    conds = []
    for eps in (1e-3, 1e-5, 1e-6, 1e-7):
        out = schur_care(*_weakly_observable(eps, mixed=True))
        conds.append(out.basis_cond)
        if out.basis_cond >= SCHUR_CARE_SINGULAR_COND:
            assert out.refusal is SchurRefusal.SINGULAR_BASIS and not out.other_solver_useful
        elif out.basis_cond >= SCHUR_CARE_MAX_COND:
            assert out.refusal is SchurRefusal.ILL_CONDITIONED and out.other_solver_useful
        else:
            assert out.refusal is None and out.X is not None
    assert conds == sorted(conds)
    assert conds[0] < SCHUR_CARE_MAX_COND <= SCHUR_CARE_SINGULAR_COND <= conds[-1]


def test_the_kalman_candidate_skips_scipy_only_for_a_singular_basis(monkeypatch):
    import scipy.linalg as sla

    import obscert.distance.gamma_iteration as gamma_iteration

    calls = []
    real = sla.solve_continuous_are

    def counted(*args, **kw):
        calls.append(1)
        return real(*args, **kw)

    monkeypatch.setattr(gamma_iteration.sla, "solve_continuous_are", counted)
    # cond(U1) about 1.5e10: the Schur result is declined, SciPy's QZ gives the gain
    ill = _weakly_observable(1e-5, mixed=True)
    assert schur_care(*ill).refusal is SchurRefusal.ILL_CONDITIONED
    assert gamma_iteration.kalman_gain(*ill, False) is not None and calls == [1]
    # cond(U1) about 1.5e12: no other solver is tried, no candidate
    singular = _weakly_observable(1e-6, mixed=True)
    assert schur_care(*singular).refusal is SchurRefusal.SINGULAR_BASIS
    assert gamma_iteration.kalman_gain(*singular, False) is None and calls == [1]


def test_the_structural_candidate_names_a_singular_basis():
    import obscert
    from obscert.certify.lyapunov_pair import lyapunov_candidate

    A, C = _weakly_observable(1e-7, mixed=True)
    cand = lyapunov_candidate(obscert.observability(obscert.LinearSystem(A, C)), 0.0)
    assert cand.P is None and cand.L is None
    assert "condition number above 1e12" in cand.note and "no other Riccati solver" in cand.note
