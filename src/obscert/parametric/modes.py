"""Detectability of a family: the unobservable block's characteristic polynomial, decided.

With ``K`` a polynomial basis of the unobservable subspace (``n x d``) and ``S`` ``d`` rows
of ``K`` with ``det K_S != 0``, the block ``X`` with ``A K = K X`` is
``X = K_S^-1 (A K)_S`` (rational functions; ``A K = K X`` is then checked exactly).  Its
characteristic polynomial ``chi(s)`` (Faddeev-LeVerrier) is that of ``A22`` in the Kalman
decomposition (seed eq. 10).  ``chi`` is factored over ``Q(params)[s]``; a factor of
degree one in ``s`` gives an eigenvalue that is a rational function ``lam(params)``:
decided when constant (continuous time: stable iff ``lam < 0``; discrete: ``|lam| < 1``),
else a condition ``lam < 0`` (``-1 < lam < 1``) on the parameters.  A factor of higher
degree with constant coefficients is decided by Routh-Hurwitz (Schur-Cohn after the
bilinear map in discrete time, :func:`obscert.structure.polystab.polynomial_stability`);
one with parametric coefficients is left undecided and said so.
"""

from __future__ import annotations

from fractions import Fraction

from flint import fmpq_mpoly

from ..structure.polystab import polynomial_stability
from .analysis_result import Detectability, ModeVerdict
from .rational_functions import RationalFunction, parameter_context
from .symbolic import SymbolicSystem

__all__ = ["mode_verdict"]


def _select_rows(kernel: list[list[fmpq_mpoly]], d: int) -> list[int]:
    """``d`` rows of ``kernel`` with a nonzero minor (greedy, exact over Q(params))."""
    chosen: list[int] = []
    basis: list[tuple[int, list[RationalFunction]]] = []
    for i, row in enumerate(kernel):
        v = [RationalFunction(e) for e in row]
        for piv, b in basis:
            if not v[piv].is_zero():
                f = v[piv]
                v = [x - f * y for x, y in zip(v, b)]
        lead = next((j for j, x in enumerate(v) if not x.is_zero()), None)
        if lead is None:
            continue
        inv = 1 / v[lead]
        basis.append((lead, [x * inv for x in v]))
        chosen.append(i)
        if len(chosen) == d:
            break
    return chosen


RMatrix = list[list[RationalFunction]]


def _solve(square: RMatrix, rhs: RMatrix) -> RMatrix:
    """``square^-1 rhs`` by Gauss-Jordan over rational functions (``square`` nonsingular)."""
    d = len(square)
    m = [list(square[i]) + list(rhs[i]) for i in range(d)]
    for k in range(d):
        piv = next(i for i in range(k, d) if not m[i][k].is_zero())
        m[k], m[piv] = m[piv], m[k]
        inv = 1 / m[k][k]
        m[k] = [x * inv for x in m[k]]
        for i in range(d):
            if i != k and not m[i][k].is_zero():
                f = m[i][k]
                m[i] = [x - f * y for x, y in zip(m[i], m[k])]
    return [row[d:] for row in m]


def _charpoly(x: list[list[RationalFunction]], one: RationalFunction) -> list[RationalFunction]:
    """Coefficients ``[1, c_(d-1), ..., c_0]`` of ``det(s I - X)`` (Faddeev-LeVerrier)."""
    d = len(x)
    coeffs = [one]
    m = [[one * 0 for _ in range(d)] for _ in range(d)]
    for k in range(1, d + 1):
        m = [[sum((x[i][t] * m[t][j] for t in range(d)), one * 0) + (coeffs[-1] if i == j else one * 0)
              for j in range(d)] for i in range(d)]
        xm_trace = sum((x[i][t] * m[t][i] for i in range(d) for t in range(d)), one * 0)
        coeffs.append(xm_trace * Fraction(-1, k))
    return coeffs


