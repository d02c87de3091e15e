"""Tests of obscert.distance.level_set: the level-set bound of the continuous-time distance.

Proven below an independent dense-grid minimum of sigma_min over the closed right
half-plane, close to it at the target, and re-proven from its stored lines alone; the chord
bound between lines against exact arithmetic and the concavity it stands on; the walk.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from obscert.distance.level_set import (
    LevelSetStop,
    check_level_set,
    chord_intervals,
    chord_step,
    interval_bounds,
    level_set_lower_bound,
    lines_lower,
    lipschitz_lower,
)
from obscert.distance.pair import scaled_pair
from obscert.distance.witness_bound import witness_upper_bound
from obscert.errors import ModelError
from obscert.testing.planted import planted_system

__all__ = []


def _planted_pair(seed: int, n: int, modes: int, spread: float):
    rng = np.random.default_rng(seed)
    sys = planted_system(n, -rng.uniform(0.05, 1.0, modes), p=2, spread=spread, rng=rng).system
    return scaled_pair(sys.A, sys.C, discrete=False)


def _grid_min(pair, radius: float, k: int = 81) -> float:
    """min sigma_min(M(x + iy)) over a dense grid of the half disc (an upper estimate of d)."""
    A, C = np.asarray(pair.A), np.asarray(pair.C)
    n = A.shape[0]
    xs = np.linspace(0.0, radius, k)
    ys = np.linspace(0.0, radius, 2 * k)
    best = np.inf
    stacked = np.vstack([A, C]).astype(complex)
    for x in xs:
        M = np.broadcast_to(stacked, (ys.size,) + stacked.shape).copy()
        M[:, np.arange(n), np.arange(n)] -= (x + 1j * ys)[:, None]
        best = min(best, float(np.min(np.linalg.svd(M, compute_uv=False)[:, -1])))
    return best


@pytest.mark.parametrize(("seed", "n", "modes", "spread"), [(1, 6, 2, 1.0), (2, 9, 3, 1e3),
                                                            (3, 12, 1, 1e5)])
def test_lower_bound_is_below_the_grid_minimum_and_reaches_the_target(seed, n, modes, spread):
    pair = _planted_pair(seed, n, modes, spread)
    w = witness_upper_bound(pair)
    ls = level_set_lower_bound(pair, w.upper_abs, target_ratio=0.9)
    assert ls.stopped is LevelSetStop.TARGET
    grid = _grid_min(pair, ls.radius)
    assert ls.lower_scaled <= grid
    assert ls.lower_scaled >= 0.85 * min(grid, w.upper_abs / pair.time_scale)
    assert ls.lines[0].x == 0.0 and all(ln.q > 0 for ln in ls.lines)
    assert ls.evaluations == ls.eigen_solves + ls.svds
    # re-proven from the stored lines alone, same bits
    stored = check_level_set(pair, w.upper_abs, [ln.x for ln in ls.lines],
                             [ln.q for ln in ls.lines])
    assert stored == ls.lower_scaled


def test_a_tampered_level_does_not_verify():
    pair = _planted_pair(4, 8, 2, 10.0)
    w = witness_upper_bound(pair)
    ls = level_set_lower_bound(pair, w.upper_abs)
    xs, qs = [ln.x for ln in ls.lines], [ln.q for ln in ls.lines]
    k = min(range(len(qs)), key=lambda i: ls.lines[i].estimate)
    qs[k] = (2.0 * ls.lines[k].estimate) ** 2  # a level above the line's minimum is crossed
    assert check_level_set(pair, w.upper_abs, xs, qs) < ls.lower_scaled


def test_budget_and_tighter_target():
    pair = _planted_pair(5, 10, 2, 1.0)
    w = witness_upper_bound(pair)
    cut = level_set_lower_bound(pair, w.upper_abs, max_evaluations=3)
    assert cut.stopped is LevelSetStop.EVALUATIONS
    fine = level_set_lower_bound(pair, w.upper_abs, target_ratio=0.98)
    assert fine.stopped is LevelSetStop.TARGET
    assert fine.lower >= cut.lower
    est = min(w.upper_abs / pair.time_scale, min(ln.estimate for ln in fine.lines))
    assert fine.lower_scaled >= 0.98 * est


def test_lipschitz_lower_between_lines():
    # two lines at 0 and 1 with levels 1 and 1: m >= (1 + 1 - 1) / 2 on [0, 1]
    assert lipschitz_lower([0.0, 1.0], [1.0, 1.0], 3.0, 5.0) == pytest.approx(0.5, abs=1e-15)
    assert lipschitz_lower([0.0, 1.0], [1.0, 1.0], 3.0, 5.0) <= 0.5
    assert lipschitz_lower([0.0], [0.0], 1.0, 0.0) == 0.0
    # beyond the right end only its level is known: the bound never exceeds it
    assert lipschitz_lower([0.0], [5.0], 1.0, 0.5) == 0.5


def _exact_chord_minimum(a: float, b: float, qa: float, qb: float) -> Fraction:
    """min over theta in [0, 1] of (1 - t) q_a + t q_b - t (1 - t) h^2, in exact arithmetic."""
    A, B, QA, QB = (Fraction(v) for v in (a, b, qa, qb))
    h2 = (B - A) ** 2
    t = (h2 + QA - QB) / (2 * h2)
    t = min(max(t, Fraction(0)), Fraction(1))
    return (1 - t) * QA + t * QB - t * (1 - t) * h2


def test_chord_bound_is_the_exact_minimum_of_a_one_state_pair():
    # n = 1: m(x)^2 = (a - x)^2 + c^2, so m^2 - x^2 is linear and its chord is exact
    a, c = 0.3, 0.1
    xs = [0.0, 0.45, 0.6, 1.7]
    exact = [(Fraction(a) - Fraction(x)) ** 2 + Fraction(c) ** 2 for x in xs]
    qs = [float(v) if Fraction(float(v)) <= v else math.nextafter(float(v), 0.0) for v in exact]
    bounds = chord_intervals(np.array(xs), np.array(qs))
    for k in range(len(xs) - 1):
        lo, hi = Fraction(xs[k]), Fraction(xs[k + 1])
        # the true minimum of m over the interval: at x = a if inside, else at an end
        xm = min(max(Fraction(a), lo), hi)
        true_sq = (Fraction(a) - xm) ** 2 + Fraction(c) ** 2
        assert Fraction(float(bounds[k])) ** 2 <= true_sq
        assert float(bounds[k]) >= math.sqrt(float(true_sq)) * (1.0 - 1e-12)
    # across the minimiser x = 0.3 the chord is exact and the 1-Lipschitz bound far weaker:
    # (sqrt(0.1) + sqrt(0.0325) - 0.45) / 2 = 0.023
    assert float(bounds[0]) == pytest.approx(0.1, rel=1e-12)
    assert lipschitz_lower([0.0, 0.45], [math.sqrt(qs[0]), math.sqrt(qs[1])], 5.0, 5.0) < 0.03


@pytest.mark.parametrize("seed", range(6))
def test_chord_bound_is_below_the_exact_minimum_of_its_quadratic(seed):
    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(0.0, 2.0, 6))
    x[0] = 0.0
    q = rng.uniform(0.0, 1.0, 6) * rng.choice([1e-6, 1.0, 10.0], 6)
    bounds = chord_intervals(x, q)
    for k in range(5):
        exact = _exact_chord_minimum(x[k], x[k + 1], q[k], q[k + 1])
        bk = Fraction(float(bounds[k]))
        if exact <= 0:
            assert bk == 0
        else:
            assert bk * bk <= exact                       # proven below
            assert float(bk) >= math.sqrt(float(exact)) * (1.0 - 1e-9)  # and sharp


@pytest.mark.parametrize("seed", range(4))
def test_m_squared_minus_x_squared_is_concave(seed):
    # the fact the chord bound stands on, against an independent dense minimisation
    rng = np.random.default_rng(seed)
    A, C = rng.standard_normal((6, 6)) / math.sqrt(6), rng.standard_normal((1, 6))
    stacked = np.vstack([A, C]).astype(complex)

    def smallest(x, ys):
        M = np.broadcast_to(stacked, (ys.size,) + stacked.shape).copy()
        M[:, np.arange(6), np.arange(6)] -= (x + 1j * ys)[:, None]
        s = np.linalg.svd(M, compute_uv=False)[:, -1]
        return s, ys[int(np.argmin(s))]

    def m2(x):
        _, y = smallest(x, np.linspace(-4.0, 4.0, 4001))
        return float(np.min(smallest(x, np.linspace(y - 0.004, y + 0.004, 801))[0])) ** 2

    xs = np.linspace(0.0, 1.5, 7)
    g = np.array([m2(x) - x * x for x in xs])
    # second differences of a concave function are <= 0 (up to the minimisation's error)
    assert np.all(g[:-2] - 2.0 * g[1:-1] + g[2:] <= 1e-6)


def test_interval_bounds_take_the_larger_bound_and_the_end():
    xs, qs = [0.0, 0.5], [0.04, 0.04]       # levels 0.2 at 0 and 0.5, end level 0.3 at 1
    b = interval_bounds(xs, qs, 1.0, 0.3)
    # [0, 0.5]: Lipschitz (0.4 - 0.5) / 2 < 0, chord sqrt(0.04 - 0.0625) < 0 -> 0
    assert b[0] == 0.0
    # [0.5, 1]: the chord of q = 0.04 and 0.09 over h = 0.5 is outside (|dq| < h^2):
    # 0.065 - 0.0625 - 0.0025 / 1 = 0; Lipschitz (0.2 + 0.3 - 0.5) / 2 = 0
    assert b[1] <= 1e-9
    xs, qs = [0.0, 0.1], [0.04, 0.04]
    b = interval_bounds(xs, qs, 0.2, 0.2)
    assert b[0] == pytest.approx(math.sqrt(0.04 - 0.0025), rel=1e-12)
    assert b[0] > lipschitz_lower([0.0, 0.1], [0.2, 0.2], 0.2, 0.2)
    # the half-line beyond R at its level, and the chord to R just below it
    assert 0.15 * (1.0 - 1e-12) <= lines_lower(xs, qs, 0.2, 0.15) <= 0.15
    assert lines_lower([0.0], [0.0], 1.0, 0.0) == 0.0


def test_chord_step_meets_the_target_on_its_prediction():
    q_a, target_sq = 0.05, 0.02
    for slope in (0.3, 0.0, -0.05, -0.4):
        h = chord_step(q_a - target_sq, slope)
        assert h > 0
        q_b = q_a + slope * h
        bound = chord_intervals(np.array([0.0, h]), np.array([q_a, q_b]))[0]
        assert bound ** 2 == pytest.approx(target_sq, rel=1e-6)


def test_level_set_bad_input_is_named():
    pair = _planted_pair(6, 5, 1, 1.0)
    with pytest.raises(ModelError, match="increasing from 0"):
        check_level_set(pair, 0.1, [0.1, 0.0], [0.0, 0.0])
    with pytest.raises(ModelError, match="same nonzero length"):
        check_level_set(pair, 0.1, [0.0], [0.0, 1.0])
    discrete = scaled_pair(np.asarray(pair.A), np.asarray(pair.C), discrete=True)
    with pytest.raises(ModelError, match="continuous-time"):
        level_set_lower_bound(discrete, 0.1)
    with pytest.raises(ModelError, match="target_ratio"):
        level_set_lower_bound(pair, 0.1, target_ratio=1.0)


def _uniform_start(ev, lines, radius, upper_s, target_ratio, hints, max_evaluations):
    """The lines x = k R / 8 as first lines (the start the walk replaced), for comparison."""
    for k in range(8):
        x = radius * k / 8
        prev = lines[max(lines)].y if lines else 0.0
        lines[x] = ev.line(x, hints + [prev])
    return False


def test_the_walk_reaches_the_target_with_fewer_solves_than_a_uniform_start(monkeypatch):
    import obscert.distance.level_set as level_set

    cases = [(1, 6, 2, 1.0), (2, 9, 3, 1e3), (3, 12, 1, 1e5), (7, 16, 4, 1.0)]
    walked = uniform = 0
    for case in cases:
        pair = _planted_pair(*case)
        w = witness_upper_bound(pair)
        ls = level_set_lower_bound(pair, w.upper_abs, target_ratio=0.9)
        assert ls.stopped is LevelSetStop.TARGET
        walked += ls.eigen_solves
        with monkeypatch.context() as m:
            m.setattr(level_set, "_walk", _uniform_start)
            ref = level_set_lower_bound(pair, w.upper_abs, target_ratio=0.9)
        assert ref.stopped is LevelSetStop.TARGET
        uniform += ref.eigen_solves
        # both proven bounds reach the target of the same upper estimate
        est = min(w.upper_abs / pair.time_scale, min(ln.estimate for ln in ls.lines))
        assert ls.lower_scaled >= 0.9 * est
    assert walked < uniform


def test_the_chord_bound_needs_fewer_lines_than_the_lipschitz_bound_alone(monkeypatch):
    import obscert.distance.level_set as level_set

    chord, lipschitz = 0, 0
    for case in [(1, 6, 2, 1.0), (2, 9, 3, 1e3), (3, 12, 1, 1e5), (7, 16, 4, 1.0)]:
        pair = _planted_pair(*case)
        w = witness_upper_bound(pair)
        ls = level_set_lower_bound(pair, w.upper_abs, target_ratio=0.9)
        chord += len(ls.lines)
        with monkeypatch.context() as m:
            m.setattr(level_set, "chord_intervals", lambda x, q: np.zeros(x.size - 1))
            m.setattr(level_set, "chord_step", lambda room, slope: 0.0)
            ref = level_set_lower_bound(pair, w.upper_abs, target_ratio=0.9)
        assert ls.stopped is ref.stopped is LevelSetStop.TARGET
        lipschitz += len(ref.lines)
    assert chord < 0.75 * lipschitz


def test_a_walk_near_the_end_of_its_budget_still_covers_the_whole_region(monkeypatch):
    import obscert.distance.level_set as level_set

    pair = _planted_pair(2, 9, 3, 1e3)
    w = witness_upper_bound(pair)
    short = level_set_lower_bound(pair, w.upper_abs, target_ratio=0.9999, max_evaluations=6)
    assert short.stopped is LevelSetStop.EVALUATIONS
    assert max(ln.x for ln in short.lines) >= 0.875 * short.radius
    assert short.lower_scaled > 0
    assert check_level_set(pair, w.upper_abs, [ln.x for ln in short.lines],
                           [ln.q for ln in short.lines]) == short.lower_scaled
    # without the reserve the walk stops where the budget ends and proves nothing beyond
    monkeypatch.setattr(level_set, "_WALK_RESERVE", 0)
    cut = level_set_lower_bound(pair, w.upper_abs, target_ratio=0.9999, max_evaluations=6)
    assert max(ln.x for ln in cut.lines) < 0.5 * cut.radius and cut.lower_scaled == 0.0


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(40))
def test_a_sharp_target_stays_below_an_independent_grid_minimum(seed):
    # the chord bound at a demanding target, on ill-scaled planted pairs of 3-15 states: the
    # proven lower end never exceeds a dense-grid minimum of sigma_min over the half disc
    rng = np.random.default_rng(1000 + seed)
    n = int(rng.integers(3, 16))
    modes = int(rng.integers(1, min(4, n)))
    sys = planted_system(n, -rng.uniform(0.05, 1.0, modes), p=int(rng.integers(1, 3)),
                         spread=float(10 ** rng.uniform(0, 4)), rng=rng).system
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    w = witness_upper_bound(pair)
    ls = level_set_lower_bound(pair, w.upper_abs, target_ratio=0.99)
    reference = min(_grid_min(pair, ls.radius, k=61), w.upper_abs / pair.time_scale)
    assert ls.lower_scaled <= reference
    assert ls.stopped is not LevelSetStop.TARGET or ls.lower_scaled >= 0.95 * reference
