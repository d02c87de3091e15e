"""The rank-drop locus of a symbolic model, by recursion on rationally parametrised pieces.

Let ``r`` be the generic rank (:func:`~obscert.parametric.generic_rank.generic_rank`) and
``m_0, ..., m_k`` the maximal minors it returns, ``G = gcd(m_i)``, ``h_i = m_i / G``.
Every point where the rank drops is a common zero of all ``r x r`` minors, hence of the
``m_i``, hence lies in ``V(G)`` or in ``V(h_0, ..., h_k)``:

* ``V(G)``: the union of ``V(q)`` over the irreducible factors ``q`` of ``G`` (the
  codimension-one candidates);
* ``V(h)``: lower-dimensional candidates, split into pieces by
  :func:`~obscert.parametric.splitting.split_zeros` (a Groebner basis ``{1}`` proves
  there are none).

A piece left as ``q(x) = 0`` with ``q`` irreducible of degree two or more in the last free
parameter (algebraic points) is decided over the number field ``Q[x]/(q)``
(:func:`~obscert.parametric.algebraic.rank_at_roots`): kept as an *algebraic* component
when the rank drops there, dropped (proven spurious) when it does not.  A set shown to have
no real points beyond the pieces split off with it
(:class:`~obscert.parametric.splitting.NoRealPoints`) is kept as *no real points*.  Other
unsolved pieces are kept as *unresolved* equations.

Each candidate piece is parametrised, the model is restricted to it and analysed in the
same way (a piece on which a denominator of the model vanishes is outside the model and
skipped): if its generic rank is below ``r`` it is a component (and its own analysis gives
where the rank drops further inside it); if not, the points of it where the rank drops
are those of its own components, which are added here.  The recursion ends because every
piece has fewer free parameters.  Candidates come from random combinations of minors, so
spurious candidates occur; each is decided exactly by the restricted rank, so the result
does not depend on the random choices (only the work does).  A piece contained in another
component is dropped (that component's own analysis covers it).
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from fractions import Fraction

from flint import fmpq_mpoly

from .algebraic import has_real_root, rank_at_roots, rank_on_hypersurface_sample
from .fraction_free import Budget, PolyMatrix
from .generic_rank import generic_rank
from .rational_functions import RationalFunction, parameter_context
from .splitting import NoRealPoints, Piece, Unresolved, primitive, split_zeros
from .symbolic import SymbolicSystem

__all__ = ["LocusNode", "analyse_locus", "node_equations", "contains", "unique_algebraic"]

SPURIOUS_SAMPLES = 3
"""Random points of a hypersurface sampled for the full rank before its rank drop is kept."""

AlgebraicEntry = tuple[tuple[fmpq_mpoly, ...], int, bool]
"""An algebraic component: its equations (original parameters), rank, whether it has real points."""


@dataclass
class LocusNode:
    """A family: ``model`` in its free parameters, ``images`` of the eliminated ones (polynomials
    in ``model.params``), its generic rank and kernel, the components inside it."""

    model: SymbolicSystem
    images: dict[str, fmpq_mpoly]
    rank: int
    kernel: PolyMatrix
    children: list[LocusNode] = field(default_factory=list)
    unresolved: list[tuple[fmpq_mpoly, ...]] = field(default_factory=list)
    algebraic: list[AlgebraicEntry] = field(default_factory=list)
    no_real: list[tuple[fmpq_mpoly, ...]] = field(default_factory=list)


def _gcd(polys: tuple[fmpq_mpoly, ...]) -> fmpq_mpoly:
    g = polys[0]
    for p in polys[1:]:
        g = g.gcd(p)
    return g


def analyse_locus(model: SymbolicSystem, budget: Budget, rng: random.Random,
                  images: dict[str, fmpq_mpoly] | None = None, original: tuple[str, ...] | None = None
                  ) -> LocusNode:
    """The :class:`LocusNode` tree of ``model`` (see the module docstring)."""
    budget.count_model()
    original = original or model.params
    gr = generic_rank(model, budget, rng, combinations=len(model.params) + 1)
    node = LocusNode(model, dict(images or {}), gr.rank, gr.kernel)
    if gr.rank == 0 or not model.params or not gr.minors:
        return node
    g = _gcd(gr.minors)
    pieces: list[Piece | Unresolved | NoRealPoints] = []
    if not g.is_constant():
        pieces.extend(split_zeros([g], budget))
    quotients = [m / g for m in gr.minors]
    if not any(q.is_constant() for q in quotients):
        pieces.extend(split_zeros(quotients, budget))
    for piece in pieces:
        composed = _compose(node, piece)
        try:
            restricted = model.restricted(piece.free, _images_as_functions(model, piece))
        except ZeroDivisionError:
            continue  # the piece lies where the model is undefined (a denominator vanishes)
        if isinstance(piece, (Unresolved, NoRealPoints)):
            where = LocusNode(restricted, composed, node.rank, [])
            equations = tuple(node_equations(where, original)) + tuple(
                _lift_equation(e, piece.free, original) for e in piece.equations)
            if isinstance(piece, NoRealPoints):
                node.no_real.append(equations)
                continue
            if len(piece.free) == 1 and len(piece.equations) == 1:
                rank = rank_at_roots(restricted, piece.equations[0])
                if rank < node.rank:
                    node.algebraic.append((equations, rank, has_real_root(piece.equations[0])))
            elif len(piece.equations) == 1 and _spurious(restricted, piece.equations[0], node.rank, rng):
                pass  # the rank does not drop on this hypersurface (proven at sampled points)
            else:
                node.unresolved.append(equations)
            continue
        child = analyse_locus(restricted, budget, rng, composed, original)
        if child.rank < node.rank:
            node.children.append(child)
        else:
            node.children.extend(child.children)
        node.unresolved.extend(child.unresolved)
        node.no_real.extend(child.no_real)
        if child.rank >= node.rank:
            node.algebraic.extend(child.algebraic)
    node.children = _prune(node.children, original)
    node.algebraic = unique_algebraic(node.algebraic)
    return node


def unique_algebraic(entries: list[AlgebraicEntry]) -> list[AlgebraicEntry]:
    """``entries`` with each set (the same equations up to a constant factor and order,
    reached from several pieces) kept once, first occurrence first."""
    out = []
    seen: set[frozenset[str]] = set()
    for entry in entries:
        key = frozenset(str(primitive(e)) for e in entry[0])
        if key not in seen:
            seen.add(key)
            out.append(entry)
    return out


def _spurious(model: SymbolicSystem, q: fmpq_mpoly, rank: int, rng: random.Random) -> bool:
    """Whether the rank at some sampled points of ``q = 0`` already equals ``rank``."""
    degrees = q.degrees()
    x = max(range(len(degrees)), key=lambda i: degrees[i])
    for _ in range(SPURIOUS_SAMPLES):
        values = {nm: Fraction(rng.randint(-40, 40), rng.randint(1, 7))
                  for i, nm in enumerate(model.params) if i != x}
        if rank_on_hypersurface_sample(model, q, values) >= rank:
            return True
    return False


def _images_as_functions(model: SymbolicSystem, piece: Piece | Unresolved | NoRealPoints
                         ) -> dict[str, RationalFunction]:
    return {k: RationalFunction(v) for k, v in piece.images.items()}


def _compose(node: LocusNode, piece: Piece | Unresolved | NoRealPoints) -> dict[str, fmpq_mpoly]:
    """Images of every eliminated original parameter in the piece's free parameters."""
    ctx = parameter_context(piece.free)
    gens = [piece.images[nm] if nm in piece.images else ctx.gen(piece.free.index(nm))
            for nm in node.model.params]
    out = {k: (v.compose(*gens, ctx=ctx) if gens else ctx.constant(v.leading_coefficient()
                                                                    if not v.is_zero() else 0))
           for k, v in node.images.items()}
    out.update(piece.images)
    return out


