r"""The level sets: a continuous-time lower bound of the distance, each line proven by axis exclusion.

For the scaled pair ``(A, C)`` (:mod:`obscert.distance.pair`, continuous time) the
distance is

.. math:: d = \min_{\mathrm{Re}\,\lambda \ge 0} f(\lambda),\qquad
          f(\lambda) = \sigma_{\min}\begin{bmatrix} A - \lambda I \\ C \end{bmatrix}

(:mod:`obscert.distance.witness_bound`).  Write ``lambda = x + i y`` and
``m(x) = min_y f(x + i y)``, the smallest value on the vertical line ``Re lambda = x``;
then ``d = min_{x >= 0} m(x)``.

**One line.** ``s`` is a singular value of ``M(x + i y)`` for some real ``y`` iff the
Hamiltonian matrix ``H(x, s^2)`` has an eigenvalue on the imaginary axis, and its absence is
proven by :func:`~obscert.distance.axis_exclusion.exclude_imaginary_axis`. Along the line
``f(x + i y) -> inf`` as ``|y| -> inf`` and ``f`` is continuous, so when ``H(x, s^2)``
provably has no imaginary eigenvalue, ``f(x + i y) > s`` for every ``y``: ``m(x) > s``. The
level is found as in the level-set method for the H-infinity norm (S. Boyd and V.
Balakrishnan, Systems & Control Letters 15 (1990) 1-7; N. A. Bruinsma and M. Steinbuch,
ibid. 14 (1990) 287-293) and for the distance to instability (R. Byers, SIAM J. Sci. Stat.
Comput. 9 (1988) 875-881): from the smallest computed value ``s`` on the line, the test runs
at ``s (1 - delta)``; the imaginary eigenvalues it finds bound the intervals where ``f <
s``, whose midpoints give a smaller ``s`` (quadratic convergence), until the exclusion is
proven. ``delta`` starts at ``2^-12`` and grows by 16 when two eigenvalues meeting on the
axis keep the Bauer-Fike proof from resolving the level.

**Between lines.**  ``f`` is 1-Lipschitz in ``lambda`` (Weyl's inequality, as in
:mod:`obscert.distance.covering`), hence so is ``m`` in ``x``: with proven levels ``s_a``,
``s_b`` at lines ``a < b``,

.. math:: m(x) \ge \max(s_a - (x - a),\ s_b - (b - x)) \ge \tfrac12 (s_a + s_b - (b - a))
          \quad (a \le x \le b)

(the bound of S. A. Piyavskii, USSR Comput. Math. Math. Phys. 12 (1972) 57-67).

A sharper bound comes from the form of ``f^2``.  With ``lambda = x + i y``,

.. math:: f(\lambda)^2 = \lambda_{\min}\bigl(M^H M\bigr),\qquad
          M^H M = A^T A + C^T C - x (A + A^T) - i y (A^T - A) + (x^2 + y^2) I,

so ``f(lambda)^2 - |lambda|^2`` is the smallest eigenvalue of a Hermitian matrix affine in
``(x, y)``: by the Rayleigh quotient, ``lambda_min(K) = min_{||v|| = 1} v^H K v``, a
minimum of affine functions, hence concave.  A minimum over ``y`` of concave
functions of ``x`` is concave, so ``g(x) = m(x)^2 - x^2`` is concave, and with ``q_a <=
m(a)^2``, ``q_b <= m(b)^2`` it lies above its chord: for ``x = a + theta h``, ``h = b - a``,

.. math:: m(x)^2 \ge (1 - \theta) q_a + \theta q_b - \theta (1 - \theta) h^2,

whose smallest value over ``[0, 1]`` is ``(q_a + q_b) / 2 - h^2 / 4 - (q_a - q_b)^2 / (4
h^2)`` when ``|q_a - q_b| < h^2`` and ``min(q_a, q_b)`` otherwise
(:func:`chord_intervals`).  Where ``m`` is flat at a level ``s`` the chord loses ``h^2 /
(8 s)`` where the Lipschitz bound loses ``h / 2``: lines ``sqrt(8 (1 - target_ratio)) s``
apart meet the target there, instead of ``2 (1 - target_ratio) s``.  Each interval takes
the larger of the two bounds (:func:`interval_bounds`).  For
``x >= R``, ``f(lambda) >= sigma_min(A - lambda I) >= |lambda| - ||A||_2 >= R - ||A||_2``,
so the lines cover ``[0, R]``, with ``R`` itself and the half-line beyond it at the level
``R - ||A||_2``; any ``R`` is valid, and ``R = ||A||_2 + upper`` (``upper`` a proven upper
bound of ``d``) makes that level at least ``d``.  The proven lower bound is the smallest
bound over the intervals and the half-line.  The first lines walk from ``x = 0`` to ``R``,
each step as long as the target would allow if ``m^2`` kept the slope of the last two lines
(:func:`_walk`); then the search refines the interval with the
smallest bound until that reaches ``target_ratio`` times the best upper estimate (the
smallest value seen on any line, or the witness's bound), or a budget of evaluations
(eigenvalue solves and SVDs) is spent, or the levels are at rounding level (``2^-36
||[A; C]||_2``, where the exclusion cannot resolve them) or eight lines went unproven.
The bound converges to ``d`` as the target goes to 1.

Related global methods for the whole plane, without proof: M. Gu, SIAM J. Matrix Anal.
Appl. 21 (2000) 989-1003; M. Gu, E. Mengi, M. L. Overton, J. Xia and J. Zhu, SIAM J.
Matrix Anal. Appl. 28 (2006) 477-502; for the closed right half-plane (the stabilizability
radius) the trisection of D. C. Khanh, H. T. Quyen and D. D. X. Thanh, Electron. Trans.
Numer. Anal. 40 (2013) 407-413.  Here every "no crossing" decision is proven (Bauer-Fike with a
rigorous residual) and every value between lines by the Lipschitz or the chord bound.

The smallest computed values on the lines (``x + i y``) are upper-bound candidates: a
verified witness is built there (:func:`obscert.distance.witness_bound.witness_from_starts`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import NDArray

from ..errors import ModelError
from ..verify.floating import (
    down,
    up,
)
from ..verify.norms import norm2_upper
from ..verify.shifted_values import shifted_smallest_values
from .axis_exclusion import (
    BOUND_SLACK,
    GramEnclosure,
    exclude_imaginary_axis,
    gram_enclosure,
    hamiltonian_template,
)
from .pair import ScaledPair, check_bound_pair, check_search_budget

__all__ = [
    "LevelSetStop", "LevelSetLine", "LevelSetBound", "level_set_lower_bound",
    "check_level_set", "lipschitz_lower", "chord_intervals", "interval_bounds", "lines_lower",
    "chord_step", "lines_lower_bound", "line_level",
]


Array = NDArray[np.float64]


_DELTA0 = 2.0**-12
"""First relative back-off ``delta`` of the level below the line's smallest value."""
_DELTA_GROWTH = 16.0
_DELTA_MAX = 0.25
_LINE_STEPS = 12
"""Exclusion attempts per line at most."""
_WALK_FILL = 0.9
"""The walk's step is this fraction of the step its predicted level would allow."""
_WALK_MAX_SLOPE = 0.9
"""The predicted slope of ``m`` is clipped to ``[-1, 0.9]`` (``m`` is 1-Lipschitz; a slope
near 1 would predict an unbounded step)."""
_WALK_MIN_STEP = 2.0**-12
"""The walk never steps less than this fraction of ``R``."""
_WALK_BLIND_STEP = 0.125
"""After a line below the target (or without a proof) the walk steps ``R / 8``."""
_WALK_BLIND_LINES = 8
"""A walk near the end of its budget ends with the lines ``x = k R / 8`` ahead of it."""
_WALK_RESERVE = 3 * _WALK_BLIND_LINES
"""Evaluations kept for those lines (one eigenvalue solve and about two SVDs each)."""
_RESOLUTION = 2.0**-40
"""Intervals are not split below this fraction of ``R``."""
_KEEP_CANDIDATES = 4
_FLOOR = 2.0**-36
"""No search below this fraction of ``||[A; C]||_2``: the eigenvectors of ``H`` are then too
ill-conditioned for the exclusion to resolve the level (the distance is at rounding level;
a witness decides such cases)."""
_MAX_UNPROVEN = 8
"""The search stops (``RESOLUTION``) after this many lines without a proof."""


