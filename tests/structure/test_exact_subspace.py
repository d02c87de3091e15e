"""The exact unobservable subspace helpers: the boundary shortcut equals the Krylov route."""

from __future__ import annotations

import numpy as np
import pytest
from flint import fmpq_mat

from obscert.structure.exact import exact_observability
from obscert.structure.exact_subspace import boundary_kernel, observable_basis, rank_mod_p
from obscert.verify.elimination import kernel_fmpq
from obscert.verify.rational import to_fmpq_mat


def _pair(n: int, unobs: list[float], rng: np.random.Generator, p: int = 2
          ) -> tuple[np.ndarray, np.ndarray]:
    """A dyadic pair with the unobservable block ``diag(unobs)`` hidden by an exact
    (permutation and sign) change of basis, so the structure is exact in binary64."""
    k = len(unobs)
    r = n - k
    A11 = np.round(rng.standard_normal((r, r)) * 8) / 8
    A21 = np.round(rng.standard_normal((k, r)) * 8) / 8
    A = np.zeros((n, n))
    A[:r, :r] = A11
    A[r:, :r] = A21
    A[r:, r:] = np.diag(unobs)
    C = np.zeros((p, n))
    C[:, :r] = np.round(rng.standard_normal((p, r)) * 4) / 4
    perm = rng.permutation(n)
    sign = rng.choice([-1.0, 1.0], n)
    T = np.eye(n)[:, perm] * sign                       # exact orthogonal: T^-1 = T'
    return T.T @ A @ T, C @ T


def _krylov_route(A: np.ndarray, C: np.ndarray) -> tuple[int, fmpq_mat, list[int]]:
    qa, qc = to_fmpq_mat(A), to_fmpq_mat(C)
    basis, pivots = observable_basis(qa, qc, A.shape[0])
    N, free = kernel_fmpq(basis, pivots, A.shape[0])
    return len(pivots), N, free


@pytest.mark.parametrize("discrete", [False, True])
def test_boundary_shortcut_gives_the_krylov_subspace(discrete: bool) -> None:
    rng = np.random.default_rng(11)
    lam0 = 1.0 if discrete else 0.0
    checked = 0
    for _ in range(20):
        A, C = _pair(7, [lam0], rng)
        qa, qc = to_fmpq_mat(A), to_fmpq_mat(C)
        rank, N, free = _krylov_route(A, C)
        if rank != 6:                                   # a random draw may lose more rank
            continue
        assert rank_mod_p(qa, qc, 7) == 6
        got = boundary_kernel(qa, qc, 7, discrete)
        assert got is not None
        assert got[0] == N and got[1] == free
        res = exact_observability(A, C, 0.1 if discrete else None)
        assert res.rank == 6 and res.verdict == "not_detectable"
        assert res.unobservable_basis == tuple(tuple(r) for r in N.tolist())
        checked += 1
    assert checked >= 10


def test_boundary_shortcut_declines_off_the_boundary() -> None:
    rng = np.random.default_rng(12)
    A, C = _pair(6, [-0.5], rng)
    qa, qc = to_fmpq_mat(A), to_fmpq_mat(C)
    assert boundary_kernel(qa, qc, 6, False) is None      # A v = 0, C v = 0 has no solution
    res = exact_observability(A, C)
    rank, N, _ = _krylov_route(A, C)
    assert res.rank == rank == 5 and res.verdict == "detectable"
    assert res.unobservable_basis == tuple(tuple(r) for r in N.tolist())


def test_two_dimensional_deficiency_takes_the_krylov_route() -> None:
    rng = np.random.default_rng(13)
    A, C = _pair(7, [0.0, -0.25], rng)
    res = exact_observability(A, C)
    rank, N, _ = _krylov_route(A, C)
    assert res.rank == rank == 5
    assert res.unobservable_basis == tuple(tuple(r) for r in N.tolist())
    assert res.witness is not None and res.witness[0] == 0


def _krylov_rank(A: np.ndarray, C: np.ndarray) -> int:
    """Rank of ``[C; CA; ...; CA^(n-1)]`` over the rationals, formed block by block."""
    n = A.shape[0]
    qa, block = to_fmpq_mat(A), to_fmpq_mat(C)
    rows = []
    for _ in range(n):
        rows += block.tolist()
        block = block * qa
    return fmpq_mat(rows).rank()


@pytest.mark.parametrize("seed", range(6))
def test_modular_rank_equals_the_rational_krylov_rank(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(3, 25))
    p = int(rng.integers(1, 4))
    k = int(rng.integers(0, n))                    # exactly unobservable modes
    A, C = _pair(n, list(rng.integers(-3, 3, k) / 4.0), rng, p)
    expected = _krylov_rank(A, C)
    assert expected <= n - k
    assert rank_mod_p(to_fmpq_mat(A), to_fmpq_mat(C), n) == expected


def test_modular_rank_of_a_chain_that_grows_one_row_at_a_time() -> None:
    # integrator chain x1' = x2, ..., observed at x1: rank n only after n - 1 powers
    n = 33
    A = np.eye(n, k=1)
    C = np.zeros((1, n))
    C[0, 0] = 1.0
    assert rank_mod_p(to_fmpq_mat(A), to_fmpq_mat(C), n) == n
    C2 = np.zeros((1, n))
    C2[0, 5] = 1.0                                 # sees x6 ... x33 only
    assert rank_mod_p(to_fmpq_mat(A), to_fmpq_mat(C2), n) == n - 5
