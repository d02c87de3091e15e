"""The exactly scaled (balanced, at a rate shifted) pair on which the distance is measured.

**The scaled pair.**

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

**Building it from a model.**  :func:`scaled_pair` balances
(:func:`obscert.structure.balance.balance_pair`), chooses the time scale and hands the exact
rescaling to :func:`rescale`.

At a requested decay rate the robust problem is posed for the shifted pair
(:func:`shifted_matrix`): ``(A + a I, C)`` in continuous time (``a``-detectability of
``(A, C)`` is detectability of it), ``(A / rho, C)`` in discrete time.  The shift is one
floating-point operation per entry; :func:`shift_error_bound` bounds what it rounds, in the
balanced coordinates, so that ball statements about the computed shifted pair carry over to
the exact one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from flint import fmpq
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen
from ..errors import ModelError
from ..structure.balance import Balancing, balance_pair, nearest_power_of_two
from ..system import as_real_matrix, as_square_matrix
from ..verify.floating import ETA, U, up
from ..verify.norms import norm2_lower, norm2_upper, spectral_norm

__all__ = [
    "ScaledPair", "rescale", "scaled_pair", "pair_from_scales", "plain_rate", "shifted_matrix",
    "shift_error_bound", "check_bound_pair", "check_search_budget",
]


Array = NDArray[np.float64]

BOUND_SLACK = 1e-12
"""A rounded-up bound is enlarged by this relative amount more: room for the rounding of the
few operations that combine it (far above the unit roundoff, far below any decision)."""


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
    a = as_square_matrix("A", A)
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


def _exact(x: float) -> fmpq:
    """The binary64 number ``x`` as an exact rational."""
    return fmpq(*float(x).as_integer_ratio())

def plain_rate(rate: float, discrete: bool) -> bool:
    """Whether ``rate`` is plain detectability (``a = 0``, ``rho = 1``): no shift."""
    return rate == (1.0 if discrete else 0.0)


def shifted_matrix(A: ArrayLike, rate: float, discrete: bool) -> np.ndarray:
    """``fl(A + a I)`` (continuous, ``rate = a``) or ``fl(A / rho)`` (discrete, ``rate = rho``).

    ``(A, C)`` admits a gain with every eigenvalue of ``A - L C`` in ``Re < -a`` (``|.| < rho``)
    iff the shifted pair is detectable; its gain is the same ``L`` (continuous) or ``L / rho``
    (discrete).  At the plain rate ``A`` itself is returned.
    """
    a = np.array(A, dtype=float)
    if plain_rate(rate, discrete):
        return a
    if discrete:
        return a / float(rate)
    idx = np.arange(a.shape[0])
    a[idx, idx] = a[idx, idx] + float(rate)
    return a


def shift_error_bound(A: ArrayLike, shifted: ArrayLike, rate: float, pair: ScaledPair) -> float:
    """Upper bound of ``||S_b - fl(S)_b||_2`` in balanced coordinates (``S`` the exact shifted
    matrix, ``_b`` the balancing ``D^-1 . D`` of ``pair``); 0 at the plain rate.

    Continuous time: only the diagonal is rounded, and a diagonal error is unchanged by the
    similarity, so the bound is ``max_i |fl(A_ii + a) - (A_ii + a)|``, computed exactly.
    Discrete time: ``|fl(x / rho) - x / rho| <= u |fl(x / rho)| + ETA`` entrywise, which the
    balancing scales to ``u |fl(S)_b| + ETA d_j / d_i``; its Frobenius norm bounds the 2-norm.
    """
    if plain_rate(rate, pair.discrete):
        return 0.0
    a, s = np.asarray(A, dtype=float), np.asarray(shifted, dtype=float)
    if not pair.discrete:
        r = _exact(rate)
        err = max((abs(_exact(s[i, i]) - _exact(a[i, i]) - r)
                   for i in range(a.shape[0])), default=fmpq(0))
        return float(up(float(err))) if err else 0.0
    d = np.asarray(pair.state_scale, dtype=float)
    frob = float(up(math.sqrt(float(up(np.sum(np.asarray(pair.A) ** 2))))))
    ratio = float(np.max(d) / np.min(d))
    return float(up(up(U * frob * (1.0 + BOUND_SLACK)) + up(a.shape[0] * ETA * ratio)))


def pair_from_scales(A: ArrayLike, C: ArrayLike, state_scale: ArrayLike,
                     output_scale: ArrayLike, time_scale: float, *, discrete: bool
                     ) -> ScaledPair:
    """The scaled pair for given (stored) scale factors, proven exact by
    :func:`~obscert.distance.pair.rescale` (which raises ``ModelError`` otherwise)."""
    a_s, c_s = rescale(A, C, state_scale, output_scale, time_scale)
    stacked = np.vstack([a_s, c_s])
    return ScaledPair(frozen(a_s), frozen(c_s), frozen(np.asarray(state_scale, dtype=float)),
                      frozen(np.asarray(output_scale, dtype=float)), float(time_scale),
                      bool(discrete), norm2_lower(stacked), norm2_upper(stacked))

def scaled_pair(A: ArrayLike, C: ArrayLike, *, discrete: bool, balance: bool = True,
                balancing: Balancing | None = None, upper: bool = True) -> ScaledPair:
    """Balance ``(A, C)`` and, in continuous time, scale time by the power of two nearest
    ``||[A_b; C_b]||_2``; see the module docstring.

    Parameters
    ----------
    A, C : array_like
    discrete : bool
        Discrete time keeps ``tau = 1``.
    balance : bool
        ``False`` uses ``D = I``, ``E = I`` (comparison and tests).
    balancing : Balancing, optional
        ``balance_pair(A, C)`` of exactly these matrices when the caller has it (the
        structure step's at the plain rate); used with ``balance=True`` only.
    upper : bool
        ``False`` skips the proven upper bound of ``||[A_s; C_s]||_2`` for a caller that
        does not use it: ``norm_upper`` is then ``inf`` (still an upper bound).
    """
    a = as_square_matrix("A", A)
    c = as_real_matrix("C", C, (None, a.shape[0]))
    bal = balancing if balance and balancing is not None else balance_pair(a, c, enabled=balance)
    nu_b = spectral_norm(np.vstack([bal.A, bal.C])) if a.size else 0.0
    tau = 1.0 if discrete else nearest_power_of_two(nu_b)
    a_s, c_s = rescale(a, c, bal.state_scale, bal.output_scale, tau)
    stacked = np.vstack([a_s, c_s])
    return ScaledPair(frozen(a_s), frozen(c_s), frozen(bal.state_scale),
                      frozen(bal.output_scale), tau, bool(discrete), norm2_lower(stacked),
                      norm2_upper(stacked) if upper else math.inf)


def check_bound_pair(pair: ScaledPair, upper_abs: float, bound: str) -> None:
    """The pair and upper bound a global lower bound of the distance starts from (the
    covering, the level sets): a :class:`ScaledPair` with at least one state and a finite
    nonnegative ``upper_abs``; ``bound`` names the bound in the message.

    Raises
    ------
    ModelError
        Naming the argument and what was expected.
    """
    if not isinstance(pair, ScaledPair):
        raise ModelError(f"pair must be a ScaledPair, found {type(pair).__name__}")
    if np.asarray(pair.A).shape[0] == 0:
        raise ModelError(f"matrix A must have at least one state for {bound}")
    if isinstance(upper_abs, bool) or not isinstance(upper_abs, (int, float)) \
            or not (math.isfinite(upper_abs) and upper_abs >= 0):
        raise ModelError(f"upper_abs must be a finite nonnegative upper bound, found {upper_abs!r}")


def check_search_budget(target_ratio: float, max_evaluations: int) -> None:
    """The target and budget of a global lower bound's search: ``0 < target_ratio < 1`` and
    a positive integer ``max_evaluations``.

    Raises
    ------
    ModelError
        Naming the argument and what was expected.
    """
    if isinstance(target_ratio, bool) or not isinstance(target_ratio, (int, float)) \
            or not 0.0 < target_ratio < 1.0:
        raise ModelError(f"target_ratio must be a number in (0, 1), found {target_ratio!r}")
    if isinstance(max_evaluations, bool) or not isinstance(max_evaluations, (int, np.integer)) \
            or max_evaluations < 1:
        raise ModelError(f"max_evaluations must be a positive integer, found {max_evaluations!r}")
