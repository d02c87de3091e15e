"""The exact unobservable subspace of binary64 data: modular rank bound and Krylov basis.

Helpers of :func:`obscert.structure.exact.exact_observability` (its module docstring
states the method): the rank of ``[C; CA; CA^2; ...]`` modulo a word-size prime, a lower
bound of the rational rank (rank ``n`` proves observability); the one-dimensional
unobservable subspace at the boundary eigenvalue, when the modular rank is ``n - 1``; and
the block Krylov echelon basis of the observable row space over the rationals (FLINT).
"""

from __future__ import annotations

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
    rank modulo any prime: rank ``n`` modulo ``p`` is a proof of rank ``n``.  The chain is
    grown as in :func:`observable_basis`, in word-size arithmetic, until its rank
    modulo ``p`` is ``n`` or stops growing.
    """
    if qc.nrows() == 0:
        return 0
    za, _ = qa.numer_denom()
    zc, _ = qc.numer_denom()
    ap = nmod_mat(za, _PRIME)
    basis, rank = nmod_mat(zc, _PRIME).rref()
    rows = basis.tolist()[:rank]
    new = nmod_mat(rows, _PRIME) if rank else None
    while new is not None and rank < n:
        grown, r2 = nmod_mat(rows + (new * ap).tolist(), _PRIME).rref()
        if r2 == rank:
            return int(rank)
        full = grown.tolist()[:r2]
        old = {next(j for j, x in enumerate(r) if x) for r in rows}
        fresh = [r for r in full if next(j for j, x in enumerate(r) if x) not in old]
        rows, rank, new = full, r2, nmod_mat(fresh, _PRIME)
    return int(rank)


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
    rows = [[qa[i, j] - (lam0 if i == j else 0) for j in range(n)] for i in range(n)]
    rows += [[qc[i, j] for j in range(n)] for i in range(qc.nrows())]
    r, pivots = rref_fmpq(fmpq_mat(rows))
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
