"""Symbolic evaluation of a model builder: chosen keywords left as parameters.

The builders of :mod:`obscert.models` are float functions of their keywords.  The
parameters asked for here enter them *multi-affinely*: a Markov rate, a gravity value, a
specific-force component appears in the matrices as ``c * p`` and a correlation time as
``c / tau`` (:data:`RECIPROCAL_KEYWORDS`).  With ``u_i = p_i`` (or ``1 / p_i``) such a
builder is

    M(u) = sum over subsets S of {1..k} of  M_S * prod_{i in S} (u_i - 1),

and the coefficients are read off the builder itself at the ``2^k`` corners
``u in {1, 2}^k`` by Moebius inversion, ``M_S = sum_{T in S} (-1)^{|S - T|} M(1 + 1_T)``,
in exact rational arithmetic on the values the builder returns, each read as the shortest
decimal that rounds to it (:func:`~obscert.parametric.rational_functions.exact_number`:
``0.025`` is ``1/40``, so that conditions read as the data were written; a computed
entry such as ``sin(0.1)`` becomes a 17-digit decimal within half an ulp of the builder's
number).  No model equation is restated: the symbolic model is the builder's own.  Where
the builder's arithmetic is exact (products by 0, 1, 2, sums with zero: every case of the
seed models and of ``ned15`` at a level attitude) the coefficients are exactly the
builder's numbers; otherwise a coefficient below the rounding level of the probes
(``|M_S| <= 2^k * 8 eps max |M(T)|``) is set to zero and the others are within rounding
of the builder's.

The extraction is then checked at :data:`CHECK_POINTS` further points ``u`` (values
``3, 1/2, 5/4, ...``): the builder's matrices there must equal the symbolic model's within
``16 k eps`` of the entries' scale; a keyword that does not enter multi-affinely (an
attitude angle, a velocity) fails this check with a :class:`~obscert.errors.ModelError`
that names it.  The fixed keywords are passed to the builder as given.
"""

from __future__ import annotations

import inspect
import itertools
import re
from collections.abc import Callable, Mapping, Sequence
from fractions import Fraction
from typing import Any

import numpy as np

from ..errors import ModelError
from ..models import BUILDERS
from ..system import LinearSystem
from .rational_functions import RationalFunction, exact_number, parameter_context
from .symbolic import SymbolicSystem

__all__ = ["RECIPROCAL_KEYWORDS", "CHECK_POINTS", "ParameterRef", "parse_parameter",
           "symbolic_from_builder", "resolve_builder"]

SCALE_FLOOR = 1e-300
"""Floor of the entry size in the error bound, so that an all-zero matrix gets a bound of zero size."""

RECIPROCAL_KEYWORDS: Mapping[str, frozenset[str]] = {
    "ned15": frozenset({"tau_gyro", "tau_accel"}),
    "sins16": frozenset({"earth_radius"}),
}
"""Builder keywords entering as ``c / p`` (correlation times, a radius), per builder name."""

CHECK_POINTS = 3
"""Points beyond the corners at which the extracted model is compared with the builder."""

_EPS = float(np.finfo(float).eps)
_CHECK_VALUES = (Fraction(3), Fraction(1, 2), Fraction(5, 4), Fraction(7, 3), Fraction(3, 8))
_REF = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")


class ParameterRef:
    """A parameter: a builder keyword, or component ``index`` of a vector keyword."""

    __slots__ = ("keyword", "index", "name")

    def __init__(self, keyword: str, index: int | None):
        self.keyword, self.index = keyword, index
        self.name = keyword if index is None else f"{keyword}[{index}]"


def parse_parameter(text: str) -> ParameterRef:
    """``"g"`` or ``"specific_force_body[0]"`` as a :class:`ParameterRef`."""
    m = _REF.match(text) if isinstance(text, str) else None
    if m is None:
        raise ModelError(f"a parameter must be a keyword or keyword[index], found {text!r}")
    return ParameterRef(m.group(1), None if m.group(2) is None else int(m.group(2)))


