"""``parametric_observability``: the generic rank and exactly where it drops, cross-checked.

The model is a builder (with ``params`` symbolic and the rest ``fixed``,
:func:`~obscert.parametric.builders.symbolic_from_builder`) or a
:class:`~obscert.parametric.symbolic.SymbolicSystem`.  The locus is computed exactly
(:mod:`obscert.parametric.locus`) within a :class:`~obscert.parametric.fraction_free.Budget`;
then every component and the generic case are compared at random rational points with the
exact rank of the model there and with the float :func:`obscert.observability` of its
binary64 rounding (:class:`~obscert.parametric.analysis_result.PointCheck`).

The float route, :func:`sampled_generic_rank`, stays available for models beyond the
budget: the largest float rank at random points, a lower bound of the generic rank that
equals it with high probability (it says nothing about where the rank drops).
"""

from __future__ import annotations

import random
from collections.abc import Callable, Iterable, Mapping, Sequence
from fractions import Fraction
from math import lcm
from typing import Any

from flint import fmpq, fmpq_mat, fmpq_mpoly

from ..entry import entry_point
from ..errors import ModelError
from ..structure import observability
from ..system import LinearSystem
from .analysis_result import Component, Detectability, ModeVerdict, ParametricObservability, PointCheck
from .builders import symbolic_from_builder
from .fraction_free import Budget, ExactRouteTooLarge
from .locus import LocusNode, analyse_locus, node_equations
from .modes import mode_verdict
from .splitting import primitive
from .symbolic import SymbolicSystem

__all__ = ["parametric_observability", "sampled_generic_rank", "format_direction", "CHECKS_PER_COMPONENT"]

POINT_ATTEMPTS = 20
"""Random points of a component tried for one where the model's denominator does not vanish."""

CHECKS_PER_COMPONENT = 2
"""Random points compared on each component and at generic points."""


def _as_symbolic(model: Any, params: Sequence[str] | None, fixed: Mapping[str, Any] | None) -> SymbolicSystem:
    if isinstance(model, SymbolicSystem):
        if params is not None and tuple(params) != model.params:
            raise ModelError(f"the SymbolicSystem's parameters are {list(model.params)}, "
                             f"params= names {list(params)}")
        return model
    return symbolic_from_builder(model, list(params or ()), fixed)


@entry_point(models=())
def parametric_observability(
    model: str | Callable[..., LinearSystem] | SymbolicSystem,
    params: Sequence[str] | None = None,
    fixed: Mapping[str, Any] | None = None,
    *,
    budget: Budget | None = None,
    seed: int = 0,
    cross_check: bool = True,
) -> ParametricObservability:
    """Generic rank and rank-drop locus of a model with symbolic parameters, exactly.

    Parameters
    ----------
    model
        A builder name (``"sins16"``), a builder function, or a :class:`SymbolicSystem`.
    params
        The builder keywords left symbolic; a component of a vector keyword as
        ``"name[i]"`` (``"specific_force_body[0]"``).  Ignored for a SymbolicSystem.
    fixed
        The other keywords (and the other components of a vector keyword).
    budget
        Size limits of the exact route (:class:`Budget`); default ``Budget()``.
    seed
        Seed of the random points and combinations (the result does not depend on it,
        only the work does; the cross-check points do).
    cross_check
        Compare with the float :func:`obscert.observability` at random points.

    Returns
    -------
    ParametricObservability

    Raises
    ------
    ExactRouteTooLarge
        When the budget is exceeded (the message names what to fix).
    ModelError
        For bad parameters or a builder not multi-affine in them.
    """
    budget = budget or Budget()
    sym = _as_symbolic(model, params, fixed)
    if len(sym.params) > budget.max_params:
        raise ExactRouteTooLarge(
            f"too large for the exact route: {len(sym.params)} symbolic parameters (budget "
            f"max_params={budget.max_params}); fix some of {list(sym.params)} numerically (fixed=...)")
    rng = random.Random(seed)
    root = analyse_locus(sym, budget, rng)
    original = sym.params
    checks_rng = random.Random(seed + 1)
    components = tuple(_component(c, sym, root, original, checks_rng, cross_check) for c in root.children
                       ) + _algebraic(root)
    directions, states = _directions(root)
    den = sym.denominator()
    return ParametricObservability(
        params=original, n=sym.n, generic_rank=root.rank, components=components,
        unobservable_directions=directions, unobservable_states=states,
        modes=mode_verdict(sym, root.kernel),
        undefined="" if den.is_constant() else f"{primitive(den)} = 0",
        unresolved=_unique(", ".join(f"{primitive(e)} = 0" for e in eqs) for eqs in root.unresolved),
        no_real_points=_unique(", ".join(f"{primitive(e)} = 0" for e in eqs) for eqs in root.no_real),
        cross_check=_checks(sym, root, root, original, checks_rng) if cross_check else (),
        largest_terms=budget.largest_terms, models_analysed=budget.models,
    )


def _component(node: LocusNode, sym: SymbolicSystem, root: LocusNode, original: tuple[str, ...],
               rng: random.Random, cross_check: bool) -> Component:
    equations = tuple(f"{primitive(e)} = 0" for e in node_equations(node, original))
    directions, states = _directions(node)
    return Component(
        condition=equations,
        substitution=tuple((k, str(node.images[k])) for k in original if k in node.images),
        free=node.model.params, rank=node.rank, unobservable_directions=directions,
        unobservable_states=states, modes=mode_verdict(node.model, node.kernel),
        components=tuple(_component(c, sym, root, original, rng, cross_check) for c in node.children
                         ) + _algebraic(node),
        cross_check=_checks(sym, node, root, original, rng) if cross_check else (),
    )


