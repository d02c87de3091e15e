"""Tests of obscert.observer.design_radius: the proven robustness radius of a design's gain."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import obscert as oc
from obscert.distance.pair import scaled_pair
from obscert.errors import ModelError
from obscert.filters.hinf import hinf_norm
from obscert.observer import ObserverDesign, synthesize_observer
from obscert.observer.design_radius import check_gain_evidence, gain_radius, scaled_gain
from obscert.testing.planted import planted_system


def _balanced(sys, L):
    pair = scaled_pair(sys.A, sys.C, discrete=sys.discrete)
    tau = pair.time_scale
    Ab, Cb = np.asarray(pair.A) * tau, np.asarray(pair.C) * tau
    return Ab, Cb, scaled_gain(L, pair), pair


def _stable(F, discrete):
    ev = np.linalg.eigvals(F)
    return bool(np.all(np.abs(ev) < 1.0)) if discrete else bool(np.all(ev.real < 0.0))


@pytest.fixture(scope="module", params=["continuous", "discrete"])
def design(request):
    dt = None if request.param == "continuous" else 0.1
    eig = [-0.4] if dt is None else [0.6]
    pl = planted_system(6, eig, p=2, spread=1e3, dt=dt, rng=np.random.default_rng(11))
    des = synthesize_observer(pl.system, "decay")
    assert des.designed
    return des


def test_design_reports_a_proven_bracket(design):
    d = design.distance
    assert d is not None and design.robust is not None
    assert 0.0 < d.lower <= d.upper < 1.0
    assert d.lower_method.startswith("design gain: bounded-real inequality")
    assert design.data_rtol == oc.Tolerances().data_rtol
    ok, why, radius = check_gain_evidence(design.robust, design.system, design.L)
    assert ok, why
    assert radius >= d.lower


def test_radius_is_below_the_stability_radius_of_that_gain(design):
    """``lower <= r(L) = 1 / ||(sI - F)^-1 [I, -L]||_inf`` (balanced coordinates)."""
    sys = design.system
    Ab, Cb, Lb, pair = _balanced(sys, design.L)
    n = sys.n
    F = Ab - Lb @ Cb
    B = np.hstack([np.eye(n), -Lb])
    h = hinf_norm(F, B, np.eye(n), dt=sys.dt).value
    nu = float(np.linalg.norm(np.vstack([Ab, Cb]), 2))
    assert design.distance.lower * nu <= (1.0 / h) * (1 + 1e-6)


def test_perturbations_inside_the_radius_keep_the_gain_stabilising(design):
    sys = design.system
    Ab, Cb, Lb, _ = _balanced(sys, design.L)
    n, p = sys.n, sys.p
    nu = float(np.linalg.norm(np.vstack([Ab, Cb]), 2))
    r = 0.99 * design.distance.lower * nu
    rng = np.random.default_rng(3)
    for _ in range(200):
        D = rng.standard_normal((n + p, n)) + 1j * rng.standard_normal((n + p, n))
        D *= r / np.linalg.norm(D, 2)
        F = (Ab + D[:n]) - Lb @ (Cb + D[n:])
        assert _stable(F, sys.discrete)


def test_upper_is_a_witness_no_gain_beats(design):
    """At the minimiser, ``sigma_min([A_b - lambda I; C_b]) <= upper * nu`` (up to the SVD's
    rounding): the witness perturbation of that size makes lambda unobservable."""
    sys = design.system
    Ab, Cb, _, _ = _balanced(sys, design.L)
    lam = design.distance.minimiser
    nu = float(np.linalg.norm(np.vstack([Ab, Cb]), 2))
    M = np.vstack([Ab - lam * np.eye(sys.n), Cb])
    assert np.linalg.svd(M, compute_uv=False)[-1] <= design.distance.upper * nu * (1 + 1e-9)
    assert abs(lam) >= 1.0 - 1e-15 if sys.discrete else lam.real >= 0.0


def test_json_round_trip_keeps_the_radius_and_re_verifies(design):
    back = ObserverDesign.from_json(design.to_json())
    assert back.distance.lower == design.distance.lower
    assert back.distance.upper == design.distance.upper
    assert back.data_rtol == design.data_rtol
    assert back.robust.delta == design.robust.delta
    assert back.verify()


def test_evidence_of_another_gain_fails_the_design_check(design):
    other = dataclasses.replace(design, L=design.L * 1.5)
    chk = oc.observer.check_design(other)
    assert not chk.ok and "another gain" in chk.reason
    inflated = dataclasses.replace(design, distance=dataclasses.replace(
        design.distance, lower=design.distance.lower * 4))
    chk = oc.observer.check_design(inflated)
    assert not chk.ok and "below the stored distance.lower" in chk.reason


def test_malformed_stored_radius_is_refused_on_load(design):
    d = design.to_dict()
    d["data_rtol"] = 1e-9
    with pytest.raises(oc.errors.VerificationError, match="key 'data_rtol': must be a float.hex"):
        ObserverDesign.from_dict(d)


def test_unstable_gain_has_no_radius():
    sys = oc.LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[1.0, 0.0]])
    got = gain_radius(sys, np.array([[-1.0], [0.0]]))
    assert got.radius == 0.0 and got.evidence is None
    assert "not stable" in got.label


def test_gain_of_wrong_shape_is_named():
    sys = oc.LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[1.0, 0.0]])
    with pytest.raises(ModelError, match="matrix L"):
        gain_radius(sys, np.ones((3, 1)))


def test_infeasible_design_has_no_radius_and_tolerances_are_checked():
    # detectable (the unobservable mode is -0.5), but no gain reaches the rate 1
    sys = oc.LinearSystem([[0.0, 0.0], [0.0, -0.5]], [[1.0, 0.0]])
    des = synthesize_observer(sys, "decay", decay_rate=1.0)
    assert str(des.verdict) == "infeasible" and des.distance is None and des.robust is None
    with pytest.raises(ModelError, match="tol must be a Tolerances"):
        synthesize_observer(sys, "decay", tol=1e-9)


def test_data_rtol_of_the_design_follows_tol():
    sys = oc.LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[1.0, 0.0]])
    des = synthesize_observer(sys, "decay", tol=oc.Tolerances(data_rtol=1e-4))
    assert des.designed and des.data_rtol == 1e-4
    # the double integrator: the gain's radius is far above 1e-4, well below the distance
    assert 1e-4 < des.distance.lower <= des.distance.upper


@pytest.mark.parametrize("objective", ["h2", "hinf"])
def test_h2_and_hinf_designs_carry_the_radius(objective):
    ps = planted_system(4, [-0.4], rng=np.random.default_rng(10))
    G = np.random.default_rng(11).standard_normal((4, 1))
    kwargs = dict(G=G, Q=np.eye(1), R=0.1 * np.eye(ps.system.p)) if objective == "h2" else dict(G=G)
    des = synthesize_observer(ps.system, objective, **kwargs)
    assert des.designed, des.reason
    assert 0.0 < des.distance.lower <= des.distance.upper
    assert des.verify()
