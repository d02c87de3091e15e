r"""Coordinates of the H2 observer LMI: balancing, time scale, decorrelated scaled noise.

**Decorrelation** (Anderson & Moore, "Optimal Filtering", 1979, ch. 5).  Write
``w = w~ + N R^-1 v`` with ``w~`` uncorrelated with ``v``, ``E[w~ w~'] = Q~ = Q - N R^-1 N'``.
With ``L~ = L - G N R^-1`` and ``A~ = A - G N R^-1 C``,

    G w - L v = G w~ - L~ v,    A - L C = A~ - L~ C,

so the error system is that of ``(A~, C)`` with uncorrelated noise ``B_w = G Q~^(1/2)``,
``R = R_c R_c'`` (Cholesky), in both time domains.

**Scaling.**  ``x = D z``, ``y = E y_s`` from :func:`obscert.structure.balance_pair`; in
continuous time also ``t = T tau`` with ``T = 2^round(-log2 ||A_s||)``; finally a common
power-of-two factor ``c`` on the noise (``X`` scales with ``c``, ``L`` does not).  In the
scaled data ``A_s = T D^-1 A D``, ``C_s = E^-1 C D``, ``G_s = sqrt(T) D^-1 G``,
``R_s = E^-1 R E^-1 / T``, ``N_s = N E^-1 / sqrt(T)`` the gain is ``L_s = T D^-1 L E``, so
``L = D (L_s / T) E^-1``; every map is exact (powers of two) except ``sqrt(T)`` on an odd
exponent, where the rounding is that of one multiplication.

:class:`ObserverScaling` holds the coordinates (:func:`observer_scaling`; also used by
:mod:`obscert.lmi.hinf_observer`) and their further diagonal rescaling
(:meth:`ObserverScaling.rescaled`, the covariance rescaling of :mod:`obscert.lmi.h2`);
:func:`scaled_noise_data` forms the decorrelated, scaled noise data of the LMI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen
from ..structure.balance import Balancing, balance_pair, nearest_power_of_two
from ..verify.norms import spectral_norm

__all__ = ["ObserverScaling", "observer_scaling"]

Array = NDArray[np.float64]



@dataclass(frozen=True, eq=False)
class ObserverScaling:
    """Scaled coordinates of an observer problem: ``x = D z``, ``y = E y_s``, ``t = T tau``.

    Attributes
    ----------
    balancing : Balancing
        ``D`` (state_scale), ``E`` (output_scale) and the balanced pair.
    time_scale : float
        ``T`` (a power of two; 1 in discrete time).
    A, C : ndarray
        Scaled pair ``T D^-1 A D``, ``E^-1 C D`` (exact).
    """

    balancing: Balancing
    time_scale: float
    A: Array
    C: Array

    def gain_to_original(self, L_s: Array) -> Array:
        """``L = D (L_s / T) E^-1`` for a gain of the scaled pair."""
        return self.balancing.gain_to_original(L_s / self.time_scale)

    def states_in(self, M: Array) -> Array:
        """``D^-1 M``: a matrix acting into the state equation (``G``, ``B_w``)."""
        return M / self.balancing.state_scale[:, None]

    def outputs_in(self, M: Array) -> Array:
        """``E^-1 M``: a matrix acting into the measurement equation (``D_w``)."""
        return M / self.balancing.output_scale[:, None]

    def rescaled(self, s: Array) -> ObserverScaling:
        """The same coordinates with the states further scaled, ``z = diag(s) z'``.

        Parameters
        ----------
        s : ndarray, shape (n,)
            Powers of two, so every map stays exact.

        Returns
        -------
        ObserverScaling
            State scale ``D diag(s)``, the same output and time scales.
        """
        b = self.balancing
        A = (b.A * s[None, :]) / s[:, None]
        C = b.C * s[None, :]
        bal = Balancing(frozen(b.state_scale * s), b.output_scale, frozen(A), frozen(C),
                        spectral_norm(A), spectral_norm(C))
        return ObserverScaling(bal, self.time_scale, frozen(self.time_scale * A),
                               frozen(np.array(C)))


def observer_scaling(A: Array, C: Array, discrete: bool) -> ObserverScaling:
    """Balance the pair and, in continuous time, scale time to ``||A_s||_2 ~ 1``."""
    bal = balance_pair(A, C)
    T = 1.0
    if not discrete:
        T = 1.0 / nearest_power_of_two(bal.norm_A)
    return ObserverScaling(bal, T, frozen(T * bal.A), frozen(np.array(bal.C)))


@dataclass(frozen=True)
class ScaledNoise:
    """Decorrelated, scaled noise data: ``A~``, ``C``, ``B_w``, ``R``, ``R_c``, ``G N R^-1``."""

    A: Array
    C: Array
    Bw: Array
    R: Array
    Rc: Array
    cross: Array


def scaled_noise_data(sc: ObserverScaling, G: Array, Q: Array, R: Array, N: Array | None
                      ) -> ScaledNoise:
    """The noise data in the coordinates ``sc``: decorrelated (``N`` removed), ``B_w B_w' = Q~``."""
    T = sc.time_scale
    e = sc.balancing.output_scale
    Gs = math.sqrt(T) * sc.states_in(G)
    Rs = R / np.outer(e, e) / T
    A, C = sc.A, sc.C
    if N is None:
        Qt, cross = Q, np.zeros((A.shape[0], C.shape[0]))
    else:
        Ns = (N / e[None, :]) / math.sqrt(T)
        RinvNt = np.linalg.solve(Rs, Ns.T)
        Qt = Q - 0.5 * (Ns @ RinvNt + (Ns @ RinvNt).T)
        cross = Gs @ RinvNt.T
        A = A - cross @ C
    w, V = np.linalg.eigh(0.5 * (Qt + Qt.T))
    w = np.where(w > 0.0, w, 0.0)
    Bw = Gs @ (V * np.sqrt(w)[None, :])
    c = 1.0 / nearest_power_of_two(max(float(np.linalg.norm(Bw, 2)) ** 2, float(np.linalg.norm(Rs, 2))))
    Rs = c * Rs
    Rc = np.asarray(np.linalg.cholesky(0.5 * (Rs + Rs.T)), dtype=np.float64)  # float64 in, float64 out
    return ScaledNoise(A, C, math.sqrt(c) * Bw, Rs, Rc, cross)
