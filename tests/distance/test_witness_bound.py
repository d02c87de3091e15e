"""Tests of obscert.distance.witness_bound: the local witness search and the verified witness.

The local search of the witness bound: exact projection onto the region, and the
routes used from 48 states on reach what the full-SVD search reaches.

Witness upper bound of the distance to non-detectability: known answers, marginal modes,
and an independent check of the perturbation it stands for.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from obscert.distance import witness_bound as wb
from obscert.distance import witness_bound as ws
from obscert.distance.pair import rescale, scaled_pair
from obscert.distance.witness_bound import in_region, into_region, witness_residual_upper, witness_upper_bound
from obscert.errors import ModelError
from obscert.testing import planted_system
from obscert.testing.planted import integer_block_system

__all__ = []


def test_points_inside_the_unit_disk_are_pushed_exactly_onto_the_region():
    for z in (complex(0.6, 0.8 - 1e-16), complex(0.999999999, 0.0), 1e-3j, 0j):
        w = into_region(z, True)
        re, im = Fraction(w.real), Fraction(w.imag)
        assert re * re + im * im >= 1
        assert abs(abs(w) - max(1.0, abs(z))) < 1e-12
    assert into_region(complex(-1e-16, 2.0), False) == complex(0.0, 2.0)


@pytest.mark.slow
@pytest.mark.parametrize("n", [20, 64])
def test_search_by_the_smallest_triple_finds_what_the_svd_finds(n, monkeypatch):
    """The gradient steps by QR and inverse iteration (used from 48 states on) and by the
    full SVD (below) reach the same witness on the integer block model."""
    sys = integer_block_system(n, 2, 3, 1)
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    found = {}
    for route, threshold in (("svd", 10**9), ("triple", 1)):
        monkeypatch.setattr(ws, "_TRIPLE_MIN_STATES", threshold)
        found[route] = wb.witness_upper_bound(pair)
    assert found["triple"].upper == pytest.approx(found["svd"].upper, rel=1e-9)
    assert abs(found["triple"].eigenvalue - found["svd"].eigenvalue) <= 1e-6 * abs(found["svd"].eigenvalue)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 3, 6, 9, 14, 26])
def test_large_pairs_find_the_witness_of_the_full_svd_search(seed, monkeypatch):
    """From 48 states on the grid is valued on the normal matrix and a local run stops where
    it joins an earlier run's end; on planted pairs (continuous and discrete, ill-scaled)
    this reaches the upper bound of the search by full SVDs that runs every start to the end."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(48, 101))
    dt = None if seed % 2 == 0 else 0.1
    ev = [complex(rng.uniform(-0.5, 0.2))] if dt is None else [complex(rng.uniform(0.5, 1.1))]
    p = int(rng.integers(1, 4))
    sys = planted_system(n, ev, p=p, rng=rng, spread=[1, 1e3, 1e6][seed % 3], dt=dt).system
    pair = scaled_pair(sys.A, sys.C, discrete=dt is not None)
    fast = wb.witness_upper_bound(pair)
    monkeypatch.setattr(ws, "_TRIPLE_MIN_STATES", 10**9)
    full = wb.witness_upper_bound(pair)
    assert fast.upper == pytest.approx(full.upper, rel=1e-9, abs=1e-13)


@pytest.mark.slow
def test_a_run_that_joins_an_earlier_end_stops_there(monkeypatch):
    """Two starts in one basin: the second run stops once it is within the join distance of
    the first run's end, so it evaluates less than it does without the rule."""
    sys = integer_block_system(64, 2, 3, 1)
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    counts = {}
    for join in (0.0, ws._JOIN):
        monkeypatch.setattr(ws, "_JOIN", join)
        counts[join] = wb.witness_upper_bound(pair)
    assert counts[ws._JOIN].upper == pytest.approx(counts[0.0].upper, rel=1e-9)
    assert counts[ws._JOIN].evaluations < counts[0.0].evaluations


