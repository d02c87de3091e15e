"""Exact observability and detectability of the numbers exactly as given.

``exact_observability(A, C, dt)`` decides, in rational arithmetic on the binary64 data
(:mod:`obscert.verify.rational`), the observable dimension, the unobservable subspace ``N``
(the largest A-invariant subspace in ``ker C``), the matrix ``K`` of ``A`` restricted to it
(``A N = N K``), the characteristic polynomial of ``K`` (that of ``A22`` in the Kalman
decomposition, seed eq. 10) and whether every root of it is strictly stable.  The verdict
is a proof about the given numbers: ``"detectable"`` or ``"not_detectable"``, never
inconclusive.

Semantics.  Rounding destroys exact structure: a model whose entries went through
floating-point transformations (a rotation matrix, a product, a change of basis) is
generically *exactly* observable, because an exact zero pattern or an exact linear
dependence rarely survives rounding.  The exact answer is therefore a statement about the
numbers given; the tolerance-based answer (:func:`obscert.structure.observability`) is the
engineering one, about the model those numbers approximate.  Where the model's zeros are
exact (integer or dyadic data, zero blocks, identity blocks, equal parameters entered as
the same float) the two must agree, and a disagreement is a finding worth reporting.

Method.  The observable row space is the smallest space of row vectors that contains the
rows of ``C`` and is invariant under right multiplication by ``A`` (Kalman's criterion,
seed section 2): the Krylov chains ``c_i, c_i A, c_i A^2, ...`` are followed, on the
integer-scaled data, until each becomes dependent, with independence decided by
incremental fraction-free (Bareiss) elimination.  Its annihilator
``ker [C; CA; ...; CA^(n-1)]`` is the unobservable subspace (the limit of
``N_0 = ker C, N_(k+1) = N_k & A^(-1) N_k``), returned as the reduced (RREF-based)
rational kernel basis; ``K`` is read off the free coordinates, where ``N`` is the
identity.  Stability of the characteristic polynomial: Routh-Hurwitz in continuous time
(:func:`routh_hurwitz`); in discrete time Routh-Hurwitz after the Moebius map of the unit
disk onto the left half plane (:func:`bilinear_routh`), which gives the same answers as
the Schur-Cohn recursion (:func:`schur_cohn`, also provided) with shorter integers.
Either decision is exact; any zero in a Routh column means "not stable".  An unstable
rational root (:func:`unstable_rational_roots`) yields an exact witness ``A v = lam v``,
``C v = 0``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from fractions import Fraction
from operator import mul
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._arrays import frozen
from ..verify.rational import content_free, exact_ratios, lcm_scale, to_float_array
from ..verify.elimination import (
    charpoly_exact,
    charpoly_integer,
    nullspace_integer,
    rank_exact,
    row_integer,
)
from ..errors import ModelError
from .polystab import (
    PolynomialStability,
    bilinear_routh,
    polynomial_stability,
    routh_hurwitz,
    schur_cohn,
    unstable_rational_roots,
)

__all__ = [
    "PolynomialStability",
    "routh_hurwitz",
    "schur_cohn",
    "bilinear_routh",
    "polynomial_stability",
    "unstable_rational_roots",
    "ExactObservability",
    "exact_observability",
]

RationalTuple = tuple[tuple[Fraction, ...], ...]



@dataclass(frozen=True, eq=False)
class ExactObservability:
    """Exact observability structure of ``(A, C)`` (see :func:`exact_observability`).

    Attributes
    ----------
    n, rank : int
        State dimension and exact observable dimension.
    discrete : bool
        Discrete time (stability region: open unit disk) or continuous (open left half plane).
    unobservable_basis : tuple of tuples of Fraction, shape (n, n - rank)
        Columns span the unobservable subspace; identity on the free coordinates.
    restricted_matrix : tuple of tuples of Fraction, shape (n - rank, n - rank)
        ``K`` with ``A N = N K`` exactly.
    charpoly : tuple of Fraction
        ``det(x I - K)``, monic, highest power first (``(1,)`` when ``rank == n``).
    stability : PolynomialStability
        The Routh-Hurwitz (continuous) or bilinear Routh (discrete) decision on
        ``charpoly``, with root counts where the test gives them.
    stable : bool
        All unobservable modes strictly stable (True when ``rank == n``).
    verdict : str
        ``"detectable"`` or ``"not_detectable"``.
    witness : tuple (Fraction, tuple of Fraction) or None
        ``(lam, v)`` with ``v != 0``, ``A v = lam v``, ``C v = 0`` and ``lam`` on the
        unstable side, when an unstable rational eigenvalue was found.
    elapsed : float
        Wall-clock seconds of the computation.
    A, C : tuple of tuples of Fraction
        The exact input data (for :meth:`verify`).
    """

    n: int
    rank: int
    discrete: bool
    unobservable_basis: RationalTuple
    restricted_matrix: RationalTuple
    charpoly: tuple[Fraction, ...]
    stability: PolynomialStability
    stable: bool
    verdict: str
    witness: tuple[Fraction, tuple[Fraction, ...]] | None
    elapsed: float
    A: RationalTuple
    C: RationalTuple

    @property
    def observable(self) -> bool:
        """Whether the pair is exactly observable (``rank == n``)."""
        return self.rank == self.n

    def basis_float(self) -> NDArray[np.float64]:
        """``unobservable_basis`` rounded to binary64, shape ``(n, n - rank)``, read-only."""
        return frozen(to_float_array(self.unobservable_basis, self.n - self.rank))

    def restricted_matrix_float(self) -> NDArray[np.float64]:
        """``restricted_matrix`` rounded to binary64, read-only."""
        k = self.n - self.rank
        return frozen(to_float_array(self.restricted_matrix, k))

    def charpoly_float(self) -> NDArray[np.float64]:
        """``charpoly`` rounded to binary64 (``numpy.poly`` convention), read-only."""
        return frozen(np.array([float(c) for c in self.charpoly], dtype=float))

    def witness_float(self) -> tuple[float, NDArray[np.float64]] | None:
        """The witness rounded to binary64, or None."""
        if self.witness is None:
            return None
        lam, v = self.witness
        return float(lam), frozen(np.array([float(x) for x in v], dtype=float))

    def verify(self) -> bool:
        """Re-check every claim exactly, without reusing the construction.

        ``N`` has full column rank ``n - rank``; ``C N = 0`` and ``A N = N K``; the rank of
        the Kalman observability matrix ``[C; CA; ...; CA^(n-1)]`` (formed explicitly) is
        ``rank``, so ``N`` is the whole unobservable subspace; ``charpoly`` is that of
        ``K``; the stability decision and verdict follow from it; the witness satisfies
        its equations exactly.
        """
        n, k = self.n, self.n - self.rank
        N = [list(r) for r in self.unobservable_basis]
        K = [list(r) for r in self.restricted_matrix]
        A = [list(r) for r in self.A]
        C = [list(r) for r in self.C]
        if len(N) != n or any(len(r) != k for r in N) or len(K) != k:
            return False
        if k and rank_exact(N) != k:
            return False
        for j in range(k):
            col = [N[i][j] for i in range(n)]
            if any(_dot(c, col) != 0 for c in C):
                return False
            an = [_dot(a, col) for a in A]
            nk = [sum((N[i][l] * K[l][j] for l in range(k)), Fraction(0)) for i in range(n)]
            if an != nk:
                return False
        if _kalman_rank(A, C, n) != self.rank:
            return False
        if tuple(charpoly_exact(K) if k else [Fraction(1)]) != self.charpoly:
            return False
        if polynomial_stability(list(self.charpoly), self.discrete).stable != self.stable:
            return False
        if self.verdict != ("detectable" if self.stable else "not_detectable"):
            return False
        if self.witness is not None:
            lam, v = self.witness
            side = abs(lam) >= 1 if self.discrete else lam >= 0
            if not side or all(x == 0 for x in v) or any(_dot(c, v) != 0 for c in C):
                return False
            if any(_dot(a, v) != lam * x for a, x in zip(A, v)):
                return False
        return True

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary; rationals as ``"p/q"`` strings (exact)."""
        s = self.stability
        return {
            "n": self.n, "rank": self.rank, "discrete": self.discrete,
            "verdict": self.verdict, "stable": self.stable,
            "unobservable_basis": [[str(x) for x in r] for r in self.unobservable_basis],
            "restricted_matrix": [[str(x) for x in r] for r in self.restricted_matrix],
            "charpoly": [str(c) for c in self.charpoly],
            "stability": {"test": s.test, "unstable_count": s.unstable_count,
                          "boundary_count": s.boundary_count},
            "witness": None if self.witness is None else {
                "eigenvalue": str(self.witness[0]), "vector": [str(x) for x in self.witness[1]]},
            "elapsed": self.elapsed,
        }


