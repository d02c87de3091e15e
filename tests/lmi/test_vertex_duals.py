"""Tests of obscert.lmi.vertex_duals: Farkas certificates and irreducible infeasible vertex sets."""

from __future__ import annotations

import math

import numpy as np

from obscert.lmi.observer_problem import ObserverProblem, region_parts
from obscert.lmi.regions import half_plane
from obscert.lmi.vertex_duals import check_dual, infeasible_subset
from obscert.testing.planted import planted_system


def _opposite_scalars():
    one = np.array([[1.0]])
    # A = 1 needs L c > 1: c = 1 and c = -1 cannot share a gain; c = 2 agrees with c = 1
    return [(one, one), (one, 2.0 * one), (one, -one)]


def test_farkas_certificate_of_an_infeasible_vertex_pair():
    pairs = _opposite_scalars()
    parts = region_parts(half_plane(0.0))
    sol = ObserverProblem(pairs, parts).solve()
    assert sol.outcome.status.infeasible_like and sol.duals is not None
    chk = check_dual(pairs, parts, 0.0, sol.duals)
    assert chk.ok and chk.residual_y < 1e-8
    # a certificate that ignores the third vertex no longer balances the C-part
    broken = (sol.duals[0], sol.duals[1], tuple(np.zeros_like(w) for w in sol.duals[2]))
    assert not check_dual(pairs, parts, 0.0, broken).ok
    zero = tuple(tuple(np.zeros_like(w) for w in row) for row in sol.duals)
    assert not check_dual(pairs, parts, 0.0, zero).ok


def test_infeasible_subset_finds_the_breaking_pair():
    subset, sol, count = infeasible_subset(_opposite_scalars(), region_parts(half_plane(0.0)))
    assert subset == (0, 2) and sol is not None and count >= 4


def test_infeasible_subset_finds_a_triple_when_every_pair_is_feasible():
    # n = 1, p = 2, A = 1: L c_i > 1 for outputs c_i at 30, 120, 240 degrees.  Every pair fits
    # an open half-plane, but 120, 240 with 0 or 30 surround the origin: no common L.
    one = np.array([[1.0]])
    ang = np.deg2rad([0.0, 120.0, 240.0, 30.0])
    pairs = [(one, np.array([[math.cos(a)], [math.sin(a)]])) for a in ang]
    parts = region_parts(half_plane(0.0))
    subset, sol, _ = infeasible_subset(pairs, parts)
    assert subset is not None and len(subset) == 3 and {1, 2} <= set(subset)
    assert check_dual([pairs[i] for i in subset], parts, 0.0, sol.duals).ok
    for drop in subset:  # irreducible: every proper subset is feasible
        rest = [pairs[i] for i in subset if i != drop]
        assert ObserverProblem(rest, parts).solve().float_feasible


def test_feasible_vertex_set_has_no_infeasible_subset():
    rng = np.random.default_rng(29)
    ps = planted_system(3, [], p=1, rng=rng)  # a generic (hence observable) pair
    assert ps.rank == 3
    A, C = np.asarray(ps.system.A), np.asarray(ps.system.C)
    subset, sol, _ = infeasible_subset([(A, C), (1.01 * A, C)], region_parts(half_plane(0.1)))
    assert subset is None and sol is None




def test_dual_and_bisection_names_live_in_their_own_modules():
    """One home per name: synthesis (below both) no longer re-exports them (no cycle)."""
    import obscert.lmi.observer_problem as syn
    import obscert.lmi.rate_bisection as rb
    import obscert.lmi.vertex_duals as vd

    for module, names in ((vd, ("DualCheck", "check_dual", "infeasible_subset", "DUAL_RTOL",
                                "PAIR_SEARCH_MAX")),
                          (rb, ("RateStep", "RateSearch", "max_rate_lmi"))):
        for name in names:
            assert name in module.__all__
            assert not hasattr(syn, name), f"obscert.lmi.observer_problem still carries {name}"
