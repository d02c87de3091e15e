"""Exact rational linear algebra on the numbers exactly as given.

Every binary64 number is a dyadic rational ``m * 2**e``; :func:`to_fractions` converts it
without rounding, and a matrix of such numbers becomes an *integer* matrix after
multiplication by a common power of two (:func:`common_denominator`).  The procedures below
work on Python integers with fraction-free (Bareiss) elimination, whose intermediate
entries are minors of the input and therefore stay polynomially bounded in size, and return
:class:`fractions.Fraction` results.  No floating-point operation takes part in a decision.

Rational matrices are plain ``list[list[Fraction]]`` (row-major).  Inputs may be numpy
arrays (integer, float or object dtype holding Fractions) or nested sequences of ``int``,
``float``, :class:`~fractions.Fraction` or :class:`~decimal.Decimal`.

References
----------
E. H. Bareiss, "Sylvester's identity and multistep integer-preserving Gaussian
elimination", Math. Comp. 22 (1968) 565-578.
S. J. Berkowitz, "On computing the determinant in small parallel time using a small number
of processors", Inform. Process. Lett. 18 (1984) 147-150.
G. Nakos, P. Turner, R. Williams, "Fraction-free algorithms for linear and polynomial
equations", ACM SIGSAM Bull. 31 (1997) 11-19 (fraction-free Gauss-Jordan).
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
    "rref_exact",
    "rank_exact",
    "nullspace_exact",
    "charpoly_exact",
    "exact_ratios",
    "lcm_scale",
    "row_integer",
    "nullspace_integer",
    "charpoly_integer",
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


# --------------------------------------------------------------------------- elimination


def row_integer(ratios: list[list[_Ratio]]) -> list[list[int]]:
    """Scale each row by its own common denominator (row space unchanged)."""
    return [lcm_scale([r])[0][0] if r else [] for r in ratios]


def _fraction_free_gauss_jordan(
    a: list[list[int]], ncols: int, *, reduce_above: bool = True
) -> tuple[list[list[int]], list[int], int]:
    """Fraction-free (Bareiss) Gauss-Jordan elimination of an integer matrix, in place.

    Returns ``(a, pivots, d)``: rows ``0..r-1`` of ``a`` equal ``d * R`` with ``R`` the
    reduced row echelon form (every pivot entry equals ``d``; with ``reduce_above=False``
    only the echelon form is produced), ``pivots`` the pivot columns, and the remaining
    rows zero.  Each division is exact because every intermediate entry is a minor of the
    input (Bareiss 1968; Nakos, Turner, Williams 1997).
    """
    m = len(a)
    pivots: list[int] = []
    prev = 1
    r = 0
    for c in range(ncols):
        if r == m:
            break
        piv = next((i for i in range(r, m) if a[i][c] != 0), None)
        if piv is None:
            continue
        a[r], a[piv] = a[piv], a[r]
        rowr = a[r]
        p = rowr[c]
        for i in range(0 if reduce_above else r + 1, m):
            if i == r:
                continue
            rowi = a[i]
            f = rowi[c]
            lo = 0 if i < r else c
            rowi[lo:] = [(p * x - f * y) // prev for x, y in zip(rowi[lo:], rowr[lo:])]
        prev = p
        pivots.append(c)
        r += 1
    return a, pivots, prev


def _rows_for_elimination(m: Any, name: str) -> tuple[list[list[int]], int]:
    ratios, _, cols = exact_ratios(m, name)
    return row_integer(ratios), cols


def rref_exact(m: Any, name: str = "matrix") -> tuple[RationalMatrix, tuple[int, ...]]:
    """Reduced row echelon form (nonzero rows only) and the pivot columns, exactly."""
    z, cols = _rows_for_elimination(m, name)
    a, pivots, d = _fraction_free_gauss_jordan(z, cols)
    return [[Fraction(x, d) for x in a[i]] for i in range(len(pivots))], tuple(pivots)


def rank_exact(m: Any, name: str = "matrix") -> int:
    """Exact rank (fraction-free echelon form of the row-scaled integer matrix)."""
    z, cols = _rows_for_elimination(m, name)
    return len(_fraction_free_gauss_jordan(z, cols, reduce_above=False)[1])


def nullspace_integer(z: list[list[int]], ncols: int) -> tuple[list[list[int]], int, list[int]]:
    """Integer kernel basis of an integer matrix: ``(Nz, d, free)`` with ``ker = span(Nz / d)``.

    ``Nz`` is ``ncols x k`` (columns are basis vectors), ``Nz[free[i], j] = d * delta_ij``
    and the pivot coordinates are read from ``d * rref``; so ``Nz / d`` is the reduced
    kernel basis.  ``z`` is not modified.
    """
    a, pivots, d = _fraction_free_gauss_jordan([r[:] for r in z], ncols)
    pivset = set(pivots)
    free = [c for c in range(ncols) if c not in pivset]
    nz = [[0] * len(free) for _ in range(ncols)]
    for j, f in enumerate(free):
        nz[f][j] = d
        for i, c in enumerate(pivots):
            nz[c][j] = -a[i][f]
    if d < 0:
        nz = [[-x for x in r] for r in nz]
        d = -d
    return nz, d, free


def nullspace_exact(m: Any, name: str = "matrix") -> RationalMatrix:
    """Rational basis of ``ker m`` as the columns of an ``n x k`` matrix.

    The basis is the reduced one: on the free (non-pivot) coordinates it is the identity,
    on the pivot coordinates it is minus the corresponding RREF column.  ``k = 0`` gives
    ``n`` empty rows.
    """
    z, cols = _rows_for_elimination(m, name)
    nz, d, _ = nullspace_integer(z, cols)
    return [[Fraction(x, d) for x in r] for r in nz]


# --------------------------------------------------------------------------- charpoly


def charpoly_integer(z: list[list[int]]) -> list[int]:
    """Characteristic polynomial ``det(x I - z)`` of an integer matrix, highest first.

    Division-free (Berkowitz 1984): with ``z = [[a, R], [C, Z1]]`` (``Z1`` trailing),
    ``chi_z = T chi_Z1`` where ``T`` is lower-triangular Toeplitz with first column
    ``(1, -a, -R C, -R Z1 C, ..., -R Z1**(s-1) C)``.  ``O(n**4)`` integer operations.
    """
    n = len(z)
    if n == 0:
        return [1]
    poly = [1, -z[n - 1][n - 1]]
    for k in range(n - 2, -1, -1):
        s = n - 1 - k
        row_r = z[k][k + 1 :]
        col = [z[i][k] for i in range(k + 1, n)]
        sub = [z[i][k + 1 :] for i in range(k + 1, n)]
        t = [1, -z[k][k]]
        vec = col
        for j in range(s):
            t.append(-sum(x * y for x, y in zip(row_r, vec)))
            if j < s - 1:
                vec = [sum(x * y for x, y in zip(r, vec)) for r in sub]
        poly = [sum(t[i - j] * poly[j] for j in range(max(0, i - s - 1), min(i, s) + 1))
                for i in range(s + 2)]
    return poly


def charpoly_exact(m: Any, name: str = "matrix") -> list[Fraction]:
    """Characteristic polynomial ``det(x I - m)`` exactly, monic, coefficients highest first.

    ``m = Z / d`` with ``Z`` integer gives ``c_j(m) = c_j(Z) / d**j``, and ``c(Z)`` comes
    from the division-free Berkowitz algorithm.

    Raises
    ------
    ModelError
        If ``m`` is not square or has a bad entry.
    """
    ratios, rows, cols = exact_ratios(m, name)
    if rows != cols:
        raise ModelError(f"matrix {name} must be square, found shape ({rows}, {cols})")
    z, d = lcm_scale(ratios)
    return [Fraction(c, d**j) for j, c in enumerate(charpoly_integer(z))]
