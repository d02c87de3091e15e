"""Tests of obscert.observer.gain_riccati: near-optimal bounded-real certificates of one gain."""

from __future__ import annotations

import numpy as np
import pytest

from obscert.bench.design_radii import reference_radius
from obscert.distance.bounded_real import verify_bounded_real
from obscert.distance.pair import scaled_pair
from obscert.models import sins16
from obscert.observer import synthesize_observer
from obscert.observer.design_radius import gain_radius, scaled_gain
from obscert.observer.gain_riccati import NORM_RTOL, radius_norm, riccati_candidates
from obscert.testing.planted import planted_system


@pytest.mark.parametrize("dt", [None, 0.1])
def test_riccati_candidates_prove_close_to_the_stability_radius(dt):
    eigs = [-0.5, -1.0] if dt is None else [0.6, -0.3]
    sys = planted_system(10, eigs, p=3, spread=1e3, dt=dt, rng=np.random.default_rng(4)).system
    des = synthesize_observer(sys, "h2", Q=np.eye(10), R=np.eye(3))
    assert des.designed
    pair = scaled_pair(sys.A, sys.C, discrete=sys.discrete)
    L_s = scaled_gain(des.L, pair)
    F = np.asarray(pair.A) - L_s @ np.asarray(pair.C)
    h = radius_norm(F, L_s, sys.discrete)
    label, Y = next(iter(riccati_candidates(F, L_s, sys.discrete, h)))
    assert np.array_equal(Y, Y.T)
    chk = verify_bounded_real(sys.A, sys.C, Y, L_s, state_scale=pair.state_scale,
                              output_scale=pair.output_scale, time_scale=pair.time_scale,
                              dt=sys.dt)
    ref = reference_radius(sys, des.L)
    # kappa = 1.02: the proven radius is close to 1 / (1.02 h), and never above r(L)
    assert chk.ok and 0.9 * ref <= chk.delta_rel <= ref


@pytest.mark.parametrize("objective", ["h2", "hinf"])
def test_the_paper_model_h2_and_hinf_gains_get_their_radius(objective):
    # printed data: the H2 gain is large (||L_s|| ~ 2e5); the unrefined Riccati solution
    # proved 1e-5 of the radius
    sys = sins16()
    kw = {"Q": np.eye(16), "R": np.eye(sys.p)} if objective == "h2" else {}
    des = synthesize_observer(sys, objective, **kw)
    assert des.designed and des.verify()
    got = gain_radius(sys, des.L, P=des.P)
    ref = reference_radius(sys, des.L)
    assert got.radius == des.distance.lower
    assert 0.8 * ref <= got.radius <= ref
    # the certificate's own norm is computed to the bracket width NORM_RTOL
    assert got.reference == pytest.approx(ref, rel=3 * NORM_RTOL)


def test_no_candidate_for_an_unstable_closed_loop():
    F = np.array([[0.1, 0.0], [0.0, -1.0]])
    assert list(riccati_candidates(F, np.zeros((2, 1)), False)) == []
