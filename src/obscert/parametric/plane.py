"""The points of a set given by equations in two parameters ``(u, v)``, decided exactly.

:func:`plane_points` splits ``V(f_1, ..., f_m)`` with ``g = gcd(f_i)`` into the curve
``V(g)`` and the finite set ``V(f_1/g, ..., f_m/g)``.

*Finite sets.*  Every common zero has its ``v`` among the roots of
``R(v) = gcd_(i<j) res_u(f_i, f_j)`` (a resultant vanishes where two polynomials have a
common root in ``u``; Cox, Little and O'Shea, *Ideals, Varieties, and Algorithms*, ch. 3
par. 6), together with the polynomials free of ``u``.  For each irreducible factor
``r(v)`` of ``R`` the common root in ``u`` is the gcd of the ``f_i(u, theta)`` over the
number field ``K = Q[v]/(r)`` (Euclid's algorithm in ``K[u]``, inverses by the extended
Euclidean algorithm in ``Q[v]``): degree 0, no point over ``r``; degree 1, the single point
``u = phi(theta)`` over each root ``theta`` of ``r`` (:class:`PlanePoints`); degree two or
more, its roots when ``r`` is linear (``v`` rational: points over the roots of each factor
of the fibre's polynomial in ``u``), else the other elimination order is tried, then the
set is left undecided.  Its real
points are those over the real roots of ``r`` (``phi`` has rational coefficients).

*Curves* ``q(u, v) = 0``, ``q`` irreducible with ``deg_u q >= 1``.  A real point where
``dq/du != 0`` lies on a real branch (implicit function theorem), so without branches
every real point lies on the finite set ``V(q, dq/du)``.  Branches are excluded exactly:
over each open interval between consecutive real roots of
``D(v) = lc_u(q) res_u(q, dq/du)`` the number of real roots of ``q(., v)`` is constant
(roots move continuously and meet or escape only where ``D`` vanishes), and it is counted
at one rational point of each interval (:func:`~obscert.parametric.real_roots.separating_points`,
Sturm counts).  All counts zero: the curve's real points are the real points of
``V(q, dq/du)``, returned as points, and the curve as *no real points beyond them*
(:attr:`PlaneSplit.no_real`).  A curve ``r(v) = 0`` free of ``u`` (lines over the roots of
``r``) has no real point when ``r`` has no real root.  Anything else (a curve with a real
branch, lines over real roots) is returned undecided, never dropped.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from math import lcm

from flint import fmpq, fmpq_mpoly, fmpq_poly, fmpz_mpoly, fmpz_mpoly_ctx

from .fraction_free import Budget
from .real_roots import real_root_count, separating_points

__all__ = ["PlanePoints", "PlaneSplit", "plane_points", "MAX_PAIRS"]

MAX_PAIRS = 6
"""Pairs of polynomials whose resultants are combined (the first ones, shortest first)."""

KPoly = list[fmpq_poly]
"""A polynomial in ``u`` over ``Q[v]/(r)``: coefficients (lowest first) of degree ``< deg r``."""


@dataclass(frozen=True, eq=False)
class PlanePoints:
    """The points ``solved = phi(theta)``, ``root_of = theta`` over the roots ``theta`` of
    the irreducible ``r`` (``phi`` of degree below ``deg r``; a rational point when
    ``deg r = 1``)."""

    solved: str
    root_of: str
    phi: fmpq_poly
    r: fmpq_poly

    @property
    def real(self) -> bool:
        return real_root_count(self.r) > 0


@dataclass(frozen=True, eq=False)
class PlaneSplit:
    """``points``; ``no_real``: curves whose real points are all among ``points``;
    ``undecided``: equations of sets not decided."""

    points: tuple[PlanePoints, ...]
    no_real: tuple[fmpq_mpoly, ...]
    undecided: tuple[tuple[fmpq_mpoly, ...], ...]


def _zpoly(p: fmpq_mpoly, zctx: fmpz_mpoly_ctx) -> fmpz_mpoly:
    scale = lcm(*[int(c.q) for c in p.coeffs()]) if len(p) else 1
    return zctx.from_dict({m: int(c * scale) for m, c in zip(p.monoms(), p.coeffs())})


def _in_u(p: fmpq_mpoly, iu: int) -> dict[int, fmpq_poly]:
    """``p`` as ``sum_k c_k(v) u^k``."""
    iv = 1 - iu
    acc: dict[int, dict[int, fmpq]] = {}
    for m, c in zip(p.monoms(), p.coeffs()):
        acc.setdefault(m[iu], {})[m[iv]] = c
    out = {}
    for k, terms in acc.items():
        top = max(terms)
        out[k] = fmpq_poly([terms.get(j, 0) for j in range(top + 1)])
    return out


def _as_v(p: fmpq_mpoly, iu: int) -> fmpq_poly:
    parts = _in_u(p, iu)
    if set(parts) - {0}:
        raise ValueError("the polynomial depends on the eliminated parameter")
    return parts.get(0, fmpq_poly([0]))


def _resultant(p: fmpq_mpoly, q: fmpq_mpoly, iu: int, budget: Budget) -> fmpq_poly:
    ctx = p.context()
    zctx = fmpz_mpoly_ctx.get(ctx.names(), "degrevlex")
    res = _zpoly(p, zctx).resultant(_zpoly(q, zctx), ctx.names()[iu])
    monoms: list[tuple[int, ...]] = list(res.monoms())
    back = budget.measure(ctx.from_dict({m: int(c) for m, c in zip(monoms, res.coeffs())}), "a resultant")
    return _as_v(back, iu)


def field_inverse(a: fmpq_poly, r: fmpq_poly) -> fmpq_poly:
    """``a^-1`` in ``Q[v]/(r)`` (``r`` irreducible, ``a`` not a multiple of ``r``)."""
    g, s, _ = a.xgcd(r)
    if g.degree() != 0:
        raise ArithmeticError("element not invertible modulo the irreducible polynomial")
    return s / g.coeffs()[0] % r


def _reduce(p: fmpq_mpoly, iu: int, r: fmpq_poly) -> KPoly:
    parts = _in_u(p, iu)
    out = [fmpq_poly([0])] * (max(parts, default=0) + 1)
    for k, c in parts.items():
        out[k] = c % r
    return _trim(out)


def _trim(a: KPoly) -> KPoly:
    while a and a[-1].is_zero():
        a = a[:-1]
    return a


def _kgcd(a: KPoly, b: KPoly, r: fmpq_poly) -> KPoly:
    """A gcd in ``K[u]``, ``K = Q[v]/(r)``, by Euclid's algorithm."""
    a, b = _trim(a), _trim(b)
    while b:
        inv = field_inverse(b[-1], r)
        while len(a) >= len(b):
            f = a[-1] * inv % r
            shift = len(a) - len(b)
            a = _trim([(x - f * b[i - shift]) % r if i >= shift else x for i, x in enumerate(a)])
        a, b = b, a
    return a


