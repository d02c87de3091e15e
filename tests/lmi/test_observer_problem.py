"""Tests of obscert.lmi.observer_problem: region LMIs, decay family, common scaling, gain bound.

The decay bisection is tested in tests/lmi/test_rate_bisection.py, the Farkas duals and
infeasible vertex subsets in tests/lmi/test_vertex_duals.py.
"""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np
import pytest

from obscert.errors import ModelError
from obscert.lmi import solve
from obscert.lmi.observer_problem import (
    GainScaling,
    ObserverProblem,
    common_scaling,
    decay_parts,
    region_parts,
)
from obscert.lmi.regions import decay_region, disk, half_plane, sector, vertical_strip
from obscert.testing.planted import planted_system


def planted_pair(rng, n_obs, eigs, p=1):
    """``(A, C)`` with ``n_obs`` observable states and the unobservable spectrum ``eigs``."""
    ps = planted_system(n_obs + len(eigs), eigs, p=p, rng=rng)
    assert ps.rank == n_obs
    return np.asarray(ps.system.A), np.asarray(ps.system.C)


def observable_pair(rng, n, p=1):
    """A generic (hence observable) Gaussian pair of O(1) scale."""
    return planted_pair(rng, n, [], p=p)

REGIONS = [half_plane(1.0), disk(-2.0, 1.5), sector(0.5), vertical_strip(0.5, 3.0),
           half_plane(0.5) & sector(0.6) & disk(-1.0, 2.0)]


@pytest.mark.parametrize("region", REGIONS, ids=lambda r: r.describe())
def test_region_lmi_places_every_eigenvalue(region):
    rng = np.random.default_rng(21)
    A, C = observable_pair(rng, 5, 2)
    sol = ObserverProblem([(A, C)], region_parts(region)).solve()
    assert sol.outcome.status.solved_like and sol.float_feasible
    eigs = np.linalg.eigvals(A - sol.L @ C)
    assert region.contains(eigs)


def test_decay_family_equals_the_decay_regions():
    for t in (0.0, 0.3, 0.9):
        ct = decay_parts(False)[0]
        assert np.array_equal(ct.L(t), half_plane(t).L) and np.array_equal(ct.M, half_plane(t).M)
        dt = decay_parts(True)[0]
        r = decay_region(1.0 - t, True)
        assert np.allclose(dt.L(t), r.L, rtol=0, atol=1e-16) and np.array_equal(dt.M, r.M)


def test_time_scaled_region_is_the_scaled_set():
    # z in D  <=>  z / tau in the region of region_parts(D, tau)
    rng = np.random.default_rng(22)
    region, tau = half_plane(0.4) & sector(0.3), 8.0
    part_sets = region_parts(region, tau)
    for z in rng.uniform(-3, 3, 200) + 1j * rng.uniform(-3, 3, 200):
        w = z / tau
        lam = max(float(np.linalg.eigvalsh(p.L0 + p.M * w + p.M.T * np.conj(w))[-1]) for p in part_sets)
        if abs(region.depth(z)) > 1e-9:
            assert (lam < 0) == region.contains(z)


def test_common_scaling_maps_back_exactly():
    rng = np.random.default_rng(23)
    A, C = observable_pair(rng, 4, 2)
    s = np.array([1e-3, 1.0, 1e2, 1e4])
    A, C = (A * s[None, :]) / s[:, None], C * s[None, :]
    sc = common_scaling([(A, C), (1.1 * A, C)], discrete=False)
    (As, Cs), _ = sc.pairs
    d, e, tau = sc.state_scale, sc.output_scale, sc.time_scale
    assert np.all(np.log2(d) % 1 == 0) and np.all(np.log2(e) % 1 == 0) and math.log2(tau) % 1 == 0
    assert np.array_equal(sc.gram_to_original(np.eye(4)), np.diag(1.0 / d**2))
    # A - L C is similar to tau (A_s - L_s C_s) through D
    L_s = rng.standard_normal((4, 2))
    L = sc.gain_to_original(L_s)
    lhs = (A - L @ C) @ np.diag(d)
    rhs = np.diag(d) @ (tau * (As - L_s @ Cs))
    assert np.allclose(lhs, rhs, rtol=1e-12, atol=1e-12 * np.abs(lhs).max())
    assert max(np.linalg.norm(a, 2) for a, _ in sc.pairs) < 2.0


def _textbook_gain_lmi(A, C, mu, rate):
    """P >= I, ||Y|| <= mu, He(PA - YC) + 2 rate P <= -eps I: the standard form."""
    n, p = A.shape[0], C.shape[0]
    P = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, p))
    M = P @ A - Y @ C
    cons = [P - np.eye(n) >> 0, -(M + M.T) / 2 * 2 - 2 * rate * P >> 1e-6 * np.eye(n),
            cp.bmat([[mu * np.eye(p), Y.T], [Y, mu * np.eye(n)]]) >> 0]
    return solve(cp.Problem(cp.Minimize(0), cons))


def test_gain_bound_is_respected_and_less_conservative_than_the_textbook_form():
    rng = np.random.default_rng(27)
    A, C = observable_pair(rng, 4, 1)
    ones = GainScaling(1.0, np.ones(4), np.ones(1))
    unbounded = ObserverProblem([(A, C)], region_parts(half_plane(1.0))).solve()
    assert unbounded.float_feasible
    mus = [0.5 * 2.0 ** k for k in range(12)]
    ours = textbook = None
    for mu in mus:
        gain = GainScaling(mu, ones.state_scale, ones.output_scale)
        sol = ObserverProblem([(A, C)], region_parts(half_plane(1.0)), gain).solve()
        if sol.float_feasible:
            assert np.linalg.norm(sol.L, 2) <= mu * (1 + 1e-7)  # sufficient condition holds
            assert np.max(np.linalg.eigvals(A - sol.L @ C).real) < -1.0
            ours = mu if ours is None else ours
        if textbook is None and _textbook_gain_lmi(A, C, mu, 1.0).status.solved_like:
            textbook = mu
    # on this seeded pair the textbook form needs a bound 8x larger (64 vs 512)
    assert ours is not None and textbook is not None and ours < textbook


def test_gain_bound_in_scaled_coordinates():
    rng = np.random.default_rng(28)
    A, C = observable_pair(rng, 4, 2)
    s = np.array([1e-2, 1.0, 10.0, 1e3])
    A, C = (A * s[None, :]) / s[:, None], 3.0 * C * s[None, :]
    sc = common_scaling([(A, C)], discrete=False)
    mu = 40.0
    gain = GainScaling(mu, sc.state_scale, sc.output_scale, sc.time_scale)
    sol = ObserverProblem(sc.pairs, region_parts(half_plane(0.5), sc.time_scale), gain).solve()
    assert sol.float_feasible
    L = sc.gain_to_original(sol.L)
    assert np.linalg.norm(L, 2) <= mu * (1 + 1e-7)
    assert np.max(np.linalg.eigvals(A - L @ C).real) < -0.5


def test_problem_needs_data():
    with pytest.raises(ModelError, match="at least one"):
        ObserverProblem([], region_parts(half_plane(0.0)))
