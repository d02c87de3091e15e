"""Rigorous floating-point bounds: directed rounding steps and rounding-error enclosures.

Arithmetic model (IEEE 754 binary64, rounding to nearest, the NumPy/LAPACK default): for
every operation ``fl(x op y) = (x op y)(1 + delta) + eta`` with ``|delta| <= u = 2**-53``
and an absolute underflow term ``|eta| <= ETA``.  ``ETA = 2**-1000`` is far above the
gradual-underflow error ``2**-1075`` and even above ``2**-1022`` (flush-to-zero), so the
bounds hold whatever the BLAS does with subnormals.  A dot product of length ``k``
computed in any order, with or without fused multiply-add, then satisfies
``|fl(x' y) - x' y| <= gamma_k |x|' |y| + 2 k ETA`` with ``gamma_k = k u / (1 - k u)``
(Higham, "Accuracy and Stability of Numerical Algorithms", 2nd ed., SIAM 2002, Lemma 3.1
and eq. 3.5).  Bounds are themselves computed in floating point; every step that must not
underestimate is followed by :func:`up` (the next float towards +inf), which is enough
because a round-to-nearest result is within half an ulp of the exact value.

Proofs of positive definiteness and norm bounds built on these enclosures are in
:mod:`obscert.verify.definiteness`.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ModelError

__all__ = [
    "U",
    "ETA",
    "gamma",
    "up",
    "down",
    "add_up",
    "abs_matmul_upper",
    "sum_squares_upper",
    "entry_squares_upper",
    "matmul_error",
    "rounding_error",
    "symmetrised",
]

Array = NDArray[np.float64]

U = 2.0**-53
ETA = 2.0**-1000


# --------------------------------------------------------------------------- directed steps
def up(x: ArrayLike) -> Array:
    """Next float towards +inf (elementwise): an upper bound of one rounded operation.

    A scalar (``float``, ``numpy.float64``) takes :func:`math.nextafter`, the same IEEE
    operation without the ufunc's overhead, returned as ``numpy.float64`` as the ufunc does.
    """
    if type(x) is float or type(x) is np.float64:
        return np.float64(math.nextafter(x, math.inf))  # type: ignore[return-value]
    return np.nextafter(x, np.inf)


def down(x: ArrayLike) -> Array:
    """Next float towards -inf (elementwise): a lower bound of one rounded operation."""
    if type(x) is float or type(x) is np.float64:
        return np.float64(math.nextafter(x, -math.inf))  # type: ignore[return-value]
    return np.nextafter(x, -np.inf)


def fraction_up(num: int, den: int) -> float:
    """A float ``>= num / den`` (``den > 0``; Python's ``int / int`` rounds to nearest)."""
    return float(up(num / den))


@functools.lru_cache(maxsize=256)
def gamma(k: int) -> float:
    """A float ``>= gamma_k = k u / (1 - k u)`` (Higham 2002, eq. 3.8)."""
    if k * U >= 0.25:
        raise ModelError(f"dimension {k} is too large for the rounding-error bounds (k u >= 1/4)")
    return fraction_up(k, 2**53 - k)


@functools.lru_cache(maxsize=256)
def recip_one_minus_gamma_up(k: int) -> float:
    """A float ``>= 1 / (1 - gamma_k) = (1 - k u) / (1 - 2 k u)``."""
    return fraction_up(2**53 - k, 2**53 - 2 * k)


def add_up(*terms: ArrayLike) -> Array:
    """Upper bound of the exact sum of nonnegative terms (elementwise)."""
    first = terms[0]
    if (type(first) is float or type(first) is np.float64) and all(
            type(t) is float or type(t) is np.float64 for t in terms):
        # scalars: the same additions and steps in Python floats (no array round trips)
        acc = float(first)
        for t in terms[1:]:
            acc = math.nextafter(acc + float(t), math.inf)  # type: ignore[arg-type]
        return np.asarray(acc, dtype=float)
    total = np.asarray(first, dtype=float)
    for t in terms[1:]:
        if not (type(t) is float or type(t) is np.float64
                or (type(t) is np.ndarray and t.dtype == np.float64)):
            t = np.asarray(t, dtype=float)
        total = total + t                 # a new array (never the caller's)
        if type(total) is np.ndarray and total.ndim:
            np.nextafter(total, np.inf, out=total)
        else:
            total = np.nextafter(total, np.inf)
    return np.asarray(total, dtype=float)


def abs_matmul_upper(X: Array, Y: Array) -> Array:
    """Entrywise upper bound of the exact product ``X Y`` of nonnegative matrices.

    ``fl(X Y) >= (1 - gamma_k) X Y - 2 k ETA``, hence ``X Y <= (fl(X Y) + 2 k ETA) /
    (1 - gamma_k)``.
    """
    k = X.shape[-1]
    if k == 0:
        return np.zeros(X.shape[:-1] + Y.shape[1:])
    Z = X @ Y
    return up(add_up(Z, 2 * k * ETA) * recip_one_minus_gamma_up(k))


def sum_squares_upper(x: Array) -> float:
    """Upper bound of the exact ``x^T x`` of a nonnegative vector, as a Python float.

    The bound of :func:`abs_matmul_upper` for the ``1 x k`` by ``k x 1`` product, the same
    operations in the same order (hence the same bits), in scalar arithmetic: for a short
    vector the array round trips cost more than the product.
    """
    k = x.size
    if k == 0:
        return 0.0
    z = float((x[None, :] @ x[:, None])[0, 0])
    return math.nextafter(math.nextafter(z + 2 * k * ETA, math.inf) * recip_one_minus_gamma_up(k),
                          math.inf)


def entry_squares_upper(X: Array) -> float:
    """Upper bound of the exact sum of squares of all entries of a real array, as a float.

    The same bits as ``sum_squares_upper(np.abs(X).ravel())`` without the copy of ``|X|``:
    ``x_i * x_i`` and ``|x_i| * |x_i|`` are the same exact product, hence the same rounded
    dot product (in the same order, with or without fused multiply-add), and the bound
    ``(fl(x^T x) + 2 k ETA) / (1 - gamma_k)`` of :func:`sum_squares_upper` follows with the
    same operations.  An empty array gives 0; a nonempty one a positive bound.
    """
    v = X.ravel()
    k = v.size
    if k == 0:
        return 0.0
    z = float(v @ v)
    return math.nextafter(math.nextafter(z + 2 * k * ETA, math.inf) * recip_one_minus_gamma_up(k),
                          math.inf)


def matmul_error(absX: Array, absY: Array, bound: Array | None = None) -> Array:
    """Upper bound of ``|fl(X Y) - X Y|`` from ``|X|``, ``|Y|``: ``gamma_k |X||Y| + 2 k ETA``.

    ``bound`` may pass a precomputed ``abs_matmul_upper(absX, absY)``.
    """
    k = absX.shape[-1]
    if bound is None:
        bound = abs_matmul_upper(absX, absY)
    return add_up(up(gamma(k) * bound), 2 * k * ETA)


def rounding_error(Z: ArrayLike) -> Array:
    """Upper bound of the error of one elementwise operation whose result is ``Z``.

    ``|fl(x) - x| <= u |fl(x)| + ETA`` (Higham 2002, eq. 2.5).
    """
    return add_up(U * np.abs(np.asarray(Z, dtype=float)), ETA)


def symmetrised(F: Array, E: Array) -> tuple[Array, Array]:
    """Symmetric part of a computed ``F`` with ``|F - R| <= E`` for a symmetric exact ``R``.

    Returns ``(F_s, E_s)`` with ``F_s = fl((F + F') / 2)`` exactly symmetric and
    ``|F_s - R| <= E_s``.
    """
    Fs = 0.5 * (F + F.T)
    Es = add_up(up(0.5 * add_up(E, E.T)), rounding_error(Fs), ETA)
    return Fs, np.maximum(Es, Es.T)
