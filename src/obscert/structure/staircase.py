"""Orthogonal staircase reduction: observable and unobservable subspaces without powers of A.

The Kalman rank criterion ``rank [C; CA; ...; CA^(n-1)] = n`` is exact in theory and
fragile in floating point: the powers of A amplify rounding by ``||A||^(n-1)`` and a rank
decided on that matrix changes with the tolerance.  The staircase algorithm (Van Dooren,
"The generalized eigenstructure problem in linear system theory", IEEE TAC 26(1), 1981;
Varga, "Computation of irreducible generalized state-space realizations", Kybernetika 26,
1990) reaches the same subspaces by a sequence of SVDs of blocks of the data, each an
orthogonal (backward stable) step.

It is run on the dual pair (F, G) = (A', C'): the controllable subspace of (A', C') is the
row space of the observability matrix, whose orthogonal complement is the unobservable
subspace ker O.  With ``Z`` the accumulated orthogonal transformation,

    Z' A' Z = [[F11, F12], [0, F22]],   Z' C' = [[G1], [0]]

and, transposed, ``Z' A Z = [[A11, 0], [A21, A22]]``, ``C Z = [C1, 0]``: the Kalman
observability form of seed eq. 10 with an orthogonal change of basis.

The same routine on (A, B) gives the controllable subspace (seed eq. 9).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import lapack

from ..arrays import frozen

__all__ = ["StaircaseStep", "Staircase", "controllability_staircase"]


@dataclass(frozen=True, eq=False)
class StaircaseStep:
    """Rank evidence of one staircase step.

    Attributes
    ----------
    singular_values : ndarray
        All singular values of the block examined at this step (descending).
    rank : int
        How many were judged nonzero (``> threshold``).
    threshold : float
        The absolute threshold used.
    gap : float
        ``sigma_rank / sigma_(rank+1)`` (``inf`` when nothing was dropped, or when the
        largest dropped value is exactly zero; ``0`` when nothing was kept but something was
        there to keep).
    """

    singular_values: NDArray[np.float64]
    rank: int
    threshold: float
    gap: float

    @property
    def largest_dropped(self) -> float:
        """The largest singular value judged zero (0.0 when none)."""
        s = self.singular_values
        return float(s[self.rank]) if self.rank < s.size else 0.0

    @property
    def smallest_kept(self) -> float:
        """The smallest singular value judged nonzero (``inf`` when none)."""
        return float(self.singular_values[self.rank - 1]) if self.rank > 0 else float("inf")


@dataclass(frozen=True, eq=False)
class Staircase:
    """Result of a controllability staircase of (F, G).

    Attributes
    ----------
    Z : ndarray, shape (n, n)
        Orthogonal; its first ``rank`` columns span the controllable subspace.
    rank : int
        Dimension of the controllable subspace.
    steps : tuple of StaircaseStep
        The evidence of every step, in order.
    block_sizes : tuple of int
        The staircase block sizes (ranks of the steps that kept something).
    neglected : float
        An upper bound of the Frobenius norm of everything set to zero by the rank
        decisions (absolute: compare with the norm of the data); a coupling dropped at an
        intermediate step and again when the last step examines the whole block counts
        twice.
    """

    Z: NDArray[np.float64]
    rank: int
    steps: tuple[StaircaseStep, ...]
    block_sizes: tuple[int, ...]
    neglected: float


def _gap(s: NDArray[np.float64], r: int) -> float:
    if r == s.size:
        return float("inf")
    if r == 0:
        return 0.0 if s[0] > 0 else float("inf")
    return float("inf") if s[r] == 0 else float(s[r - 1] / s[r])


def controllability_staircase(F: NDArray, G: NDArray, threshold: float) -> Staircase:
    """Orthogonal staircase of the pair (F, G), ``F`` n x n, ``G`` n x m.

    Parameters
    ----------
    F, G
        The pair; for observability pass ``(A.T, C.T)``.
    threshold
        Absolute singular-value threshold: values ``<= threshold`` count as zero.  The
        caller makes it scale-aware (see :mod:`obscert.tolerances`).

    Returns
    -------
    Staircase

    Notes
    -----
    Step k takes the SVD ``G_k = U S W'`` of the current input block, keeps the ``r_k``
    singular values above the threshold, and rotates the not-yet-reached coordinates by an
    orthogonal ``Q`` whose first ``r_k`` columns are those of ``U`` (up to signs): the
    Householder reflectors of the QR factorisation of ``U[:, :r_k]`` (LAPACK ``dgeqrf``),
    applied in factored form (``dormqr``).  The next input block is the coupling of the
    newly reached coordinates into the rest; the older reached coordinates couple into the
    rest only by what earlier steps neglected and by rounding.  Before the staircase stops
    on a step that reaches nothing, the whole coupling of the reached coordinates into the
    rest is examined, so that nothing the earlier steps neglected is lost: the last step's
    evidence is that of the whole block.  A step costs ``O(n m_k r_k)`` for ``m_k``
    unreached coordinates, the whole reduction ``O(n^3)`` (a full ``U`` applied at every
    step would cost ``O(n^4 / m)`` with ``m`` inputs).
    """
    n = F.shape[0]
    Fw = np.array(F, dtype=float, copy=True, order="F")
    Z = np.eye(n, order="F")
    steps: list[StaircaseStep] = []
    sizes: list[int] = []
    neglected_sq = 0.0
    done = 0  # coordinates [0, done) are reached
    block = np.array(G, dtype=float, copy=True)  # rows: coordinates [done, n)
    newest = 0  # how many coordinates the last step reached (0: the block is G or whole)
    while done < n:
        if block.size == 0:
            break
        U, s, _ = np.linalg.svd(block, full_matrices=False)
        r = int(np.count_nonzero(s > threshold))
        if r == 0 and 0 < newest < done:
            # the newest coupling reaches nothing: examine all of it before stopping
            block = Fw[done:, :done]
            U, s, _ = np.linalg.svd(block, full_matrices=False)
            r = int(np.count_nonzero(s > threshold))
        steps.append(StaircaseStep(frozen(s), r, float(threshold), _gap(s, r)))
        if r < s.size:                          # nothing is neglected when all is kept
            neglected_sq += float((s[r:] ** 2).sum())
        if r == 0:
            break
        _rotate_unreached(Fw, Z, done, U[:, :r])
        sizes.append(r)
        done += r
        newest = r
        block = Fw[done:, done - r:done]
    return Staircase(frozen(np.ascontiguousarray(Z)), done, tuple(steps), tuple(sizes),
                     float(np.sqrt(neglected_sq)))


def _rotate_unreached(Fw: NDArray, Z: NDArray, done: int, Ur: NDArray) -> None:
    """Rotate the coordinates ``[done, n)`` in place by the orthogonal ``Q`` of the
    Householder QR factorisation of ``Ur`` (orthonormal columns): ``Fw <- T' Fw T``,
    ``Z <- Z T`` with ``T = diag(I, Q)``; ``Q[:, :r] = Ur diag(+-1)`` (``Q' Ur`` is upper
    triangular and orthogonal)."""
    if Ur.shape[0] == 0:
        return
    qr, tau, _, info = lapack.dgeqrf(np.asfortranarray(Ur))
    if info != 0:
        raise np.linalg.LinAlgError(f"dgeqrf failed with info {info}")
    idx = slice(done, None)
    # Q' from the left on the unreached rows of Fw, Q from the right on its unreached
    # columns and on those of Z; dormqr's work size is at least the other dimension
    for M, side, trans, part in ((Fw, "L", "T", (idx, slice(None))),
                                 (Fw, "R", "N", (slice(None), idx)),
                                 (Z, "R", "N", (slice(None), idx))):
        c = np.asfortranarray(M[part])
        lwork = max(1, c.shape[1] if side == "L" else c.shape[0]) * 64
        out, _, info = lapack.dormqr(side, trans, qr, tau, c, lwork)
        if info != 0:
            raise np.linalg.LinAlgError(f"dormqr failed with info {info}")
        M[part] = out
