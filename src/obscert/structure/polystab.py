"""Exact stability of integer/rational polynomials (continuous and discrete time).

Used by :mod:`obscert.structure.exact` on the characteristic polynomial of the unobservable
block.  All decisions are exact: the Routh and Schur-Cohn recursions run on integer
coefficient vectors, and the polynomial algebra (primitive parts, the bilinear map,
deflation, rational roots by factorisation) is FLINT's ``fmpz_poly`` / ``fmpq_poly``:

* :func:`routh_hurwitz`: all roots in the open left half plane iff every entry of the
  first Routh column is nonzero and of one sign (Routh 1877; Hurwitz 1895);
* :func:`schur_cohn`: all roots in the open unit disc (Schur-Cohn recursion, with Marden's
  root count, "Geometry of Polynomials", AMS 1966, ch. X);
* :func:`bilinear_routh`: the same discrete-time question by the bilinear map
  ``z = (1 + s) / (1 - s)`` and Routh-Hurwitz (faster at high degree);
* :func:`unstable_rational_roots`: every rational root on the unstable side (exact, from
  FLINT's factorisation over the integers), for witnesses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from flint import fmpq, fmpq_poly, fmpz_poly

from ..errors import ModelError
from ..verify.rational import content_free, exact_ratios, lcm_scale

__all__ = [
    "PolynomialStability",
    "routh_hurwitz",
    "schur_cohn",
    "bilinear_routh",
    "polynomial_stability",
    "unstable_rational_roots",
]


@dataclass(frozen=True, eq=False)
class PolynomialStability:
    """Exact stability decision for a real polynomial.

    Attributes
    ----------
    stable : bool
        Every root strictly inside the stability region: the open left half plane
        (``test == "routh-hurwitz"``) or the open unit disk (``"schur-cohn"``).  A nonzero
        constant has no roots and is stable (``"trivial"``).
    test : str
    unstable_count, boundary_count : int or None
        Number of roots (with multiplicity) strictly outside the region and on its
        boundary, when the test determines them; None when it does not (a singular
        Routh array or Schur-Cohn chain with boundary roots left after deflation).
    """

    stable: bool
    test: str
    unstable_count: int | None
    boundary_count: int | None


def _integer_poly(coeffs: Any) -> list[int]:
    """Primitive integer polynomial (highest first, leading > 0) with the roots of ``coeffs``."""
    ratios, _, deg1 = exact_ratios([list(coeffs)], "polynomial coefficients")
    if deg1 == 0 or ratios[0][0][0] == 0:
        raise ModelError(
            "polynomial coefficients must be non-empty with a nonzero leading coefficient"
        )
    z = lcm_scale(ratios)[0][0]
    g = math.gcd(*z) * (1 if z[0] > 0 else -1)
    return [x // g for x in z]


def _sign_changes(col: list[int]) -> int:
    return sum(1 for x, y in zip(col, col[1:]) if (x > 0) != (y > 0))


def _routh_column(a: list[int]) -> list[int] | None:
    """Signed numerators of the first column of the Routh array, or None if one is zero.

    Each row is kept as an integer vector over one positive denominator:
    ``row_(k+1)[j] = row_(k-1)[j+1] - (row_(k-1)[0] / row_k[0]) row_k[j+1]``, reduced by
    the gcd of the row and its denominator (the reduced values are ratios of Hurwitz
    determinants, so their size grows linearly).
    """
    width = (len(a) + 1) // 2
    prev, dprev = a[0::2], 1
    cur, dcur = a[1::2] + [0] * (width - len(a[1::2])), 1
    col = [prev[0]]
    for _ in range(len(a) - 1):
        if cur[0] == 0:
            return None
        col.append(cur[0])
        sign = 1 if cur[0] > 0 else -1
        new = [sign * (cur[0] * prev[j + 1] - prev[0] * cur[j + 1]) for j in range(width - 1)] + [0]
        dnew = dprev * abs(cur[0])
        g = math.gcd(dnew, *new)
        prev, dprev, cur, dcur = cur, dcur, [x // g for x in new], dnew // g
    return col


def _times_linear(a: list[int], c0: int, c1: int) -> list[int]:
    """``a(x) * (c0 x + c1)``, highest first."""
    return [c0 * x + c1 * y for x, y in zip(a + [0], [0] + a)]


def routh_hurwitz(coeffs: Any) -> PolynomialStability:
    """Exact Hurwitz test: are all roots of ``coeffs`` (highest first) in ``Re < 0``?

    Routh's criterion: with a positive leading coefficient, the polynomial is Hurwitz iff
    every entry of the first column of the Routh array is positive; any zero entry means
    not Hurwitz.  A regular array (no zero) has no imaginary-axis roots and as many open
    right-half-plane roots as sign changes (Gantmacher, *The Theory of Matrices* II,
    ch. XV).  Zero roots are deflated and counted on the boundary; after a premature zero
    the count is retried on the reversed polynomial and on ``(x + 1) p``.
    """
    a = _integer_poly(coeffs)
    if len(a) == 1:
        return PolynomialStability(True, "trivial", 0, 0)
    q = _strip_trailing_zeros(a)
    m = len(a) - len(q)
    col = _routh_column(q)
    stable = m == 0 and col is not None and all(x > 0 for x in col)
    for alt in (q[::-1], _times_linear(q, 1, 1)):
        if col is not None:
            break
        col = _routh_column(_integer_poly(alt))
    if col is None:
        return PolynomialStability(stable, "routh-hurwitz", None, None)
    return PolynomialStability(stable, "routh-hurwitz", _sign_changes(col), m)


def _strip_trailing_zeros(a: list[int]) -> list[int]:
    end = len(a)
    while end > 1 and a[end - 1] == 0:
        end -= 1
    return a[:end]


def _deflate(a: list[int], root: int) -> tuple[list[int], int]:
    """Divide out ``(x - root)`` as often as it divides ``a`` (FLINT exact division)."""
    p = fmpz_poly(a[::-1])
    lin = fmpz_poly([-root, 1])
    count = 0
    while p.degree() > 0 and p(root) == 0:
        p, count = p // lin, count + 1
    return [int(c) for c in reversed(p.coeffs())], count


def _shrink(c: list[int], d: int) -> list[int]:
    """``c / |d|`` when ``|d| > 1`` divides every entry, else ``c`` without its content.

    Dividing a polynomial by a positive number changes neither its roots nor the signs
    used below.  ``d`` is the pivot two steps back, which in practice divides the
    transform exactly (sizes then grow linearly, as in Bareiss' elimination); when it
    does not, the content is removed instead.  Either way the result is exact.
    """
    d = abs(d)
    if d > 1 and all(x % d == 0 for x in c):
        return [x // d for x in c]
    return content_free(c)


def _schur_stable(a: list[int]) -> bool:
    """Schur-Cohn recursion on ``a`` (highest first), fraction-free.

    ``p`` (degree ``n``) is Schur stable iff ``|a_n| > |a_0|`` and
    ``(a_n p(z) - a_0 z^n p(1/z)) / z`` is (I. Schur, J. reine angew. Math. 147, 1917;
    A. Cohn, Math. Z. 14, 1922).
    """
    c, back = a[::-1], [0, 0]  # lowest first; leading coefficients of earlier steps
    while len(c) > 1:
        a0, an = c[0], c[-1]
        if abs(an) <= abs(a0):
            return False
        back = [back[1], an]
        c = _shrink([an * x - a0 * y for x, y in zip(c[1:], reversed(c[:-1]))], back[0])
    return True


def _marden_inside(a: list[int]) -> int | None:
    """Roots in ``|z| < 1`` by the Schur-Cohn-Marden chain (``a`` highest first), or None.

    ``f_{j+1} = f_j(0) f_j - [z^(n-j)] f_j * f_j^*`` (formal degree ``n - j - 1``, each
    step divided by a positive number), ``delta_(j+1) = f_(j+1)(0)``; if every
    ``P_k = delta_1 ... delta_k`` is nonzero there is no root on the circle and the
    number inside is the number of negative ``P_k`` (the Schur-Cohn theorem in the form
    given by M. Marden, *Geometry of Polynomials*, AMS, 1966).
    """
    c, back = a[::-1], [0, 0]
    inside, sign = 0, 1
    for _ in range(len(a) - 1):
        back = [back[1], c[0]]
        c = _shrink([c[0] * x - c[-1] * y for x, y in zip(c[:-1], reversed(c[1:]))], back[0])
        if c[0] == 0:
            return None
        sign = sign if c[0] > 0 else -sign
        inside += sign < 0
    return inside


def schur_cohn(coeffs: Any) -> PolynomialStability:
    """Exact Schur test: are all roots of ``coeffs`` (highest first) in ``|z| < 1``?

    Decision by the Schur-Cohn recursion (Jury's table in another arrangement): the
    polynomial is Schur stable iff ``|a_n| > |a_0|`` and the degree-reduced transform
    ``(a_n p(z) - a_0 z^n p(1/z)) / z`` is Schur stable.  Roots ``z = 1`` and ``z = -1``
    are deflated and counted on the boundary; the remaining roots are counted by
    Marden's theorem when the chain is regular (retried on ``(2z + 1) p``).
    """
    a = _integer_poly(coeffs)
    if len(a) == 1:
        return PolynomialStability(True, "trivial", 0, 0)
    if _schur_stable(a):
        return PolynomialStability(True, "schur-cohn", 0, 0)
    q, b1 = _deflate(a, 1)
    q, b2 = _deflate(q, -1)
    deg = len(q) - 1
    inside = _marden_inside(q) if deg else 0
    if inside is None:
        inside = _marden_inside(_times_linear(q, 2, 1))
        inside = None if inside is None else inside - 1
    if inside is None:
        return PolynomialStability(False, "schur-cohn", None, None)
    return PolynomialStability(False, "schur-cohn", deg - inside, b1 + b2)


def _bilinear(a: list[int]) -> list[int]:
    """``(1 - s)^n a((1 + s) / (1 - s))``, highest first (``a`` highest first, degree ``n``)."""
    n = len(a) - 1
    plus, minus = fmpz_poly([1, 1]), fmpz_poly([1, -1])
    out = fmpz_poly([])
    for i, c in enumerate(reversed(a)):  # c is the coefficient of z^i
        if c:
            out += c * plus**i * minus ** (n - i)
    coeffs = [int(x) for x in out.coeffs()] + [0] * (n + 1 - len(out.coeffs()))
    return coeffs[::-1]


def bilinear_routh(coeffs: Any) -> PolynomialStability:
    """Exact Schur test by the Moebius map ``z = (1 + s) / (1 - s)`` and Routh-Hurwitz.

    The map takes the open left half plane onto the open unit disk and the imaginary
    axis onto the unit circle without ``z = -1`` (E. I. Jury, *Theory and Application of
    the z-Transform Method*, Wiley, 1964).  Roots ``z = +/-1`` are deflated first and
    counted on the boundary; the transformed polynomial then keeps the degree, and its
    Routh test decides and counts.  Same answers as :func:`schur_cohn`, with entries
    about half as long (Hurwitz rather than Schur-Cohn determinants), hence faster for
    high degrees.
    """
    a = _integer_poly(coeffs)
    if len(a) == 1:
        return PolynomialStability(True, "trivial", 0, 0)
    q, b1 = _deflate(a, 1)
    q, b2 = _deflate(q, -1)
    if len(q) == 1:
        return PolynomialStability(False, "bilinear-routh", 0, b1 + b2)
    res = routh_hurwitz(_bilinear(q))
    if res.unstable_count is None or res.boundary_count is None:
        return PolynomialStability(False, "bilinear-routh", None, None)
    return PolynomialStability(res.stable and b1 + b2 == 0, "bilinear-routh",
                               res.unstable_count, res.boundary_count + b1 + b2)


def polynomial_stability(coeffs: Any, discrete: bool) -> PolynomialStability:
    """:func:`bilinear_routh` if ``discrete`` else :func:`routh_hurwitz`."""
    return bilinear_routh(coeffs) if discrete else routh_hurwitz(coeffs)


def unstable_rational_roots(
    coeffs: Any, discrete: bool, hints: Any = (), *, max_candidates: int = 2000
) -> list[fmpq]:
    """Every rational root on the unstable side (``x >= 0``; ``|x| >= 1`` when ``discrete``).

    The roots are exact and complete: FLINT factors the primitive integer polynomial, and
    the rational roots are those of its linear factors.  Ordered most unstable first, each
    once.  ``hints`` and ``max_candidates`` (a candidate search of an earlier method) no
    longer influence the result; they are accepted so that calls keep working.
    """
    a = _integer_poly(coeffs)
    roots = [r for r, _ in fmpq_poly(a[::-1]).roots()]
    side = [r for r in roots if (abs(r) >= 1 if discrete else r >= 0)]
    return sorted(side, key=lambda c: -abs(c) if discrete else -c)
