"""Exact observability and detectability of the numbers exactly as given.

``exact_observability(A, C, dt)`` decides, in rational arithmetic on the binary64 data
(FLINT, through :mod:`obscert.verify.rational` and :mod:`obscert.verify.elimination`),
the observable dimension, the unobservable subspace ``N``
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
seed section 2).  It is grown in blocks: ``W_0 = rowspace C`` and ``W_(k+1) = W_k +
W_k A``; with ``D_k`` the rows of the reduced echelon basis of ``W_k`` whose pivots are
new at step ``k``, ``W_(k+1) = W_k + span(D_k A)`` (as ``W_(k-1) A`` lies in ``W_k``),
so each step multiplies only the new rows by ``A`` and re-reduces one ``fmpq_mat``
(FLINT's RREF).  The rank stops growing after at most ``n`` steps (the observability
index).  Before that, rank ``n`` is tried modulo a word-size prime (a lower bound of the
rank over the rationals, so rank ``n`` there proves observability at once): generic data,
whose exact Krylov rows grow by the bits of ``A`` at every step, are decided in
word-size arithmetic; at modular rank ``n - 1`` a nonzero exact solution of ``A v = lam0 v``,
``C v = 0`` at the boundary eigenvalue (``lam0 = 0``, discrete ``1``: the marginal modes
of INS error models) settles rank ``n - 1`` and the unobservable vector with one RREF.  Its
annihilator ``ker [C; CA; ...; CA^(n-1)]`` is the unobservable
subspace,
returned as the reduced (RREF-based) rational kernel basis; ``K`` is read off the free
coordinates, where ``N`` is the identity, and ``A N = N K`` is checked exactly.  The
characteristic polynomial of ``K`` is FLINT's.  Stability of it: Routh-Hurwitz in
continuous time (:func:`routh_hurwitz`); in discrete time Routh-Hurwitz after the
Moebius map of the unit disk onto the left half plane (:func:`bilinear_routh`), which
gives the same answers as the Schur-Cohn recursion (:func:`schur_cohn`, also provided)
with shorter integers.  Either decision is exact; any zero in a Routh column means "not
stable".  Every unstable rational root (:func:`unstable_rational_roots`, exact and
complete by factorisation) yields an exact witness ``A v = lam v``, ``C v = 0``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from flint import fmpq, fmpq_mat
from numpy.typing import NDArray

from ..arrays import frozen
from ..entry import entry_point
from ..errors import ModelError
from ..verify.elimination import charpoly_exact, kernel_fmpq, rank_exact, rref_fmpq
from ..verify.rational import content_free, to_float_array, to_fmpq_mat
from .exact_subspace import boundary_kernel, full_rank_mod_p, observable_basis, rank_mod_p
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

RationalTuple = tuple[tuple[fmpq, ...], ...]


@dataclass(frozen=True, eq=False)
class ExactObservability:
    """Exact observability structure of ``(A, C)`` (see :func:`exact_observability`).

    Attributes
    ----------
    n, rank : int
        State dimension and exact observable dimension.
    discrete : bool
        Discrete time (stability region: open unit disk) or continuous (open left half plane).
    unobservable_basis : tuple of tuples of fmpq, shape (n, n - rank)
        Columns span the unobservable subspace; identity on the free coordinates.
    restricted_matrix : tuple of tuples of fmpq, shape (n - rank, n - rank)
        ``K`` with ``A N = N K`` exactly.
    charpoly : tuple of fmpq
        ``det(x I - K)``, monic, highest power first (``(1,)`` when ``rank == n``).
    stability : PolynomialStability
        The Routh-Hurwitz (continuous) or bilinear Routh (discrete) decision on
        ``charpoly``, with root counts where the test gives them.
    stable : bool
        All unobservable modes strictly stable (True when ``rank == n``).
    verdict : str
        ``"detectable"`` or ``"not_detectable"``.
    witness : tuple (fmpq, tuple of fmpq) or None
        ``(lam, v)`` with ``v != 0``, ``A v = lam v``, ``C v = 0`` and ``lam`` on the
        unstable side, when an unstable rational eigenvalue was found.
    elapsed : float
        Wall-clock seconds of the computation.
    A, C : tuple of tuples of fmpq
        The exact input data (for :meth:`verify`).
    """

    n: int
    rank: int
    discrete: bool
    unobservable_basis: RationalTuple
    restricted_matrix: RationalTuple
    charpoly: tuple[fmpq, ...]
    stability: PolynomialStability
    stable: bool
    verdict: str
    witness: tuple[fmpq, tuple[fmpq, ...]] | None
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
        return frozen(to_float_array([list(self.charpoly)], len(self.charpoly))[0])

    def witness_float(self) -> tuple[float, NDArray[np.float64]] | None:
        """The witness rounded to binary64, or None."""
        if self.witness is None:
            return None
        lam, v = self.witness
        return to_float_array([[lam]], 1)[0, 0].item(), frozen(to_float_array([list(v)], len(v))[0])

    def verify(self) -> bool:
        """Re-check every claim exactly, without reusing the construction.

        ``N`` has full column rank ``n - rank``; ``C N = 0`` and ``A N = N K``; the rank of
        the Kalman observability matrix ``[C; CA; ...; CA^j]`` (formed explicitly, block
        by block until its rank stops growing) is ``rank``, so ``N`` is the whole
        unobservable subspace; ``charpoly`` is that of ``K``; the stability decision and
        verdict follow from it; the witness satisfies its equations exactly.
        """
        n, k = self.n, self.n - self.rank
        if len(self.unobservable_basis) != n or any(len(r) != k for r in self.unobservable_basis) \
                or len(self.restricted_matrix) != k:
            return False
        A, C = fmpq_mat(n, n, [x for r in self.A for x in r]), _rows_mat(self.C, n)
        if k:
            N = fmpq_mat(n, k, [x for r in self.unobservable_basis for x in r])
            K = fmpq_mat(k, k, [x for r in self.restricted_matrix for x in r])
            if rank_exact(N) != k or not _is_zero(C * N) or A * N != N * K:
                return False
        if _kalman_rank(A, C, n) != self.rank:
            return False
        if tuple(charpoly_exact(self.restricted_matrix) if k else [fmpq(1)]) != self.charpoly:
            return False
        if polynomial_stability(list(self.charpoly), self.discrete).stable != self.stable:
            return False
        if self.verdict != ("detectable" if self.stable else "not_detectable"):
            return False
        if self.witness is not None:
            lam, v = self.witness
            side = abs(lam) >= 1 if self.discrete else lam >= 0
            col = fmpq_mat(n, 1, list(v))
            if not side or all(x == 0 for x in v) or not _is_zero(C * col):
                return False
            if A * col != col * lam:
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


def _rows_mat(rows: Any, n: int) -> fmpq_mat:
    """``fmpq_mat`` of a row tuple; ``n`` columns also when there are no rows."""
    return fmpq_mat(len(rows), n, [x for r in rows for x in r]) if rows else fmpq_mat(0, n)


def _is_zero(q: fmpq_mat) -> bool:
    return q.nrows() == 0 or q.ncols() == 0 or q == fmpq_mat(q.nrows(), q.ncols())


def _kalman_rank(A: fmpq_mat, C: fmpq_mat, n: int) -> int:
    """Exact rank of ``[C; CA; ...; CA^(n-1)]`` formed by repeated multiplication.

    The blocks are appended until the rank stops growing; it cannot grow afterwards (the
    row space of the blocks so far is then A-invariant), nor beyond ``n``.
    """
    if full_rank_mod_p(A, C, n):
        return n
    block, rows, rank = C, [], 0
    for _ in range(n):
        if block.nrows() == 0:
            break
        rows.extend(block.tolist())
        new = rank_exact(fmpq_mat(rows))
        if new == rank or new == n:
            return new
        rank, block = new, block * A
    return rank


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


def _frac_tuple(q: fmpq_mat) -> RationalTuple:
    return tuple(tuple(r) for r in q.tolist()) if q.ncols() else tuple(() for _ in range(q.nrows()))


def _find_witness(
    K: fmpq_mat, N: fmpq_mat, cp: list[fmpq], discrete: bool
) -> tuple[fmpq, tuple[fmpq, ...]] | None:
    """``(lam, v)`` for the most unstable rational root of ``cp``, or None if it has none.

    ``v = N w`` with ``K w = lam w`` (the reduced kernel vector of ``K - lam I``), scaled to
    a content-free integer vector whose first nonzero entry is positive.
    """
    k = K.nrows()
    for lam in unstable_rational_roots(cp, discrete):
        shifted = K - fmpq_mat([[lam if i == j else 0 for j in range(k)] for i in range(k)])
        r, pivots = rref_fmpq(shifted)
        w, free = kernel_fmpq(r, pivots, k)
        if not free:
            continue
        col = fmpq_mat(k, 1, [w[i, 0] for i in range(k)])
        num, _ = (N * col).numer_denom()
        v = content_free([int(x) for x in num.entries()])
        sign = 1 if next(x for x in v if x) > 0 else -1
        return lam, tuple(fmpq(sign * x) for x in v)
    return None


@entry_point(models=())
def exact_observability(A: Any, C: Any, dt: float | None = None) -> ExactObservability:
    """Exact observable dimension, unobservable subspace and detectability of ``(A, C)``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix: floats (taken exactly), integers or rationals (``fmpq``, ``Fraction``).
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
    Cost: the Krylov chain modulo a word-size prime (a lower bound of the rank; rank
    ``n`` ends there); at a modular rank ``n - 1`` one RREF of ``[A - lam0 I; C]`` (``lam0``
    the boundary eigenvalue, 0 or 1) may settle the rank and the unobservable vector
    (:func:`~obscert.structure.exact_subspace.boundary_kernel`); otherwise one FLINT RREF
    of at most ``rank + p`` rows per Krylov step (the number of steps
    is the observability index plus one, at most ``n``), one product ``A N`` for ``K``,
    and FLINT's characteristic polynomial of the ``k``-dimensional block ``K``.
    """
    t0 = time.perf_counter()
    discrete = _check_dt(dt)
    qa = to_fmpq_mat(A, "A")
    n, na = qa.nrows(), qa.ncols()
    if n == 0 or n != na:
        raise ModelError(
            f"matrix A must be square and non-empty with shape (n, n), found ({n}, {na})"
        )
    qc = to_fmpq_mat(C, "C")
    p, nc = qc.nrows(), qc.ncols()
    if nc != n and not (p == 0 and not isinstance(C, np.ndarray)):
        raise ModelError(f"matrix C must have shape (p, {n}) to match A, found ({p}, {nc})")
    if nc != n:
        qc = fmpq_mat(0, n)
    rank_p = rank_mod_p(qa, qc, n)
    boundary = boundary_kernel(qa, qc, n, discrete) if rank_p == n - 1 else None
    if boundary is not None:
        # rank n - 1 proven by the modular bound and the unobservable boundary vector
        (N, free), rank = boundary, n - 1
    else:
        if rank_p == n:
            basis, pivots = fmpq_mat(n, n, [int(i == j) for i in range(n) for j in range(n)]), \
                tuple(range(n))
        else:
            basis, pivots = observable_basis(qa, qc, n)
        rank = len(pivots)
        N, free = kernel_fmpq(basis, pivots, n)
    k = n - rank
    if k:
        AN = qa * N
        K = fmpq_mat([[AN[f, j] for j in range(k)] for f in free])  # N[free] = I
        if AN != N * K:
            raise RuntimeError("internal error: the computed unobservable subspace is not "
                               "A-invariant")
        cp = [fmpq(c) for c in reversed(K.charpoly().coeffs())]
    else:
        K, cp = fmpq_mat(0, 0), [fmpq(1)]
    stab = polynomial_stability(cp, discrete)
    witness = None if stab.stable else _find_witness(K, N, cp, discrete)
    return ExactObservability(
        n=n, rank=rank, discrete=discrete,
        unobservable_basis=_frac_tuple(N), restricted_matrix=_frac_tuple(K),
        charpoly=tuple(cp), stability=stab,
        stable=stab.stable, verdict="detectable" if stab.stable else "not_detectable",
        witness=witness, elapsed=time.perf_counter() - t0, A=_frac_tuple(qa), C=_frac_tuple(qc),
    )