class LevelSetStop(Enum):
    """What ended :func:`level_set_lower_bound`."""

    TARGET = "target"
    EVALUATIONS = "evaluations"
    RESOLUTION = "resolution"


@dataclass(frozen=True)
class LevelSetLine:
    """One line ``Re lambda = x`` of the scaled pair.

    Attributes
    ----------
    x : float
    q : float
        The squared level ``s^2`` at which ``H(x, q)`` was proven free of imaginary
        eigenvalues (0 when no proof succeeded).
    level : float
        Proven lower bound of ``m(x)``: ``sqrt(q)`` rounded down (0 without a proof).
    estimate : float
        The smallest computed ``f(x + i y)`` on the line (an upper estimate of ``m(x)``).
    y : float
        Where it was computed.
    """

    x: float
    q: float
    level: float
    estimate: float
    y: float


@dataclass(frozen=True, eq=False)
class LevelSetBound:
    """Outcome of :func:`level_set_lower_bound`.

    Attributes
    ----------
    lower : float
        Proven lower bound of ``d / ||[A; C]||_2`` (relative; 0 when none above 0).
    lower_abs : float
        Proven lower bound of ``d`` for the balanced pair (``tau`` times the scaled one).
    lower_scaled : float
        The same for the scaled pair.
    stopped : LevelSetStop
    evaluations : int
        Eigenvalue solves (exclusion attempts) plus SVDs.
    eigen_solves, svds : int
    lines : tuple of LevelSetLine
        Sorted by ``x``; ``lines[0].x == 0``.
    radius : float
        ``R``: the lines cover ``[0, R]``.
    candidates : tuple of complex
        The best computed points (scaled ``lambda``), best first.
    best_value : float
        Smallest computed ``f`` on a line, relative (``inf`` if none).
    method : str
    """

    lower: float
    lower_abs: float
    lower_scaled: float
    stopped: LevelSetStop
    evaluations: int
    eigen_solves: int
    svds: int
    lines: tuple[LevelSetLine, ...]
    radius: float
    candidates: tuple[complex, ...]
    best_value: float
    method: str