def test_grid_points_that_do_not_settle_are_valued_by_the_svd(monkeypatch):
    """With one inverse-iteration step no grid point settles: every one is left to the
    stacked SVD, and the values are exactly the SVD's."""
    from obscert.distance import singular as normal_values

    sys = integer_block_system(64, 2, 3, 1)
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    A, C = np.asarray(pair.A), np.asarray(pair.C)
    lams = [complex(0.0, t) for t in np.linspace(0.0, 1.0, 9)]
    monkeypatch.setattr(normal_values, "VALUES_MAX_STEPS", 1)
    got = ws.Sigma(A, C, False).grid_values(lams)
    ref = ws.Sigma(A, C, False).values(lams)
    assert np.array_equal(got, ref)
    monkeypatch.undo()
    settled = ws.Sigma(A, C, False).grid_values(lams)
    assert np.all(settled >= ref * (1 - 1e-13)) and np.all(settled <= ref * (1 + 1e-4))


def _diag_case(discrete: bool):
    """A = diag(a_obs, a_unobs), C = [1, 0]: the columns of M(lambda) are orthogonal, so
    sigma_min(M(lambda)) = min(sqrt(|a_obs - lambda|^2 + c^2), |a_unobs - lambda|); with
    the values below the minimum over the unstable region is |a_unobs - boundary| = 0.5
    (continuous: a_unobs = -0.5 at lambda = 0; discrete: a_unobs = 0.5 at lambda = 1)."""
    if discrete:
        A = np.diag([-0.6, 0.5])
    else:
        A = np.diag([-2.0, -0.5])
    return A, np.array([[1.0, 0.0]])


@pytest.mark.parametrize("discrete", [False, True])
def test_known_answer_of_a_diagonal_pair(discrete):
    A, C = _diag_case(discrete)
    pair = scaled_pair(A, C, discrete=discrete)
    tau = pair.time_scale
    Ab, Cb = np.asarray(pair.A) * tau, np.asarray(pair.C) * tau
    assert np.array_equal(Ab, A)  # a diagonal similarity leaves a diagonal A unchanged
    d = 0.5
    nu = np.linalg.norm(np.vstack([Ab, Cb]), 2)
    w = witness_upper_bound(pair)
    assert d / nu <= w.upper <= d / nu * (1 + 1e-12)
    assert w.upper_abs == pytest.approx(d, rel=1e-12)
    assert w.eigenvalue == pytest.approx(1.0 if discrete else 0.0, abs=1e-9)


@pytest.mark.parametrize("dt,eig", [(None, 0.0), (0.1, 1.0)])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_marginal_unobservable_mode_gives_a_rounding_level_upper_bound(dt, eig, seed):
    rng = np.random.default_rng(seed)
    ps = planted_system(12, [eig, -0.3 if dt is None else 0.4], p=3, spread=1e4, dt=dt, rng=rng)
    pair = scaled_pair(ps.system.A, ps.system.C, discrete=dt is not None)
    w = witness_upper_bound(pair)
    assert w.upper < 1e-13
    assert in_region(w.eigenvalue, dt is not None)
    assert abs(w.eigenvalue - eig) < 1e-10


@pytest.mark.parametrize("dt", [None, 0.1])
def test_the_witness_perturbation_makes_an_exactly_unobservable_mode(dt):
    """Independent check in complex arithmetic: Delta = -r v^H / ||v||^2 annihilates v and
    its norm is below the proven bound (times nu)."""
    rng = np.random.default_rng(5)
    ps = planted_system(10, [-0.2] if dt is None else [0.6], p=2, spread=1e3, dt=dt, rng=rng)
    pair = scaled_pair(ps.system.A, ps.system.C, discrete=dt is not None)
    w = witness_upper_bound(pair)
    lam_s = w.eigenvalue / pair.time_scale
    A, C = np.asarray(pair.A), np.asarray(pair.C)
    n = A.shape[0]
    M = np.vstack([A - lam_s * np.eye(n), C]).astype(complex)
    v = np.asarray(w.vector)
    r = M @ v
    Delta = -np.outer(r, v.conj()) / np.vdot(v, v).real
    assert np.linalg.norm((M + Delta) @ v) < 1e-14 * np.linalg.norm(M, 2)
    nu_s = np.linalg.norm(np.vstack([A, C]), 2)
    assert np.linalg.norm(Delta, 2) / nu_s <= w.upper * (1 + 1e-12)
    # the bound is tight, not just valid
    assert np.linalg.norm(Delta, 2) / nu_s >= w.upper * (1 - 1e-8)


