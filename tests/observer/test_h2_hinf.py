"""Tests of obscert.observer.h2_hinf: H2 and H-infinity designs, verified without the solver."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from obscert.models import sins16
from obscert.observer.synthesis import ObserverDesign, synthesize_observer
from obscert.testing.planted import planted_system


def _tampered(design: ObserverDesign, factor: float = 1.5) -> ObserverDesign:
    return dataclasses.replace(design, L=design.L * factor)


@pytest.mark.parametrize("dt", [None, 0.1])
def test_h2_design_is_verified_by_recomputing_the_cost(dt):
    ps = planted_system(5, [-0.4] if dt is None else [0.6], dt=dt, rng=np.random.default_rng(8))
    G = np.random.default_rng(9).standard_normal((5, 2))
    d = synthesize_observer(ps.system, "h2", G=G, Q=np.eye(2), R=0.1 * np.eye(ps.system.p))
    assert d.verdict == "designed" and d.verify() and d.bound > 0
    assert not _tampered(d, 1.01).verify()  # the cost changes with the gain


def test_h2_design_on_the_printed_sins16_model_matches_kalman():
    # seed paper's default 16-state model: positive Markov rates (unstable modes), an
    # observable pair, so the Kalman filter exists and the H2 LMI is feasible
    from obscert.filters.riccati import kalman_filter

    sys = sins16()
    G, Q, R = np.eye(16), np.eye(16), np.eye(6)
    d = synthesize_observer(sys, "h2", Q=Q, R=R, G=G)
    assert d.verdict == "designed", d.reason
    assert d.verify()
    kf = kalman_filter(sys, Q, R, G)
    trace_x = float(np.trace(kf.X))
    assert abs(d.bound - trace_x) <= 1e-6 * trace_x
    assert np.linalg.norm(d.L - kf.L) <= 1e-4 * np.linalg.norm(kf.L)
    assert np.max(d.closed_loop_eigenvalues.real) < 0
    assert d.outcome.raw_status == "Solved"


def test_h2_design_without_a_stabilising_gain_names_the_status_and_what_to_try():
    ps = planted_system(5, [0.4], rng=np.random.default_rng(8))  # unstable unobservable mode
    d = synthesize_observer(ps.system, "h2", G=np.eye(5), Q=np.eye(5), R=np.eye(ps.system.p))
    assert d.verdict == "inconclusive" and d.L is None and not d.verify()
    assert f"Clarabel status '{d.outcome.raw_status}'" in d.reason
    assert "try: check detectability" in d.reason


@pytest.mark.parametrize("dt", [None, 0.1])
def test_hinf_design_confirms_gamma(dt):
    ps = planted_system(4, [-0.4] if dt is None else [0.6], dt=dt, rng=np.random.default_rng(10))
    G = np.random.default_rng(11).standard_normal((4, 1))
    d = synthesize_observer(ps.system, "hinf", G=G)
    assert d.verdict == "designed" and d.verify() and d.bound > 0
    lower = dataclasses.replace(d, bound=0.5 * d.bound)
    assert not lower.verify()  # half of gamma is below the norm
