"""Build the exactly scaled pair of :mod:`obscert.verify.scaled_pair` from a model.

Balancing (:func:`obscert.structure.balance.balance_pair`) lives in ``structure/``, above
``verify/``; this module joins the two: it balances, chooses the time scale and hands the
exact rescaling to :func:`obscert.verify.scaled_pair.rescale`.

At a requested decay rate the robust problem is posed for the shifted pair
(:func:`shifted_matrix`): ``(A + a I, C)`` in continuous time (``a``-detectability of
``(A, C)`` is detectability of it), ``(A / rho, C)`` in discrete time.  The shift is one
floating-point operation per entry; :func:`shift_error_bound` bounds what it rounds, in the
balanced coordinates, so that ball statements about the computed shifted pair carry over to
the exact one.
"""

from __future__ import annotations

import math

import numpy as np
from flint import fmpq
from numpy.typing import ArrayLike

from .._arrays import frozen
from ..errors import ModelError
from ..structure.balance import Balancing, balance_pair, nearest_power_of_two
from ..system import as_real_matrix
from ..verify.floating import ETA, U, up
from ..verify.norms import norm2_lower, norm2_upper, spectral_norm
from ..verify.scaled_pair import ScaledPair, rescale

__all__ = ["scaled_pair", "pair_from_scales", "plain_rate", "shifted_matrix", "shift_error_bound"]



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
    return float(up(up(U * frob * (1.0 + 1e-12)) + up(a.shape[0] * ETA * ratio)))


def pair_from_scales(A: ArrayLike, C: ArrayLike, state_scale: ArrayLike,
                     output_scale: ArrayLike, time_scale: float, *, discrete: bool
                     ) -> ScaledPair:
    """The scaled pair for given (stored) scale factors, proven exact by
    :func:`~obscert.verify.scaled_pair.rescale` (which raises ``ModelError`` otherwise)."""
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
    a = as_real_matrix("A", A)
    if a.shape[0] != a.shape[1]:
        raise ModelError(f"matrix A must be square, found shape {a.shape}")
    c = as_real_matrix("C", C, (None, a.shape[0]))
    bal = balancing if balance and balancing is not None else balance_pair(a, c, enabled=balance)
    nu_b = spectral_norm(np.vstack([bal.A, bal.C])) if a.size else 0.0
    tau = 1.0 if discrete else nearest_power_of_two(nu_b)
    a_s, c_s = rescale(a, c, bal.state_scale, bal.output_scale, tau)
    stacked = np.vstack([a_s, c_s])
    return ScaledPair(frozen(a_s), frozen(c_s), frozen(bal.state_scale),
                      frozen(bal.output_scale), tau, bool(discrete), norm2_lower(stacked),
                      norm2_upper(stacked) if upper else math.inf)
