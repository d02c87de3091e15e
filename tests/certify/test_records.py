"""records: the verdict, the witness and the solver record, and their JSON forms."""

from __future__ import annotations

import json

import numpy as np
import pytest

import obscert as oc
from obscert.certify.certificate import DetectabilityCertificate
from obscert.certify.records import SolverRecord, Verdict, Witness
from obscert.models import single_channel_augmented, sins16
from obscert.testing.planted import planted_system


def _same_bits(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


@pytest.fixture(scope="module")
def certs() -> dict[str, DetectabilityCertificate]:
    out = {
        "detectable": oc.certify_detectability(single_channel_augmented(-0.1, -0.1)),
        "not_detectable": oc.certify_detectability(single_channel_augmented(0.01, 0.01)),
        "exact_witness": oc.certify_detectability(
            sins16(alpha_gyro=(0.0, 0.0, 0.0), alpha_accel=(0.0, 0.0, 0.0))),
        # a marginal mode is not detectable within the data's precision; about the
        # binary64 numbers alone (robust=False) it stays undecided
        "inconclusive": oc.certify_detectability(
            planted_system(8, [0.0, -0.5], rng=np.random.default_rng(7)).system, robust=False),
        "discrete_detectable": oc.certify_detectability(
            planted_system(6, [0.5, -0.3], dt=0.1, rng=np.random.default_rng(2)).system),
        "discrete_not_detectable": oc.certify_detectability(
            planted_system(6, [1.5], dt=0.1, rng=np.random.default_rng(2)).system),
    }
    expected = {"detectable": "detectable", "not_detectable": "not_detectable",
                "exact_witness": "not_detectable", "inconclusive": "inconclusive",
                "discrete_detectable": "detectable", "discrete_not_detectable": "not_detectable"}
    for key, cert in out.items():
        assert cert.verdict == expected[key], (key, cert.reason)
    assert out["exact_witness"].witness.rational is not None
    assert out["not_detectable"].witness.rational is None
    return out


# ----------------------------------------------------------------------------- verdict type
def test_verdict_compares_with_plain_strings():
    assert Verdict.DETECTABLE == "detectable" and str(Verdict.NOT_DETECTABLE) == "not_detectable"
    assert Verdict("inconclusive") is Verdict.INCONCLUSIVE
    assert {v.value for v in Verdict} == {"detectable", "not_detectable", "inconclusive"}


# ----------------------------------------------------------------------------- parts
def test_witness_round_trip_by_itself(certs):
    for key in ("not_detectable", "exact_witness"):
        w = certs[key].witness
        v = Witness.from_dict(json.loads(json.dumps(w.to_dict(), allow_nan=False)))
        assert v.eigenvalue == w.eigenvalue and v.rational == w.rational and v.exact == w.exact
        assert _same_bits(v.vector, np.asarray(w.vector, complex))
        assert not v.vector.flags.writeable


def test_witness_complex_eigenvalue_and_signed_zero():
    w = Witness(complex(-0.0, 2.5), np.array([1.0 + 0.5j, -0.0j]), 1e-17, 0.0, 2e-17)
    v = Witness.from_dict(json.loads(json.dumps(w.to_dict())))
    assert v.eigenvalue == w.eigenvalue and np.signbit(v.eigenvalue.real)
    assert _same_bits(v.vector, w.vector) and v.dual is None and v.rational is None


def test_solver_record_round_trip_and_defaults():
    rec = SolverRecord("lmi", ("structure: failed", "lmi: verified"), "Solved", 0.25)
    back = SolverRecord.from_dict(json.loads(json.dumps(rec.to_dict())))
    assert (back.method, back.attempts, back.raw_status, back.seconds) == (
        "lmi", ("structure: failed", "lmi: verified"), "Solved", 0.25)
    bare = SolverRecord.from_dict({"method": "none"})
    assert (bare.attempts, bare.raw_status, bare.seconds) == ((), "", 0.0)