def _dot(a: Any, b: Any) -> Fraction:
    return sum((x * y for x, y in zip(a, b)), Fraction(0))


def _kalman_rank(A: list[list[Fraction]], C: list[list[Fraction]], n: int) -> int:
    """Exact rank of ``[C; CA; ...; CA^(n-1)]`` formed by repeated multiplication."""
    za, _ = lcm_scale([[x.as_integer_ratio() for x in r] for r in A])
    block = row_integer([[x.as_integer_ratio() for x in r] for r in C])
    zat = list(zip(*za))
    rows: list[list[int]] = []
    for _ in range(n):
        rows.extend(block)
        block = [content_free([sum(map(mul, r, col)) for col in zat]) for r in block]
    return rank_exact(rows) if rows else 0


def _bareiss_insert(
    u: list[int], echelon: list[tuple[int, list[int]]]
) -> tuple[int, list[int]] | None:
    """Eliminate ``u`` by the fraction-free pivots so far; ``(pivot column, row)`` or None.

    Row ``k`` of ``echelon`` is the raw row ``k`` after ``k`` Bareiss steps, with its pivot
    column; by Sylvester's identity every division is exact and every entry is a minor of
    the raw rows, for any order of the pivot columns (Bareiss 1968).
    """
    prev = 1
    for c, e in echelon:
        p, f = e[c], u[c]
        u = [(p * x - f * y) // prev for x, y in zip(u, e)]
        prev = p
    col = next((i for i, x in enumerate(u) if x), None)
    return None if col is None else (col, u)


def _observable_rows(za: list[list[int]], crows: list[list[int]], n: int) -> list[list[int]]:
    """Independent rows ``c_i A^j`` spanning ``span{C, CA, CA^2, ...}`` (row-scaled to integers).

    Chains are followed one output at a time: ``c_i A^j`` is kept until it depends on the
    rows kept so far; the span of the kept rows is then A-invariant (Krylov argument).
    """
    zat = [list(col) for col in zip(*za)]
    raw: list[list[int]] = []
    echelon: list[tuple[int, list[int]]] = []
    for u in crows:
        while len(raw) < n:
            red = _bareiss_insert(u, echelon)
            if red is None:
                break
            raw.append(u)
            echelon.append(red)
            u = content_free([sum(map(mul, u, col)) for col in zat])
    return raw


def _check_dt(dt: Any) -> bool:
    if dt is None:
        return False
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.integer, np.floating)):
        raise ModelError(f"dt must be None (continuous time) or a positive number, found {dt!r}")
    if not math.isfinite(float(dt)) or float(dt) <= 0.0:
        raise ModelError(
            f"dt must be None (continuous time) or a finite positive number, found {dt!r}"
        )
    return True


