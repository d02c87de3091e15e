"""max_decay_rate: the structural supremum, a certificate just inside it, the LMI bracket."""

from __future__ import annotations

import numpy as np
import pytest

import obscert as oc
from obscert.testing.planted import planted_system


def test_max_decay_rate_matches_structure_and_lmi():
    rng = np.random.default_rng(11)
    pl = planted_system(8, [-0.3, -0.6], rng=rng)
    res = oc.max_decay_rate(pl.system)
    assert res.supremum == pytest.approx(0.3, rel=1e-9)
    assert res.certified is not None and res.certified.decay_rate >= 0.3 * (1 - 1e-3) * 0.999
    assert res.certified.decay_rate < 0.3
    assert res.lmi_bracket is not None and res.consistent


def test_max_decay_rate_discrete_and_observable():
    rng = np.random.default_rng(12)
    pl = planted_system(8, [0.4, -0.7], dt=0.1, rng=rng)
    res = oc.max_decay_rate(pl.system)
    assert res.supremum == pytest.approx(0.7, rel=1e-9)
    assert res.certified is not None and 0.7 < res.certified.decay_rate <= 0.7 + 1e-3 * 0.3 + 1e-12
    obs = oc.max_decay_rate(planted_system(5, [], rng=rng).system, lmi_check=False)
    assert obs.supremum == float("inf")


def test_paper_model_with_stable_rates_is_limited_by_its_slowest_markov_mode():
    sys = oc.models.sins16(alpha_gyro=(-0.01, -0.01, -0.01), alpha_accel=(-0.01, -0.01, -0.01))
    res = oc.max_decay_rate(sys, lmi_check=False)
    assert res.supremum == pytest.approx(0.01, rel=1e-9)
    assert res.certified is not None and res.certified.verify()
    assert 0.01 * (1 - 2e-3) <= res.certified.decay_rate < 0.01
