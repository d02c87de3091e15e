"""The exactly scaled pair on which distances and robust certificates are computed.

The yardstick of the distance to non-detectability is the balanced pair
``A_b = D^-1 A D``, ``C_b = E^-1 C D`` of :func:`obscert.structure.balance.balance_pair`
(``D``, ``E`` diagonal with power-of-two entries).  In continuous time the pair is also
divided by ``tau``, the power of two nearest ``nu_b = ||[A_b; C_b]||_2``:

    A_s = A_b / tau,    C_s = C_b / tau          (continuous time; tau = 1 in discrete time)

Every step multiplies by powers of two, so ``(A_s, C_s)`` represents the original data
without rounding (checked: the data are rebuilt from the scaled pair and compared bit for
bit).  Distances scale with ``tau`` and norms too, so *relative* distances
``d / ||[A; C]||_2`` are the same for ``(A_b, C_b)`` and ``(A_s, C_s)``; a perturbation
``[dA_s; dC_s]`` of the scaled pair is ``tau [dA_s; dC_s]`` of the balanced one.  Dividing
by ``tau`` maps the imaginary axis and the right half-plane onto themselves, so the
continuous-time unstable region is unchanged; the unit circle is not, which is why
discrete time keeps ``tau = 1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ModelError
from ..system import as_real_matrix
from .norms import spectral_norm

__all__ = ["ScaledPair", "rescale"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ScaledPair:
    """A pair ``(A, C)`` scaled exactly for the robust computations.

    Attributes
    ----------
    A, C : ndarray
        ``A_s = D^-1 A D / tau`` and ``C_s = E^-1 C D / tau`` (exact).
    state_scale, output_scale : ndarray
        Diagonals of ``D`` and ``E`` (powers of two).
    time_scale : float
        ``tau`` (a power of two; 1 in discrete time).
    discrete : bool
    norm_lower, norm_upper : float
        Proven bounds of ``||[A_s; C_s]||_2``; ``tau`` times them bound
        ``nu = ||[A_b; C_b]||_2``.
    """

    A: Array
    C: Array
    state_scale: Array
    output_scale: Array
    time_scale: float
    discrete: bool
    norm_lower: float
    norm_upper: float

    @property
    def n(self) -> int:
        """State dimension."""
        return int(self.A.shape[0])

    @property
    def norm(self) -> float:
        """Floating-point value of ``nu = ||[A_b; C_b]||_2`` (balanced, unscaled time)."""
        return self.time_scale * spectral_norm(np.vstack([self.A, self.C]))


def _is_power_of_two(x: Array) -> bool:
    mant, _ = np.frexp(np.asarray(x, dtype=float))
    return bool(np.all(mant == 0.5))


def rescale(A: ArrayLike, C: ArrayLike, state_scale: ArrayLike, output_scale: ArrayLike,
            time_scale: float = 1.0) -> tuple[Array, Array]:
    """``(D^-1 A D / tau, E^-1 C D / tau)``, proven exact.

    Parameters
    ----------
    A : array_like, shape (n, n)
    C : array_like, shape (p, n)
    state_scale : array_like, shape (n,)
        Diagonal of ``D``; positive powers of two.
    output_scale : array_like, shape (p,)
        Diagonal of ``E``; positive powers of two.
    time_scale : float
        ``tau``, a positive power of two.

    Raises
    ------
    ModelError
        If a scale factor is not a positive power of two, or if the scaling is not exact
        (an entry underflows or overflows), which the round trip back to ``A`` and ``C``
        detects: for power-of-two factors rounding can only occur there.
    """
    a = as_real_matrix("A", A)
    if a.shape[0] != a.shape[1]:
        raise ModelError(f"matrix A must be square, found shape {a.shape}")
    n = a.shape[0]
    c = as_real_matrix("C", C, (None, n))
    d = np.asarray(state_scale, dtype=float).ravel()
    e = np.asarray(output_scale, dtype=float).ravel()
    tau = float(time_scale)
    for name, v, size in (("state_scale", d, n), ("output_scale", e, c.shape[0])):
        if v.shape != (size,):
            raise ModelError(f"{name} must have shape ({size},), found {v.shape}")
        if not (np.all(v > 0) and np.all(np.isfinite(v)) and _is_power_of_two(v)):
            raise ModelError(f"{name} must hold positive powers of two (an exact scaling)")
    if not (tau > 0 and math.isfinite(tau) and _is_power_of_two(np.array([tau]))):
        raise ModelError(f"time_scale must be a positive power of two, found {time_scale!r}")
    a_s = ((a * d[None, :]) / d[:, None]) / tau
    c_s = ((c * d[None, :]) / e[:, None]) / tau
    back_a = ((a_s * tau) * d[:, None]) / d[None, :]
    back_c = ((c_s * tau) * e[:, None]) / d[None, :]
    if not (np.array_equal(back_a, a) and np.array_equal(back_c, c)):
        raise ModelError("the scaling of A and C is not exact in binary64 (an entry underflows "
                         "or overflows); the scaled pair would not represent the data")
    return a_s, c_s
