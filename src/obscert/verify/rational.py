"""Exact rational linear algebra on the numbers exactly as given.

Every binary64 number is a dyadic rational ``m * 2**e``; :func:`to_fractions` converts it
without rounding, and a matrix of such numbers becomes an *integer* matrix after
multiplication by a common power of two (:func:`common_denominator`).  The procedures here
and in :mod:`obscert.verify.elimination` work on Python integers (fraction-free, Bareiss),
whose intermediate entries stay polynomially bounded in size, and return
:class:`fractions.Fraction` results.  No floating-point operation takes part in a decision.

Rational matrices are plain ``list[list[Fraction]]`` (row-major).  Inputs may be numpy
arrays (integer, float or object dtype holding Fractions) or nested sequences of ``int``,
``float``, :class:`~fractions.Fraction` or :class:`~decimal.Decimal`.

References
----------
E. H. Bareiss, "Sylvester's identity and multistep integer-preserving Gaussian
elimination", Math. Comp. 22 (1968) 565-578.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from decimal import Decimal
from fractions import Fraction
from numbers import Integral, Rational
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ModelError

__all__ = [
    "RationalMatrix",
    "to_fractions",
    "common_denominator",
    "dyadic_scaling",
    "to_float_array",
    "transpose",
    "mat_add",
    "mat_sub",
    "mat_mul",
    "mat_scale",
    "identity",
    "is_zero_matrix",
    "is_positive_definite_exact",
    "is_negative_definite_exact",
    "exact_ratios",
    "lcm_scale",
]

RationalMatrix = list[list[Fraction]]

_Ratio = tuple[int, int]


# --------------------------------------------------------------------------- conversion


def _ratio(x: Any, name: str, index: tuple[int, int]) -> _Ratio:
    """Exact ``(numerator, denominator > 0)`` of one scalar entry, or ModelError."""
    if isinstance(x, (bool, np.bool_)):
        raise ModelError(f"matrix {name} must be numeric, found boolean {x!r} at index {index}")
    if isinstance(x, (Integral, np.integer)):
        return int(x), 1
    if isinstance(x, (float, np.floating)):
        value = float(x)  # exact for float16/32/64
        if not math.isfinite(value):
            raise ModelError(f"matrix {name} must be finite, found {value!r} at index {index}")
        return value.as_integer_ratio()
    if isinstance(x, Rational):
        return int(x.numerator), int(x.denominator)
    if isinstance(x, Decimal):
        if not x.is_finite():
            raise ModelError(f"matrix {name} must be finite, found {x!r} at index {index}")
        return x.as_integer_ratio()
    raise ModelError(
        f"matrix {name} must hold real int/float/Fraction entries, found "
        f"{type(x).__name__} {x!r} at index {index}"
    )


def _shape_rows(a: Any, name: str) -> tuple[list[list[Any]], int, int]:
    """Rows of a 2-D input as Python lists, with ``(rows, cols)``; ModelError otherwise."""
    if isinstance(a, np.ndarray):
        if a.ndim != 2:
            raise ModelError(
                f"matrix {name} must be 2-D, found {a.ndim}-D array of shape {a.shape}"
            )
        if a.dtype.kind not in "iufO":
            raise ModelError(f"matrix {name} must be real numeric, found dtype {a.dtype}")
        return a.tolist(), int(a.shape[0]), int(a.shape[1])
    if isinstance(a, (str, bytes)) or not isinstance(a, Sequence):
        raise ModelError(
            f"matrix {name} must be a 2-D array or a sequence of rows, found {type(a).__name__}"
        )
    rows: list[list[Any]] = []
    for i, row in enumerate(a):
        if isinstance(row, (str, bytes)) or not isinstance(row, (Sequence, np.ndarray)):
            raise ModelError(
                f"matrix {name} must be 2-D: row {i} is {type(row).__name__}, not a sequence"
            )
        rows.append(list(row))
    ncols = len(rows[0]) if rows else 0
    for i, row in enumerate(rows):
        if len(row) != ncols:
            raise ModelError(
                f"matrix {name} must be rectangular: row 0 has {ncols} entries, "
                f"row {i} has {len(row)}"
            )
    return rows, len(rows), ncols


def exact_ratios(a: Any, name: str) -> tuple[list[list[_Ratio]], int, int]:
    """Exact ``(numerator, denominator)`` pairs and the shape; see :func:`to_fractions`."""
    rows, m, n = _shape_rows(a, name)
    return [[_ratio(x, name, (i, j)) for j, x in enumerate(r)] for i, r in enumerate(rows)], m, n


def content_free(v: list[int]) -> list[int]:
    """Divide an integer vector by the gcd of its entries (its content)."""
    g = math.gcd(*v)
    return [x // g for x in v] if g > 1 else v


def to_fractions(a: Any, name: str = "matrix") -> RationalMatrix:
    """Convert a 2-D real matrix to Fractions, exactly (binary64 entries are dyadic).

    Raises
    ------
    ModelError
        For non-2-D or ragged input, non-numeric, complex, boolean, NaN or infinite entries.
    """
    ratios, _, _ = exact_ratios(a, name)
    return [[Fraction(p, q) for p, q in r] for r in ratios]


def lcm_scale(ratios: list[list[_Ratio]]) -> tuple[list[list[int]], int]:
    """``(Z, d)`` with ``Z / d`` the matrix of ratios and ``d`` the lcm of the denominators."""
    den = 1
    for r in ratios:
        for _, q in r:
            if den % q:
                den = den * q // math.gcd(den, q)
    return [[p * (den // q) for p, q in r] for r in ratios], den


def common_denominator(a: Any, name: str = "matrix") -> tuple[list[list[int]], int]:
    """Integer matrix ``Z`` and the least ``d > 0`` with ``a == Z / d`` exactly.

    For binary64 data ``d`` is a power of two (see :func:`dyadic_scaling`).
    """
    ratios, _, _ = exact_ratios(a, name)
    return lcm_scale(ratios)


def dyadic_scaling(a: Any, name: str = "matrix") -> tuple[list[list[int]], int]:
    """Integer matrix ``Z`` and the least ``e >= 0`` with ``a == Z * 2**-e`` exactly.

    Raises
    ------
    ModelError
        If an entry is not a dyadic rational (e.g. the Fraction 1/3).
    """
    z, den = common_denominator(a, name)
    if den & (den - 1):
        raise ModelError(f"matrix {name} has a non-dyadic entry (common denominator {den})")
    return z, den.bit_length() - 1


def to_float_array(m: Sequence[Sequence[Any]], ncols: int | None = None) -> NDArray[np.float64]:
    """Nearest binary64 array of a rational matrix (``float(Fraction)`` rounds correctly)."""
    rows = [[float(x) for x in r] for r in m]
    cols = ncols if ncols is not None else (len(rows[0]) if rows else 0)
    return np.array(rows, dtype=float).reshape(len(rows), cols)


# --------------------------------------------------------------------------- arithmetic


def transpose(m: RationalMatrix, ncols: int | None = None) -> RationalMatrix:
    """Transpose; ``ncols`` gives the column count of a matrix with no rows."""
    cols = ncols if ncols is not None else (len(m[0]) if m else 0)
    return [[m[i][j] for i in range(len(m))] for j in range(cols)]


def _check_same(a: RationalMatrix, b: RationalMatrix, what: str) -> None:
    if len(a) != len(b) or any(len(x) != len(y) for x, y in zip(a, b)):
        raise ModelError(f"{what}: shapes differ")


def mat_add(a: RationalMatrix, b: RationalMatrix) -> RationalMatrix:
    """Entrywise ``a + b``."""
    _check_same(a, b, "mat_add")
    return [[x + y for x, y in zip(ra, rb)] for ra, rb in zip(a, b)]


def mat_sub(a: RationalMatrix, b: RationalMatrix) -> RationalMatrix:
    """Entrywise ``a - b``."""
    _check_same(a, b, "mat_sub")
    return [[x - y for x, y in zip(ra, rb)] for ra, rb in zip(a, b)]


def mat_scale(c: Fraction | int, a: RationalMatrix) -> RationalMatrix:
    """``c * a``."""
    return [[c * x for x in r] for r in a]


def mat_mul(a: RationalMatrix, b: RationalMatrix, ncols: int | None = None) -> RationalMatrix:
    """Exact product ``a @ b``; ``ncols`` is the column count of ``b`` when ``b`` has no rows."""
    inner = len(b)
    if any(len(r) != inner for r in a):
        raise ModelError(f"mat_mul: inner dimensions differ (b has {inner} rows)")
    bt = transpose(b, ncols)
    return [[sum((x * y for x, y in zip(r, c)), Fraction(0)) for c in bt] for r in a]


def identity(n: int) -> RationalMatrix:
    """The ``n x n`` identity with Fraction entries."""
    return [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]


def is_zero_matrix(a: Sequence[Sequence[Any]]) -> bool:
    """Whether every entry is exactly zero."""
    return all(x == 0 for r in a for x in r)


# --------------------------------------------------------------------------- definiteness


def _symmetric_integer(m: Any, name: str) -> list[list[int]]:
    ratios, rows, cols = exact_ratios(m, name)
    if rows != cols:
        raise ModelError(f"matrix {name} must be square, found shape ({rows}, {cols})")
    z, _ = lcm_scale(ratios)
    for i in range(rows):
        for j in range(i + 1, rows):
            if z[i][j] != z[j][i]:
                raise ModelError(
                    f"matrix {name} must be exactly symmetric: entries ({i}, {j}) and ({j}, {i}) "
                    f"differ ({Fraction(*ratios[i][j])} vs {Fraction(*ratios[j][i])})"
                )
    return z


def _integer_pd(z: list[list[int]]) -> bool:
    """Sylvester's criterion by symmetric Bareiss elimination (upper triangle only).

    After step ``k`` the active entry ``a[k][k]`` is the leading principal minor of order
    ``k + 1`` (Bareiss 1968, eq. 2.5), so the first non-positive pivot decides.
    """
    n = len(z)
    a = [row[:] for row in z]
    prev = 1
    for k in range(n):
        p = a[k][k]
        if p <= 0:
            return False
        rowk = a[k]
        for i in range(k + 1, n):
            f = rowk[i]  # equals a[i][k] by symmetry of the active block
            rowi = a[i]
            rowi[i:] = [(p * x - f * y) // prev for x, y in zip(rowi[i:], rowk[i:])]
        prev = p
    return True


def is_positive_definite_exact(m: Any, name: str = "M") -> bool:
    """Decide ``m > 0`` exactly for a symmetric real matrix given as floats or rationals.

    The entries are taken exactly (no rounding), scaled by their common denominator to an
    integer matrix, and all leading principal minors are tested for positivity (Sylvester's
    criterion) via fraction-free symmetric elimination.  The empty ``0 x 0`` matrix is
    positive definite (vacuously).  Cost ``~n**3 / 6`` integer operations.

    Raises
    ------
    ModelError
        If ``m`` is not square, not exactly symmetric, or has a non-finite or non-real entry.
    """
    return _integer_pd(_symmetric_integer(m, name))


def is_negative_definite_exact(m: Any, name: str = "M") -> bool:
    """Decide ``m < 0`` exactly (i.e. ``-m > 0``); see :func:`is_positive_definite_exact`."""
    z = _symmetric_integer(m, name)
    return _integer_pd([[-x for x in r] for r in z])
