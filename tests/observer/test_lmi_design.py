"""Tests of obscert.observer.lmi_design: decay, region, vertex and gain-bounded designs, solver outcomes."""

from __future__ import annotations

import dataclasses

import clarabel
import numpy as np
import pytest

import obscert.lmi.observer_problem as syn
from obscert.lmi.regions import disk, half_plane, sector, vertical_strip
from obscert.models import sins16
from obscert.observer.design_check import check_design
from obscert.observer.synthesis import ObserverDesign, synthesize_observer
from obscert.system import LinearSystem
from obscert.testing.planted import planted_system

#: Markov rates < 0 make every 16-state SINS pair detectable (seed paper, section 4 cases).
STABLE_MARKOV = dict(alpha_gyro=[-0.01, -0.02, -0.03], alpha_accel=[-0.01, -0.02, -0.03])


@pytest.fixture(scope="module")
def planted_ct():
    """Continuous time, unobservable eigenvalues -0.5, -1.0, state scales spread 100x."""
    return planted_system(6, [-0.5, -1.0], spread=100.0, rng=np.random.default_rng(1))


@pytest.fixture(scope="module")
def planted_dt():
    """Discrete time, unobservable eigenvalues 0.5, -0.3 (|.| < 1: detectable)."""
    return planted_system(6, [0.5, -0.3], dt=0.1, spread=10.0, rng=np.random.default_rng(2))


def _tampered(design: ObserverDesign, factor: float = 1.5) -> ObserverDesign:
    return dataclasses.replace(design, L=design.L * factor)


# --------------------------------------------------------------------------- decay
@pytest.mark.parametrize("rate", [None, 0.0, 0.3, 0.49])
def test_decay_design_continuous(planted_ct, rate):
    d = synthesize_observer(planted_ct.system, "decay", decay_rate=rate)
    assert d.verdict == "designed" and d.reason == "" and d.verify()
    a = 0.0 if rate is None else rate
    assert d.bound == a
    assert np.all(d.closed_loop_eigenvalues.real < -a)
    assert all(v["residual_lower_bound"] > 0 for v in d.verification["vertices"])
    assert not _tampered(d, 1e3).verify()


@pytest.mark.parametrize("rate", [None, 0.8, 0.52])
def test_decay_design_discrete(planted_dt, rate):
    d = synthesize_observer(planted_dt.system, "decay", decay_rate=rate)
    assert d.verdict == "designed" and d.verify()
    rho = 1.0 if rate is None else rate
    assert d.bound == rho and np.all(np.abs(d.closed_loop_eigenvalues) < rho)
    assert not _tampered(d, 50.0).verify()


def test_rate_beyond_an_unobservable_mode_is_infeasible_with_a_witness(planted_ct, planted_dt):
    d = synthesize_observer(planted_ct.system, "decay", decay_rate=0.7)
    assert d.verdict == "infeasible" and d.L is None and d.witness is not None
    assert abs(d.witness.eigenvalue - (-0.5)) < 1e-9 and d.witness.depth < 0
    assert "-0.5" in d.reason and d.verify()
    moved = dataclasses.replace(d, witness=dataclasses.replace(d.witness, eigenvalue=-0.9 + 0j))
    assert not moved.verify()  # inside the region now, and no longer an eigenvalue
    ddt = synthesize_observer(planted_dt.system, "decay", decay_rate=0.4)
    assert ddt.verdict == "infeasible" and abs(abs(ddt.witness.eigenvalue) - 0.5) < 1e-9


def test_largest_decay_rate_matches_the_structural_bound(planted_ct, planted_dt):
    d = synthesize_observer(planted_ct.system, "decay", maximize_decay=True)
    assert d.verdict == "designed" and d.verify()
    # sup = -max Re(unobservable eigenvalues) = 0.5; bisection stops within 1e-3 relative
    assert 0.5 * (1 - 2e-3) < d.bound < 0.5 and abs(d.verification["decay_supremum"] - 0.5) < 1e-9
    assert np.all(d.closed_loop_eigenvalues.real < -d.bound)
    assert [s for s in d.steps if s[1]] and d.steps[0][0] == 0.0
    ddt = synthesize_observer(planted_dt.system, "decay", maximize_decay=True)
    assert ddt.verdict == "designed" and ddt.verify()
    assert 0.5 < ddt.bound < 0.5 + 2e-3 * 0.5  # rho* = max |unobservable| = 0.5


