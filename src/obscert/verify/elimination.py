"""Exact elimination: reduced row echelon form, rank, kernel, characteristic polynomial.

Thin, exactly specified wrappers around FLINT (``fmpq_mat.rref``, ``fmpz_mat.rank``,
``fmpz_mat.charpoly``; W. Hart et al., *FLINT: Fast Library for Number Theory*), which
eliminate fraction-free or multimodularly, so entry sizes stay polynomially bounded.
Inputs are converted exactly by :mod:`obscert.verify.rational`; results are ``fmpq``
(``list[list[fmpq]]`` matrices, coefficient lists) or Python integers.

The kernel basis is the *reduced* one: identity on the free (non-pivot) coordinates,
minus the corresponding RREF column on the pivot coordinates, so it is unique.

References
----------
E. H. Bareiss, "Sylvester's identity and multistep integer-preserving Gaussian
elimination", Math. Comp. 22 (1968) 565-578.
"""

from __future__ import annotations

from typing import Any

from flint import fmpq, fmpq_mat

from ..errors import ModelError
from .rational import RationalMatrix, to_fmpq_mat, to_fmpz_mat

__all__ = [
    "rref_exact",
    "rank_exact",
    "nullspace_exact",
    "charpoly_exact",
    "rref_fmpq",
    "kernel_fmpq",
]


# --------------------------------------------------------------------------- elimination




def rref_fmpq(q: fmpq_mat) -> tuple[fmpq_mat, tuple[int, ...]]:
    """Nonzero rows of the reduced row echelon form of ``q`` and its pivot columns."""
    m, n = q.nrows(), q.ncols()
    if m == 0 or n == 0:
        return fmpq_mat(0, n), ()
    r, rank = q.rref()
    pivots: list[int] = []
    for i in range(rank):
        pivots.append(next(j for j in range(pivots[-1] + 1 if pivots else 0, n) if r[i, j] != 0))
    # the first ``rank`` rows, from the row-major entries in one list
    return fmpq_mat(rank, n, r.entries()[: rank * n]) if rank else \
        fmpq_mat(0, n), tuple(pivots)


def kernel_fmpq(r: fmpq_mat, pivots: tuple[int, ...], n: int) -> tuple[fmpq_mat, list[int]]:
    """Reduced kernel basis ``N`` (``n x (n - rank)``) of a matrix with RREF ``r``, and the
    free columns: ``N[free] = I``, ``N[pivots] = -r[:, free]``."""
    pivset = set(pivots)
    free = [c for c in range(n) if c not in pivset]
    k = len(free)
    if k == 0:
        return fmpq_mat(n, 0), free
    rows: list[list[Any]] = [[0] * k for _ in range(n)]
    for j, f in enumerate(free):
        rows[f][j] = 1
        for i, c in enumerate(pivots):
            rows[c][j] = -r[i, f]
    return fmpq_mat(rows), free


def _lists(q: fmpq_mat, ncols: int) -> RationalMatrix:
    if q.ncols() == 0:
        return [[] for _ in range(q.nrows())]
    return [list(x) for x in q.tolist()] if q.nrows() else []


def rref_exact(m: Any, name: str = "matrix") -> tuple[RationalMatrix, tuple[int, ...]]:
    """Reduced row echelon form (nonzero rows only) and the pivot columns, exactly."""
    q = to_fmpq_mat(m, name)
    r, pivots = rref_fmpq(q)
    return _lists(r, q.ncols()), pivots


def rank_exact(m: Any, name: str = "matrix") -> int:
    """Exact rank (FLINT's fraction-free rank of the integer-scaled matrix)."""
    z, _ = to_fmpz_mat(m, name)
    if z.nrows() == 0 or z.ncols() == 0:
        return 0
    return int(z.rank())




def nullspace_exact(m: Any, name: str = "matrix") -> RationalMatrix:
    """Rational basis of ``ker m`` as the columns of an ``n x k`` matrix (the reduced basis).

    ``k = 0`` gives ``n`` empty rows.
    """
    q = to_fmpq_mat(m, name)
    r, pivots = rref_fmpq(q)
    nq, _ = kernel_fmpq(r, pivots, q.ncols())
    return _lists(nq, nq.ncols())


# --------------------------------------------------------------------------- charpoly




def charpoly_exact(m: Any, name: str = "matrix") -> list[fmpq]:
    """Characteristic polynomial ``det(x I - m)`` exactly, monic, coefficients highest first.

    ``m = Z / d`` with ``Z`` integer gives ``c_j(m) = c_j(Z) / d**j``; ``c(Z)`` is FLINT's
    (multimodular) integer characteristic polynomial.

    Raises
    ------
    ModelError
        If ``m`` is not square or has a bad entry.
    """
    z, d = to_fmpz_mat(m, name)
    if z.nrows() != z.ncols():
        raise ModelError(f"matrix {name} must be square, found shape ({z.nrows()}, {z.ncols()})")
    if z.nrows() == 0:
        return [fmpq(1)]
    coeffs = list(reversed(z.charpoly().coeffs()))
    return [fmpq(int(c), d**j) for j, c in enumerate(coeffs)]
