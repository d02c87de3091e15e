"""Tests of obscert.export.rounding: the rounded gain re-verified, for certificates and designs."""

from __future__ import annotations

import numpy as np
import pytest

import obscert as oc
from obscert.export.gain import check_rounding, export_gain, load_exported_json
from obscert.models import sins16
from obscert.observer.synthesis import synthesize_observer
from obscert.testing.planted import planted_system
from obscert.verify import verify_lyapunov

NEGATIVE = dict(alpha_gyro=(-0.001, -0.04, -0.025), alpha_accel=(-0.001, -0.04, -0.025))


@pytest.fixture(scope="module")
def sins_cert():
    return oc.certify_detectability(sins16(**NEGATIVE))


def test_rounded_gain_still_verifies_independently(sins_cert):
    chk = check_rounding(sins_cert)
    assert chk.ok_before and chk.ok_after and chk.reason == ""
    assert 0 < chk.max_rel_change <= 2.0**-24  # round to nearest, binary32
    s = sins_cert.system
    again = verify_lyapunov(s.A, s.C, sins_cert.P, chk.L_rounded,
                            decay_rate=sins_cert.decay_rate, dt=s.dt)
    assert again.ok and again.margin == chk.margin_after
    assert chk.margin_lost == pytest.approx(chk.margin_before - chk.margin_after, abs=0)
    exact = check_rounding(sins_cert, "float64")
    assert exact.max_abs_change == 0.0 and exact.margin_lost == 0.0


def test_observer_designs_export_with_their_objective():
    pl = planted_system(6, [-0.5], p=2, rng=np.random.default_rng(5))
    decay = synthesize_observer(pl.system, "decay", decay_rate=0.1)
    assert decay.designed
    doc = load_exported_json(export_gain(decay, problem="planted"))
    assert doc["provenance"]["objective"] == "decay"
    assert doc["provenance"]["certified_decay_rate"] == 0.1
    h2 = synthesize_observer(pl.system, "h2", Q=np.eye(6), R=np.eye(2), G=np.eye(6))
    chk = check_rounding(h2)
    assert h2.designed and chk.ok_after and "h2" in chk.what
    doc = load_exported_json(export_gain(h2, fmt="json"))
    assert doc["provenance"]["bound"] == pytest.approx(h2.bound)