# --------------------------------------------------------------------------- regions
REGIONS_CT = [half_plane(0.2), disk(-2.0, 1.8), sector(0.4), vertical_strip(0.2, 5.0),
              half_plane(0.2) & sector(0.3) & disk(-1.5, 1.4)]


@pytest.mark.parametrize("region", REGIONS_CT, ids=lambda r: r.describe())
def test_region_design_places_every_eigenvalue(planted_ct, region):
    d = synthesize_observer(planted_ct.system, "region", region=region)
    assert d.verdict == "designed" and d.verify() and d.bound is None
    assert region.contains(d.closed_loop_eigenvalues)
    assert d.verification["vertices"][0]["eigenvalue_depth"] > 0
    assert not _tampered(d, 20.0).verify()


@pytest.mark.parametrize("region", [disk(0.0, 0.9), disk(0.2, 0.6), disk(-0.1, 0.7),
                                    disk(0.0, 0.9) & vertical_strip(-0.7, 0.5)],
                         ids=lambda r: r.describe())
def test_region_design_discrete(planted_dt, region):
    d = synthesize_observer(planted_dt.system, "region", region=region)
    assert d.verdict == "designed" and d.verify()
    assert region.contains(d.closed_loop_eigenvalues)


def test_region_excluding_an_unobservable_mode_is_infeasible(planted_ct):
    d = synthesize_observer(planted_ct.system, "region", region=disk(-3.0, 2.0))
    assert d.verdict == "infeasible" and d.witness is not None and d.verify()


def test_exact_verification_of_a_region_design():
    ps = planted_system(4, [-0.5], rng=np.random.default_rng(5))
    region = half_plane(0.3) & sector(0.4)
    d = synthesize_observer(ps.system, "region", region=region)
    assert d.verify("exact") and d.verify("rigorous-float")
    assert not _tampered(d, 10.0).verify("exact")


# --------------------------------------------------------------------------- vertices
def _sins_vertices() -> list[LinearSystem]:
    """Three operating points: different attitudes and specific forces."""
    return [
        sins16(angles=(0.1, 0.2, 0.1), **STABLE_MARKOV),
        sins16(angles=(0.3, 0.1, 0.4), specific_force=(0.3, 9.8, -0.2), **STABLE_MARKOV),
        sins16(angles=(-0.1, 0.3, -0.2), specific_force=(-0.2, 9.75, 0.3), **STABLE_MARKOV),
    ]


def test_robust_sins16_design_is_certified_at_every_vertex():
    V = _sins_vertices()
    d = synthesize_observer(V[0], "decay", decay_rate=0.002, vertices=V)
    assert d.verdict == "designed" and d.verify()
    assert d.closed_loop_eigenvalues.shape == (3, 16)
    assert np.all(d.closed_loop_eigenvalues.real < -0.002)
    assert len(d.verification["vertices"]) == 3
    assert all(v["residual_lower_bound"] > 0 and v["p_lower_bound"] > 0
               for v in d.verification["vertices"])
    # each vertex is checked on its own data: shifting one vertex's spectrum breaks it
    shifted = V[2].replace(A=V[2].A + 0.05 * np.eye(16))
    chk = check_design(dataclasses.replace(d, systems=(V[0], V[1], shifted)))
    assert not chk.ok and chk.reason.startswith("vertex 2:")


def _opposite_scalars() -> list[LinearSystem]:
    one = [[1.0]]
    # x' = x: any gain needs L c > 1, so c = 1 and c = -1 admit no common gain
    return [LinearSystem(one, [[1.0]]), LinearSystem(one, [[2.0]]), LinearSystem(one, [[-1.0]]),
            LinearSystem([[2.0]], [[1.0]])]


def test_infeasible_vertex_set_reports_the_breaking_subset():
    V = _opposite_scalars()
    d = synthesize_observer(V[0], "decay", vertices=V)
    assert d.verdict == "infeasible" and d.breaking_vertices == (0, 2)
    assert "vertices [0, 2]" in d.reason and d.verify()
    assert d.verification["dual"]["residual_y"] < 1e-6
    ok = synthesize_observer(V[0], "decay", vertices=[V[0], V[1], V[3]])
    assert ok.verdict == "designed" and ok.verify()


