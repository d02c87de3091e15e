"""The filter CARE with unit weights by Laub's ordered-Schur method.

``A X + X A' - X C'C X + I = 0``: the stabilising solution from the stable invariant
subspace of its Hamiltonian (A. J. Laub, "A Schur method for solving algebraic Riccati
equations", IEEE TAC 24(6), 1979).  The closed-form detectability candidates
(:mod:`obscert.certify.lyapunov_pair`) build ``P1 = X^{-1}`` from it; nothing rests on it
unverified.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

__all__ = ["schur_care", "SchurCare", "SchurRefusal", "SCHUR_CARE_MAX_COND",
           "SCHUR_CARE_MIN_SEPARATION", "SCHUR_CARE_SINGULAR_COND"]

#: Largest condition number of the basis block ``U1`` accepted from the Schur method.
SCHUR_CARE_MAX_COND = 1e10
#: Smallest distance of the selected Hamiltonian eigenvalues from the imaginary axis,
#: relative to ``||H||_1``, accepted from the Schur method (well above ``sqrt(eps)``).
SCHUR_CARE_MIN_SEPARATION = 1e-6
SCHUR_CARE_SINGULAR_COND = 1e12
"""From this condition number of the basis block ``U1`` of the *balanced* Hamiltonian on, no
other Riccati solver is tried for a candidate.  Two orthonormal bases of the stable invariant
subspace differ by an orthogonal factor, so their ``U1`` have the same singular values: a QZ
method on the same balanced problem meets the same ``cond(U1)``, and ``X = U2 U1^{-1}``
has ``||X||`` of order ``1/sigma_min(U1)``.  An ill-conditioned basis that comes from the
scaling of the states alone is balanced away first (:func:`schur_care` tries the
symplectically balanced Hamiltonian before it decides).  Measured on the continuous-time
systems of the reliability run (seed 2581319777, 5,000 cases): no candidate that SciPy's
solver gave after a refusal at ``cond(U1) >= 1e10`` was verified (382 refusals); the largest
``cond(U1)`` of a refusal after which SciPy's candidate verified was ``1.5e8``."""


class SchurRefusal(StrEnum):
    """Why :func:`schur_care` gave no solution."""

    EMPTY_SPLIT = "the Hamiltonian's stable invariant subspace does not have the state dimension"
    NEAR_AXIS = "selected Hamiltonian eigenvalues within 1e-6 ||H||_1 of the imaginary axis"
    ILL_CONDITIONED = "the stable subspace's basis block U1 has a condition number above 1e10"
    SINGULAR_BASIS = ("the stable subspace's basis block U1 has a condition number above 1e12: "
                      "the Riccati solution is too ill-conditioned for a verifiable candidate")
    NOT_DEFINITE = "the solution is not finite or not positive definite"
    NOT_FINITE = "the Hamiltonian is not finite"
    FAILED = "the ordered Schur decomposition failed"


@dataclass(frozen=True, eq=False)
class SchurCare:
    """Outcome of :func:`schur_care`.

    Attributes
    ----------
    X, G : ndarray or None
        The solution and the lower Cholesky factor that proved it positive definite
        (computed), or ``None`` with a :attr:`refusal`.
    refusal : SchurRefusal or None
    basis_cond : float
        ``cond_2(U1)`` (``nan`` when not reached).
    """

    X: NDArray | None
    G: NDArray | None
    refusal: SchurRefusal | None
    basis_cond: float

    @property
    def other_solver_useful(self) -> bool:
        """Whether a different Riccati solver may still give a verifiable candidate: not
        after a solution, and not when ``U1`` is singular to the candidates' needs
        (:data:`SCHUR_CARE_SINGULAR_COND`)."""
        return self.refusal is not None and self.refusal is not SchurRefusal.SINGULAR_BASIS


def schur_care(A: NDArray, C: NDArray) -> SchurCare:
    """Stabilising ``X`` of ``A X + X A' - X C'C X + I = 0`` by Laub's Schur method, with the
    lower Cholesky factor ``G`` that proved it positive definite, or the reason of a refusal.

    The Hamiltonian ``H = [[A', -C'C], [-I, -A]]`` has, for a detectable and stabilisable
    pair, exactly ``r`` eigenvalues in the open left half plane; an ordered real Schur form
    ``H Z = Z T`` with those first gives the stable invariant subspace ``[U1; U2]`` and
    ``X = U2 U1^{-1}`` (A. J. Laub, "A Schur method for solving algebraic Riccati
    equations", IEEE TAC 24(6), 1979).  About four times cheaper than SciPy's
    ``solve_continuous_are`` (a QZ of the extended pencil) at n = 16, and accurate on
    balanced data.  Refused (:class:`SchurRefusal`) when the split is not ``r`` / ``r`` or
    not clear of the imaginary axis, ``U1`` is ill-conditioned, or ``X`` is not symmetric
    positive definite; the callers then use SciPy's solver where
    :attr:`SchurCare.other_solver_useful`.  An ill-conditioned ``U1`` is tried once more on
    the symplectically balanced Hamiltonian ``T^-1 H T``, ``T = diag(D, D^-1)``
    (:func:`scipy.linalg.matrix_balance` of ``|H|``, its halves combined as in P. Benner,
    SIAM J. Sci. Comput. 22 (2001) 1885-1904): the Riccati equation of the scaled pair
    ``(D A D^-1, C D^-1)`` with weight ``D^2``, whose solution is ``D X D``; the outcome,
    and ``basis_cond``, are then those of the balanced problem.  Nothing rests on the result: the certificate
    built from it is verified.
    """
    r = A.shape[0]
    if r == 0:
        return SchurCare(np.zeros((0, 0)), np.zeros((0, 0)), None, 1.0)
    H = np.empty((2 * r, 2 * r))
    H[:r, :r] = A.T
    H[:r, r:] = -(C.T @ C)
    H[r:, :r] = -np.eye(r)
    H[r:, r:] = -A
    if not np.isfinite(H).all():
        return SchurCare(None, None, SchurRefusal.NOT_FINITE, float("nan"))
    first = _schur_attempt(H, None)
    if first.refusal not in (SchurRefusal.ILL_CONDITIONED, SchurRefusal.SINGULAR_BASIS):
        return first
    # an ill-conditioned basis may come from the scaling of the states alone: once more on
    # the symplectically balanced Hamiltonian (what decides, and what the other solver would
    # meet, is the basis of the balanced problem)
    d = _symplectic_scaling(H)
    if d is None:
        return first
    return _schur_attempt(H, d)