def mode_verdict(model: SymbolicSystem, kernel: list[list[fmpq_mpoly]]) -> ModeVerdict:
    """The :class:`ModeVerdict` of ``model`` with unobservable basis ``kernel``."""
    n = model.n
    d = len(kernel[0]) if kernel else 0
    if d == 0:
        return ModeVerdict(Detectability.DETECTABLE, "1")
    ctx = parameter_context(model.params)
    one = RationalFunction(ctx.constant(1))
    k = [[RationalFunction(e) for e in row] for row in kernel]
    ak = [[sum((model.A[i][t] * k[t][j] for t in range(n) if not model.A[i][t].is_zero()), one * 0)
           for j in range(d)] for i in range(n)]
    rows = _select_rows(kernel, d)
    x = _solve([k[i] for i in rows], [ak[i] for i in rows])
    check = [[sum((k[i][t] * x[t][j] for t in range(d)), one * 0) for j in range(d)] for i in range(n)]
    if any(not (check[i][j] - ak[i][j]).is_zero() for i in range(n) for j in range(d)):
        raise ArithmeticError("the unobservable basis is not A-invariant")
    coeffs = _charpoly(x, one)
    s_name = "s" if "s" not in model.params else "s_"
    sctx = parameter_context(tuple(model.params) + (s_name,))
    s = sctx.gen(len(model.params))
    lift = list(sctx.gens()[: len(model.params)])
    common = ctx.constant(1)
    for c in coeffs:
        common = common * (c.den / common.gcd(c.den))
    poly = sctx.constant(0)
    for power, c in zip(range(d, -1, -1), coeffs):
        term = (c.num * (common / c.den)).compose(*lift, ctx=sctx) if lift else sctx.constant(
            (c.num * (common / c.den)).leading_coefficient() if not c.num.is_zero() else 0)
        poly = poly + term * s ** power
    text = str(poly)
    discrete = model.dt is not None
    eigenvalues: list[str] = []
    conditions: list[str] = []
    undecided: list[str] = []
    unstable = False
    _, factors = poly.factor()
    for f, _mult in factors:
        deg_s = f.degrees()[-1]
        if deg_s == 0:
            continue
        coeff_s = _coefficients_in_s(f, len(model.params), deg_s, ctx)
        if all(c.is_constant() for c in coeff_s):
            values = [_constant(c) for c in coeff_s]
            if not polynomial_stability(values, discrete).stable:
                unstable = True
            if deg_s == 1:
                eigenvalues.append(str(-values[1] / values[0]))
            continue
        if deg_s == 1:
            lam = RationalFunction(-coeff_s[1]) / RationalFunction(coeff_s[0])
            eigenvalues.append(str(lam))
            conditions.append(f"-1 < {lam} < 1" if discrete else f"{lam} < 0")
            continue
        undecided.append(str(f))
    if unstable:
        verdict = Detectability.NOT_DETECTABLE
    elif undecided:
        verdict = Detectability.UNDECIDED
    elif conditions:
        verdict = Detectability.CONDITIONAL
    else:
        verdict = Detectability.DETECTABLE
    reason = ("factors with parametric coefficients of degree > 1 in s: " + ", ".join(undecided)
              if undecided and not unstable else "")
    return ModeVerdict(verdict, text, tuple(eigenvalues), tuple(conditions) if not unstable else (), reason)


def _coefficients_in_s(f: fmpq_mpoly, s_index: int, deg: int, ctx: object) -> list[fmpq_mpoly]:
    """Coefficients of ``f`` in ``s`` (highest first) as polynomials of ``ctx``."""
    out = {k: {} for k in range(deg + 1)}  # type: dict[int, dict[tuple[int, ...], object]]
    for monom, c in zip(f.monoms(), f.coeffs()):
        out[monom[s_index]][monom[:s_index]] = c
    return [ctx.from_dict(out[k]) if out[k] else ctx.constant(0)  # type: ignore[attr-defined]
            for k in range(deg, -1, -1)]


def _constant(p: fmpq_mpoly) -> Fraction:
    if p.is_zero():
        return Fraction(0)
    q = p.leading_coefficient()
    return Fraction(int(q.p), int(q.q))

