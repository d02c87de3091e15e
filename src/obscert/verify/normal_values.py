r"""Smallest singular values of ``M(lambda) = [A - lambda I; C]`` along a list of points, from
the normal matrix.

The witness search (:mod:`obscert.verify.witness_bound`) ranks the points of a grid on the
boundary of the unstable region by ``sigma(lambda) = sigma_min(M(lambda))``; it needs the
values only to pick starting points, not as a proof.  A values-only SVD of the ``(n + p) x
n`` complex matrix costs about ``(8/3) n^3`` complex operations per point.  The normal matrix

.. math:: N(\lambda) = M(\lambda)^H M(\lambda) = G_0 - x S + |\lambda|^2 I + i\,y K,
          \qquad \lambda = x + i y,

is formed in ``O(n^2)`` from the parts of :func:`~obscert.verify.normal_threshold.normal_form`,
and its Cholesky factorisation (LAPACK ``zpotrf``, ``n^3 / 3``) gives inverse iteration
``w <- N^{-1} w`` at ``O(n^2)`` a step (``zpotrs``; Golub and Van Loan, "Matrix
Computations", 4th ed., 2013, section 8.2.2).  Along a grid the smallest singular vectors
of neighbouring points are close, so each point starts from the previous point's vector and
settles in a few steps.

**What is returned.**  For the final unit vector ``v`` the value is ``||M(lambda) v||``,
evaluated on ``M`` itself: by Courant-Fischer it is never below ``sigma_min`` (up to the
rounding of one product and a norm), and it converges to it from above.  The error of the
computed ``N`` (about ``u ||M||^2``) only tilts ``v``; the value stays accurate unless the
two smallest singular values are both near ``sqrt(u) ||M||``.  The steps stop when the
value changes by at most ``1e-6`` relative (after at most 16 steps).  Where the
factorisation fails, the value is not finite, the steps do not settle, or the value is
small (below ``1e-6 ||M||_F``, where the ranking matters most and the normal matrix is least
accurate), ``nan`` is returned and the caller takes the SVD.

Nothing here is a proof: the witness at the best point is verified rigorously by
:func:`obscert.verify.witness_bound.witness_residual_upper`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import lapack

from .normal_threshold import NormalForm, normal_matrix_into

__all__ = ["smallest_values", "VALUE_RTOL", "MAX_STEPS", "SMALL_RTOL"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]

VALUE_RTOL = 1e-6
"""Inverse iteration stops when the value changes by at most this, relative."""
MAX_STEPS = 16
"""Steps per point before the point is left to the SVD."""
SMALL_RTOL = 1e-6
"""Values below this times ``||[A; C]||_F`` are left to the SVD."""


def smallest_values(form: NormalForm, stacked: CArray, lams: Sequence[complex]) -> Array:
    """Estimates of ``sigma_min(M(lambda_k))`` (module docstring), ``nan`` where not settled.

    Parameters
    ----------
    form : NormalForm
        :func:`~obscert.verify.normal_threshold.normal_form` of the pair ``(A, C)``.
    stacked : ndarray, shape (n + p, n), complex
        ``[A; C]``.
    lams : sequence of complex
        The points, in an order in which neighbours are close (a grid along a line or a
        circle): each starts from the previous point's vector.

    Returns
    -------
    ndarray of float, shape (len(lams),)
        Upper estimates of the smallest singular values (never below them up to rounding),
        or ``nan`` for the points to evaluate otherwise.
    """
    n = form.G.shape[0]
    out = np.full(len(lams), math.nan)
    if n == 0 or len(lams) == 0:
        return out
    small = SMALL_RTOL * float(np.linalg.norm(stacked))
    H = np.zeros((n, n), dtype=complex)
    diag = H.reshape(-1)[:: n + 1].real
    # LAPACK factors the Fortran view H^T = conj(N): its inverse iteration gives conj(v)
    w = np.full(n, 1.0 / math.sqrt(n), dtype=complex)
    for k, lam in enumerate(lams):
        lam = complex(lam)
        x, y = lam.real, lam.imag
        normal_matrix_into(form, x, y, x * x + y * y, 0.0, H, diag)
        factor, info = lapack.zpotrf(H.T, lower=1, clean=0, overwrite_a=1)
        if info != 0:
            continue
        value_k, w = _iterate(factor, stacked, lam, w)
        if value_k >= small:
            out[k] = value_k
    return out


def _iterate(factor: CArray, stacked: CArray, lam: complex, w: CArray) -> tuple[float, CArray]:
    """Inverse iteration with the factor of ``conj(N)`` from ``w``: ``(value, w)``, the value
    ``nan`` when the steps did not settle (``w`` is then the last finite iterate, still the
    better start for the next point)."""
    n = factor.shape[0]
    previous = math.inf
    for _ in range(MAX_STEPS):
        z, info = lapack.zpotrs(factor, w, lower=1)
        norm = float(np.linalg.norm(z))
        if info != 0 or not (0.0 < norm < math.inf):
            return math.nan, w
        w = z / norm
        v = w.conj()
        Mv = stacked @ v
        Mv[:n] -= lam * v
        value = float(np.linalg.norm(Mv))
        if not math.isfinite(value):
            return math.nan, w
        if previous - value <= VALUE_RTOL * value:
            return value, w
        previous = value
    return math.nan, w
