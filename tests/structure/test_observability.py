"""Observability structure on planted systems and hand examples."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import obscert as oc
from obscert.structure import observability
from obscert.testing.planted import planted_system


def _subspace_distance(U: np.ndarray, V: np.ndarray) -> float:
    """Sine of the largest principal angle between range(U) and range(V)."""
    Qu, _ = np.linalg.qr(U)
    Qv, _ = np.linalg.qr(V)
    s = np.linalg.svd(Qu.T @ Qv, compute_uv=False)
    return float(np.sqrt(max(0.0, 1.0 - s.min() ** 2)))


def _single_channel_augmented(a_w: float, a_g: float, g: float = 9.81) -> oc.LinearSystem:
    # seed eq. 12 with Markov states; written out independently of obscert.models
    A = np.zeros((5, 5))
    A[0, 3] = 1.0
    A[1, 0] = g
    A[1, 4] = 1.0
    A[2, 1] = 1.0
    A[3, 3] = a_g
    A[4, 4] = a_w
    C = np.zeros((2, 5))
    C[0, 1] = C[1, 2] = 1.0
    return oc.LinearSystem(A, C, state_names=["alpha", "V", "R", "d_omega", "d_w"])


def test_seed_c2_equal_alphas_rank_four_and_direction():
    a = -0.01
    rep = observability(_single_channel_augmented(a, a))
    assert rep.rank == 4 and not rep.observable
    # the unobservable direction is (1, 0, 0, a, -g): alpha(t) g + d_w(t) == 0 for all t
    v = np.array([1.0, 0.0, 0.0, a, -9.81])
    assert _subspace_distance(rep.unobservable_basis, v[:, None]) < 1e-12
    assert set(rep.unobservable_states) == {"alpha", "d_omega", "d_w"}
    (combo,) = rep.combinations
    coeffs = dict(combo.coefficients)
    assert coeffs["alpha"] == pytest.approx(1.0)
    assert coeffs["d_omega"] == pytest.approx(a, rel=1e-12)
    assert coeffs["d_w"] == pytest.approx(-9.81, rel=1e-12)
    assert rep.unobservable_eigenvalues.real == pytest.approx([a], rel=1e-10)
    assert rep.verdict == "detectable"


@pytest.mark.parametrize("a, verdict", [(0.01, "not_detectable"), (0.0, "inconclusive")])
def test_seed_c2_nonnegative_alpha_not_certified_detectable(a, verdict):
    rep = observability(_single_channel_augmented(a, a))
    assert rep.rank == 4
    assert rep.verdict == verdict
    assert (rep.reason == "") == (verdict != "inconclusive")


def test_seed_c2_distinct_alphas_observable():
    rep = observability(_single_channel_augmented(-0.01, -0.02))
    assert rep.rank == 5 and rep.observable and rep.verdict == "detectable"
    assert rep.unobservable_basis.shape == (5, 0)
    assert rep.unobservable_states == ()


def _check_decomposition(sys: oc.LinearSystem, rep) -> None:
    d = rep.decomposition
    T = d.T
    n, r = sys.n, rep.rank
    assert np.linalg.norm(T.T @ T - np.eye(n), 2) < 1e-12 * n
    At = T.T @ sys.A @ T
    Ct = sys.C @ T
    nA, nC = np.linalg.norm(sys.A, 2), np.linalg.norm(sys.C, 2)
    assert np.allclose(At[:r, :r], d.A11, atol=1e-12 * nA)
    assert np.allclose(At[r:, r:], d.A22, atol=1e-12 * nA)
    assert np.allclose(Ct[:, :r], d.C1, atol=1e-12 * nC)
    assert d.residual == pytest.approx(
        max(np.linalg.norm(At[:r, r:], 2) / nA if r < n else 0.0,
            np.linalg.norm(Ct[:, r:], 2) / nC if r < n else 0.0), rel=1e-6, abs=1e-300)


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(2, 40),
    k_frac=st.floats(0.0, 0.6),
    log_spread=st.floats(0.0, 8.0),
    seed=st.integers(0, 2**32 - 1),
    stable=st.booleans(),
    discrete=st.booleans(),
)
# a weakly observable random block: the rank (right) is decided within gap_warn of its threshold
@example(n=18, k_frac=0.3125, log_spread=0.0, seed=191, stable=False, discrete=True)
def test_planted_rank_subspace_and_verdict(n, k_frac, log_spread, seed, stable, discrete):
    rng = np.random.default_rng(seed)
    k = int(round(k_frac * n))
    if discrete:
        mags = rng.uniform(0.2, 0.8, k) if stable else rng.uniform(1.2, 2.0, k)
        eigs = mags * rng.choice([-1.0, 1.0], k)
    else:
        eigs = -rng.uniform(0.1, 1.0, k) if stable else rng.uniform(0.1, 1.0, k)
    pl = planted_system(n, eigs, spread=10.0**log_spread, dt=0.1 if discrete else None, rng=rng)
    rep = observability(pl.system)
    assert rep.rank == pl.rank
    assert rep.unobservable_basis.shape == (n, k)
    if k:
        assert _subspace_distance(rep.unobservable_basis, pl.unobservable_basis) < 1e-6
        assert np.sort(rep.unobservable_eigenvalues.real) == pytest.approx(np.sort(eigs), abs=1e-6)
    _check_decomposition(pl.system, rep)
    expected = "detectable" if (stable or k == 0) else "not_detectable"
    if rep.rank_evidence.fragile and rep.rank_evidence.alternative_verdict != expected:
        # the random observable block can be weakly observable itself: a rank decided within
        # gap_warn of its threshold whose neighbour disagrees makes the verdict inconclusive
        assert rep.verdict == "inconclusive" and rep.reason.startswith("fragile rank")
    else:
        assert rep.verdict == expected
    assert sum(not m.observable for m in rep.modes) == k and len(rep.modes) == n


@pytest.mark.parametrize("n", [60])
def test_planted_n60_ill_scaled(n):
    rng = np.random.default_rng(60)
    eigs = np.concatenate([-rng.uniform(0.1, 1.0, 10), [0.5, -0.3]])
    pl = planted_system(n, eigs, spread=1e8, rng=rng)
    rep = observability(pl.system)
    assert rep.rank == pl.rank == n - 12
    assert rep.verdict == "not_detectable"
    assert _subspace_distance(rep.unobservable_basis, pl.unobservable_basis) < 1e-6
    _check_decomposition(pl.system, rep)


def test_rank_tolerance_changes_the_decision_on_a_tiny_coupling():
    # y = x0, x0' = eps x1, x1' = x0 - x1: observable, but only through a coupling of size eps
    eps = 1e-11
    sys = oc.LinearSystem([[0.0, eps], [1.0, -1.0]], [[1.0, 0.0]])
    rep = observability(sys, balance=False)
    assert rep.rank == 1
    assert rep.rank_evidence.largest_dropped == pytest.approx(eps / rep.rank_evidence.scale, rel=1e-6)
    # balancing turns the couplings (eps, 1) into (sqrt(eps), sqrt(eps)): observable
    balanced = observability(sys)
    assert balanced.rank == 2
    assert balanced.balancing.spread == pytest.approx(eps**-0.5, rel=1.0)
    assert observability(sys, oc.Tolerances(rank_rtol=1e-12), balance=False).rank == 2


def test_boundary_mode_is_inconclusive_and_margin_is_a_setting():
    A = np.diag([-1.0, -1e-10])
    C = [[1.0, 0.0]]
    rep = observability(oc.LinearSystem(A, C))
    assert rep.verdict == "inconclusive" and "margin" in rep.reason
    rep2 = observability(oc.LinearSystem(A, C), oc.Tolerances(stability_rtol=1e-12))
    assert rep2.verdict == "detectable"


def test_discrete_unit_circle_boundary():
    A = np.diag([0.5, 1.0])
    rep = observability(oc.LinearSystem(A, [[1.0, 0.0]], dt=1.0))
    assert rep.verdict == "inconclusive"
    rep = observability(oc.LinearSystem(np.diag([0.5, 0.9]), [[1.0, 0.0]], dt=1.0))
    assert rep.verdict == "detectable"


def test_output_free_states_are_named_and_pattern_survives_scaling():
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    C = [[1.0, 0.0, 0.0]]
    names = ["pos", "vel", "hidden"]
    rep = observability(oc.LinearSystem(A, C, state_names=names))
    assert rep.unobservable_states == ("hidden",)
    S = np.diag([1e-6, 1.0, 1e6])
    rep2 = observability(oc.LinearSystem(np.linalg.solve(S, A @ S), np.asarray(C) @ S, state_names=names))
    assert rep2.unobservable_states == ("hidden",)
    assert str(rep2.combinations[0]) == "hidden"


def test_rejects_non_system():
    with pytest.raises(TypeError, match="LinearSystem"):
        observability(np.eye(2))


# ----------------------------------------------------------------------------- fragile rank
def _weak_pair(c: float, a2: float) -> oc.LinearSystem:
    """y = x0; x1 reaches y only through the symmetric coupling c (balancing keeps it c)."""
    return oc.LinearSystem([[-1.0, c], [c, a2]], [[1.0, 0.0]])


def test_rank_decided_on_a_hair_is_fragile_with_the_neighbouring_rank():
    rep = observability(_weak_pair(1.5e-9, -0.5))
    ev = rep.rank_evidence
    assert ev.threshold == pytest.approx(1e-9, rel=1e-6)
    assert rep.rank == 2 and ev.fragile and ev.alternative_rank == 1
    assert ev.deciding_ratio == pytest.approx(1.5, rel=1e-6)   # smallest kept / threshold
    assert ev.alternative_eigenvalues.real == pytest.approx([-0.5], rel=1e-6)
    # both decisions give "detectable": the verdict stands, the reason says it was close
    assert ev.alternative_verdict == "detectable" and rep.verdict == "detectable"
    assert "fragile rank" in rep.reason and "rank 1" in rep.reason
    # the other side: a coupling just below the threshold is dropped, keeping it gives 2
    low = observability(_weak_pair(0.5e-9, -0.5)).rank_evidence
    assert low.fragile and low.alternative_rank == 2
    assert low.deciding_ratio == pytest.approx(2.0, rel=1e-6)  # threshold / largest dropped
    clear = observability(_weak_pair(1e-3, -0.5))
    assert not clear.rank_evidence.fragile and clear.rank_evidence.alternative_rank is None
    assert clear.rank_evidence.alternative_verdict is None and clear.reason == ""
    for r in (rep, clear):
        d = json.loads(json.dumps(r.to_dict(), allow_nan=False))
        assert d["rank_evidence"]["fragile"] is r.rank_evidence.fragile
        assert d["rank_evidence"]["alternative_rank"] == r.rank_evidence.alternative_rank
    with pytest.raises(dataclasses.FrozenInstanceError):
        ev.fragile = False
    with pytest.raises(ValueError):
        ev.alternative_eigenvalues[...] = 0.0


def test_fragile_rank_whose_neighbour_changes_the_verdict_is_inconclusive():
    rep = observability(_weak_pair(1.5e-9, 0.5))       # x1 unstable, seen only through c
    ev = rep.rank_evidence
    assert rep.rank == 2 and ev.fragile and ev.alternative_verdict == "not_detectable"
    assert rep.verdict == "inconclusive" and "different verdicts" in rep.reason
    # PBH with the staircase's threshold: sigma_min at 0.5 is about 0.55 c < threshold
    (m,) = [m for m in rep.modes if abs(m.value - 0.5) < 1e-6]
    assert m.structural_observable and not m.observable and m.pbh_conflict
    assert m.sigma_min <= m.threshold == rep.tol.rank_rtol
    # a looser gap_warn makes the same decision unremarkable
    rep2 = observability(_weak_pair(1.5e-9, 0.5), oc.Tolerances(gap_warn=1.2))
    assert not rep2.rank_evidence.fragile and rep2.verdict == "detectable"


def _planted_n59():
    """Issue 8: discrete time, one unobservable mode planted at 1, ill-scaling 1.7e4."""
    return planted_system(59, [1.0], p=3, spread=1.7e4, dt=0.1, rng=np.random.default_rng(0))


def test_planted_marginal_mode_n59_is_never_silently_observable():
    pl = _planted_n59()
    rep = observability(pl.system)
    ev = rep.rank_evidence
    # the last staircase step is decided within a factor ~1 of the threshold, whichever way
    # rounding tips it on this machine: fragile, and the two decisions are 58 and 59
    assert ev.fragile and ev.deciding_ratio < 10.0
    assert {rep.rank, ev.alternative_rank} == {pl.rank, pl.rank + 1}
    # the decision giving the planted rank finds the planted eigenvalue
    eigs = rep.unobservable_eigenvalues if rep.rank == pl.rank else ev.alternative_eigenvalues
    assert np.abs(np.asarray(eigs) - 1.0).max() < 1e-8
    # one decision is "detectable", the other marginal: the structure cannot say
    assert rep.verdict == "inconclusive" and "fragile rank" in rep.reason
    # the mode at 1 is unobservable in the modes, by the staircase or by PBH
    near = [m for m in rep.modes if abs(m.value - 1.0) < 1e-8]
    assert near and all(not m.observable and m.stable is None for m in near)
    if rep.rank == pl.rank + 1:
        (m,) = near
        assert m.pbh_conflict and m.sigma_min <= m.threshold