def _lift_equation(e: fmpq_mpoly, free: tuple[str, ...], original: tuple[str, ...]) -> fmpq_mpoly:
    ctx = parameter_context(original)
    return e.compose(*[ctx.gen(original.index(nm)) for nm in free], ctx=ctx) if free else ctx.constant(
        e.leading_coefficient() if not e.is_zero() else 0)


def node_equations(node: LocusNode, original: tuple[str, ...]) -> list[fmpq_mpoly]:
    """``x - phi_x`` for every eliminated parameter, as polynomials in ``original``."""
    ctx = parameter_context(original)
    free = node.model.params
    lift = [ctx.gen(original.index(nm)) for nm in free]
    out = []
    for name in original:
        if name in node.images:
            phi = node.images[name]
            lifted = phi.compose(*lift, ctx=ctx) if lift else ctx.constant(
                phi.leading_coefficient() if not phi.is_zero() else 0)
            out.append(ctx.gen(original.index(name)) - lifted)
    return out


def contains(outer: LocusNode, inner: LocusNode, original: tuple[str, ...]) -> bool:
    """Whether every point of ``inner`` lies on ``outer`` (its equations vanish there)."""
    ctx = parameter_context(inner.model.params)
    point = [inner.images[nm] if nm in inner.images else ctx.gen(inner.model.params.index(nm))
             for nm in original]
    for eq in node_equations(outer, original):
        value = eq.compose(*point, ctx=ctx) if point else eq
        if not value.is_zero():
            return False
    return True


def _prune(children: list[LocusNode], original: tuple[str, ...]) -> list[LocusNode]:
    kept: list[LocusNode] = []
    for i, c in enumerate(children):
        redundant = False
        for j, o in enumerate(children):
            if i == j or not contains(o, c, original):
                continue
            if not contains(c, o, original) or j < i:
                redundant = True
                break
        if not redundant:
            kept.append(c)
    return kept