def test_vertex_with_an_obstruction_is_named():
    good = planted_system(4, [-0.2], rng=np.random.default_rng(6)).system
    bad = planted_system(4, [-0.05], rng=np.random.default_rng(7)).system
    d = synthesize_observer(good, "decay", decay_rate=0.1, vertices=[good, bad])
    assert d.verdict == "infeasible" and d.breaking_vertices == (1,) and d.witness.vertex == 1


# --------------------------------------------------------------------------- gain bound
def test_max_gain_norm_is_respected(planted_ct):
    free = synthesize_observer(planted_ct.system, "decay", decay_rate=0.2)
    norm_free = float(np.linalg.norm(free.L, 2))
    bounded = None
    for mu in (0.5 * norm_free, norm_free, 2.0 * norm_free, 8.0 * norm_free):
        d = synthesize_observer(planted_ct.system, "decay", decay_rate=0.2, max_gain_norm=mu)
        if d.designed:
            bounded = (mu, d)
            break
        assert d.verdict == "inconclusive" and "only sufficient" in d.reason
    assert bounded is not None
    mu, d = bounded
    assert d.verify() and d.verification["gain_norm_upper"] <= mu
    assert np.linalg.norm(d.L, 2) <= mu
    assert not dataclasses.replace(d, max_gain_norm=0.5 * float(np.linalg.norm(d.L, 2))).verify()


# --------------------------------------------------------------------------- solver outcomes
@pytest.fixture
def sdp_only(monkeypatch):
    """Fixed-rate decay designs without their structured (Riccati) candidate: the SDP runs."""
    import obscert.observer.riccati_designs as rd

    def absent(sys, report, rate):
        return rd.RiccatiCandidate("decay", "none", None, None, None, 0, (), "disabled"), None

    monkeypatch.setattr(rd, "decay_candidate", absent)


def _rewrite_status(monkeypatch, raw_status: str) -> None:
    real = clarabel.DefaultSolver

    def fake(P, q, A, b, cones, settings):
        solver = real(P, q, A, b, cones, settings)

        class Wrapped:
            def solve(self):
                res = solver.solve()
                return type("Res", (), dict(
                    status=raw_status, x=res.x, z=res.z, s=res.s, obj_val=res.obj_val,
                    obj_val_dual=res.obj_val_dual, solve_time=res.solve_time,
                    iterations=res.iterations, r_prim=res.r_prim, r_dual=res.r_dual))()

        return Wrapped()

    monkeypatch.setattr(clarabel, "DefaultSolver", fake)


@pytest.mark.parametrize("raw", ["NumericalError", "InsufficientProgress"])
def test_injected_solver_failures_are_inconclusive_with_the_raw_status(monkeypatch, planted_ct, raw,
                                                                      sdp_only):
    _rewrite_status(monkeypatch, raw)
    for kw in (dict(objective="region", region=sector(0.3)),
               dict(objective="decay", maximize_decay=True)):
        d = synthesize_observer(planted_ct.system, **kw)
        assert d.verdict == "inconclusive" and d.L is None
        assert d.outcome.raw_status == raw and repr(raw) in d.reason
        assert not d.verify()
    # a fixed decay rate falls back on the certificate of certify_detectability at the rate,
    # verified like any candidate; the solver's status stays on record
    d = synthesize_observer(planted_ct.system, "decay")
    assert d.designed and d.verify() and d.outcome.raw_status == raw
    assert "the LMI gave none" in d.verification["candidate"]


def test_solved_status_with_a_bad_point_is_inconclusive(monkeypatch, planted_ct, sdp_only):
    real = syn.solve

    def spoiled(problem, settings=None, retry=True):
        out = real(problem, settings=settings, retry=retry)
        for var in problem.variables():
            if var.name() == "Y":
                var.value = 1e3 * np.ones(var.shape)
        return out

    monkeypatch.setattr(syn, "solve", spoiled)
    d = synthesize_observer(planted_ct.system, "region", region=sector(0.3))
    assert d.outcome.status.name == "SOLVED"
    assert d.verdict == "inconclusive" and "failed verification" in d.reason