def test_residual_bound_is_rigorous_and_rejects_a_zero_vector():
    rng = np.random.default_rng(3)
    A, C = rng.standard_normal((6, 6)), rng.standard_normal((2, 6))
    v = rng.standard_normal(6) + 1j * rng.standard_normal(6)
    lam = 0.3 + 0.7j
    exact = np.linalg.norm(np.vstack([A - lam * np.eye(6), C]) @ v) / np.linalg.norm(v)
    bound = witness_residual_upper(A, C, lam, v)
    assert exact <= bound <= exact * (1 + 1e-12)
    with pytest.raises(ModelError, match="nonzero"):
        witness_residual_upper(A, C, lam, np.zeros(6, dtype=complex))


def test_rescale_rejects_inexact_or_non_power_of_two_scalings():
    A, C = np.eye(2), np.ones((1, 2))
    with pytest.raises(ModelError, match="state_scale"):
        rescale(A, C, [1.0, 3.0], [1.0])
    with pytest.raises(ModelError, match="time_scale"):
        rescale(A, C, [1.0, 1.0], [1.0], 3.0)
    with pytest.raises(ModelError, match="not exact"):
        rescale(np.array([[0.0, 1.2345e-300], [0.0, 1.0]]), C, [1.0, 2.0**-60], [1.0])


def test_runs_into_a_known_minimum_stop_there():
    from obscert.bench.systems import few_modes_bench_system
    from obscert.distance.pair import scaled_pair
    from obscert.distance.witness_bound import witness_from_starts, witness_upper_bound

    s = few_modes_bench_system(60).system
    pair = scaled_pair(s.A, s.C, discrete=False)
    w = witness_upper_bound(pair)
    lam = w.eigenvalue / pair.time_scale
    starts = [lam + 0.05 * abs(lam) + 0.05j * abs(lam)]
    free = witness_from_starts(pair, starts, method="m")
    joined = witness_from_starts(pair, starts, method="m", known=[lam])
    assert joined.evaluations < free.evaluations  # stopped on reaching the known minimum
    assert free.upper <= 1.001 * w.upper  # the same minimum, found again without it


def test_projected_gradient_norm_is_that_of_l_bfgs_b():
    lo, hi = np.array([0.0, 0.0]), np.array([2.0, 2.0])
    # at the lower corner a gradient pointing out of the box is held by the bound
    assert wb.projected_gradient_norm(np.array([0.0, 0.0]), np.array([0.3, 0.1]), lo, hi) == 0.0
    # inside, the gradient itself; a step to the bound caps it
    assert wb.projected_gradient_norm(np.array([1.0, 1.0]), np.array([0.3, -0.5]), lo, hi) == 0.5
    assert wb.projected_gradient_norm(np.array([0.1, 1.0]), np.array([0.3, 0.0]), lo, hi) == 0.1


def test_repeated_and_stationary_starts_give_the_runs_scipy_gives(monkeypatch):
    """Below 48 states a start already run, or one where the projected gradient already
    meets the tolerance, is not handed to SciPy: the best point is the one every start run
    by L-BFGS-B gives, with fewer evaluations."""
    from scipy.optimize import minimize

    sys = planted_system(9, [-0.7, -1.1], p=2, rng=np.random.default_rng(11)).system
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    A, C = np.asarray(pair.A), np.asarray(pair.C)
    radius, bounds, floor = wb.search_bounds(A, pair.norm_upper, False)
    starts = [0j, 0j, 0.2 + 0.1j, 0.2 + 0.1j, 0.05j]
    ours = wb.Sigma(A, C, False)
    wb.descend(ours, starts, bounds, floor, radius)
    ref = wb.Sigma(A, C, False)
    for z in starts:
        minimize(ref.value_grad, ref.coords(z), jac=True, method="L-BFGS-B", bounds=bounds,
                 options={"maxiter": 60, "ftol": 1e-15, "gtol": 1e-13})
    assert ours.best == ref.best and ours.best_lam == ref.best_lam
    assert ours.count < ref.count
