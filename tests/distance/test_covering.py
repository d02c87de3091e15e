"""Tests of obscert.distance.covering: the region, its dyadic cells and the covering bound.

Region of the covering: its initial cells cover the half disc / half annulus, and a cell
is discarded only when it provably misses the region.

Global covering lower bound: never above the witness upper bound or any sampled value of
sigma_min, close to hand-computed distances, honest about budgets; the fixed-gain fallback
certificate.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from obscert.distance.bracket import distance_to_non_detectability
from obscert.distance.covering import (
    COVERING_FULL_STATES,
    centres_within_budget,
    covering_lower_bound,
    in_region,
    initial_cells,
    keep_cells,
)
from obscert.distance.gamma_iteration import robust_certificate
from obscert.distance.pair import scaled_pair
from obscert.distance.witness_bound import witness_upper_bound
from obscert.errors import ModelError
from obscert.system import LinearSystem
from obscert.testing import planted_system
from obscert.testing.planted import integer_block_system

__all__ = []


@pytest.mark.parametrize("discrete", [False, True])
def test_initial_cells_cover_the_region(discrete):
    radius, side = 3.0, 4.0
    x, y, h = initial_cells(side, discrete, radius)
    rng = np.random.default_rng(1)
    r = rng.uniform(1.0 if discrete else 0.0, radius, 2000)
    t = rng.uniform(0.0, np.pi if discrete else np.pi / 2, 2000)
    pts = r * np.exp(1j * t)
    inside = ((np.abs(pts.real[:, None] - x[None, :]) <= h[None, :])
              & (np.abs(pts.imag[:, None] - y[None, :]) <= h[None, :]))
    assert np.all(inside.any(axis=1))
    assert x.size < (16 if discrete else 8) * 8  # some cells were discarded


def test_cells_missing_the_region_are_discarded():
    h = np.array([0.25])
    # continuous time: a cell in Re < 0 goes, one touching the imaginary axis stays
    assert not keep_cells(np.array([-0.5]), np.array([1.0]), h, False, 2.0)[0]
    assert keep_cells(np.array([-0.25]), np.array([1.0]), h, False, 2.0)[0]
    # beyond the radius, or below the real axis
    assert not keep_cells(np.array([3.0]), np.array([3.0]), h, False, 2.0)[0]
    assert not keep_cells(np.array([1.0]), np.array([-0.5]), h, False, 2.0)[0]
    # discrete time: a cell inside the unit disc goes, one across the circle stays
    assert not keep_cells(np.array([0.25]), np.array([0.25]), h, True, 2.0)[0]
    assert keep_cells(np.array([0.75]), np.array([0.25]), h, True, 2.0)[0]
    assert list(in_region(np.array([0.5 + 0.1j, -0.1 + 1j]), False)) == [True, False]
    assert list(in_region(np.array([0.5 + 0.1j, -0.1 + 1j]), True)) == [False, True]


def _sampled_min(pair, count=4000, seed=0):
    """Smallest sigma_min(M(lambda)) over random points of the region and its boundary
    (each one an upper bound of d for the scaled pair)."""
    A, C = np.asarray(pair.A), np.asarray(pair.C)
    n = A.shape[0]
    rng = np.random.default_rng(seed)
    R = np.linalg.norm(A, 2) + 1.0
    if pair.discrete:
        rad = np.concatenate([np.ones(count // 2), 1.0 + rng.uniform(0, R, count // 2)])
        lam = rad * np.exp(1j * rng.uniform(0, np.pi, count))
    else:
        lam = np.concatenate([1j * rng.uniform(0, R, count // 2),
                              rng.uniform(0, R, count // 2) + 1j * rng.uniform(0, R, count // 2)])
    M = np.broadcast_to(np.vstack([A, C]).astype(complex), (count, n + C.shape[0], n)).copy()
    M[:, np.arange(n), np.arange(n)] -= lam[:, None]
    return float(np.min(np.linalg.svd(M, compute_uv=False)[:, -1]))


def _planted(n, eigs, p, spread, dt, seed):
    return planted_system(n, eigs, p=p, spread=spread, dt=dt,
                          rng=np.random.default_rng(seed)).system


CASES = [
    # (n, unobservable eigenvalues, p, spread, dt)
    (8, [-0.3], 2, 1.0, None),
    (20, [-0.05, -0.8], 1, 1e6, None),
    (40, [-0.2, -0.5, -0.9], 3, 1e4, None),
    (12, [0.4], 2, 1e3, None),          # unstable unobservable mode
    (12, [0.0, -0.3], 2, 1e5, None),    # marginal
    (10, [0.5, -0.3], 2, 1e2, 0.1),
    (24, [0.9, -0.95], 1, 1e6, 0.1),
    (40, [0.2, 0.6, -0.4], 4, 1e4, 0.1),
    (12, [1.3], 2, 1e3, 0.1),           # unstable
    (12, [1.0, 0.4], 3, 1e5, 0.1),      # marginal
]


@pytest.mark.slow
@pytest.mark.parametrize("n,eigs,p,spread,dt", CASES)
def test_covering_lower_never_exceeds_upper_bounds(n, eigs, p, spread, dt):
    sys = _planted(n, eigs, p, spread, dt, seed=n + p)
    pair = scaled_pair(sys.A, sys.C, discrete=sys.discrete)
    w = witness_upper_bound(pair)
    cov = covering_lower_bound(pair, w.upper_abs)
    assert 0.0 <= cov.lower <= w.upper
    # independent: every sampled value of sigma_min in the region bounds d from above
    assert cov.lower * float(pair.norm_upper) <= _sampled_min(pair)
    assert cov.lower_abs <= w.upper_abs
    if w.upper > 1e-12:  # detectable with a distance above rounding: the target is reached
        assert cov.stopped == "target"
        assert cov.lower >= 0.85 * w.upper
    else:
        assert cov.lower < 1e-12
    b = distance_to_non_detectability(sys)
    assert b.lower <= b.upper and b.upper <= w.upper


def _exact_diagonal(pair):
    """A = diag(a1, a2), C = [c1, 0]: the columns of M(lambda) are orthogonal, so
    sigma_min(M(lambda)) = min(sqrt(|a1 - lambda|^2 + c1^2), |a2 - lambda|); both terms are
    minimised over the region at the boundary point nearest a1 resp. a2."""
    A, C = np.asarray(pair.A), np.asarray(pair.C)
    a1, a2, c1 = A[0, 0], A[1, 1], C[0, 0]
    assert A[0, 1] == A[1, 0] == C[0, 1] == 0.0
    def dist(a):  # distance of a real a to the region (|a| <= 1 in discrete time)
        return max(0.0, 1.0 - abs(a)) if pair.discrete else max(0.0, -a)

    d = min(math.hypot(dist(a1), c1), dist(a2))
    return d / np.linalg.norm(np.vstack([A, C]), 2)


@pytest.mark.parametrize("A,C,dt", [
    (np.diag([-2.0, -0.5]), [[1.0, 0.0]], None),
    (np.diag([-0.1, -3.0]), [[0.25, 0.0]], None),   # minimum through the observable mode
    (np.diag([-0.6, 0.5]), [[1.0, 0.0]], 0.1),
    (np.diag([0.9, -0.2]), [[0.05, 0.0]], 0.1),
    (np.array([[-1.5]]), [[0.7]], None),             # scalar: d = sqrt(a^2 + c^2)
])
def test_hand_computable_distance_within_the_target_ratio(A, C, dt):
    sys = LinearSystem(A, C, dt=dt)
    pair = scaled_pair(sys.A, sys.C, discrete=sys.discrete)
    exact = _exact_diagonal(pair) if A.shape[0] == 2 else 1.0  # scalar: d = ||[a; c]||
    w = witness_upper_bound(pair)
    cov = covering_lower_bound(pair, w.upper_abs, target_ratio=0.9)
    assert cov.stopped == "target"
    assert 0.9 * exact * (1 - 1e-9) <= cov.lower <= exact
    assert exact <= w.upper * (1 + 1e-12)


def test_budget_exhaustion_is_reported():
    sys = _planted(40, [-0.2, -0.5], 2, 1e4, None, seed=7)
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    w = witness_upper_bound(pair)
    few = covering_lower_bound(pair, w.upper_abs, max_evaluations=60)
    assert few.stopped == "evaluations" and few.lower < few.target
    assert few.lower <= w.upper
    again = covering_lower_bound(pair, w.upper_abs, max_evaluations=60)
    assert (again.lower, again.evaluations, again.cells) == (few.lower, few.evaluations, few.cells)
    # the level sets (continuous time) come first; a budget of one stops them, so the
    # covering runs and its own budget ends it
    b = distance_to_non_detectability(sys, max_evaluations=60, level_set_evaluations=1)
    assert b.covering_stopped == "evaluations" and "stopped by evaluations" in b.lower_method


def test_budget_buys_the_same_work_at_any_size():
    assert COVERING_FULL_STATES == 256
    for n in (1, 40, 255, 256):
        assert centres_within_budget(200_000, n) == 200_000   # small pairs: the count itself
    assert centres_within_budget(200_000, 512) == 25_000      # (256 / 512)^3 = 1/8
    assert centres_within_budget(200_000, 1000) == 3355       # floor(200000 * 0.2560^3 ... )
    assert centres_within_budget(200_000, 2000) == 419
    assert centres_within_budget(1, 10_000) == 1              # never below one centre
    sizes = [256, 300, 500, 1000, 1500, 2000, 4000]
    got = [centres_within_budget(200_000, n) for n in sizes]
    assert got == sorted(got, reverse=True)
    for n, k in zip(sizes, got):   # the work k n^3 stays within that of the whole budget at 256
        assert k * n**3 <= 200_000 * 256**3 < (k + 1) * n**3


@pytest.mark.parametrize("budget, n", [(0, 10), (-3, 10), (True, 10), (2.0, 10), (10, 0),
                                       (10, 1.5), (10, None)])
def test_budget_conversion_rejects_what_is_not_a_positive_count(budget, n):
    with pytest.raises(ModelError, match="must be a positive integer"):
        centres_within_budget(budget, n)


@pytest.mark.slow
def test_covering_improves_the_witness_when_the_local_search_misses():
    """On this system the local witness search stops in a local minimum; the covering's best
    centres lead to a smaller verified upper bound (and the bracket, whose global search in
    continuous time starts from the level sets' lines, gets there too)."""
    from obscert.distance.bracket import witness_after_covering

    sys = planted_system(40, [-0.3, -0.5, -0.7], p=2, spread=1e4,
                         rng=np.random.default_rng(7)).system
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    first = witness_upper_bound(pair)
    better = witness_after_covering(pair, first, covering_lower_bound(pair, first.upper_abs))
    assert better.upper < 0.9 * first.upper
    assert "covering" in better.method
    b = distance_to_non_detectability(sys)
    assert b.upper < 0.9 * first.upper
    assert b.ratio >= 0.85


@pytest.mark.slow
def test_fixed_gain_fallback_certificate_and_covering_on_single_output_systems(family):
    """Single-output planted systems where the gamma-iteration finds no verifiable
    candidate (the H-infinity Riccati solution is too ill-conditioned at gamma*): the
    Kalman gain's own radius is proven on one of them, and the covering gives all of them
    a lower bound close to the upper one."""
    fam = family(None, 303, 25)
    fallback = robust_certificate(fam[21].A, fam[21].C)
    assert fallback.ok and "fallback" in fallback.method
    assert fallback.check.delta_rel > 0
    for i in (1, 6, 16, 21):
        b = distance_to_non_detectability(fam[i], level_set_evaluations=1)  # the covering decides
        assert b.lower >= 0.85 * b.upper > 0
        assert b.lower_method.startswith("covering")
        assert b.certificate_lower <= b.lower


def test_bad_parameters_and_frozen_result():
    sys = LinearSystem(np.diag([-2.0, -0.5]), [[1.0, 0.0]])
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    w = witness_upper_bound(pair)
    for kw, name in (({"target_ratio": 1.0}, "target_ratio"),
                     ({"max_evaluations": 0}, "max_evaluations"),
                     ({"max_evaluations": 2.5}, "max_evaluations")):
        with pytest.raises(ModelError, match=name):
            covering_lower_bound(pair, w.upper_abs, **kw)
    with pytest.raises(ModelError, match="upper_abs"):
        covering_lower_bound(pair, math.inf)
    with pytest.raises(ModelError, match="ScaledPair"):
        covering_lower_bound(np.eye(2), 1.0)  # type: ignore[arg-type]
    with pytest.raises(ModelError, match="refine"):
        distance_to_non_detectability(sys, refine=1)  # type: ignore[arg-type]
    cov = covering_lower_bound(pair, w.upper_abs)
    with pytest.raises(AttributeError):
        cov.lower = 1.0  # type: ignore[misc]


@pytest.mark.slow
@pytest.mark.parametrize("n,eigs,p,spread,dt", [CASES[0], CASES[2], CASES[4], CASES[5],
                                                CASES[7], CASES[9]])
def test_threshold_test_route_agrees_with_the_svd_route(n, eigs, p, spread, dt):
    """Both routes prove bounds never above the sampled distance; at the target they agree
    to within the target ratio, and the method says which argument proved the cells."""
    sys = _planted(n, eigs, p, spread, dt, seed=n + p)
    pair = scaled_pair(sys.A, sys.C, discrete=sys.discrete)
    w = witness_upper_bound(pair)
    svd = covering_lower_bound(pair, w.upper_abs, cholesky=False)
    chol = covering_lower_bound(pair, w.upper_abs, cholesky=True)
    sampled = _sampled_min(pair)
    assert svd.threshold_tests == 0 and "0 Cholesky threshold tests" in svd.method
    for cov in (svd, chol):
        assert 0.0 <= cov.lower <= w.upper
        assert cov.lower * float(pair.norm_upper) <= sampled
    if w.upper > 1e-12:
        assert chol.stopped == "target" and chol.lower >= 0.85 * w.upper
        assert 0.9 * svd.lower <= chol.lower <= svd.lower / 0.9
        assert chol.threshold_proven > 0
        assert "proven by the threshold test" in chol.method
        # the witness still gets starting points about as good as the SVD route's
        assert chol.candidates and chol.best_value <= 1.1 * svd.best_value
    else:  # marginal: the distance is at rounding level, below the test's resolution
        assert chol.lower < 1e-12 and chol.threshold_proven < chol.evaluations


@pytest.mark.parametrize("A,C,dt", [
    (np.diag([-2.0, -0.5]), [[1.0, 0.0]], None),
    (np.diag([-0.1, -3.0]), [[0.25, 0.0]], None),
    (np.diag([-0.6, 0.5]), [[1.0, 0.0]], 0.1),
    (np.diag([0.9, -0.2]), [[0.05, 0.0]], 0.1),
])
def test_threshold_route_never_exceeds_a_hand_computed_distance(A, C, dt):
    sys = LinearSystem(A, C, dt=dt)
    pair = scaled_pair(sys.A, sys.C, discrete=sys.discrete)
    exact = _exact_diagonal(pair)
    w = witness_upper_bound(pair)
    cov = covering_lower_bound(pair, w.upper_abs, target_ratio=0.9, cholesky=True)
    assert cov.stopped == "target"
    assert cov.threshold_tests == 0 or cov.threshold_proven > 0  # 0: the initial grid decided
    assert 0.9 * exact * (1 - 1e-9) <= cov.lower <= exact


def test_threshold_test_is_automatic_from_32_states():
    small = _planted(12, [-0.3], 2, 1e3, None, seed=3)
    large = _planted(40, [-0.3], 2, 1e3, None, seed=3)
    for sys, used in ((small, False), (large, True)):
        pair = scaled_pair(sys.A, sys.C, discrete=False)
        cov = covering_lower_bound(pair, witness_upper_bound(pair).upper_abs,
                                   target_ratio=0.5)
        assert (cov.threshold_tests > 0) is used


def _svd_count(cov) -> int:
    """The stacked-SVD evaluations a covering's method string reports."""
    return int(re.search(r"after (\d+) stacked-SVD evaluations", cov.method).group(1))


@pytest.mark.slow
def test_threshold_route_settles_the_initial_grid_without_the_svd():
    """From the start the threshold is ``target`` times the witness's upper bound, so the
    initial cells go to the Cholesky test first; far fewer SVDs, the same proven target."""
    sys = integer_block_system(40, 2, 3, 1)
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    w = witness_upper_bound(pair)
    svd = covering_lower_bound(pair, w.upper_abs, target_ratio=0.25, cholesky=False)
    chol = covering_lower_bound(pair, w.upper_abs, target_ratio=0.25, cholesky=True)
    assert svd.stopped == chol.stopped == "target"
    assert chol.lower >= 0.25 * min(w.upper, chol.best_value) * (1 - 1e-12)
    assert chol.lower <= w.upper and chol.lower * float(pair.norm_upper) <= _sampled_min(pair)
    assert chol.threshold_proven > 0
    assert _svd_count(chol) < _svd_count(svd) / 4


def test_covering_progress_counts_centres_against_its_budget():
    from obscert.distance.covering import covering_lower_bound
    from obscert.distance.witness_bound import witness_upper_bound
    from obscert.entry import phase_listener
    from obscert.testing.planted import planted_system

    rng = np.random.default_rng(5)
    sys = planted_system(12, [-0.3], p=1, rng=rng).system
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    w = witness_upper_bound(pair)
    seen: list[str] = []
    with phase_listener(seen.append):
        cov = covering_lower_bound(pair, w.upper_abs, target_ratio=0.99, max_evaluations=400)
    counts = [int(re.match(r"covering: (\d+) of 400 centres evaluated", s).group(1)) for s in seen]
    assert counts and counts == sorted(counts) and counts[-1] <= 400
    assert len(counts) <= 10 and cov.evaluations >= counts[-1]
