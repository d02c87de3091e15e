"""Tests of obscert.export.rounding: the rounded gain re-verified, for certificates and designs."""

from __future__ import annotations

import numpy as np
import pytest

import obscert as oc
from obscert.export.gain import export_gain
from obscert.export.json_document import load_exported_json
from obscert.export.rounding import check_rounding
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


# --------------------------------------------------------------------------- robustness radius
@pytest.fixture(scope="module")
def sins_design():
    des = synthesize_observer(sins16(**NEGATIVE), "decay")
    assert des.designed
    return des


def test_radius_is_re_proven_after_rounding(sins_design):
    chk = check_rounding(sins_design)
    assert chk.radius_ok and chk.radius_reason == ""
    assert chk.data_rtol == sins_design.data_rtol
    assert chk.radius_before == sins_design.distance.lower
    assert 0.0 < chk.radius_after <= sins_design.distance.upper
    # binary32 moves L by 2^-24 relative: the radius may only move at that level
    assert abs(chk.radius_after - chk.radius_before) <= 1e-4 * chk.radius_before
    exact = check_rounding(sins_design, "float64")
    assert exact.radius_after == exact.radius_before


def test_certificate_radius_uses_its_bounded_real_matrix(sins_cert):
    chk = check_rounding(sins_cert)
    assert sins_cert.robust is not None and sins_cert.robust.kind == "bounded-real"
    assert chk.radius_before >= sins_cert.robust.lower  # the stored level, or beyond it
    assert chk.radius_ok


def test_export_refuses_a_rounded_gain_below_data_rtol(monkeypatch):
    import obscert.observer.riccati_designs as rd
    from obscert.export import ExportError

    # the LMI's gain (the structured Riccati candidate switched off) on the printed model at
    # a few rates: the first design whose float32 rounding costs radius
    monkeypatch.setattr(rd, "decay_candidate", lambda sys, report, rate: (
        rd.RiccatiCandidate("decay", "none", None, None, None, 0, (), "disabled"), None))
    for rate in (0.0, 0.001, 0.002, 0.005, 0.01, 0.02):
        design = synthesize_observer(sins16(), "decay", decay_rate=rate)
        chk = check_rounding(design)
        if chk.radius_after < chk.radius_before:
            break
    between = 0.5 * (chk.radius_after + chk.radius_before)
    assert chk.radius_after < between < chk.radius_before
    with pytest.raises(ExportError, match="rounding L to float32 leaves a proven robustness "
                       "radius") as info:
        export_gain(design, data_rtol=between)
    msg = str(info.value)
    assert f"data_rtol = {between:g}" in msg and "before rounding" in msg
    assert info.value.check is not None and not info.value.check.radius_ok


def test_export_refuses_a_gain_whose_radius_is_below_data_rtol(sins_design):
    from obscert.export import ExportError

    limit = 2.0 * sins_design.distance.lower
    with pytest.raises(ExportError, match="not above the data precision data_rtol = .* even "
                       "before rounding"):
        export_gain(sins_design, data_rtol=limit)
    forced = export_gain(sins_design, fmt="c", data_rtol=limit, force=True)
    assert "WARNING: FORCED EXPORT. The rounded gain's proven robustness radius is NOT" in forced
    assert "NOT above it)" in forced
    with pytest.raises(ExportError, match="data_rtol must be a number in"):
        export_gain(sins_design, data_rtol=2.0)


def test_exports_state_the_radius_rounded_down(sins_design):
    from obscert.tolerances import fmt_lower, fmt_upper

    chk = check_rounding(sins_design)
    doc = load_exported_json(export_gain(sins_design))
    rec = doc["robustness_radius"]
    assert rec["lower"] == float(fmt_lower(chk.radius_after)) <= chk.radius_after
    assert rec["distance_upper"] == float(fmt_upper(sins_design.distance.upper))
    assert rec["holds_at_data_rtol"] is True and rec["data_rtol"] == sins_design.data_rtol
    assert doc["rounding_check"]["radius_after"] == chk.radius_after
    header = export_gain(sins_design, fmt="c")
    assert (f"proven robustness radius of the rounded gain: {fmt_lower(chk.radius_after)} "
            f"relative to ||[A_b; C_b]||_2; no gain can exceed "
            f"{fmt_upper(sins_design.distance.upper)}") in header
    assert "data_rtol = 1e-09: holds)" in header
