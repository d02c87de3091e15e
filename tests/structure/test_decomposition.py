"""decomposition: orthogonal T, block lower triangular T'AT, CT = [C1, 0], four-part form."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from obscert.structure.decomposition import (
    four_part_decomposition,
    kalman_decomposition,
    orthonormal_completion,
)
from obscert.testing.planted import planted_system, random_orthogonal

EPS = np.finfo(float).eps


def _norm(x: np.ndarray) -> float:
    return float(np.linalg.norm(x, 2)) if x.size else 0.0


@pytest.mark.parametrize("n, k", [(4, 0), (4, 1), (5, 3), (6, 6)])
def test_orthonormal_completion(n, k):
    V = random_orthogonal(n, np.random.default_rng(n + k))[:, :k]
    W = orthonormal_completion(V)
    assert W.shape == (n, n - k)
    T = np.hstack([V, W])
    assert np.linalg.norm(T.T @ T - np.eye(n), 2) < 10 * n * EPS
    if k == 0:
        assert np.array_equal(W, np.eye(n))


@settings(max_examples=30, deadline=None)
@given(n=st.integers(2, 20), k_frac=st.floats(0.0, 1.0), seed=st.integers(0, 2**32 - 1),
       discrete=st.booleans())
def test_kalman_decomposition_of_a_planted_basis(n, k_frac, seed, discrete):
    rng = np.random.default_rng(seed)
    k = int(round(k_frac * (n - 1)))
    eigs = rng.uniform(-1.5, 1.5, k)
    pl = planted_system(n, eigs, dt=0.1 if discrete else None, rng=rng)
    A, C = np.array(pl.system.A), np.array(pl.system.C)
    V, _ = np.linalg.qr(np.asarray(pl.unobservable_basis))      # independent of the staircase
    d = kalman_decomposition(A, C, V)
    T, r = np.asarray(d.T), n - k
    assert d.rank == r
    assert np.linalg.norm(T.T @ T - np.eye(n), 2) < 10 * n * EPS
    assert np.array_equal(T[:, r:], V)
    At, Ct = T.T @ A @ T, C @ T
    nA, nC = _norm(A), _norm(C)
    work = 100 * n * EPS
    assert _norm(At[:r, r:]) <= work * nA                 # block lower triangular
    assert _norm(Ct[:, r:]) <= work * nC                  # C T = [C1, 0]
    assert np.array_equal(d.A11, At[:r, :r]) and np.array_equal(d.A21, At[r:, :r])
    assert np.array_equal(d.A22, At[r:, r:]) and np.array_equal(d.C1, Ct[:, :r])
    expected = max(_norm(At[:r, r:]) / nA, _norm(Ct[:, r:]) / nC)
    assert d.residual == pytest.approx(expected, rel=1e-12, abs=0.0)
    assert d.residual <= work
    # the unobservable block carries the planted spectrum
    if k:
        assert np.allclose(np.sort(np.linalg.eigvals(d.A22).real), np.sort(eigs), atol=1e-8)


def test_kalman_decomposition_residual_detects_a_wrong_basis():
    A = np.diag([-1.0, -2.0, -3.0])
    C = np.array([[1.0, 1.0, 0.0]])
    right = kalman_decomposition(A, C, np.array([[0.0], [0.0], [1.0]]))
    assert right.residual == 0.0 and right.rank == 2
    wrong = kalman_decomposition(A, C, np.array([[1.0], [0.0], [0.0]]))
    assert wrong.residual == pytest.approx(1.0 / np.sqrt(2.0), rel=1e-12)


def test_observable_pair_has_empty_unobservable_blocks():
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    C = np.array([[1.0, 0.0]])
    d = kalman_decomposition(A, C, np.zeros((2, 0)))
    assert d.rank == 2 and d.A22.shape == (0, 0) and d.A21.shape == (0, 2)
    assert np.array_equal(d.T, np.eye(2)) and d.residual == 0.0


def _four_part_system(rng, dims):
    """Random data in Kalman four-part form (co, c_uo, uc_uo, uc_o), hidden by a rotation."""
    a, b, c, e = dims
    n = a + b + c + e
    i_co, i_cuo = slice(0, a), slice(a, a + b)
    i_ucuo, i_uco = slice(a + b, a + b + c), slice(a + b + c, n)
    M = rng.standard_normal((n, n))
    A = np.zeros((n, n))
    for rows, cols in [(i_co, i_co), (i_co, i_uco), (i_cuo, i_co), (i_cuo, i_cuo),
                       (i_cuo, i_ucuo), (i_cuo, i_uco), (i_ucuo, i_ucuo), (i_ucuo, i_uco),
                       (i_uco, i_uco)]:
        A[rows, cols] = M[rows, cols]
    B = np.zeros((n, 2))
    B[: a + b] = rng.standard_normal((a + b, 2))
    C = np.zeros((2, n))
    C[:, i_co] = rng.standard_normal((2, a))
    C[:, i_uco] = rng.standard_normal((2, e))
    Q = random_orthogonal(n, rng)
    return (Q @ A @ Q.T, Q @ B, C @ Q.T, Q[:, : a + b], Q[:, a: a + b + c])


@pytest.mark.parametrize("dims", [(1, 1, 1, 1), (2, 1, 2, 1), (3, 0, 2, 2), (2, 2, 0, 1),
                                  (0, 2, 2, 1), (2, 1, 1, 0)])
def test_four_part_decomposition_pattern(dims):
    rng = np.random.default_rng(sum(d * 10**i for i, d in enumerate(dims)))
    A, B, C, R, N = _four_part_system(rng, dims)
    fp = four_part_decomposition(A, B, C, R, N)
    a, b, c, e = dims
    n = a + b + c + e
    assert fp.dims == {"co": a, "c_uo": b, "uc_uo": c, "uc_o": e}
    T = np.asarray(fp.T)
    assert np.linalg.norm(T.T @ T - np.eye(n), 2) < 10 * n * EPS
    At, Bt, Ct = T.T @ A @ T, T.T @ B, C @ T
    assert np.array_equal(fp.A, At) and np.array_equal(fp.B, Bt) and np.array_equal(fp.C, Ct)
    ic, iuc = slice(0, a + b), slice(a + b, n)
    iuo = np.r_[a:a + b + c]
    io = np.r_[0:a, a + b + c:n]
    work = 100 * n * EPS
    nA, nB, nC = _norm(A), _norm(B), _norm(C)
    assert _norm(At[iuc, ic]) <= work * nA          # R is A-invariant
    assert _norm(Bt[iuc, :]) <= work * nB           # B lies in R
    assert _norm(Ct[:, iuo]) <= work * nC           # N lies in ker C
    assert _norm(At[np.ix_(io, iuo)]) <= work * nA  # N is A-invariant
    assert fp.residual <= work
    # the columns really are the planted subspaces
    if b:
        cos = np.linalg.svd(T[:, a:a + b].T @ R, compute_uv=False)
        assert cos.max() > 1 - 1e-12
        cos = np.linalg.svd(T[:, a:a + b].T @ N, compute_uv=False)
        assert cos.max() > 1 - 1e-12


def test_four_part_without_inputs():
    A = np.diag([-1.0, -2.0])
    C = np.array([[1.0, 0.0]])
    fp = four_part_decomposition(A, np.zeros((2, 0)), C, np.zeros((2, 0)), np.array([[0.0], [1.0]]))
    assert fp.dims == {"co": 0, "c_uo": 0, "uc_uo": 1, "uc_o": 1}
    assert fp.residual == 0.0