def lipschitz_lower(xs: Sequence[float], levels: Sequence[float], radius: float,
                    end_level: float) -> float:
    """Proven lower bound of ``min_{0 <= x <= R} m(x)`` from proven line levels, by the
    1-Lipschitz bound alone.

    ``xs`` sorted, ``xs[0] == 0``, all ``< radius``; ``levels[k] <= m(xs[k])``;
    ``end_level <= m(x)`` for every ``x >= radius`` (``radius - ||A||_2``).  Each interval
    contributes ``(s_a + s_b - (b - a)) / 2`` (module docstring), rounded down, and the
    half-line beyond ``radius`` contributes ``end_level``; the result is at least 0.
    """
    x = np.array([*xs, radius], dtype=float)
    s = np.array([*levels, end_level], dtype=float)
    return _least(_lipschitz_intervals(x, s), end_level)


def _lipschitz_intervals(x: Array, s: Array) -> Array:
    """Per interval ``[x_k, x_k+1]``: ``down(down(down(s_a + s_b) - up(b - a)) * 0.5)``."""
    width = up(x[1:] - x[:-1])
    return down(down(down(s[:-1] + s[1:]) - width) * 0.5)


def _least(vals: Array, end_level: float) -> float:
    """The smallest of the intervals' bounds and ``end_level``, at least 0 (NaN ignored)."""
    vals = vals[~np.isnan(vals)]
    best = min(float(vals.min()) if vals.size else math.inf, end_level)
    return max(best, 0.0) if math.isfinite(best) else 0.0


def chord_intervals(x: Array, q: Array) -> Array:
    """Per interval ``[a, b] = [x_k, x_k+1]``: a proven lower bound of ``min m`` over it from
    the concavity of ``g(x) = m(x)^2 - x^2`` (module docstring), given ``q_k <= m(x_k)^2``.

    On the interval ``m(x)^2 >= F(theta) = (1 - theta) q_a + theta q_b - theta (1 - theta)
    h^2`` with ``x = a + theta h``, ``h = b - a``.  ``F`` is a convex quadratic whose
    smallest value on the real line is ``(q_a + q_b) / 2 - h^2 / 4 - (q_a - q_b)^2 / (4 h^2)``,
    a bound everywhere; when ``|q_a - q_b| >= h^2`` its vertex lies outside ``(0, 1)`` and
    the smallest value on ``[0, 1]`` is ``min(q_a, q_b)``.  Every operation is rounded in the
    safe direction (``h`` enters through its own lower and upper bounds), and the square
    root of the bound, rounded down, bounds ``m``.
    """
    a, b = x[:-1], x[1:]
    qa, qb = q[:-1], q[1:]
    diff = b - a
    h_hi, h_lo = up(diff), down(diff)
    hh_hi, hh_lo = up(h_hi * h_hi), down(h_lo * h_lo)
    dq = np.abs(qa - qb)
    d_hi, d_lo = up(dq), down(dq)
    mean_lo = down(down(qa + qb) * 0.5)
    with np.errstate(divide="ignore", invalid="ignore"):
        spread_hi = np.where(hh_lo > 0, up(up(d_hi * d_hi) / down(4.0 * hh_lo)), np.inf)
    vertex_lo = down(down(mean_lo - up(hh_hi * 0.25)) - spread_hi)
    squared = np.where(d_lo >= hh_hi, np.minimum(qa, qb), vertex_lo)
    return np.where(squared > 0, down(np.sqrt(np.maximum(squared, 0.0))), 0.0)


