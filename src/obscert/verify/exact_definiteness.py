"""Exact positive definiteness of symmetric matrices given as binary64 or rational numbers.

A matrix ``M`` is scaled by its common denominator to a symmetric integer matrix ``Z``
(same inertia) and decided in three stages, the first that applies deciding.  A small
matrix (``n`` times the bit length of its largest diagonal entry at most
:data:`_MINORS_BITS`) is first decided by Sylvester's criterion on its exact leading
principal minors (FLINT's fraction-free LU), when that needs no row exchange.

1. *Preconditioned congruence* (proves ``Z > 0``).  From a floating-point Cholesky factor
   ``G`` of the diagonally scaled ``D^-1 M D^-1 ~ G G'`` (``D`` a diagonal of powers of
   two) an upper-triangular integer matrix ``V ~ c D^-1 G^-T`` with nonzero diagonal is
   rounded; it is nonsingular, so ``Y = V' Z V`` (exact, FLINT) has the inertia of ``Z``
   (Sylvester's law of inertia), and ``Y ~ c' I``.  ``Y`` is shown positive definite by
   strict diagonal dominance (Gershgorin), the row sums of absolute values formed exactly:

       Y_ii > sum_(j != i) |Y_ij|   for every i,

   ``n**2`` integer additions and ``n`` comparisons.  (It accepts whatever the bounds
   ``sqrt(n - 1) (sum_(j != i) Y_ij**2)**(1/2)`` or ``(n - 1) max_j |Y_ij|`` accept.)
   ``V = 2**T D^-1 K``, ``K`` the rounding of ``G^-T``
   to :data:`_PRECONDITIONER_BITS` bits, keeps the rounding small relative to every row
   whatever the spread of ``D`` (multi-word entries via
   :func:`~obscert.verify.dyadic.shifted_fmpz_mat`); if that fails, ``V`` is rounded
   column by column and ``E^-1 Y E^-1``, ``E = diag(2**u_i)``, ``4**u_i ~ Y_ii``, is
   tested on bit lengths.
2. *Negative direction* (disproves): a dyadic ``x`` (the rounded eigenvector of the
   smallest float eigenvalue) with ``x' Z x <= 0``.
3. *Characteristic polynomial*: ``det(x I - Z)`` has only real roots, so all are positive
   exactly when its coefficients strictly alternate in sign (Descartes' rule of signs is
   exact for real-rooted polynomials).

Floating point only proposes ``V`` and ``x``; every decision is an identity or inequality
between integers, so the answer is a proof about the numbers given with no assumption on
the floating-point environment.

References
----------
S. M. Rump, "Verification of positive definiteness", BIT 46 (2006) 433-452 (the
preconditioned test, here in exact arithmetic).  R. A. Horn and C. R. Johnson, *Matrix
Analysis*, 2nd ed., Cambridge 2013, Thm 4.5.8 (inertia) and 6.1.1 (Gershgorin).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from flint import fmpq_mat, fmpz_mat
from numpy.typing import NDArray

from ..errors import ModelError
from .dyadic import shifted_fmpz_mat
from .rational import to_fmpq_mat, to_fmpz_mat

__all__ = ["is_positive_definite_exact", "is_negative_definite_exact", "integer_pd"]


def _symmetric_integer(m: Any, name: str) -> fmpz_mat:
    z, _ = to_fmpz_mat(m, name)
    rows, cols = z.nrows(), z.ncols()
    if rows != cols:
        raise ModelError(f"matrix {name} must be square, found shape ({rows}, {cols})")
    if z != z.transpose():
        i, j = next((i, j) for i in range(rows) for j in range(i + 1, rows) if z[i, j] != z[j, i])
        q = to_fmpq_mat(m, name) if not isinstance(m, fmpz_mat) else fmpq_mat(z)
        raise ModelError(
            f"matrix {name} must be exactly symmetric: entries ({i}, {j}) and ({j}, {i}) "
            f"differ ({q[i, j]} vs {q[j, i]})"
        )
    return z


#: Bits kept of each column of the preconditioner ``V`` (its entries are ``k * 2**-s``).
_PRECONDITIONER_BITS = 40


def _approximation(z: fmpz_mat, n: int) -> NDArray[np.float64]:
    """A float matrix proportional to ``Z`` (entries shifted to a common safe range).

    Only a preconditioner is computed from it, so its accuracy affects the success of
    the test, never its correctness.
    """
    entries = z.entries()
    top = max((x.bit_length() for x in entries), default=0)
    shift = max(0, top - 900)
    return np.array([float(x >> shift) if shift else float(x) for x in entries]).reshape(n, n)


def _dyadic_columns(V: NDArray[np.float64], bits: int) -> list[int]:
    """Integers ``round(V_ij * 2**s_j)`` with ``s_j`` giving column maxima of about ``2**bits``
    (``bits <= 52``, so the integers fit in int64), row-major."""
    cmax = np.max(np.abs(V), axis=0)
    _, e = np.frexp(np.where(cmax > 0, cmax, 1.0))
    K = np.round(np.ldexp(V, (bits - e)[None, :]))
    return K.astype(np.int64).ravel().tolist()


def _dominant_uniform(Y: fmpz_mat, n: int) -> bool:
    """Strict diagonal dominance of ``Y`` (``E = I``): ``Y_ii > sum_(j != i) |Y_ij|``, i.e.
    ``2 Y_ii > sum_j |Y_ij|``, for every row (module docstring, stage 1), in integers."""
    e = Y.entries()                                  # row-major, one pass
    for i in range(n):
        row = e[i * n:(i + 1) * n]
        if row[i] <= 0 or 2 * row[i] <= sum(map(abs, row)):
            return False
    return True


def _dominant_scaled(Y: fmpz_mat, n: int) -> bool:
    """Strict diagonal dominance of ``E^-1 Y E^-1``, ``E = diag(2**u_i)``, ``4**u_i ~ Y_ii``,
    on bit lengths: ``2**(b(Y_ii) - 1 - 2 u_i) > (n - 1) max_j 2**(b(Y_ij) - u_i - u_j)``
    with ``b`` the bit length (``2**(b-1) <= |y| < 2**b``)."""
    b = np.array([x.bit_length() for x in Y.entries()], dtype=np.int64).reshape(n, n)
    if any(Y[i, i] <= 0 for i in range(n)):
        return False
    u = (b.diagonal() - 1) // 2
    lhs = b.diagonal() - 1 - 2 * u                          # 2**lhs <= Y_ii / 4**u_i
    off = np.where(np.eye(n, dtype=bool), -(1 << 40), b - u[:, None] - u[None, :])
    bound = off.max(axis=1) + max(1, int(n - 1).bit_length())  # >= log2 of the off-sum
    return bool(np.all(lhs > bound))


def _congruence_proves_pd(z: fmpz_mat, approx: NDArray[np.float64]) -> bool:
    """True when ``Y = V' Z V`` is proven positive definite (False: not decided here).

    ``approx`` is a float matrix proportional to ``Z`` (module docstring, stage 1).  First
    ``V = 2**T D^-1 K`` with ``K`` the rounding of ``G^-T`` to integers of
    :data:`_PRECONDITIONER_BITS` bits and ``2**T`` the least power making it integral:
    its rounding error is small relative to every row however far ``D`` spreads, and
    ``Y ~ 4**c I``, so the unscaled test :func:`_dominant_uniform` applies.  When that
    fails, ``V`` is rounded column by column instead (entries ``k * 2**-s_j``) and tested
    with the scaled bit-length form :func:`_dominant_scaled`.
    """
    n = z.nrows()
    d = np.diag(approx)
    if not (np.all(np.isfinite(approx)) and np.all(d > 0)):
        return False
    _, t = np.frexp(d)
    t = t // 2
    S = np.ldexp(approx, -(t[:, None] + t[None, :]))
    try:
        G = np.linalg.cholesky(S)
        Ginv = np.triu(np.linalg.inv(G).T)               # G^-T, upper triangular
    except np.linalg.LinAlgError:
        return False
    if not np.all(np.isfinite(Ginv)) or np.any(np.diag(Ginv) == 0):
        return False
    _, e = np.frexp(np.max(np.abs(Ginv)))
    K = np.round(np.ldexp(Ginv, _PRECONDITIONER_BITS - int(e))).astype(np.int64)
    if np.all(np.diag(K) != 0):
        V = shifted_fmpz_mat(K, np.broadcast_to((t.max() - t)[:, None], K.shape))
        if _dominant_uniform(V.transpose() * (z * V), n):
            return True
    W = np.ldexp(Ginv, -t[:, None])                       # D^-1 G^-T
    if not (np.all(np.isfinite(W)) and np.all(np.diag(W) != 0)):
        return False
    vi = _dyadic_columns(W, _PRECONDITIONER_BITS)
    if any(vi[i * n + i] == 0 for i in range(n)):
        return False
    V = fmpz_mat(n, n, vi)
    return _dominant_scaled(V.transpose() * (z * V), n)


def _negative_direction(z: fmpz_mat, approx: NDArray[np.float64]) -> bool:
    """True when a dyadic ``x`` with ``x' Z x <= 0`` is found (from the float eigenvector)."""
    n = z.nrows()
    d = np.abs(np.diag(approx))
    if not np.all(np.isfinite(approx)):
        return False
    _, t = np.frexp(np.where(d > 0, d, 1.0))
    t = t // 2
    S = np.ldexp(approx, -(t[:, None] + t[None, :]))
    try:
        _, vecs = np.linalg.eigh(S)
    except np.linalg.LinAlgError:
        return False
    x = np.ldexp(vecs[:, 0], -t)
    if not np.all(np.isfinite(x)):
        return False
    xi = _dyadic_columns(x[:, None], 50)
    if not any(xi):
        return False
    xv = fmpz_mat(n, 1, xi)
    return (xv.transpose() * z * xv)[0, 0] <= 0


