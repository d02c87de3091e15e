"""Diagonal balancing of the pair (A, C) before any rank or solver decision.

INS error models span eight orders of magnitude (``1/R ~ 1.6e-7`` beside ``g ~ 9.8``).
Orthogonal methods are backward stable *relative to the norm of the data*, so a rank
decision on raw data can mistake a physical coupling of size ``1e-7 ||A||`` for rounding.
A diagonal similarity ``x = D z`` with power-of-two entries changes no eigenvalue, no rank
and no zero pattern, introduces no rounding, and brings the entries to comparable size.

    A_s = D^{-1} A D,        C_s = E^{-1} C D

with ``D`` (states) and ``E`` (outputs) from :func:`scipy.linalg.matrix_balance` applied to
the stacked nonnegative matrix ``[[|A|, |C|'], [|C|, 0]]`` (Parlett & Reinsch,
"Balancing a matrix for calculation of eigenvalues and eigenvectors", Numer. Math. 13
(1969); the stacking couples outputs and states as in the pair balancing of the SLICOT
routine TB01ID).  Output scaling ``E`` does not change observability; it only equalises
the measurement rows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..arrays import frozen
from ..verify.norms import spectral_norm

__all__ = ["Balancing", "balance_pair", "IRREDUCIBLE_FLOOR", "nearest_power_of_two"]

#: Size, relative to the smallest nonzero entry, of the coupling added between every pair
#: of coordinates before balancing (see :func:`balance_pair`).
IRREDUCIBLE_FLOOR = 1e-2


@dataclass(frozen=True, eq=False)
class Balancing:
    """A diagonal similarity ``x = D z`` and output scaling ``y = E w``.

    Attributes
    ----------
    state_scale : ndarray, shape (n,)
        Diagonal of ``D`` (powers of two).
    output_scale : ndarray, shape (p,)
        Diagonal of ``E`` (powers of two).
    A, C : ndarray
        The balanced data ``D^{-1} A D`` and ``E^{-1} C D`` (exact: no rounding).
    norm_A, norm_C : float
        Their computed spectral norms ``||A||_2``, ``||C||_2`` (LAPACK SVD; not bounds).
    """

    state_scale: NDArray[np.float64]
    output_scale: NDArray[np.float64]
    A: NDArray[np.float64]
    C: NDArray[np.float64]
    norm_A: float
    norm_C: float

    def states_to_original(self, v: NDArray) -> NDArray:
        """Map balanced state vectors (columns) back: ``x = D z``."""
        return self.state_scale[:, None] * v if v.ndim == 2 else self.state_scale * v

    def gain_to_original(self, L_s: NDArray) -> NDArray:
        """Map an observer gain of the balanced pair back: ``L = D L_s E^{-1}``."""
        return (self.state_scale[:, None] * L_s) / self.output_scale[None, :]

    def gram_to_original(self, P_s: NDArray) -> NDArray:
        """Map a Lyapunov matrix back: ``x' P x = z' P_s z`` gives ``P = D^{-1} P_s D^{-1}``."""
        inv = 1.0 / self.state_scale
        return inv[:, None] * P_s * inv[None, :]

    @property
    def spread(self) -> float:
        """Ratio of the largest to the smallest state scale factor."""
        return float(self.state_scale.max() / self.state_scale.min())


def balance_pair(A: NDArray, C: NDArray, *, enabled: bool = True) -> Balancing:
    """Balance the pair (A, C) by a diagonal power-of-two similarity.

    Parameters
    ----------
    A : ndarray, shape (n, n)
    C : ndarray, shape (p, n)
    enabled
        ``False`` returns the identity scaling (for comparison and tests).

    Returns
    -------
    Balancing
        Scale factors and the balanced matrices, computed without rounding.
    """
    n, p = A.shape[0], C.shape[0]
    if not enabled or n == 0:
        return Balancing(frozen(np.ones(n)), frozen(np.ones(p)), frozen(A), frozen(C),
                         spectral_norm(A), spectral_norm(C))
    # 1. outputs: rows of C to unit size (outputs may be in any unit)
    row = np.max(np.abs(C), axis=1) if C.size else np.zeros(p)
    e0 = np.ones(p)
    e0[row > 0] = _pow2(row[row > 0])
    C1 = C / e0[:, None]
    # 2. states and outputs together: Parlett-Reinsch on the stacked pair
    M = np.zeros((n + p, n + p))
    M[:n, :n] = np.abs(A)
    M[:n, n:] = np.abs(C1).T
    M[n:, :n] = np.abs(C1)
    # Diagonal entries do not influence balancing; removing them avoids a dominant diagonal
    # (e.g. Gauss-Markov rates) masking off-diagonal couplings.
    M[np.arange(n), np.arange(n)] = 0.0
    # A reducible pattern (a state with couplings in one direction only, as in integrator
    # chains) lets Parlett-Reinsch drive scale factors towards 0 or infinity.  A uniform
    # coupling far below every actual entry makes the pattern irreducible and bounds the
    # ratio of two scale factors by sqrt(max|M| / floor) without disturbing the balance of
    # the existing couplings.
    nonzero = M[M > 0]
    if nonzero.size:
        floor = IRREDUCIBLE_FLOOR * float(nonzero.min())
        M = np.where(M > 0, M, floor)
        M[np.arange(n + p), np.arange(n + p)] = 0.0
    _, (scale, _perm) = sla.matrix_balance(M, permute=False, separate=True)
    d = np.asarray(scale[:n], dtype=float)
    e1 = np.asarray(scale[n:], dtype=float)
    A_s = (A * d[None, :]) / d[:, None]
    C_s = (C1 * d[None, :]) / e1[:, None]
    # 3. one common output factor so that ||C_s|| is comparable with ||A_s|| (a rank
    #    threshold relative to max(||A||, ||C||) must not be set by the output units)
    nA, nC = spectral_norm(A_s), spectral_norm(C_s)
    gamma = float(_pow2(np.array([nC / nA]))[0]) if nA > 0 and nC > 0 else 1.0
    C_s = C_s / gamma
    e = e0 * e1 * gamma
    # dividing by a power of two scales the computed norm exactly
    return Balancing(frozen(d), frozen(e), frozen(A_s), frozen(C_s), nA, nC / gamma)


def _pow2(x: NDArray) -> NDArray:
    """Nearest power of two of positive numbers (scaling by it is exact)."""
    return np.exp2(np.round(np.log2(x)))


def nearest_power_of_two(x: float) -> float:
    """The power of two nearest ``x`` in the log scale; 1 for zero, negative or non-finite ``x``.

    Scaling by it is exact in binary64, so time and data scalings built from it lose nothing.
    """
    x = float(x)
    return float(2.0 ** round(math.log2(x))) if x > 0.0 and math.isfinite(x) else 1.0
