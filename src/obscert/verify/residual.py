"""Lyapunov and Stein residuals of an observer certificate, with rigorous error bounds.

For a gain ``L`` and a symmetric ``P`` the inequality to be verified is ``R > 0`` with

    continuous time:  R = -[(A - L C)' P + P (A - L C) + 2 a P]
    discrete time:    R = rho^2 P - (A - L C)' P (A - L C)

(Boyd, El Ghaoui, Feron, Balakrishnan, "Linear Matrix Inequalities in System and Control
Theory", SIAM 1994, sec. 5.1).  The floating-point functions return ``F = fl(R)`` and an
entrywise bound ``E >= |F - R|`` from the model of :mod:`obscert.verify.floating`; the exact
functions return an integer matrix ``Z`` with ``R = Z * 2**-e`` for some ``e``, computed
from the binary64 data without rounding (FLINT ``fmpz_mat`` products).  ``P`` must be
exactly symmetric (the callers symmetrise it, see :mod:`obscert.verify.inputs`).
"""

from __future__ import annotations

import math

import numpy as np
from flint import fmpz_mat
from numpy.typing import NDArray

from .floating import (
    ETA,
    U,
    abs_matmul_upper,
    add_up,
    matmul_error,
    rounding_error,
    symmetrised,
    up,
)
from .rational import dyadic_scaling, to_fmpz_mat

__all__ = [
    "closed_loop",
    "continuous_residual",
    "discrete_residual",
    "residual_estimate",
    "continuous_residual_exact",
    "discrete_residual_exact",
    "residual_exact_fmpz",
    "exact_residual_and_p",
    "dyadic_object_array",
    "closed_loop_dyadic",
]

Array = NDArray[np.float64]


def closed_loop(A: Array, C: Array, L: Array) -> tuple[Array, Array]:
    """``K = fl(A - fl(L C))`` and ``E_K >= |K - (A - L C)|`` entrywise.

    ``|fl(L C) - L C| <= gamma_p |L||C| + 2 p ETA`` and the subtraction errs by at most
    ``u |K| + ETA``.
    """
    K = A - L @ C
    return K, add_up(matmul_error(np.abs(L), np.abs(C)), rounding_error(K))


def continuous_residual(A: Array, C: Array, P: Array, L: Array, a: float) -> tuple[Array, Array]:
    """``F = fl(R)`` and ``E >= |F - R|`` for ``R = -[(A-LC)'P + P(A-LC) + 2 a P]``.

    With ``A - L C = K + Delta``, ``|Delta| <= E_K`` (:func:`closed_loop`) and
    ``Q = fl(P K)``: ``|P (A - L C) - Q| <= gamma_n |P||K| + |P| E_K + 2 n ETA =: E_Q``;
    then ``T1 = fl(Q + Q')``, ``T2 = fl(2 a P)``, ``F = -fl(T1 + T2)`` add one rounding
    each, so ``E = E_Q + E_Q' + u(|T1| + |T2| + |F|) + 3 ETA``.  ``F`` is exactly
    symmetric because ``fl(q_ij + q_ji) = fl(q_ji + q_ij)``.
    """
    K, EK = closed_loop(A, C, L)
    absP = np.abs(P)
    Q = P @ K
    EQ = add_up(matmul_error(absP, np.abs(K)), abs_matmul_upper(absP, EK))
    T1 = Q + Q.T
    T2 = (2.0 * a) * P
    F = -(T1 + T2)
    E = add_up(EQ, EQ.T, rounding_error(T1), rounding_error(T2), rounding_error(F))
    return F, np.maximum(E, E.T)


def discrete_residual(A: Array, C: Array, P: Array, L: Array, rho: float) -> tuple[Array, Array]:
    """``F = fl(R)`` and ``E >= |F - R|`` for ``R = rho^2 P - (A-LC)' P (A-LC)``.

    With ``A - L C = K + Delta`` (:func:`closed_loop`), ``Q = fl(P K)``, ``V = fl(K' Q)``:
    ``|K'PK - V| <= |K'| E_Q + gamma_n |K'||Q|`` with ``E_Q`` the error of ``Q``, and
    ``|(K+Delta)'P(K+Delta) - K'PK| <= E_K'|P||K| + |K'||P|E_K + E_K'|P|E_K``;
    ``r2 = fl(rho^2)`` and ``T = fl(r2 P)`` err by ``u|T| + (u r2 + ETA)|P| + ETA``; the
    difference and the final symmetrisation (:func:`~obscert.verify.floating.symmetrised`)
    add one rounding each.
    """
    K, EK = closed_loop(A, C, L)
    absP, absK = np.abs(P), np.abs(K)
    Q = P @ K
    EQ = matmul_error(absP, absK)
    V = K.T @ Q
    PK = abs_matmul_upper(absP, absK)
    PEK = abs_matmul_upper(absP, EK)
    EV = add_up(
        abs_matmul_upper(absK.T, EQ), matmul_error(absK.T, np.abs(Q)),
        abs_matmul_upper(EK.T, PK), abs_matmul_upper(absK.T, PEK), abs_matmul_upper(EK.T, PEK),
    )
    r2 = rho * rho
    T = r2 * P
    ET = add_up(rounding_error(T), up(float(add_up(U * r2, ETA)) * absP))
    D = T - V
    ED = add_up(ET, EV, rounding_error(D))
    return symmetrised(D, ED)


