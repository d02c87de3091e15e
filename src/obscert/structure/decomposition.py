"""Kalman structural decompositions with orthogonal T (seed eq. 9-10).

Observability form (seed eq. 10): with ``T = [T1, T2]`` orthogonal and ``T2`` an
orthonormal basis of the unobservable subspace (A-invariant, inside ker C),

    T' A T = [[A11, 0], [A21, A22]],     C T = [C1, 0],

``(A11, C1)`` observable; the pair is detectable iff A22 is stable (Hurwitz in continuous
time, Schur in discrete time).  Because ``T`` is orthogonal the decomposition is as well
conditioned as the data; the paper's "nonsingular change of basis" may not be.

Four-part form (seed eq. 9; Kalman, "Mathematical description of linear dynamical
systems", SIAM J. Control 1(2), 1963): with R the controllable subspace of (A, B) and N the
unobservable one, the orthonormal columns of T are ordered

    co  (R, orthogonal to R ∩ N), c-o (R ∩ N), -c-o (N, orthogonal to R ∩ N), -co (rest)

and T' A T, T' B, C T have the well-known zero pattern.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen

__all__ = [
    "KalmanDecomposition",
    "FourPartDecomposition",
    "orthonormal_completion",
    "kalman_decomposition",
    "four_part_decomposition",
]


@dataclass(frozen=True, eq=False)
class KalmanDecomposition:
    """Observability form ``T' A T = [[A11, 0], [A21, A22]]``, ``C T = [C1, 0]``.

    Attributes
    ----------
    T : ndarray (n, n), orthogonal; last ``n - rank`` columns span ker O.
    A11, A21, A22, C1 : ndarray
        Blocks of the transformed system (the structural zero blocks are not stored).
    residual : float
        ``max(||(T'AT)_12|| / ||A||, ||(CT)_2|| / ||C||)``: how far the computed ``T``
        is from exact invariance, relative to the data (2-norms).
    """

    T: NDArray[np.float64]
    A11: NDArray[np.float64]
    A21: NDArray[np.float64]
    A22: NDArray[np.float64]
    C1: NDArray[np.float64]
    residual: float

    @property
    def rank(self) -> int:
        """Dimension of the observable part."""
        return int(self.A11.shape[0])


@dataclass(frozen=True, eq=False)
class FourPartDecomposition:
    """Controllable/observable decomposition of seed eq. 9.

    Attributes
    ----------
    T : ndarray (n, n), orthogonal, columns ordered (co, c-o, -c-o, -co).
    dims : dict with keys "co", "c_uo", "uc_uo", "uc_o" (the block dimensions).
    A, B, C : ndarray
        ``T' A T``, ``T' B``, ``C T`` (full, so the pattern can be inspected).
    residual : float
        Largest structurally-zero block norm relative to the data norm.
    """

    T: NDArray[np.float64]
    dims: dict[str, int]
    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    residual: float


def orthonormal_completion(V: NDArray) -> NDArray:
    """Orthonormal basis of the orthogonal complement of range(V) (V has orthonormal cols)."""
    n, k = V.shape
    if k == 0:
        return np.eye(n)
    Q, _ = np.linalg.qr(V, mode="complete")
    return Q[:, k:]


def _orth(M: NDArray) -> NDArray:
    """Orthonormal basis of range(M) for a matrix known to have full column rank."""
    if M.shape[1] == 0:
        return M.copy()
    Q, _ = np.linalg.qr(M)
    return Q


def _rel(x: NDArray, ref: float) -> float:
    if x.size == 0:
        return 0.0
    nx = float(np.linalg.norm(x, 2))
    return nx / ref if ref > 0 else nx


def kalman_decomposition(A: NDArray, C: NDArray, unobservable: NDArray) -> KalmanDecomposition:
    """Observability form from an orthonormal basis of the unobservable subspace.

    Parameters
    ----------
    A, C
        Original data.
    unobservable : ndarray (n, k)
        Orthonormal basis of ker O in the same coordinates as A.
    """
    T2 = unobservable
    T1 = orthonormal_completion(T2)
    T = np.hstack([T1, T2])
    r = T1.shape[1]
    At = T.T @ A @ T
    Ct = C @ T
    nA = float(np.linalg.norm(A, 2))
    nC = float(np.linalg.norm(C, 2))
    residual = max(_rel(At[:r, r:], nA), _rel(Ct[:, r:], nC))
    return KalmanDecomposition(
        T=frozen(T), A11=frozen(At[:r, :r]), A21=frozen(At[r:, :r]), A22=frozen(At[r:, r:]),
        C1=frozen(Ct[:, :r]), residual=residual,
    )


def _intersection(Q1: NDArray, Q2: NDArray, tol: float) -> NDArray:
    """Orthonormal basis of range(Q1) ∩ range(Q2) by principal angles (cos ~ 1)."""
    if Q1.shape[1] == 0 or Q2.shape[1] == 0:
        return np.zeros((Q1.shape[0], 0))
    U, s, _ = np.linalg.svd(Q1.T @ Q2)
    k = int(np.count_nonzero(s > 1.0 - tol))
    return _orth(Q1 @ U[:, :k])


def four_part_decomposition(
    A: NDArray, B: NDArray, C: NDArray, controllable: NDArray, unobservable: NDArray,
    *, angle_tol: float = 1e-8,
) -> FourPartDecomposition:
    """Four-part Kalman decomposition from orthonormal bases of R and N.

    Parameters
    ----------
    controllable, unobservable : ndarray
        Orthonormal bases of the controllable subspace R and unobservable subspace N.
    angle_tol
        ``1 - cos(theta)`` below which a principal angle counts as zero (common direction).
    """
    n = A.shape[0]
    X_cuo = _intersection(controllable, unobservable, angle_tol)
    def _part(Q: NDArray, sub: NDArray) -> NDArray:
        if Q.shape[1] == 0:
            return Q
        proj = Q - sub @ (sub.T @ Q)
        U, s, _ = np.linalg.svd(proj, full_matrices=False)
        k = Q.shape[1] - sub.shape[1]
        return U[:, :k]
    X_co = _part(controllable, X_cuo)
    X_ucuo = _part(unobservable, X_cuo)
    first = np.hstack([X_co, X_cuo, X_ucuo])
    first = _orth(first) if first.shape[1] else first
    X_uco = orthonormal_completion(first)
    T = np.hstack([X_co, X_cuo, X_ucuo, X_uco])
    dims = {"co": X_co.shape[1], "c_uo": X_cuo.shape[1], "uc_uo": X_ucuo.shape[1],
            "uc_o": X_uco.shape[1]}
    At, Bt, Ct = T.T @ A @ T, T.T @ B, C @ T
    a, b, c = dims["co"], dims["c_uo"], dims["uc_uo"]
    ic = slice(0, a + b)               # controllable
    iuc = slice(a + b, n)              # uncontrollable
    iuo = np.r_[a:a + b + c]           # unobservable
    io = np.r_[0:a, a + b + c:n]       # observable part's complement of N
    nA = float(np.linalg.norm(A, 2))
    nB = float(np.linalg.norm(B, 2)) if B.size else 0.0
    nC = float(np.linalg.norm(C, 2))
    res = [_rel(At[iuc, ic], nA), _rel(Bt[iuc, :], nB) if B.size else 0.0,
           _rel(Ct[:, iuo], nC), _rel(At[np.ix_(io, iuo)], nA)]
    return FourPartDecomposition(frozen(T), dims, frozen(At), frozen(Bt), frozen(Ct), max(res))