def _descartes_pd(z: fmpz_mat) -> bool:
    """``det(x I - Z)`` of a symmetric ``Z`` (real roots): all roots positive iff its
    coefficients strictly alternate in sign (Descartes' rule is exact for real-rooted
    polynomials)."""
    c = [int(x) for x in z.charpoly().coeffs()]  # lowest first, monic
    n = len(c) - 1
    return all(x != 0 and (x > 0) == ((n - j) % 2 == 0) for j, x in enumerate(c))


#: Largest ``n * b`` (``b`` the bit length of the largest diagonal entry) for which the
#: leading minors are tried first: Bareiss's integers then have at most about ``n b`` bits
#: (Hadamard's bound, ``|Z_ij| <= max_i Z_ii`` when ``Z > 0``), cheaper than the congruence.
_MINORS_BITS = 2000


def _leading_minors_pd(z: fmpz_mat, n: int) -> bool | None:
    """Sylvester's criterion on the exact leading principal minors, or None (not decided).

    FLINT's fraction-free LU (Bareiss 1968) ``Pi Z = L D^-1 U``: without a row exchange
    (``Pi = I``) the pivot ``U_kk`` is the leading principal minor of order ``k``, and
    ``Z > 0`` exactly when all are positive (Horn and Johnson, Thm 7.2.5).  With an
    exchange (a vanishing leading minor) it is left to the other stages.
    """
    perm, _, _, U = z.fflu()
    if not perm.is_one():
        return None
    return all(U[k, k] > 0 for k in range(n))


