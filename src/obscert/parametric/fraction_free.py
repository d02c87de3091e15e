"""Fraction-free elimination on polynomial matrices, with a size budget.

Matrices are lists of rows of ``fmpq_mpoly`` (one FLINT context).  Bareiss' one-step
fraction-free elimination (E.H. Bareiss, "Sylvester's identity and multistep
integer-preserving Gaussian elimination", Math. Comp. 22, 1968, 565-578) keeps every
entry a polynomial: after step ``k`` the entries are ``(k+1) x (k+1)`` minors and the
division by the previous pivot is exact.  Run on all rows (the Gauss-Jordan form of
Nakos, Turner and Williams, "Fraction-free algorithms for linear and polynomial
equations", SIGSAM Bull. 31, 1997) it turns ``[S_J | S_F]`` (``S_J`` square nonsingular)
into ``[D I | D S_J^-1 S_F]`` with ``D = +-det S_J``, which gives a polynomial kernel basis
of ``S`` (:func:`polynomial_kernel`).

:class:`Budget` counts what the exact route may spend, in terms and degrees (never time):
every polynomial formed is measured, and one over the budget raises
:class:`ExactRouteTooLarge`, whose message names the limit and what to fix.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from flint import fmpq_mpoly

from ..errors import ObscertError

__all__ = ["ExactRouteTooLarge", "Budget", "PolyMatrix", "determinant", "polynomial_kernel",
           "mat_mul", "is_zero_matrix"]

PolyMatrix = list[list[fmpq_mpoly]]


class ExactRouteTooLarge(ObscertError, ValueError):
    """The exact parametric route would exceed its size or degree budget.

    The message names the limit that was reached and what to do: fix some parameters
    (``fixed=``), raise the budget, or take the float route (the generic rank at sampled
    points, :func:`obscert.parametric.sampled_generic_rank`).
    """


@dataclass
class Budget:
    """Limits of the exact route, counted in polynomial terms, degrees and models.

    Attributes
    ----------
    max_terms : int
        Largest number of terms of any polynomial formed (entries, minors, gcds).
    max_degree : int
        Largest total degree of any polynomial formed.
    max_params : int
        Most symbolic parameters.
    max_models : int
        Most restricted models analysed (one per candidate component, recursively).
    max_groebner_length : int
        Largest Groebner basis (number of polynomials) tried for the lower-dimensional
        components; beyond it the route stops with :class:`ExactRouteTooLarge`.
    """

    max_terms: int = 200_000
    max_degree: int = 400
    max_params: int = 6
    max_models: int = 200
    max_groebner_length: int = 200
    models: int = field(default=0, init=False)
    largest_terms: int = field(default=0, init=False)
    largest_degree: int = field(default=0, init=False)

    def measure(self, p: fmpq_mpoly, what: str) -> fmpq_mpoly:
        terms = len(p)
        if terms > self.largest_terms:
            self.largest_terms = terms
            if terms > self.max_terms:
                raise ExactRouteTooLarge(
                    f"too large for the exact route: {what} has {terms} terms (budget max_terms="
                    f"{self.max_terms}); fix some parameters numerically (fixed=...), or use the "
                    f"float route (sampled_generic_rank)")
        if terms:
            deg = p.total_degree()
            if deg > self.largest_degree:
                self.largest_degree = deg
                if deg > self.max_degree:
                    raise ExactRouteTooLarge(
                        f"too large for the exact route: {what} has degree {deg} (budget "
                        f"max_degree={self.max_degree}); fix some parameters numerically "
                        f"(fixed=...), or use the float route (sampled_generic_rank)")
        return p

    def count_model(self) -> None:
        self.models += 1
        if self.models > self.max_models:
            raise ExactRouteTooLarge(
                f"too large for the exact route: more than {self.max_models} candidate components "
                f"to analyse (budget max_models); fix some parameters numerically (fixed=...)")


def _pick_pivot(m: PolyMatrix, k: int, rows: int) -> int | None:
    best, best_len = None, 0
    for i in range(k, rows):
        e = m[i][k]
        if not e.is_zero() and (best is None or len(e) < best_len):
            best, best_len = i, len(e)
    return best


def determinant(square: Sequence[Sequence[fmpq_mpoly]], budget: Budget) -> fmpq_mpoly:
    """``det`` of a square polynomial matrix by Bareiss elimination (row pivoting)."""
    m = [list(r) for r in square]
    n = len(m)
    if n == 0:
        raise ValueError("determinant of an empty matrix")
    ctx = m[0][0].context()
    sign = 1
    prev = ctx.constant(1)
    for k in range(n - 1):
        piv = _pick_pivot(m, k, n)
        if piv is None:
            return ctx.constant(0)
        if piv != k:
            m[k], m[piv] = m[piv], m[k]
            sign = -sign
        pk = m[k][k]
        for i in range(k + 1, n):
            aik = m[i][k]
            for j in range(k + 1, n):
                e = pk * m[i][j] - aik * m[k][j]
                m[i][j] = budget.measure(e / prev if not prev.is_one() else e, "a minor")
            m[i][k] = ctx.constant(0)
        prev = pk
    det = m[n - 1][n - 1]
    return det if sign > 0 else -det


def polynomial_kernel(S: Sequence[Sequence[fmpq_mpoly]], pivots: Sequence[int],
                      budget: Budget) -> tuple[fmpq_mpoly, PolyMatrix]:
    """``(D, K)``: ``D = +-det S[:, pivots] != 0`` and a kernel basis ``K`` of ``S``.

    ``S`` is ``r x n`` with ``S[:, pivots]`` nonsingular.  ``K`` is ``n x (n - r)``,
    polynomial, one column per non-pivot column ``j``: ``D e_j - sum_i G[i, j] e_(pivots_i)``
    with ``[D I | G]`` the fraction-free Gauss-Jordan form of ``[S_J | S_F]``.  Each column
    is divided by the gcd of its entries.
    """
    r = len(S)
    n = len(S[0])
    free = [j for j in range(n) if j not in pivots]
    order = list(pivots) + free
    m = [[S[i][j] for j in order] for i in range(r)]
    ctx = S[0][0].context()
    prev = ctx.constant(1)
    for k in range(r):
        piv = _pick_pivot(m, k, r)
        if piv is None:
            raise ValueError("the pivot columns of S are singular")
        m[k], m[piv] = m[piv], m[k]
        pk = m[k][k]
        for i in range(r):
            if i == k:
                continue
            aik = m[i][k]
            for j in range(n):
                if j == k:
                    continue
                e = pk * m[i][j] - aik * m[k][j]
                m[i][j] = budget.measure(e / prev if not prev.is_one() else e, "a kernel entry")
            m[i][k] = ctx.constant(0)
        prev = pk
    # now m = [D I | G] up to the row order of the pivots (diagonal entries all equal D)
    d = m[r - 1][r - 1] if r else ctx.constant(1)
    kernel: PolyMatrix = [[ctx.constant(0) for _ in free] for _ in range(n)]
    for c, j in enumerate(free):
        column = [ctx.constant(0)] * n
        column[j] = d
        for i in range(r):
            column[order[i]] = -m[i][r + c]
        g = ctx.constant(0)
        for e in column:
            if not e.is_zero():
                g = e if g.is_zero() else g.gcd(e)
        for i in range(n):
            kernel[i][c] = column[i] / g if not g.is_zero() else column[i]
    return d, kernel


def mat_mul(a: Sequence[Sequence[fmpq_mpoly]], b: Sequence[Sequence[fmpq_mpoly]],
            budget: Budget) -> PolyMatrix:
    """``a @ b`` for polynomial matrices (zero entries skipped)."""
    if not a or not b:
        return [[] for _ in a]
    ctx = b[0][0].context() if b[0] else a[0][0].context()
    cols = len(b[0])
    out: PolyMatrix = []
    for row in a:
        acc = [ctx.constant(0) for _ in range(cols)]
        for k, x in enumerate(row):
            if x.is_zero():
                continue
            for j in range(cols):
                y = b[k][j]
                if not y.is_zero():
                    acc[j] = acc[j] + x * y
        out.append([budget.measure(e, "an observability-matrix entry") for e in acc])
    return out


def is_zero_matrix(m: Sequence[Sequence[fmpq_mpoly]]) -> bool:
    return all(e.is_zero() for row in m for e in row)