def _frac_tuple(ratios: list[list[tuple[int, int]]]) -> RationalTuple:
    return tuple(tuple(Fraction(p, q) for p, q in r) for r in ratios)


def _find_witness(
    K: list[list[Fraction]], nz: list[list[int]], cp: list[Fraction], discrete: bool
) -> tuple[Fraction, tuple[Fraction, ...]] | None:
    """``(lam, v)`` for the most unstable rational root of ``cp`` found, or None."""
    k = len(K)
    for lam in unstable_rational_roots(cp, discrete, [K[i][i] for i in range(k)]):
        shifted = [[(x - lam if i == j else x).as_integer_ratio() for j, x in enumerate(r)]
                   for i, r in enumerate(K)]
        w, _, _ = nullspace_integer(row_integer(shifted), k)
        if w and w[0]:
            v = content_free([sum(nz[i][l] * w[l][0] for l in range(k)) for i in range(len(nz))])
            sign = 1 if next(x for x in v if x) > 0 else -1
            return lam, tuple(Fraction(sign * x) for x in v)
    return None


def exact_observability(A: Any, C: Any, dt: float | None = None) -> ExactObservability:
    """Exact observable dimension, unobservable subspace and detectability of ``(A, C)``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix: floats (taken exactly), integers or Fractions.
    C : array_like, shape (p, n)
        Output matrix (``p = 0`` allowed when given as an array of shape ``(0, n)``).
    dt : float, optional
        ``None``: continuous time, detectable iff every unobservable eigenvalue has
        ``Re < 0`` (Routh-Hurwitz).  ``dt > 0``: discrete time, detectable iff every
        unobservable eigenvalue has ``|lam| < 1`` (bilinear Routh).  Seed eq. 8-11.

    Returns
    -------
    ExactObservability

    Raises
    ------
    ModelError
        Non-square or empty ``A``, ``C`` with a wrong column count, non-finite or
        non-real entries, a bad ``dt``.

    Notes
    -----
    Cost: at most ``n + p`` row reductions of length ``n`` for the rank, ``O(n^3)`` for
    the kernel and ``O(k^4)`` (Berkowitz) for the characteristic polynomial of the
    ``k``-dimensional unobservable block, all on integers.
    """
    t0 = time.perf_counter()
    discrete = _check_dt(dt)
    ra, n, na = exact_ratios(A, "A")
    if n == 0 or n != na:
        raise ModelError(
            f"matrix A must be square and non-empty with shape (n, n), found ({n}, {na})"
        )
    rc, p, nc = exact_ratios(C, "C")
    if nc != n and not (p == 0 and not isinstance(C, np.ndarray)):
        raise ModelError(f"matrix C must have shape (p, {n}) to match A, found ({p}, {nc})")
    za, da = lcm_scale(ra)
    crows = [r for r in row_integer(rc) if any(r)]
    rows = _observable_rows(za, crows, n)
    rank = len(rows)
    if rank == n:
        nz, d, free = [[] for _ in range(n)], 1, []
    else:
        nz, d, free = nullspace_integer(rows, n)
    k = n - rank
    azn = [[sum(za[i][l] * nz[l][j] for l in range(n)) for j in range(k)] for i in range(n)]
    kz = [azn[f] for f in free]  # K = kz / (da * d), since N[free] = I
    if any(azn[i][j] * d != sum(nz[i][l] * kz[l][j] for l in range(k))
           for i in range(n) for j in range(k)):
        raise RuntimeError("internal error: the computed unobservable subspace is not A-invariant")
    scale = da * d
    K = [[Fraction(x, scale) for x in r] for r in kz]
    cp = [Fraction(c, scale**j) for j, c in enumerate(charpoly_integer(kz))]
    stab = polynomial_stability(cp, discrete)
    witness = None if stab.stable else _find_witness(K, nz, cp, discrete)
    return ExactObservability(
        n=n, rank=rank, discrete=discrete,
        unobservable_basis=tuple(tuple(Fraction(x, d) for x in r) for r in nz),
        restricted_matrix=tuple(tuple(r) for r in K), charpoly=tuple(cp), stability=stab,
        stable=stab.stable, verdict="detectable" if stab.stable else "not_detectable",
        witness=witness, elapsed=time.perf_counter() - t0, A=_frac_tuple(ra), C=_frac_tuple(rc),
    )
