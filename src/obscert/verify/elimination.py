"""Exact elimination on integer matrices: reduced row echelon form, rank, nullspace, charpoly.

Fraction-free (Bareiss) Gauss-Jordan elimination keeps every intermediate entry a minor of
the input, so sizes stay polynomially bounded; the characteristic polynomial uses
Berkowitz's division-free algorithm.  Inputs are converted exactly by
:mod:`obscert.verify.rational`; results are :class:`fractions.Fraction` or integers.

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

from fractions import Fraction
from typing import Any

from ..errors import ModelError
from .rational import RationalMatrix, _Ratio, exact_ratios, identity, lcm_scale

__all__ = [
    "rref_exact",
    "rank_exact",
    "nullspace_exact",
    "charpoly_exact",
    "row_integer",
    "nullspace_integer",
    "charpoly_integer",
]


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