def resolve_builder(model: str | Callable[..., LinearSystem]) -> tuple[str, Callable[..., LinearSystem]]:
    """``(name, function)`` of a builder given by its :data:`~obscert.models.BUILDERS` key
    or as a callable (its name is then the function's)."""
    if isinstance(model, str):
        if model not in BUILDERS:
            raise ModelError(f"unknown model builder {model!r}; known builders: {sorted(BUILDERS)}")
        return model, BUILDERS[model]
    if callable(model):
        for key, fn in BUILDERS.items():
            if fn is model:
                return key, fn
        return getattr(model, "__name__", "builder"), model
    raise ModelError(f"model must be a builder name, a builder function or a SymbolicSystem, "
                     f"found {type(model).__name__}")


def _keyword_values(fn: Callable[..., LinearSystem], name: str, refs: Sequence[ParameterRef],
                    fixed: Mapping[str, Any]) -> dict[str, Any]:
    signature = inspect.signature(fn)
    known = list(signature.parameters)
    for key in list(fixed) + [r.keyword for r in refs]:
        if key not in known:
            raise ModelError(f"builder {name!r} has no parameter {key!r}; accepted: {known}")
    scalar_symbolic = {r.keyword for r in refs if r.index is None}
    clash = sorted(scalar_symbolic & set(fixed))
    if clash:
        raise ModelError(f"{clash} are both parameters and fixed")
    values: dict[str, Any] = dict(fixed)
    for r in refs:
        if r.index is None or r.keyword in values:
            continue
        default = signature.parameters[r.keyword].default
        if default is inspect.Parameter.empty or default is None:
            raise ModelError(f"parameter {r.name}: give the other components of {r.keyword!r} "
                             f"in fixed= (e.g. fixed={{{r.keyword!r}: [...]}})")
        values[r.keyword] = default
    for r in refs:
        if r.index is not None:
            vec = values[r.keyword]
            if np.ndim(vec) == 2:  # a matrix keyword: its entries row by row
                vec = list(np.ravel(np.asarray(vec, dtype=float)))
            if np.ndim(vec) != 1 or not 0 <= r.index < len(vec):
                raise ModelError(f"parameter {r.name}: {r.keyword!r} has no component {r.index} "
                                 f"(value {vec!r})")
            values[r.keyword] = [float(x) for x in vec]
    return values


def _build(fn: Callable[..., LinearSystem], base: Mapping[str, Any], refs: Sequence[ParameterRef],
           reciprocal: frozenset[str], u: Sequence[Fraction]) -> LinearSystem:
    kw = {k: (list(v) if isinstance(v, list) else v) for k, v in base.items()}
    for r, ui in zip(refs, u):
        value = float(1 / ui) if r.keyword in reciprocal else float(ui)
        if r.index is None:
            kw[r.keyword] = value
        else:
            kw[r.keyword][r.index] = value
    return fn(**kw)


def _stack(sys: LinearSystem) -> list[list[Fraction]]:
    return [[exact_number(float(x)) for x in row] for row in np.vstack([sys.A, sys.C])]