def interval_bounds(xs: Sequence[float], qs: Sequence[float], radius: float,
                    end_level: float) -> Array:
    """Proven lower bounds of ``m`` over each interval between the lines and ``R``.

    ``xs`` sorted, ``xs[0] == 0``, all ``< radius``; ``qs[k] <= m(xs[k])^2`` (0 for a line
    without a proof); ``end_level <= m(x)`` for ``x >= radius``.  Per interval the larger
    of the 1-Lipschitz bound (:func:`lipschitz_lower`, on the levels ``sqrt(q)`` rounded
    down) and the chord bound of the concave ``m^2 - x^2`` (:func:`chord_intervals`).
    """
    x = np.array([*xs, radius], dtype=float)
    end_q = float(down(end_level * end_level)) if end_level > 0 else 0.0
    q = np.array([*qs, max(end_q, 0.0)], dtype=float)
    levels = np.array([line_level(v) for v in qs] + [end_level], dtype=float)
    return np.maximum(_lipschitz_intervals(x, levels), chord_intervals(x, q))


def lines_lower(xs: Sequence[float], qs: Sequence[float], radius: float,
                end_level: float) -> float:
    """Proven lower bound of ``min_{x >= 0} m(x)``: the smallest of :func:`interval_bounds`
    and ``end_level`` (the half-line beyond ``radius``), at least 0."""
    return _least(interval_bounds(xs, qs, radius, end_level), end_level)


class _Lines:
    """The evaluations of one pair: SVDs on lines, level tests, and their counts."""

    def __init__(self, A: Array, C: Array) -> None:
        self.A, self.C = A, C
        self.n = A.shape[0]
        self.stacked = np.vstack([A, C]).astype(complex)
        self.gram: GramEnclosure = gram_enclosure(C)
        self.template = hamiltonian_template(A, self.gram)   # H(x, q) for every line
        self.svds = 0
        self.eigs = 0

    def sigma(self, x: float, ys: Array) -> Array:
        self.svds += ys.size
        return shifted_smallest_values(self.stacked, x + 1j * ys)

    def excluded(self, x: float, q: float) -> tuple[bool, Array]:
        H, err = self.template.at(x, q)
        self.eigs += 1
        exc = exclude_imaginary_axis(H, err)
        return exc.ok, exc.near_axis

    def line(self, x: float, ys: list[float]) -> LevelSetLine:
        start = np.unique(np.abs(np.asarray(ys + [0.0], dtype=float)))
        vals = self.sigma(x, start)
        k = int(np.argmin(vals))
        s, y = float(vals[k]), float(start[k])
        delta = _DELTA0
        for _ in range(_LINE_STEPS):
            q = (s * (1.0 - delta)) ** 2
            if not (q > 0 and math.isfinite(q)):
                break
            ok, near = self.excluded(x, q)
            if ok:
                return LevelSetLine(x, q, line_level(q), s, y)
            cross = np.unique(np.abs(near))
            cand = np.unique(np.concatenate([cross, 0.5 * (cross[:-1] + cross[1:]), [0.0]]))
            vals = self.sigma(x, cand)
            k = int(np.argmin(vals))
            if vals[k] < s * (1.0 - 0.25 * delta):
                s, y = float(vals[k]), float(cand[k])
            else:
                delta *= _DELTA_GROWTH
                if delta > _DELTA_MAX:
                    break
        return LevelSetLine(x, 0.0, 0.0, s, y)


