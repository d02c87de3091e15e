"""The filter CARE with unit weights by Laub's ordered-Schur method.

``A X + X A' - X C'C X + I = 0``: the stabilising solution from the stable invariant
subspace of its Hamiltonian (A. J. Laub, "A Schur method for solving algebraic Riccati
equations", IEEE TAC 24(6), 1979).  The closed-form detectability candidates
(:mod:`obscert.certify.candidates`) build ``P1 = X^{-1}`` from it; nothing rests on it
unverified.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

__all__ = ["filter_care_schur", "SCHUR_CARE_MAX_COND", "SCHUR_CARE_MIN_SEPARATION"]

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
    r = A.shape[0]
    if r == 0:
        return np.zeros((0, 0))
    H = np.block([[A.T, -(C.T @ C)], [-np.eye(r), -A]])
    if not np.all(np.isfinite(H)):
        return None
    try:
        T, Z, sdim = sla.schur(H, output="real", sort="lhp")
    except (np.linalg.LinAlgError, ValueError):
        return None
    if sdim != r:
        return None
    # the split must be clear of the imaginary axis: eigenvalues on it (an undetectable or
    # unstabilisable mode) are moved off it by rounding, by O(sqrt(eps)) when double
    if not float(np.max(np.linalg.eigvals(T[:r, :r]).real)) < -SCHUR_CARE_MIN_SEPARATION * float(
            np.linalg.norm(H, 1)):
        return None
    U1, U2 = Z[:r, :r], Z[r:, :r]
    if not np.linalg.cond(U1) < SCHUR_CARE_MAX_COND:
        return None
    X = np.linalg.solve(U1.T, U2.T).T
    X = 0.5 * (X + X.T)
    if not np.all(np.isfinite(X)):
        return None
    try:
        np.linalg.cholesky(X)
    except np.linalg.LinAlgError:
        return None
    return X
