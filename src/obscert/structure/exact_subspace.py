"""The exact unobservable subspace of binary64 data: modular rank bound and Krylov basis.

Helpers of :func:`obscert.structure.exact.exact_observability` (its module docstring
states the method): the rank of ``[C; CA; CA^2; ...]`` modulo a word-size prime, a lower
bound of the rational rank (rank ``n`` proves observability); the one-dimensional
unobservable subspace at the boundary eigenvalue, when the modular rank is ``n - 1``; and
the block Krylov echelon basis of the observable row space over the rationals (FLINT).
"""

from __future__ import annotations

import functools

from flint import fmpq_mat, nmod_mat

from ..verify.elimination import kernel_fmpq, rref_fmpq

__all__ = ["rank_mod_p", "full_rank_mod_p", "boundary_kernel", "observable_basis"]


#: Word-size prime of the modular rank test (any prime not dividing the denominators
#: works; binary64 data have power-of-two denominators).
_PRIME = 2**61 - 1


def rank_mod_p(qa: fmpq_mat, qc: fmpq_mat, n: int) -> int:
    """A proven lower bound of ``rank [C; CA; CA^2; ...]``: its rank modulo a prime.

    With ``A = Z_A / d_A`` and ``C = Z_C / d_C`` the Krylov rows of ``(Z_A, Z_C)`` are
    those of ``(A, C)`` times nonzero constants, and an integer matrix has at least its
    rank modulo any prime: rank ``n`` modulo ``p`` is a proof of rank ``n``.  Over the
    field of integers modulo ``p`` the row space of ``K_k = [C; CA; ...; CA^(k-1)]`` is
    doubled in one product, ``K_2k = [K_k; K_k A^k]``, with ``K_k`` kept as its reduced
    echelon basis and ``A^k`` by squaring; once ``K_2k`` has the rank of ``K_k`` the row
    space is ``A``-invariant and no later power adds to it (the argument of the Kalman rank
    test), so about ``log2 n`` products and eliminations decide.
    """
    if qc.nrows() == 0:
        return 0
    za, _ = qa.numer_denom()
    zc, _ = qc.numer_denom()
    power = nmod_mat(za, _PRIME)                    # A^k for the k blocks in the basis
    basis, rank = nmod_mat(zc, _PRIME).rref()
    blocks = 1
    while 0 < rank < n and blocks < n:
        # rows, stacking and selection by products with 0/1 matrices: no entry leaves FLINT
        rows = _selector(rank, basis.nrows(), 0) * basis
        stacked = _selector(2 * rank, rank, 0) * rows + _selector(2 * rank, rank, rank) * (rows * power)
        grown, r2 = stacked.rref()
        if r2 == rank:
            break
        basis, rank, blocks = grown, r2, 2 * blocks
        if rank < n and blocks < n:
            power = power * power
    return int(rank)


@functools.lru_cache(maxsize=64)
def _selector(rows: int, cols: int, offset: int) -> nmod_mat:
    """The 0/1 matrix ``S`` (``rows x cols``) with ``S[offset + i, i] = 1`` (rows beyond
    ``offset + cols`` and columns beyond ``rows - offset`` stay zero): ``S X`` places the
    first rows of ``X`` at row ``offset``."""
    entries = [0] * (rows * cols)
    for i in range(min(cols, rows - offset)):
        entries[(offset + i) * cols + i] = 1
    return nmod_mat(rows, cols, entries, _PRIME)


def full_rank_mod_p(qa: fmpq_mat, qc: fmpq_mat, n: int) -> bool:
    """True when the rank modulo a prime (:func:`rank_mod_p`) proves rank ``n``."""
    return rank_mod_p(qa, qc, n) == n


def boundary_kernel(qa: fmpq_mat, qc: fmpq_mat, n: int, discrete: bool
                     ) -> tuple[fmpq_mat, list[int]] | None:
    """The unobservable subspace when it is ``ker [A - lam0 I; C]`` and one-dimensional.

    ``lam0 = 0`` (continuous) or ``1`` (discrete), the boundary eigenvalue of marginal
    modes.  Called when the rank modulo a prime is ``n - 1`` (so the rank is at least
    ``n - 1``): a nonzero ``v`` with ``A v = lam0 v``, ``C v = 0`` spans an A-invariant
    subspace of ``ker C``, so the rank is exactly ``n - 1`` and ``span v`` is the
    unobservable subspace.  ``v`` is the reduced kernel vector (1 at its last nonzero
    coordinate), the same column as the kernel of the observable basis's echelon form:
    both have ``v`` as their only dependency, whose last nonzero coordinate is the one free
    column.  ``None`` when the kernel is not one-dimensional (nothing is concluded).
    """
    lam0 = 1 if discrete else 0
    entries = qa.entries()                       # row-major: A, then the rows of C
    if lam0:
        for i in range(n):
            entries[i * n + i] -= lam0
    entries += qc.entries()
    r, pivots = rref_fmpq(fmpq_mat(n + qc.nrows(), n, entries))
    if len(pivots) != n - 1:
        return None
    return kernel_fmpq(r, pivots, n)


def observable_basis(qa: fmpq_mat, qc: fmpq_mat, n: int) -> tuple[fmpq_mat, tuple[int, ...]]:
    """Reduced echelon basis of ``span{C, CA, CA^2, ...}`` and its pivot columns.

    Block Krylov iteration (module docstring): only the rows with new pivots are
    multiplied by ``A`` at each step.
    """
    basis, pivots = rref_fmpq(qc)
    new = basis
    while new.nrows() and len(pivots) < n:
        grown = basis.tolist() + (new * qa).tolist()
        basis2, pivots2 = rref_fmpq(fmpq_mat(grown))
        if len(pivots2) == len(pivots):
            break
        old = set(pivots)
        rows = [i for i, c in enumerate(pivots2) if c not in old]
        new = fmpq_mat([[basis2[i, j] for j in range(n)] for i in rows])
        basis, pivots = basis2, pivots2
    return basis, pivots