def symbolic_from_builder(model: str | Callable[..., LinearSystem], params: Sequence[str],
                          fixed: Mapping[str, Any] | None = None) -> SymbolicSystem:
    """The builder's model with ``params`` symbolic and the other keywords ``fixed``.

    Parameters
    ----------
    model
        A key of :data:`obscert.models.BUILDERS` or a builder function.
    params
        Keywords (``"g"``: a scalar keyword, or every component of a vector keyword with
        one symbol) or components ``"name[i]"`` of vector keywords (of a matrix keyword
        such as ``sins16``'s ``dcm``: entry ``i`` row by row).
    fixed
        Other keywords of the builder (and the other components of a vector keyword).

    Raises
    ------
    ModelError
        For an unknown keyword, a keyword the builder is not multi-affine in (see the
        module docstring), a repeated parameter, or values the builder rejects.
    """
    name, fn = resolve_builder(model)
    refs = [parse_parameter(p) for p in params]
    names = [r.name for r in refs]
    if not refs or len(set(names)) != len(names):
        raise ModelError(f"params must name one or more distinct parameters, found {list(params)}")
    reciprocal = RECIPROCAL_KEYWORDS.get(name, frozenset())
    base = _keyword_values(fn, name, refs, dict(fixed or {}))
    k = len(refs)
    corners: dict[tuple[int, ...], list[list[Fraction]]] = {}
    nominal: LinearSystem | None = None
    for t in itertools.product((0, 1), repeat=k):
        sys = _build(fn, base, refs, reciprocal, [Fraction(1 + b) for b in t])
        if nominal is None:
            nominal = sys
        corners[t] = _stack(sys)
    assert nominal is not None
    n, rows = nominal.n, nominal.n + nominal.p
    scale = max((abs(x) for m in corners.values() for row in m for x in row), default=Fraction(0))
    floor = Fraction(2**k * 8 * _EPS) * scale
    ctx = parameter_context(names)
    gens = [RationalFunction.generator(ctx, nm) for nm in names]
    shifted = [(1 / g if r.keyword in reciprocal else g) - 1 for r, g in zip(refs, gens)]
    coeffs: dict[tuple[int, ...], list[list[Fraction]]] = {}
    for s in itertools.product((0, 1), repeat=k):
        acc = [[Fraction(0)] * n for _ in range(rows)]
        for t in itertools.product(*[(0, 1) if b else (0,) for b in s]):
            sign = -1 if (sum(s) - sum(t)) % 2 else 1
            m = corners[t]
            for i in range(rows):
                for j in range(n):
                    acc[i][j] += sign * m[i][j]
        if sum(s) and any(abs(x) <= floor and x != 0 for row in acc for x in row):
            acc = [[Fraction(0) if abs(x) <= floor else x for x in row] for row in acc]
        coeffs[s] = acc
    monomials = {s: _product([shifted[i] for i in range(k) if s[i]], ctx) for s in coeffs}
    entries = [[_combine(coeffs, monomials, i, j, ctx) for j in range(n)] for i in range(rows)]
    symbolic = SymbolicSystem(tuple(names), tuple(tuple(r) for r in entries[:n]),
                              tuple(tuple(r) for r in entries[n:]), tuple(nominal.state_names),
                              tuple(nominal.output_names),
                              None if nominal.dt is None else Fraction(nominal.dt))
    _check(symbolic, fn, base, refs, reciprocal, name)
    return symbolic


def _product(factors: Sequence[RationalFunction], ctx: Any) -> RationalFunction:
    out = RationalFunction(ctx.constant(1))
    for f in factors:
        out = out * f
    return out


def _combine(coeffs: Mapping[tuple[int, ...], list[list[Fraction]]],
             monomials: Mapping[tuple[int, ...], RationalFunction], i: int, j: int,
             ctx: Any) -> RationalFunction:
    out = RationalFunction(ctx.constant(0))
    for s, m in coeffs.items():
        if m[i][j]:
            out = out + monomials[s] * m[i][j]
    return out


def _check(symbolic: SymbolicSystem, fn: Callable[..., LinearSystem], base: Mapping[str, Any],
           refs: Sequence[ParameterRef], reciprocal: frozenset[str], name: str) -> None:
    k = len(refs)
    for c in range(CHECK_POINTS):
        u = [_CHECK_VALUES[(c + i) % len(_CHECK_VALUES)] for i in range(k)]
        point = {r.name: (1 / ui if r.keyword in reciprocal else ui) for r, ui in zip(refs, u)}
        built = np.vstack([(s := _build(fn, base, refs, reciprocal, u)).A, s.C])
        a, cm = symbolic.at(point)
        exact = [[Fraction(int(x.p), int(x.q)) for x in row] for row in a.tolist() + cm.tolist()]
        size = max(float(max(abs(x) for row in exact for x in row)), float(np.max(np.abs(built))))
        bound = 16 * max(k, 1) * _EPS * max(size, SCALE_FLOOR) * max(float(max(u)), 1.0) ** k
        worst = max(abs(float(exact[i][j]) - built[i, j]) for i in range(len(exact))
                    for j in range(built.shape[1]))
        if not worst <= bound:
            raise ModelError(
                f"builder {name!r} is not multi-affine in {[r.name for r in refs]} (it differs by "
                f"{worst:.1e} from the affine model at {point}); the exact route needs parameters "
                f"that enter as c*p or c/p (rates, gravity, specific force, correlation times): "
                f"fix the others with fixed=")