def line_level(q: float) -> float:
    """``sqrt(q)`` rounded down: the level proven by an exclusion at ``q = s^2``."""
    return max(0.0, float(down(math.sqrt(q)))) if q > 0 else 0.0


def _region(pair: ScaledPair, upper_abs: float) -> tuple[float, float]:
    """``R = ||A||_2 + upper`` (rounded up) and an upper bound of ``||A||_2``."""
    a_up = float(norm2_upper(np.asarray(pair.A)))
    upper_s = float(up(upper_abs / pair.time_scale))
    return float(up(up(a_up + upper_s) * (1.0 + BOUND_SLACK))), a_up


def lines_lower_bound(pair: ScaledPair, upper_abs: float, xs: Sequence[float],
                      qs: Sequence[float]) -> float:
    """Proven lower bound of ``d`` (scaled pair) from lines with proven squared levels.

    ``xs`` sorted from 0, ``qs[k] <= m(xs[k])^2`` (:func:`lines_lower`).  The right end is
    ``R* = max(R, next float above xs[-1])`` with ``R`` of the module docstring: for ``x >=
    R*``, ``m(x) >= x - ||A||_2 >= upper``, and ``R* - ||A||_2`` (rounded down) is proven
    at ``R*``; so the bound holds whichever proven ``upper_abs`` is given.
    """
    radius, a_up = _region(pair, upper_abs)
    return _lower_in_region(radius, a_up, xs, qs)


def _lower_in_region(radius: float, a_up: float, xs: Sequence[float],
                     qs: Sequence[float]) -> float:
    """:func:`lines_lower_bound` from its region: ``R`` and the bound ``a_up`` of
    ``||A||_2`` of :func:`_region`."""
    if xs and xs[-1] >= radius:
        radius = float(up(xs[-1]))
    return lines_lower(xs, qs, radius, max(0.0, float(down(radius - a_up))))


def _validate(pair: ScaledPair, upper_abs: float) -> None:
    if isinstance(pair, ScaledPair) and pair.discrete:
        raise ModelError("the level-set bound is for continuous-time pairs; found a "
                         "discrete-time pair")
    check_bound_pair(pair, upper_abs, "a level-set bound")


def level_set_lower_bound(pair: ScaledPair, upper_abs: float, *, target_ratio: float = 0.9,
                          max_evaluations: int = 4000, starts: Sequence[complex] = ()
                          ) -> LevelSetBound:
    """Proven lower bound of the continuous-time distance by level sets (module docstring).

    Parameters
    ----------
    pair : ScaledPair
        Continuous time, from :func:`obscert.distance.pair.scaled_pair`.
    upper_abs : float
        A proven upper bound of the distance of the *balanced* pair (a witness's
        ``upper_abs``): it bounds the lines (``R``) and sets the target.
    target_ratio : float
        Stop when the proven bound reaches this fraction of the best upper estimate; in
        ``(0, 1)``.
    max_evaluations : int
        Budget of eigenvalue solves plus SVDs (positive); checked between lines.
    starts : sequence of complex
        Points of the scaled pair (a witness's ``lambda``) whose ``|Im|`` seeds every line.

    Returns
    -------
    LevelSetBound

    Raises
    ------
    ModelError
        For a discrete-time pair, a pair without state, a negative or non-finite
        ``upper_abs`` or a parameter out of range.
    """
    _validate(pair, upper_abs)
    check_search_budget(target_ratio, max_evaluations)
    A, C = np.asarray(pair.A, dtype=float), np.asarray(pair.C, dtype=float)
    ev = _Lines(A, C)
    radius, a_up = _region(pair, upper_abs)
    end_level = max(0.0, float(down(radius - a_up)))
    upper_s = float(up(upper_abs / pair.time_scale))
    hints = [abs(complex(z).imag) for z in starts]
    lines: dict[float, LevelSetLine] = {}
    if upper_s < _FLOOR * float(pair.norm_lower):  # rounding level: only the line x = 0
        lines[0.0] = ev.line(0.0, hints)
        return _result(pair, ev, lines, radius, a_up, LevelSetStop.RESOLUTION)
    stopped = LevelSetStop.TARGET
    if _walk(ev, lines, radius, upper_s, target_ratio, hints, max_evaluations):
        return _result(pair, ev, lines, radius, a_up, LevelSetStop.EVALUATIONS)
    floor = _FLOOR * float(pair.norm_lower)
    while True:
        xs = sorted(lines)
        bounds = interval_bounds(xs, [lines[x].q for x in xs], radius, end_level)
        lower = _least(bounds, end_level)
        est = min(upper_s, min(line.estimate for line in lines.values()))
        if lower >= target_ratio * est:
            stopped = LevelSetStop.TARGET
            break
        if ev.svds + ev.eigs >= max_evaluations:
            stopped = LevelSetStop.EVALUATIONS
            break
        if est < floor or sum(1 for ln in lines.values() if ln.q == 0) >= _MAX_UNPROVEN:
            stopped = LevelSetStop.RESOLUTION
            break
        pts = xs + [radius]
        k = int(np.argmin(np.where(np.isnan(bounds), -np.inf, bounds)))
        a, b = pts[k], pts[k + 1]
        x = 0.5 * (a + b)
        if not a < x < b or b - a <= _RESOLUTION * radius:
            stopped = LevelSetStop.RESOLUTION
            break
        ys = hints + [lines[a].y] + ([lines[b].y] if b in lines else [])
        lines[x] = ev.line(x, ys)
    return _result(pair, ev, lines, radius, a_up, stopped)