def _unique(texts: Iterable[str]) -> tuple[str, ...]:
    return tuple(dict.fromkeys(texts))


def _algebraic(node: LocusNode) -> tuple[Component, ...]:
    out = []
    for equations, rank, real in node.algebraic:
        out.append(Component(
            condition=tuple(f"{primitive(e)} = 0" for e in equations), substitution=(), free=(),
            rank=rank, unobservable_directions=(), unobservable_states=(),
            modes=ModeVerdict(Detectability.UNDECIDED, "", reason=(
                "the points are algebraic numbers (roots of the last equation); the rank is "
                "exact (over the number field), directions and modes are not computed there")),
            real_points=real))
    return tuple(out)


def format_direction(column: Sequence[fmpq_mpoly], names: Sequence[str]) -> str:
    """``"g*alpha + d_w"``: a kernel vector as a combination of state names (primitive
    integer polynomial coefficients, the first one with a positive leading coefficient)."""
    nonzero = [(nm, c) for nm, c in zip(names, column) if not c.is_zero()]
    if not nonzero:
        return "0"
    scale = lcm(*[int(q.q) for _, c in nonzero for q in c.coeffs()])
    sign = 1 if nonzero[0][1].leading_coefficient() > 0 else -1
    parts = []
    for k, (nm, c) in enumerate(nonzero):
        c = c * (sign * scale)
        neg = len(c) == 1 and c.leading_coefficient() < 0
        mag = -c if neg else c
        text = nm if mag.is_one() else (f"{mag}*{nm}" if len(mag) == 1 else f"({mag})*{nm}")
        parts.append(("-" if neg else "") + text if k == 0 else ("- " if neg else "+ ") + text)
    return " ".join(parts)


def _directions(node: LocusNode) -> tuple[tuple[str, ...], tuple[str, ...]]:
    names = node.model.state_names
    d = len(node.kernel[0]) if node.kernel and node.kernel[0] else 0
    if node.rank == node.model.n or d == 0:
        return (), ()
    columns = [[node.kernel[i][j] for i in range(node.model.n)] for j in range(d)]
    present = tuple(nm for i, nm in enumerate(names) if any(not col[i].is_zero() for col in columns))
    return tuple(format_direction(col, names) for col in columns), present


def _exact_rank(sym: SymbolicSystem, point: Mapping[str, Fraction]) -> int:
    a, c = sym.at(point)
    blocks = [c]
    for _ in range(sym.n - 1):
        blocks.append(blocks[-1] * a)
    rows = [[blocks[k][i, j] for j in range(sym.n)] for k in range(sym.n) for i in range(sym.p)]
    return int(fmpq_mat(rows).rank())


def _random_value(rng: random.Random) -> Fraction:
    num = rng.choice([k for k in range(-9, 10) if k])
    return Fraction(num, rng.choice([1, 2, 3, 4, 5]))


def _expected(node: LocusNode, point_node: LocusNode, original: tuple[str, ...],
              point: Mapping[str, Fraction]) -> int:
    """Rank the analysis predicts at ``point``: that of the deepest component holding it."""
    for child in node.children:
        if _on(child, original, point):
            return _expected(child, point_node, original, point)
    return node.rank


def _on(node: LocusNode, original: tuple[str, ...], point: Mapping[str, Fraction]) -> bool:
    for eq in node_equations(node, original):
        if eq(*[_q(point[nm]) for nm in original]) != 0:
            return False
    return True


def _q(x: Fraction) -> fmpq:
    return fmpq(x.numerator, x.denominator)


def _checks(sym: SymbolicSystem, node: LocusNode, root: LocusNode, original: tuple[str, ...],
            rng: random.Random) -> tuple[PointCheck, ...]:
    out = []
    den = sym.denominator()
    free = node.model.params
    for _ in range(CHECKS_PER_COMPONENT):
        for _attempt in range(POINT_ATTEMPTS):
            values = {nm: _random_value(rng) for nm in free}
            point = dict(values)
            for name, phi in node.images.items():
                v = fmpq(phi(*[_q(values[nm]) for nm in free]))
                point[name] = Fraction(int(v.p), int(v.q))
            if den(*[_q(point[nm]) for nm in original]) != 0 and not any(
                    _on(c, original, point) for c in node.children):
                break
        else:
            continue
        exact = _exact_rank(sym, point)
        floating = observability(sym.float_system(point)).rank
        out.append(PointCheck(tuple((nm, str(point[nm])) for nm in original),
                              _expected(root, node, original, point), exact, floating))
    return tuple(out)


def sampled_generic_rank(model: str | Callable[..., LinearSystem] | SymbolicSystem,
                         params: Sequence[str] | None = None, fixed: Mapping[str, Any] | None = None,
                         *, points: int = 8, seed: int = 0) -> int:
    """The float route: the largest :func:`obscert.observability` rank at ``points`` random
    parameter points (a lower bound of the generic rank, equal to it with high
    probability; no statement about where the rank drops)."""
    sym = _as_symbolic(model, params, fixed)
    rng = random.Random(seed)
    den = sym.denominator()
    best = 0
    for _ in range(points):
        point = {nm: _random_value(rng) for nm in sym.params}
        if den(*[_q(point[nm]) for nm in sym.params]) == 0:
            continue
        best = max(best, observability(sym.float_system(point)).rank)
    return best

