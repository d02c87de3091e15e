"""The filter CARE with unit weights by Laub's ordered-Schur method.

``A X + X A' - X C'C X + I = 0``: the stabilising solution from the stable invariant
subspace of its Hamiltonian (A. J. Laub, "A Schur method for solving algebraic Riccati
equations", IEEE TAC 24(6), 1979).  The closed-form detectability candidates
(:mod:`obscert.certify.lyapunov_pair`) build ``P1 = X^{-1}`` from it; nothing rests on it
unverified.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

__all__ = ["filter_care_schur", "filter_care_schur_factor", "SCHUR_CARE_MAX_COND",
           "SCHUR_CARE_MIN_SEPARATION"]

#: Largest condition number of the basis block ``U1`` accepted from the Schur method.
SCHUR_CARE_MAX_COND = 1e10
#: Smallest distance of the selected Hamiltonian eigenvalues from the imaginary axis,
#: relative to ``||H||_1``, accepted from the Schur method (well above ``sqrt(eps)``).
SCHUR_CARE_MIN_SEPARATION = 1e-6


def filter_care_schur(A: NDArray, C: NDArray) -> NDArray | None:
    """Stabilising ``X`` of ``A X + X A' - X C'C X + I = 0`` by Laub's Schur method, or None.

    The Hamiltonian ``H = [[A', -C'C], [-I, -A]]`` has, for a detectable and stabilisable
    pair, exactly ``r`` eigenvalues in the open left half plane; an ordered real Schur form
    ``H Z = Z T`` with those first gives the stable invariant subspace ``[U1; U2]`` and
    ``X = U2 U1^{-1}`` (A. J. Laub, "A Schur method for solving algebraic Riccati
    equations", IEEE TAC 24(6), 1979).  About four times cheaper than SciPy's
    ``solve_continuous_are`` (a QZ of the extended pencil) at n = 16, and accurate on
    balanced data.  Returns None -- the caller then uses SciPy -- when the split is not
    ``r`` / ``r``, ``U1`` is ill-conditioned, or ``X`` is not symmetric positive definite.
    Nothing rests on the result: the certificate built from it is verified.
    """
    found = filter_care_schur_factor(A, C)
    return None if found is None else found[0]


def filter_care_schur_factor(A: NDArray, C: NDArray) -> tuple[NDArray, NDArray] | None:
    """:func:`filter_care_schur` with the lower Cholesky factor of ``X`` that proved it
    positive definite: ``(X, G)`` with ``X = G G'`` (computed), or None."""
    r = A.shape[0]
    if r == 0:
        return np.zeros((0, 0)), np.zeros((0, 0))
    H = np.empty((2 * r, 2 * r))
    H[:r, :r] = A.T
    H[:r, r:] = -(C.T @ C)
    H[r:, :r] = -np.eye(r)
    H[r:, r:] = -A
    if not np.isfinite(H).all():
        return None
    try:
        T, Z, sdim = sla.schur(H, output="real", sort="lhp")
    except (np.linalg.LinAlgError, ValueError):
        return None
    if sdim != r:
        return None
    # the split must be clear of the imaginary axis: eigenvalues on it (an undetectable or
    # unstabilisable mode) are moved off it by rounding, by O(sqrt(eps)) when double
    # ||H||_1 (the largest column sum) and cond_2(U1) from its singular values, as
    # numpy.linalg.norm(H, 1) and numpy.linalg.cond(U1) compute them
    if not float(np.linalg.eigvals(T[:r, :r]).real.max()) < -SCHUR_CARE_MIN_SEPARATION * float(
            np.abs(H).sum(axis=0).max()):
        return None
    U1, U2 = Z[:r, :r], Z[r:, :r]
    sv = np.linalg.svd(U1, compute_uv=False)
    with np.errstate(all="ignore"):
        cond = sv[0] / sv[-1]
    if not cond < SCHUR_CARE_MAX_COND:          # False for nan (numpy's cond: inf)
        return None
    X = np.linalg.solve(U1.T, U2.T).T
    X = 0.5 * (X + X.T)
    if not np.isfinite(X).all():
        return None
    try:
        G = np.linalg.cholesky(X)
    except np.linalg.LinAlgError:
        return None
    return X, G