def _walk(ev: _Lines, lines: dict[float, LevelSetLine], radius: float, upper_s: float,
          target_ratio: float, hints: list[float], max_evaluations: int) -> bool:
    """The first lines, from ``x = 0`` to ``R``, each step as long as the target allows.

    With the target level ``T = target_ratio est`` (``est`` the best upper estimate so far)
    and the level ``s_a`` proven at the last line ``a``, the interval to the next line ``b``
    meets the target by the Lipschitz bound when ``s_a + s_b - (b - a) >= 2 T``
    (:func:`lipschitz_lower`): with ``s_b`` predicted as ``s_a + sigma (b - a)``, ``sigma``
    the slope of ``m`` between the last two lines, when ``b - a <= 2 (s_a - T) / (1 -
    sigma)``; by the chord bound when ``b - a`` is at most :func:`chord_step` of the slope
    of ``m^2``.  The step is ``0.9`` of the longer of the two, at least ``2^-12 R`` (``R /
    8`` after a line without a proof or below ``T``).  A prediction that fails costs a
    refinement later, never a proof.

    A walk whose budget is down to :data:`_WALK_RESERVE` evaluations before it reached ``R``
    ends with the lines ``x = k R / 8`` still ahead of it, so that the bound covers all of
    ``[0, R]`` (a walk cut short would prove nothing beyond its last line).  Returns
    whether the budget ran out first.
    """
    x, prev_x, prev_level, prev_q = 0.0, math.nan, math.nan, math.nan
    est = upper_s
    while x < radius:
        if lines and ev.svds + ev.eigs >= max_evaluations:
            return True
        if lines and ev.svds + ev.eigs + _WALK_RESERVE >= max_evaluations:
            for k in range(_WALK_BLIND_LINES):
                ahead = radius * k / _WALK_BLIND_LINES
                if ahead >= x and ahead not in lines:
                    lines[ahead] = ev.line(ahead, hints + [lines[max(lines)].y])
            return False
        prev_y = lines[max(lines)].y if lines else 0.0
        line = lines[x] = ev.line(x, hints + [prev_y])
        est = min(est, line.estimate)
        slope = 0.0
        if math.isfinite(prev_x):
            slope = min(max((line.level - prev_level) / (x - prev_x), -1.0), _WALK_MAX_SLOPE)
        gap = line.level - target_ratio * est
        # a line without a proof (or below the target) predicts nothing: the refinement
        # decides there, from lines R / 8 apart
        if gap > 0:
            q_slope = (line.q - prev_q) / (x - prev_x) if math.isfinite(prev_x) else 0.0
            chord = chord_step(line.q - (target_ratio * est) ** 2, q_slope)
            step = max(_WALK_FILL * max(2.0 * gap / (1.0 - slope), chord),
                       _WALK_MIN_STEP * radius)
        else:
            step = _WALK_BLIND_STEP * radius
        prev_x, prev_level, prev_q = x, line.level, line.q
        x = x + step
    return False