def _solve(polys: Sequence[fmpq_mpoly], iu: int, budget: Budget) -> list[PlanePoints] | None:
    """The points of the finite ``V(polys)`` over the roots of each factor of ``R(v)``, or
    None when some fibre has two or more points over a factor (or ``R`` vanishes)."""
    ctx = polys[0].context()
    names = ctx.names()
    with_u = sorted((p for p in polys if p.degrees()[iu] > 0), key=len)
    elim: fmpq_poly | None = None
    for p in polys:
        if p.degrees()[iu] == 0:
            pv = _as_v(p, iu)
            elim = pv if elim is None else elim.gcd(pv)
    pairs = [(with_u[i], with_u[j]) for i in range(len(with_u))
             for j in range(i + 1, len(with_u))][:MAX_PAIRS]
    if len(with_u) >= 3:  # combinations too, for polynomials that share factors pairwise
        pairs.append((sum((p * (k + 1) for k, p in enumerate(with_u)), ctx.constant(0)),
                      sum((p * (-1) ** k * (2 * k + 1) for k, p in enumerate(with_u)), ctx.constant(0))))
    for p, q in pairs:
        res = _resultant(p, q, iu, budget)
        if not res.is_zero():
            elim = res if elim is None else elim.gcd(res)
    if elim is None or elim.is_zero():
        return None
    out: list[PlanePoints] = []
    if elim.degree() <= 0:
        return out
    _, factors = elim.factor()
    for r, _mult in factors:
        r = r / r.coeffs()[-1]
        common: KPoly = []
        for p in polys:
            common = _kgcd(common, _reduce(p, iu, r), r) if common else _reduce(p, iu, r)
        common = _trim(common)
        if len(common) <= 1:
            continue  # no common zero over the roots of r
        if len(common) > 2 and r.degree() == 1:  # a rational v: the fibre's roots in u
            v0 = -r.coeffs()[0]
            fibre = fmpq_poly([c(v0) for c in common])
            for f, _m in fibre.factor()[1]:
                out.append(PlanePoints(names[1 - iu], names[iu], fmpq_poly([v0]), f / f.coeffs()[-1]))
            continue
        if len(common) > 2:
            return None
        phi = -common[0] * field_inverse(common[1], r) % r
        out.append(PlanePoints(names[iu], names[1 - iu], phi, r))
    return out


