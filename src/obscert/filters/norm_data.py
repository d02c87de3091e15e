"""Shared input checks and exact balancing of the solver-free norms.

Used by :mod:`obscert.filters.h2_norm` (H2 error covariance, observer error systems) and
:mod:`obscert.filters.hinf` (H-infinity norm): validation of the sample time and of the
state-space matrices, the stability test of ``A`` with the stability margin of
:class:`~obscert.tolerances.Tolerances`, and the exact power-of-two diagonal balancing
(:func:`scipy.linalg.matrix_balance`), which changes no eigenvalue and no transfer function.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from ..errors import ModelError
from ..system import as_real_matrix, as_square_matrix
from ..tolerances import Tolerances

Array = NDArray[np.float64]


def checked_time_step(dt: float | None) -> bool:
    """Whether ``dt`` is a sample time (discrete) or ``None`` (continuous); :class:`ModelError` otherwise."""
    if dt is None:
        return False
    ok = not isinstance(dt, bool) and isinstance(dt, (int, float, np.integer, np.floating))
    if not ok or not (math.isfinite(float(dt)) and float(dt) > 0.0):
        raise ModelError(f"dt must be None (continuous time) or a finite positive number, "
                         f"found {dt!r}")
    return True


def state_space_matrices(A: ArrayLike, B: ArrayLike, C: ArrayLike, D: ArrayLike | None
                         ) -> tuple[Array, Array, Array, Array]:
    """``(A, B, C, D)`` checked for shape (``D`` zero when ``None``)."""
    a = as_square_matrix("A", A)
    n = a.shape[0]
    b = as_real_matrix("B", B, (n, None))
    c = as_real_matrix("C", C, (None, n))
    d = (np.zeros((c.shape[0], b.shape[1])) if D is None
         else as_real_matrix("D", D, (c.shape[0], b.shape[1]), allow_empty=True))
    return a, b, c, d


def _spectral_bound(a: Array, discrete: bool) -> float:
    """Spectral abscissa (continuous) or spectral radius (discrete); ``-inf``/0 if n = 0."""
    if a.shape[0] == 0:
        return 0.0 if discrete else -math.inf
    eig = np.linalg.eigvals(a)
    return float(np.max(np.abs(eig))) if discrete else float(np.max(eig.real))


def stable_by_margin(a: Array, discrete: bool, tol: Tolerances) -> tuple[bool, float]:
    """Stable by more than the margin; in continuous time relative to ``||A||_2`` after
    an exact diagonal balancing (which changes no eigenvalue)."""
    bound = _spectral_bound(a, discrete)
    norm = float(np.linalg.norm(balance_exactly(a, a[:, :0], a[:0, :])[0], 2)) if a.size else 0.0
    margin = tol.stability_margin(norm, discrete)
    return (bound < 1.0 - margin) if discrete else (bound < -margin), bound


def balance_exactly(a: Array, b: Array, c: Array) -> tuple[Array, Array, Array, Array]:
    """Exact diagonal similarity ``T^-1 A T`` (powers of two); returns the scale too."""
    if a.shape[0] == 0:
        return a, b, c, np.ones(0)
    _, (t, _perm) = sla.matrix_balance(a, permute=False, separate=True)
    t = np.asarray(t, dtype=float)
    return (a * t[None, :]) / t[:, None], b / t[:, None], c * t[None, :], t