def chord_step(room: float, slope: float) -> float:
    """The longest step ``h`` after a line with ``q_a - T^2 = room > 0`` whose chord bound
    (:func:`chord_intervals`) meets ``T`` if ``m^2`` changes by ``slope h`` over it.

    With ``q_b = q_a + slope h`` the bound is ``q_a + slope h / 2 - h^2 / 4 - slope^2 / 4``
    while ``|slope| <= h`` (the vertex inside), else ``min(q_a, q_b)``: so ``h = slope + 2
    sqrt(room)`` for a rising ``m``, ``h = 2 sqrt(room) - |slope|`` for a falling one while
    that is at least ``|slope|``, else ``h = room / |slope|`` (``q_b = T^2``).
    """
    root = math.sqrt(room)
    if slope >= 0:
        return slope + 2.0 * root
    c = -slope
    return 2.0 * root - c if root >= c else room / c


def _result(pair: ScaledPair, ev: _Lines, lines: dict[float, LevelSetLine], radius: float,
            a_up: float, stopped: LevelSetStop) -> LevelSetBound:
    """The bound over the lines; ``radius`` and ``a_up`` are the search's :func:`_region`
    (the region of :func:`lines_lower_bound` for the same ``upper_abs``)."""
    ordered = tuple(lines[x] for x in sorted(lines))
    lower_s = _lower_in_region(radius, a_up, [ln.x for ln in ordered],
                               [ln.q for ln in ordered])
    norm_up, tau = float(pair.norm_upper), pair.time_scale
    lower = float(down(lower_s / norm_up)) if lower_s > 0 and norm_up > 0 else 0.0
    lower_abs = float(down(lower_s * tau)) if lower_s > 0 else 0.0
    best = sorted(ordered, key=lambda ln: ln.estimate)[:_KEEP_CANDIDATES]
    best_value = best[0].estimate / norm_up if best and norm_up > 0 else math.inf
    proven = sum(1 for ln in ordered if ln.q > 0)
    method = (f"level sets on {len(ordered)} lines Re lambda = x, 0 <= x < {radius:.3g} "
              f"(scaled pair), {proven} proven: no imaginary eigenvalue of the Hamiltonian "
              f"H(x, s^2) (Bauer-Fike enclosure with a rigorous residual), so min_y "
              f"sigma_min(M(x + iy)) > s; between lines the 1-Lipschitz bound in x or the "
              f"chord of the concave m(x)^2 - x^2; "
              f"{ev.eigs} eigenvalue solves, {ev.svds} SVDs; stopped by {stopped.value}")
    return LevelSetBound(lower, lower_abs, lower_s, stopped, ev.eigs + ev.svds, ev.eigs,
                         ev.svds, ordered, radius,
                         tuple(complex(ln.x, ln.y) for ln in best), best_value, method)


def check_level_set(pair: ScaledPair, upper_abs: float, xs: Sequence[float],
                    qs: Sequence[float]) -> float:
    """Re-prove a stored level-set bound: the proven lower bound of ``d`` for the scaled pair.

    Every stored line ``(x, q)`` with ``q > 0`` is re-tested (one eigenvalue solve and the
    rigorous exclusion of :mod:`obscert.distance.axis_exclusion`); a line whose test fails
    counts with level 0.  The bound between and beyond the lines is that of
    :func:`lines_lower_bound` (valid for any proven ``upper_abs``).

    Raises
    ------
    ModelError
        If the lines are not sorted, do not start at ``x = 0``, have negative or non-finite
        entries, or ``xs`` and ``qs`` differ in length; or for a bad pair or ``upper_abs``.
    """
    _validate(pair, upper_abs)
    xs_a, qs_a = np.asarray(xs, dtype=float), np.asarray(qs, dtype=float)
    if xs_a.ndim != 1 or xs_a.shape != qs_a.shape or xs_a.size == 0:
        raise ModelError(f"level-set lines: x and q must be vectors of the same nonzero "
                         f"length, found shapes {xs_a.shape} and {qs_a.shape}")
    if not (np.all(np.isfinite(xs_a)) and np.all(np.isfinite(qs_a)) and np.all(qs_a >= 0)):
        raise ModelError("level-set lines: x and q must be finite, q nonnegative")
    if xs_a[0] != 0.0 or np.any(np.diff(xs_a) <= 0):
        raise ModelError("level-set lines: x must be strictly increasing from 0")
    ev = _Lines(np.asarray(pair.A, dtype=float), np.asarray(pair.C, dtype=float))
    proven = [q if q > 0 and ev.excluded(x, q)[0] else 0.0
              for x, q in zip(xs_a.tolist(), qs_a.tolist())]
    return lines_lower_bound(pair, upper_abs, xs_a.tolist(), proven)