def _curve(q: fmpq_mpoly, budget: Budget) -> PlaneSplit:
    degrees = q.degrees()
    if 0 in degrees:  # r(v) = 0 with u free: lines over the roots of r
        iv = degrees.index(max(degrees))
        r = _as_v(q, 1 - iv)
        if real_root_count(r) == 0:
            return PlaneSplit((), (q,), ())
        return PlaneSplit((), (), ((q,),))
    iu = 0 if degrees[0] <= degrees[1] else 1
    name = q.context().names()[iu]
    dq = q.derivative(name)
    lead = _in_u(q, iu)[degrees[iu]]
    critical = _resultant(q, dq, iu, budget) * lead
    for s in separating_points(critical):
        fibre = q.subs({q.context().names()[1 - iu]: fmpq(s.numerator, s.denominator)})
        parts = _in_u(fibre, iu)
        top = max(parts)
        coeffs = [parts[k].coeffs()[0] if k in parts and not parts[k].is_zero() else 0
                  for k in range(top + 1)]
        if top > 0 and real_root_count(fmpq_poly(coeffs)) > 0:
            return PlaneSplit((), (), ((q,),))  # a real branch over this interval
    points = _solve([q, dq], iu, budget)
    if points is None:
        points = _solve([q, dq], 1 - iu, budget)
    if points is None:
        return PlaneSplit((), (), ((q,),))
    return PlaneSplit(tuple(p for p in points if p.real), (q,), ())


def plane_points(polys: Sequence[fmpq_mpoly], budget: Budget) -> PlaneSplit:
    """The decided pieces of ``V(polys)`` (two-generator context; see the module docstring)."""
    polys = [p for p in polys if not p.is_zero()]
    if not polys or polys[0].context().nvars() != 2:
        raise ValueError("plane_points needs nonzero polynomials in two parameters")
    if any(p.is_constant() for p in polys):
        return PlaneSplit((), (), ())
    g = polys[0]
    for p in polys[1:]:
        g = g.gcd(p)
    points: list[PlanePoints] = []
    no_real: list[fmpq_mpoly] = []
    undecided: list[tuple[fmpq_mpoly, ...]] = []
    if not g.is_constant():
        for q, _mult in g.factor()[1]:
            part = _curve(q, budget)
            points.extend(part.points)
            no_real.extend(part.no_real)
            undecided.extend(part.undecided)
    rest = [p / g for p in polys]
    if not any(h.is_constant() for h in rest):
        found = _solve(rest, 0, budget)
        if found is None:
            found = _solve(rest, 1, budget)
        if found is None:
            undecided.append(tuple(rest))
        else:
            points.extend(found)
    return PlaneSplit(tuple(points), tuple(no_real), tuple(undecided))