def residual_estimate(A: Array, C: Array, P: Array, L: Array, rate: float, discrete: bool
                      ) -> Array:
    """Plain floating-point ``R`` (symmetrised, no error bound): a preconditioner for the
    exact test, never a proof."""
    K = A - L @ C
    if discrete:
        R = (rate * rate) * P - K.T @ P @ K
    else:
        PK = P @ K
        R = -(PK + PK.T + (2.0 * rate) * P)
    return 0.5 * (R + R.T)


# --------------------------------------------------------------------------- exact
_Scaled = tuple[fmpz_mat, int]   # (Z, d): the exact matrix Z / d, d > 0


def _exact(a: Array | float, name: str) -> _Scaled:
    return to_fmpz_mat(np.atleast_2d(np.asarray(a, dtype=float)), name)


def _combine(x: _Scaled, y: _Scaled, sign: int) -> _Scaled:
    """``x + sign * y`` over the least common denominator (a power of two for binary64)."""
    (zx, dx), (zy, dy) = x, y
    d = dx * dy // math.gcd(dx, dy)
    zx = zx if d == dx else zx * (d // dx)
    zy = zy if d == dy else zy * (d // dy)
    return (zx + zy if sign > 0 else zx - zy), d


def _mul(x: _Scaled, y: _Scaled) -> _Scaled:
    return x[0] * y[0], x[1] * y[1]


def _closed_loop_exact(A: Array, C: Array, L: Array) -> _Scaled:
    return _combine(_exact(A, "A"), _mul(_exact(L, "L"), _exact(C, "C")), -1)


def residual_exact_fmpz(A: Array, C: Array, P: Array, L: Array, rate: float,
                        discrete: bool) -> fmpz_mat:
    """Integer ``Z`` (``fmpz_mat``) with ``Z / d = R`` exactly for some ``d > 0``.

    ``R = -[(A-LC)'P + P(A-LC) + 2 a P]`` (continuous, ``rate = a``) or ``rho^2 P -
    (A-LC)' P (A-LC)`` (discrete, ``rate = rho``).  The positive factor ``d`` does not
    change definiteness.
    """
    return exact_residual_and_p(A, C, P, L, rate, discrete)[0]


def exact_residual_and_p(A: Array, C: Array, P: Array, L: Array, rate: float,
                         discrete: bool) -> tuple[fmpz_mat, fmpz_mat]:
    """:func:`residual_exact_fmpz` and the integer matrix of ``P`` (``P`` times a
    positive power of two), converted once."""
    K = _closed_loop_exact(A, C, L)
    Pm = _exact(P, "P")
    r, dr = float(rate).as_integer_ratio()       # exact: rate == r / dr
    if not discrete:
        PK = _mul(Pm, K)
        sym = (PK[0] + PK[0].transpose(), PK[1])
        z, _ = _combine(sym, (Pm[0] * (2 * r), Pm[1] * dr), +1)
        return -z, Pm[0]
    KPK = _mul(_mul((K[0].transpose(), K[1]), Pm), K)
    z, _ = _combine((Pm[0] * (r * r), Pm[1] * dr * dr), KPK, -1)
    return z, Pm[0]


def _object_array(z: fmpz_mat) -> NDArray[np.object_]:
    out = np.empty((z.nrows(), z.ncols()), dtype=object)
    for i, row in enumerate(z.tolist()):
        out[i, :] = [int(x) for x in row]
    return out


def dyadic_object_array(a: Array | float, name: str) -> tuple[NDArray[np.object_], int]:
    """Integer object array ``Z`` and ``e >= 0`` with ``a == Z * 2**-e`` exactly."""
    arr = np.atleast_2d(np.asarray(a, dtype=float))
    z, e = dyadic_scaling(arr, name)
    out = np.empty(arr.shape, dtype=object)
    for i, row in enumerate(z):
        out[i, :] = row
    return out, e


def closed_loop_dyadic(A: Array, C: Array, L: Array) -> tuple[NDArray[np.object_], int]:
    """``(Z, e)`` with ``A - L C = Z * 2**-e`` exactly (FLINT product), as an object array."""
    z, d = _closed_loop_exact(A, C, L)
    return _object_array(z), d.bit_length() - 1


def continuous_residual_exact(A: Array, C: Array, P: Array, L: Array, a: float) -> NDArray[np.object_]:
    """Integer ``Z`` with ``Z * 2**-e = -[(A-LC)'P + P(A-LC) + 2 a P]`` exactly (some ``e``)."""
    return _object_array(residual_exact_fmpz(A, C, P, L, a, False))


def discrete_residual_exact(A: Array, C: Array, P: Array, L: Array, rho: float) -> NDArray[np.object_]:
    """Integer ``Z`` with ``Z * 2**-e = rho^2 P - (A-LC)' P (A-LC)`` exactly (some ``e``)."""
    return _object_array(residual_exact_fmpz(A, C, P, L, rho, True))