def _symplectic_scaling(H: NDArray) -> NDArray | None:
    """Powers of two ``d`` such that ``T^-1 H T``, ``T = diag(d, 1/d)``, is nearly balanced
    (the scaling of :func:`scipy.linalg.matrix_balance` of ``|H|``, its two halves
    combined by their geometric mean so that ``T`` is symplectic and ``T^-1 H T`` is the
    Hamiltonian of the scaled Riccati equation, as in P. Benner, "Symplectic balancing of
    Hamiltonian matrices", SIAM J. Sci. Comput. 22 (2001) 1885-1904); ``None`` when it is
    the identity or fails."""
    r = H.shape[0] // 2
    M = np.abs(H)
    np.fill_diagonal(M, 0.0)
    try:
        _, (t, _) = sla.matrix_balance(M, permute=False, separate=True)
    except (np.linalg.LinAlgError, ValueError):
        return None
    e = np.round((np.log2(t[:r]) - np.log2(t[r:])) / 2.0)
    if not (np.all(np.isfinite(e)) and np.any(e != 0)):
        return None
    return np.exp2(e)


def _schur_attempt(H: NDArray, d: NDArray | None) -> SchurCare:
    """Laub's method on ``H`` or, with ``d``, on ``T^-1 H T`` for ``T = diag(d, 1/d)``:
    its stable basis is ``[D^-1 U1; D U2]``, whose solution is ``X_d = D X D``, so
    ``X = D^-1 X_d D^-1`` (exact: ``d`` are powers of two)."""
    nan = float("nan")
    r = H.shape[0] // 2
    if d is not None:
        t = np.concatenate([d, 1.0 / d])
        H = H * (t[None, :] / t[:, None])
        if not np.isfinite(H).all():
            return SchurCare(None, None, SchurRefusal.NOT_FINITE, nan)
    try:
        T, Z, sdim = sla.schur(H, output="real", sort="lhp")
    except (np.linalg.LinAlgError, ValueError):
        return SchurCare(None, None, SchurRefusal.FAILED, nan)
    if sdim != r:
        return SchurCare(None, None, SchurRefusal.EMPTY_SPLIT, nan)
    U1, U2 = Z[:r, :r], Z[r:, :r]
    sv = np.linalg.svd(U1, compute_uv=False)
    with np.errstate(all="ignore"):
        cond = float(sv[0] / sv[-1])
    # the split must be clear of the imaginary axis: eigenvalues on it (an undetectable or
    # unstabilisable mode) are moved off it by rounding, by O(sqrt(eps)) when double
    # ||H||_1 (the largest column sum) and cond_2(U1) from its singular values, as
    # numpy.linalg.norm(H, 1) and numpy.linalg.cond(U1) compute them
    if not float(np.linalg.eigvals(T[:r, :r]).real.max()) < -SCHUR_CARE_MIN_SEPARATION * float(
            np.abs(H).sum(axis=0).max()):
        return SchurCare(None, None, SchurRefusal.NEAR_AXIS, cond)
    if not cond < SCHUR_CARE_MAX_COND:          # False for nan (numpy's cond: inf)
        why = (SchurRefusal.ILL_CONDITIONED if cond < SCHUR_CARE_SINGULAR_COND
               else SchurRefusal.SINGULAR_BASIS)
        return SchurCare(None, None, why, cond)
    X = np.linalg.solve(U1.T, U2.T).T
    X = 0.5 * (X + X.T)
    if d is not None:
        X = (X / d[None, :]) / d[:, None]
    if not np.isfinite(X).all():
        return SchurCare(None, None, SchurRefusal.NOT_DEFINITE, cond)
    try:
        G = np.linalg.cholesky(X)
    except np.linalg.LinAlgError:
        return SchurCare(None, None, SchurRefusal.NOT_DEFINITE, cond)
    return SchurCare(X, G, None, cond)
