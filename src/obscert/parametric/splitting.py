"""The common zeros of polynomials as a union of rationally parametrised pieces.

:func:`split_zeros` writes ``V(f_1, ..., f_m)`` (complex zeros) as a finite union of
*pieces*, each a substitution ``x_j = phi_j(free)`` of some parameters by polynomials in the
others, by recursion on factors: with ``g`` the shortest of the polynomials that has a
factor solvable as below (in one parameter: their gcd, whose zeros are the common zeros; a
Groebner basis replaces the polynomials first when it is within :data:`QUICK_GROEBNER`), ``V
= union over the irreducible factors q of g of V(q, f_1, ..., f_m)``, and a factor ``q = c x
+ d`` with ``c`` a nonzero constant is solved for ``x`` and substituted everywhere. A branch
that reaches a nonzero constant is empty. The union is exact: every common zero lies on one
piece and every point of a piece is a common zero. A factor that is not of degree one with a
constant coefficient in some parameter cannot be solved this way: a Groebner basis of the
branch (FLINT's Buchberger, ``fmpz_mpoly_vec.buchberger_naive``, within the budget) equal to
``{1}`` proves it empty; in two free parameters it is then decided by elimination
(:func:`~obscert.parametric.plane.plane_points`): its finitely many points become pieces
(a rational point, or ``x = phi(y)`` over the roots of an irreducible ``r(y)``, returned as
the one-parameter :class:`Unresolved` ``r(y) = 0``), a curve without real branches a
:class:`NoRealPoints` beside the pieces holding its real points; what is left is returned
as *unresolved*, never dropped.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from math import gcd, lcm
from typing import Any

from flint import fmpq_mpoly, fmpq_mpoly_ctx, fmpz_mpoly, fmpz_mpoly_ctx, fmpz_mpoly_vec

from .fraction_free import Budget, ExactRouteTooLarge
from .plane import plane_points
from .rational_functions import parameter_context

__all__ = ["Piece", "Unresolved", "NoRealPoints", "split_zeros", "primitive", "QUICK_GROEBNER"]

QUICK_GROEBNER = (40, 4000, 16384)
"""Limits (basis length, terms, coefficient bits) of the Groebner basis tried first on a
branch; beyond them the branch is split on the factors of its shortest polynomial."""


@dataclass(frozen=True, eq=False)
class Piece:
    """``{x_j = images[x_j]}``: ``free`` are the remaining parameters; ``images`` maps every
    substituted parameter to a polynomial in the context of ``free``."""

    free: tuple[str, ...]
    images: dict[str, fmpq_mpoly]


@dataclass(frozen=True, eq=False)
class Unresolved:
    """A branch whose equations (``= 0``, in ``free`` after ``images``) could not be solved."""

    free: tuple[str, ...]
    images: dict[str, fmpq_mpoly]
    equations: tuple[fmpq_mpoly, ...]


@dataclass(frozen=True, eq=False)
class NoRealPoints:
    """A set (equations ``= 0`` in ``free`` after ``images``) whose real points all lie on
    the pieces returned with it; its other (complex) points are not decided."""

    free: tuple[str, ...]
    images: dict[str, fmpq_mpoly]
    equations: tuple[fmpq_mpoly, ...]


Split = list[Piece | Unresolved | NoRealPoints]


def primitive(p: fmpq_mpoly) -> fmpq_mpoly:
    """``p`` divided by its content, leading coefficient positive (a canonical equation)."""
    if p.is_zero():
        return p
    ctx = p.context()
    zctx = fmpz_mpoly_ctx.get(ctx.names(), "degrevlex")
    z = _to_fmpz(p, zctx)
    coeffs = [int(x) for x in z.coeffs()]
    g = 0
    for x in coeffs:
        g = gcd(g, x)
    sign = 1 if coeffs[0] > 0 else -1
    return ctx.from_dict({m: int(x) // g * sign for m, x in zip(z.monoms(), coeffs)})


def _to_fmpz(p: fmpq_mpoly, zctx: fmpz_mpoly_ctx) -> fmpz_mpoly:
    dens = [int(x.q) for x in p.coeffs()]
    scale = lcm(*dens) if dens else 1
    return zctx.from_dict({m: int(x * scale) for m, x in zip(p.monoms(), p.coeffs())})


def _groebner(polys: Sequence[fmpq_mpoly], ctx: fmpq_mpoly_ctx, budget: Budget,
              limits: tuple[int, int, int] | None = None) -> list[fmpq_mpoly] | None:
    """A Groebner basis of ``polys``; beyond ``limits`` None, beyond the budget an error."""
    zctx = fmpz_mpoly_ctx.get(ctx.names(), "degrevlex")
    vec = fmpz_mpoly_vec([_to_fmpz(p, zctx) for p in polys], zctx)
    quick = limits is not None
    limits = limits or (budget.max_groebner_length, budget.max_terms, 64 * budget.max_degree + 4096)
    outcome: Any = vec.buchberger_naive(limits=limits)
    basis, done = outcome
    if not done and quick:
        return None
    if not done:
        raise ExactRouteTooLarge(
            f"too large for the exact route: the Groebner basis of {len(polys)} minors in "
            f"{list(ctx.names())} exceeds its budget (max_groebner_length="
            f"{budget.max_groebner_length}, max_terms={budget.max_terms}); fix some parameters "
            f"numerically (fixed=...)")
    out = []
    for q in basis:
        monoms: list[tuple[int, ...]] = list(q.monoms())
        poly = ctx.from_dict({m: int(x) for m, x in zip(monoms, q.coeffs())})
        out.append(budget.measure(poly, "a Groebner basis element"))
    return out


def _solvable(q: fmpq_mpoly) -> int | None:
    """Index of a variable in which ``q`` is ``c x + d`` with ``c`` constant, if any
    (the one whose elimination leaves the fewest terms)."""
    best, best_len = None, 0
    for i, deg in enumerate(q.degrees()):
        if deg != 1:
            continue
        ctx = q.context()
        x = ctx.gen(i)
        d = q.subs({ctx.names()[i]: 0})
        c = (q - d) / x
        if c.is_constant() and (best is None or len(d) < best_len):
            best, best_len = i, len(d)
    return best


def split_zeros(polys: Sequence[fmpq_mpoly], budget: Budget) -> Split:
    """The pieces of ``V(polys)`` (see the module docstring); ``[]`` if there is no zero."""
    if not polys:
        raise ValueError("split_zeros needs at least one polynomial")
    ctx = polys[0].context()
    return _split([p for p in polys if not p.is_zero()], ctx, tuple(ctx.names()), {}, budget)


def _split(polys: list[fmpq_mpoly], ctx: fmpq_mpoly_ctx, free: tuple[str, ...],
           images: dict[str, fmpq_mpoly], budget: Budget, reduced: bool = False
           ) -> Split:
    """Pieces of ``V(polys)``; ``reduced``: ``polys`` is a Groebner basis already."""
    if any(p.is_constant() for p in polys):
        return []
    if not polys:
        return [Piece(free, images)]
    if len(free) == 1:  # univariate: the common zeros are those of the gcd
        g = polys[0]
        for p in polys[1:]:
            g = g.gcd(p)
        if g.is_constant():
            return []
        polys = [g]
    if not reduced and len(polys) > 1:  # a basis first when it comes cheaply: it shows factors
        quick = _groebner(polys, ctx, budget, QUICK_GROEBNER)
        if quick is not None:
            return _split([b for b in quick if not b.is_zero()], ctx, free, images, budget, reduced=True)
    chosen = None
    for g in sorted(polys, key=len):
        _, factors = g.factor()
        if any(_solvable(q) is not None for q, _ in factors):
            chosen = g
            break
    if chosen is None:
        if len(free) == 1:
            _, factors = polys[0].factor()
            return [Unresolved(free, images, (primitive(q),)) for q, _ in factors]
        if reduced:
            return _unsolved(polys, free, images, budget)
        limits = (budget.max_groebner_length, budget.max_terms, 64 * budget.max_degree + 4096)
        full = _groebner(polys, ctx, budget, limits)
        if full is None:  # beyond the budget: kept, unresolved
            return _unsolved(polys, free, images, budget)
        basis = [b for b in full if not b.is_zero()]
        return _split(basis, ctx, free, images, budget, reduced=True)
    others = [p for p in polys if p is not chosen]
    out: Split = []
    for q, _mult in chosen.factor()[1]:
        i = _solvable(q)
        if i is None:  # V(q, others): a smaller set of polynomials of lower total degree
            out.extend(_split([q, *others], ctx, free, images, budget))
        else:
            out.extend(_substitute(q, i, polys, ctx, free, images, budget))
    return out


def _substitute(q: fmpq_mpoly, i: int, polys: list[fmpq_mpoly], ctx: fmpq_mpoly_ctx,
                free: tuple[str, ...], images: dict[str, fmpq_mpoly], budget: Budget
                ) -> Split:
    """The branch ``q = 0`` solved for ``free[i]``: substituted everywhere, then split."""
    name = free[i]
    d = q.subs({name: 0})
    c = (q - d) / ctx.gen(i)
    solution = -d / c
    rest = tuple(nm for nm in free if nm != name)
    sub_ctx = parameter_context(rest)
    lifted = [sub_ctx.gen(rest.index(nm)) if nm != name else None for nm in free]
    sol = solution.compose(*[lf if lf is not None else sub_ctx.constant(0) for lf in lifted],
                           ctx=sub_ctx)
    gens = [lf if lf is not None else sol for lf in lifted]
    new_images = {k: v.compose(*gens, ctx=sub_ctx) for k, v in images.items()}
    new_images[name] = sol
    new_polys = [budget.measure(b.compose(*gens, ctx=sub_ctx), "a substituted minor") for b in polys]
    return _split([p for p in new_polys if not p.is_zero()], sub_ctx, rest, new_images, budget)


def _unsolved(polys: list[fmpq_mpoly], free: tuple[str, ...], images: dict[str, fmpq_mpoly],
              budget: Budget) -> Split:
    """A branch no factor of which is solvable: in two free parameters decided by
    :func:`~obscert.parametric.plane.plane_points`, else unresolved."""
    if len(free) != 2:
        return [Unresolved(free, images, tuple(primitive(b) for b in polys))]
    decided = plane_points(polys, budget)
    out: Split = []
    for pts in decided.points:
        if pts.r.degree() == 1:  # a rational point
            theta = -pts.r.coeffs()[0] / pts.r.coeffs()[1]
            ctx0 = parameter_context(())
            values = {pts.root_of: ctx0.constant(theta), pts.solved: ctx0.constant(pts.phi(theta))}
            out.append(Piece((), _compose_images(images, free, values, ctx0)))
            continue
        ctx1 = parameter_context((pts.root_of,))
        t = ctx1.gen(0)
        phi = sum((t ** k * c for k, c in enumerate(pts.phi.coeffs())), ctx1.constant(0))
        r = sum((t ** k * c for k, c in enumerate(pts.r.coeffs())), ctx1.constant(0))
        values = {pts.root_of: t, pts.solved: phi}
        out.append(Unresolved((pts.root_of,), _compose_images(images, free, values, ctx1), (primitive(r),)))
    for q in decided.no_real:
        out.append(NoRealPoints(free, images, (primitive(q),)))
    for eqs in decided.undecided:
        out.append(Unresolved(free, images, tuple(primitive(e) for e in eqs)))
    return out


def _compose_images(images: dict[str, fmpq_mpoly], free: tuple[str, ...],
                    values: dict[str, fmpq_mpoly], ctx: fmpq_mpoly_ctx) -> dict[str, fmpq_mpoly]:
    """``images`` after ``free[i] = values[free[i]]`` (polynomials of ``ctx``), plus the
    eliminated ones of ``free``."""
    gens = [values[nm] for nm in free]
    out = {k: v.compose(*gens, ctx=ctx) for k, v in images.items()}
    out.update({nm: values[nm] for nm in free if ctx.nvars() == 0 or nm not in ctx.names()})
    return out