def integer_pd(z: fmpz_mat, approx: NDArray[np.float64] | None = None) -> bool:
    """Exact ``Z > 0`` for an exactly symmetric integer matrix (module docstring).

    Parameters
    ----------
    z : fmpz_mat
        Square and exactly symmetric (not checked here).
    approx : ndarray, optional
        A float matrix proportional to ``Z``, for the preconditioner (computed from ``Z``
        when absent).
    """
    n = z.nrows()
    if n == 0:
        return True
    diag = [z[i, i] for i in range(n)]
    if any(d <= 0 for d in diag):
        return False
    if n * max(d.bit_length() for d in diag) <= _MINORS_BITS:
        decided = _leading_minors_pd(z, n)
        if decided is not None:
            return decided
    if approx is None or np.shape(approx) != (n, n):
        approx = _approximation(z, n)
    if _congruence_proves_pd(z, approx):
        return True
    if _negative_direction(z, approx):
        return False
    return _descartes_pd(z)


def is_positive_definite_exact(m: Any, name: str = "M") -> bool:
    """Decide ``m > 0`` exactly for a symmetric real matrix given as floats or rationals.

    The entries are taken exactly (no rounding) and scaled by their common denominator to
    an integer matrix ``Z``; the decision is then a proof on ``Z`` (module docstring): a
    preconditioned congruence shown diagonally dominant proves ``Z > 0``, an exact
    ``x' Z x <= 0`` disproves it, and otherwise the sign pattern of the exact
    characteristic polynomial decides.  A nonpositive diagonal entry disproves at once.
    The empty ``0 x 0`` matrix is positive definite (vacuously).

    Raises
    ------
    ModelError
        If ``m`` is not square, not exactly symmetric, or has a non-finite or non-real entry.
    """
    approx = m if isinstance(m, np.ndarray) and m.dtype.kind == "f" else None
    return integer_pd(_symmetric_integer(m, name), approx)


def is_negative_definite_exact(m: Any, name: str = "M") -> bool:
    """Decide ``m < 0`` exactly (i.e. ``-m > 0``); see :func:`is_positive_definite_exact`."""
    approx = -m if isinstance(m, np.ndarray) and m.dtype.kind == "f" else None
    return integer_pd(-_symmetric_integer(m, name), approx)
