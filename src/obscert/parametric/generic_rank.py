"""The generic rank of a symbolic model, proven, with maximal minors for its rank-drop locus.

With ``d_A, d_C`` the lcm of the denominators of ``A`` and ``C``, the polynomial matrix

    O'(p) = [C'; C'A'; ...; C'A'^(n-1)],   A' = d_A A,  C' = d_C C,

has the rank of the observability matrix wherever ``d_A d_C != 0`` (block ``k`` is block
``k`` of ``O`` times the nonzero ``d_C d_A^k``).  Its rank over the field of rational
functions, the *generic rank* ``r``, is settled in two exact steps:

* **lower bound**: rows of ``O'`` chosen greedily (block by block) to be independent at a
  random integer point modulo the prime :data:`PRIME`, and ``r`` pivot columns of them.
  Their ``r x r`` minor ``D`` is a polynomial that is nonzero at that point, hence
  nonzero: ``rank >= r``;
* **upper bound**: the fraction-free kernel ``K`` (``n x (n - r)``, polynomial, full
  column rank as ``D != 0`` appears in it) of the chosen rows is checked to satisfy
  ``C' A'^k K = 0`` for ``k < n`` exactly: ``rank <= r``.

A random point can undercount the rank; the upper-bound check then fails and a new point
is tried (:data:`ATTEMPTS`).  The minors returned for the locus are ``D`` and random
combinations ``det(L O'_top R)`` of the ``r x r`` minors of the top blocks (Cauchy-Binet:
``det(L M R) = sum_{I,J} det L[:, I] det M[I, J] det R[J, :]``); every ``r x r`` minor of
``O'`` vanishes where the rank drops, so these do too.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from flint import fmpq, fmpq_mpoly

from ..errors import ObscertError
from .fraction_free import Budget, PolyMatrix, determinant, is_zero_matrix, mat_mul, polynomial_kernel
from .symbolic import SymbolicSystem

__all__ = ["PRIME", "ATTEMPTS", "GenericRank", "generic_rank", "polynomial_matrices"]

POINT_ATTEMPTS = 20
"""Random integer points tried for one where the denominator of the model does not vanish."""

PRIME = 2**61 - 1
"""The (Mersenne) prime of the modular rank at a random point."""
ATTEMPTS = 4
"""Random points tried before the generic rank is declared unsettled (an internal error)."""


@dataclass(frozen=True, eq=False)
class GenericRank:
    """The proven generic rank ``rank``, the kernel basis ``kernel`` (``n x (n - rank)``,
    polynomial in the model's parameters) and maximal minors ``minors`` of ``O'``."""

    rank: int
    kernel: PolyMatrix
    minors: tuple[fmpq_mpoly, ...]
    A: PolyMatrix
    C: PolyMatrix


def polynomial_matrices(model: SymbolicSystem) -> tuple[PolyMatrix, PolyMatrix]:
    """``(A', C')``: ``A`` and ``C`` times the lcm of their entries' denominators."""
    out = []
    for m in (model.A, model.C):
        ctx = m[0][0].context
        common = ctx.constant(1)
        for row in m:
            for e in row:
                if not e.den.is_constant():
                    common = common * (e.den / common.gcd(e.den))
        out.append([[e.num * (common / e.den) for e in row] for row in m])
    return out[0], out[1]


def _mod(q: fmpq) -> int:
    num, den = int(q.p), int(q.q)
    return num * pow(den, -1, PRIME) % PRIME


def _numeric(m: PolyMatrix, point: list[fmpq]) -> list[list[int]]:
    return [[_mod(fmpq(e(*point))) for e in row] for row in m]


def _independent(rows: list[list[int]], order: list[int]) -> list[int]:
    """Indices (in ``order``) of rows that are independent modulo :data:`PRIME`, greedily."""
    basis: list[tuple[int, list[int]]] = []  # (pivot column, reduced row)
    chosen = []
    for idx in order:
        v = list(rows[idx])
        for col, b in basis:
            if v[col]:
                f = v[col]
                v = [(x - f * y) % PRIME for x, y in zip(v, b)]
        lead = next((j for j, x in enumerate(v) if x), None)
        if lead is None:
            continue
        inv = pow(v[lead], -1, PRIME)
        basis.append((lead, [x * inv % PRIME for x in v]))
        chosen.append(idx)
    return chosen


def _point(model: SymbolicSystem, rng: random.Random) -> list[fmpq] | None:
    den = model.denominator()
    for _ in range(POINT_ATTEMPTS):
        point = [fmpq(rng.randint(-60, 60)) for _ in model.params]
        if not point or den(*point) != 0:
            return point
    return None


def generic_rank(model: SymbolicSystem, budget: Budget, rng: random.Random, combinations: int = 2
                 ) -> GenericRank:
    """The generic rank of ``model`` (see the module docstring), proven exactly.

    Raises
    ------
    ExactRouteTooLarge
        When a polynomial formed exceeds ``budget``.
    ObscertError
        If no random point settles the rank (not expected: each point has a probability of
        failure at most ``deg / PRIME``).
    """
    a, c = polynomial_matrices(model)
    n, p = model.n, model.p
    for _ in range(ATTEMPTS):
        point = _point(model, rng)
        if point is None:
            break
        an, cn = _numeric(a, point), _numeric(c, point)
        blocks = [cn]
        for _k in range(n - 1):
            last = blocks[-1]
            blocks.append([[sum(x * an[k][j] for k, x in enumerate(row) if x) % PRIME for j in range(n)]
                           for row in last])
        rows = [r for b in blocks for r in b]
        chosen = _independent(rows, list(range(len(rows))))
        rank = len(chosen)
        if rank == 0:
            if is_zero_matrix(c):
                ctx = a[0][0].context()
                eye = [[ctx.constant(1 if i == j else 0) for j in range(n)] for i in range(n)]
                return GenericRank(0, eye, (), a, c)
            continue
        top = max(i // p for i in chosen)
        sym = [c]
        for _k in range(top):
            sym.append(mat_mul(sym[-1], a, budget))
        sym_rows = [r for b in sym for r in b]
        selected = [sym_rows[i] for i in chosen]
        columns = _independent([[rows[i][j] for i in chosen] for j in range(n)], list(range(n)))
        d, kernel = polynomial_kernel(selected, columns, budget)
        if rank < n and not _annihilates(a, c, kernel, budget):
            continue
        minors = [d]
        zero = a[0][0].context().constant(0)
        for _k in range(combinations):
            left = [[rng.randint(-3, 3) for _ in sym_rows] for _ in range(rank)]
            right = [[rng.randint(-3, 3) for _ in range(rank)] for _ in range(n)]
            mixed = [[sum((sym_rows[i][j] * w for i, w in enumerate(lrow) if w), zero)
                      for j in range(n)] for lrow in left]
            square = [[sum((mixed[i][k] * right[k][j] for k in range(n) if right[k][j]), zero)
                       for j in range(rank)] for i in range(rank)]
            m = determinant(square, budget)
            if not m.is_zero():
                minors.append(m)
        return GenericRank(rank, kernel, tuple(minors), a, c)
    raise ObscertError("the generic rank of the parametric model could not be settled at "
                       f"{ATTEMPTS} random points")


def _annihilates(a: PolyMatrix, c: PolyMatrix, kernel: PolyMatrix, budget: Budget) -> bool:
    """``C' A'^k K == 0`` for ``k = 0 .. n-1`` (exact)."""
    block = kernel
    for _ in range(len(a)):
        if not is_zero_matrix(mat_mul(c, block, budget)):
            return False
        block = mat_mul(a, block, budget)
    return True
