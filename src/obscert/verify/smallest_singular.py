r"""The smallest singular triple of a tall complex matrix by one QR and inverse subspace iteration.

Used by the witness search (:mod:`obscert.verify.witness_bound`), which needs, at many
nearby points ``lambda``, the smallest singular value of ``M = M(lambda)`` (``m x n``,
``m >= n``) and its singular vectors for the gradient.  A full SVD with vectors costs about
seven times a QR factorisation ``M = Q R`` (LAPACK ``zgeqrf``, ``R`` only); the smallest
singular triple of ``R`` (the same singular values and right vectors as ``M``) follows from
inverse subspace iteration on ``R^H R``: with a block ``V`` of ``k`` orthonormal columns,

.. math:: W = \mathrm{orth}\big(R^{-1} R^{-H} V\big),\qquad R W = U_B \Sigma_B V_B^H,
          \qquad V \leftarrow W V_B

(two triangular solves and a ``n x k`` SVD per step: Rayleigh-Ritz, G. W. Stewart,
"Matrix Algorithms II: Eigensystems", SIAM 2001, ch. 4; Golub and Van Loan, "Matrix
Computations", 4th ed., 2013, section 8.2.4).  The error of the wanted vector shrinks by
about ``(sigma_min / sigma_(k+1))^2`` per step, so a warm start (the block of a nearby
point) converges in a few steps even when the two smallest singular values are close.

**What is returned.**  For the unit Ritz vector ``v`` the value is ``sigma = ||M v||``
evaluated on ``M`` itself and ``u = M v / sigma``.  By the Courant-Fischer theorem
``||M v|| >= sigma_min(M)`` for every unit ``v``: the value is never below the truth (up to
the rounding of one matrix-vector product and a norm), so a search that minimises it stays
an upper-bound search.  With ``M v = sigma u`` exact, the residual ``r = M^H u - sigma v``
bounds the error: some singular value lies within ``||r||`` of ``sigma``, and if the others
are at least ``delta`` away, ``sin angle(v, v_j) <= ||r|| / delta`` (the ``sin theta``
theorem of Davis and Kahan applied to ``[[0, M], [M^H, 0]]``; Stewart and Sun, "Matrix
Perturbation Theory", Academic Press 1990, ch. V).  The iteration stops once
``||r|| <= 10^-8 delta`` (``delta`` from the Ritz values; gradients then carry a relative
error of about ``10^-8``, values about ``10^-16``) or ``||r||`` is at rounding level
(``1000 u ||M||_F``).  When that does not happen within eight steps (clustered smallest
singular values), or a triangular factor is singular, the full SVD (``numpy.linalg.svd``)
decides, as before; the caller sees a smooth, accurate function either way.

Nothing here is a proof: the witness built at the best point is verified rigorously by
:func:`obscert.verify.witness_bound.witness_residual_upper`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import lapack

from ..errors import ModelError

__all__ = ["SmallestTriple", "smallest_triple", "BLOCK", "MAX_STEPS", "RESIDUAL_RTOL"]

CArray = NDArray[np.complex128]

BLOCK = 4
"""Columns of the iterated block (the wanted vector and three guards)."""
MAX_STEPS = 8
"""Steps of inverse subspace iteration before the full SVD decides."""
RESIDUAL_RTOL = 1e-8
"""Stop when ``||r|| <= 1e-8`` times the gap to the next Ritz value."""
_ROUNDING = 1000.0 * 2.0**-53
"""Stop when ``||r|| <= 1000 u ||M||_F`` (the residual cannot get much smaller)."""


@dataclass(frozen=True, eq=False)
class SmallestTriple:
    """The smallest singular triple found by :func:`smallest_triple`.

    Attributes
    ----------
    sigma : float
        ``||M v||`` for the unit vector ``v`` (at least ``sigma_min(M)`` up to rounding);
        from the full SVD when ``fallback``.
    u : ndarray, shape (m,), complex
        ``M v / sigma`` (the SVD's left vector when ``fallback``).
    v : ndarray, shape (n,), complex
        Unit right singular vector.
    block : ndarray, shape (n, k), complex
        Orthonormal right vectors of the ``k`` smallest Ritz values, smallest last: the
        warm start of a nearby matrix.
    steps : int
        Steps of inverse subspace iteration taken.
    fallback : bool
        Whether the full SVD gave the triple.
    """

    sigma: float
    u: CArray
    v: CArray
    block: CArray
    steps: int
    fallback: bool


def _full(M: CArray, k: int, steps: int) -> SmallestTriple:
    U, s, Vh = np.linalg.svd(M, full_matrices=False)
    block = np.ascontiguousarray(Vh[-k:].conj().T)  # smallest last
    return SmallestTriple(float(s[-1]), U[:, -1], Vh[-1].conj(), block, steps, True)


def smallest_triple(M: CArray, start: CArray | None = None, *, block: int = BLOCK,
                    max_steps: int = MAX_STEPS) -> SmallestTriple:
    """Smallest singular triple of ``M`` (module docstring).

    Parameters
    ----------
    M : ndarray, shape (m, n), complex
        ``m >= n >= 1``, finite.
    start : ndarray, shape (n, k), complex, optional
        Warm-start block (a previous result's ``block``); without it the full SVD is used
        (and gives the block for the next call).
    block : int
        Columns of the block when none is given; at most ``n - 1``, else the SVD is used.
    max_steps : int
        Steps before the full SVD decides.

    Raises
    ------
    ModelError
        If ``M`` is not a tall two-dimensional matrix or ``start`` has another number of rows.
    """
    M = np.asarray(M, dtype=complex)
    if M.ndim != 2 or M.shape[0] < M.shape[1] or M.shape[1] == 0:
        raise ModelError(f"matrix M must be m x n with m >= n >= 1, found shape {M.shape}")
    n = M.shape[1]
    k = min(block, n - 1) if start is None else start.shape[1]
    if start is None or k < 2 or n <= k:
        return _full(M, max(min(block, n), 1), 0)
    if start.ndim != 2 or start.shape[0] != n:
        raise ModelError(f"start block must have {n} rows, found shape {start.shape}")
    qr, _, _, info = lapack.zgeqrf(M)
    if info != 0:
        return _full(M, k, 0)
    R = np.asfortranarray(np.triu(qr[:n]))
    floor = _ROUNDING * float(np.linalg.norm(R))
    V = start
    for step in range(1, max_steps + 1):
        Y, info_h = lapack.ztrtrs(R, V, trans=2)  # R^-H V
        W, info = lapack.ztrtrs(R, Y)             # R^-1 R^-H V
        if info_h != 0 or info != 0 or not np.all(np.isfinite(W)):
            return _full(M, k, step)              # R exactly singular, or overflow
        W = np.linalg.qr(W)[0]
        ub, sb, vbh = np.linalg.svd(R @ W, full_matrices=False)
        V = W @ vbh.conj().T
        v, sig = V[:, -1], float(sb[-1])
        res = float(np.linalg.norm((ub[:, -1].conj() @ R).conj() - sig * v))  # R^H u - s v
        gap = float(sb[-2]) - sig
        if res <= max(RESIDUAL_RTOL * gap, floor):
            v = v / np.linalg.norm(v)
            Mv = M @ v
            sigma = float(np.linalg.norm(Mv))
            if not sigma > 0.0:
                return _full(M, k, step)
            return SmallestTriple(sigma, Mv / sigma, v, V, step, False)
    return _full(M, k, max_steps)
