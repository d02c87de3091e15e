"""certificate: the certificate object, the lossless JSON form, format version and system binding."""

from __future__ import annotations

import copy
import dataclasses
import json

import numpy as np
import pytest

import obscert as oc
from obscert.certify.certificate import CERTIFICATE_FORMAT, CERTIFICATE_VERSION, DetectabilityCertificate
from obscert.certify.records import Verdict
from obscert.certify.stored import verify_certificate
from obscert.models import sins16

KINDS = ["detectable", "not_detectable", "exact_witness", "inconclusive",
         "discrete_detectable", "discrete_not_detectable"]


def test_certified_property(certs):
    assert certs["detectable"].certified and certs["not_detectable"].certified
    assert not certs["inconclusive"].certified
    assert certs["inconclusive"].reason and certs["inconclusive"].verification == "none"


def test_results_are_frozen(certs):
    cert = certs["detectable"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        cert.verdict = Verdict.INCONCLUSIVE  # type: ignore[misc]
    assert not cert.P.flags.writeable and not cert.L.flags.writeable
    with pytest.raises(dataclasses.FrozenInstanceError):
        certs["not_detectable"].witness.eigenvalue = 0j  # type: ignore[misc]


# ----------------------------------------------------------------------------- JSON form
@pytest.mark.parametrize("kind", KINDS)
def test_to_dict_header_and_strict_json(certs, kind):
    cert = certs[kind]
    d = cert.to_dict()
    assert d["format"] == CERTIFICATE_FORMAT == "obscert-detectability-certificate"
    assert d["version"] == CERTIFICATE_VERSION == 1
    assert d["verdict"] == cert.verdict.value
    assert d["system_fingerprint"] == cert.system.fingerprint()
    assert d["system"]["fingerprint"] == cert.system.fingerprint()
    json.dumps(d, allow_nan=False)
    assert json.loads(cert.to_json()) == d


@pytest.mark.parametrize("kind", KINDS)
def test_json_round_trip_is_lossless(certs, kind, same_bits):
    cert = certs[kind]
    back = DetectabilityCertificate.from_json(cert.to_json())
    assert back.to_dict() == cert.to_dict()
    assert back.verdict is cert.verdict and back.reason == cert.reason
    assert back.system.fingerprint() == cert.system.fingerprint()
    assert same_bits(back.P, cert.P) and same_bits(back.L, cert.L)
    assert back.decay_rate == cert.decay_rate
    assert back.requested_rate == cert.requested_rate
    assert back.margins == cert.margins
    assert back.verification == cert.verification and back.notes == cert.notes
    assert back.solver.method == cert.solver.method
    assert back.solver.attempts == cert.solver.attempts
    assert back.solver.raw_status == cert.solver.raw_status
    if cert.witness is None:
        assert back.witness is None
    else:
        w, v = cert.witness, back.witness
        assert v.eigenvalue == w.eigenvalue
        assert same_bits(v.vector, np.asarray(w.vector, complex))
        assert same_bits(v.dual, w.dual)
        assert (v.residual_eig, v.residual_output, v.backward_error, v.exact) == (
            w.residual_eig, w.residual_output, w.backward_error, w.exact)
        assert v.rational == w.rational
    assert back.verify() == cert.verify() == cert.certified


def test_matrices_are_stored_as_float_hex(certs):
    cert = certs["detectable"]
    d = cert.to_dict()
    assert d["P"]["hex"] == [float(x).hex() for x in np.asarray(cert.P).ravel()]
    assert d["L"]["hex"] == [float(x).hex() for x in np.asarray(cert.L).ravel()]
    assert d["decay_rate"] == float(cert.decay_rate).hex()
    assert d["witness"] is None and certs["not_detectable"].to_dict()["P"] is None


def test_to_json_passes_keyword_arguments(certs):
    text = certs["detectable"].to_json(indent=None, sort_keys=True)
    assert "\n" not in text and json.loads(text)["verdict"] == "detectable"


def test_certificate_json_roundtrip_is_bit_exact_and_bound_to_its_system():
    # moved from tests/test_certify.py
    cert = oc.certify_detectability(sins16())
    back = DetectabilityCertificate.from_json(cert.to_json())
    assert np.array_equal(back.P, cert.P) and np.array_equal(back.L, cert.L)
    assert back.decay_rate == cert.decay_rate
    other = sins16(angles=(0.0, 0.0, 0.0))
    with pytest.raises(oc.VerificationError, match="different system"):
        DetectabilityCertificate.from_json(cert.to_json(), system=other)
    assert not verify_certificate(cert, other)


# ----------------------------------------------------------------------------- loading checks
def test_loading_against_the_same_system_uses_that_object(certs):
    cert = certs["detectable"]
    twin = oc.LinearSystem.from_dict(cert.system.to_dict())
    back = DetectabilityCertificate.from_json(cert.to_json(), system=twin)
    assert back.system is twin and back.verify()


def test_loading_against_another_system_fails_clearly(certs):
    cert = certs["detectable"]
    other = cert.system.replace(A=np.array(cert.system.A) * 1.5)
    with pytest.raises(oc.VerificationError, match="certificate is about a different system: fingerprint"):
        DetectabilityCertificate.from_dict(cert.to_dict(), system=other)
    # the same matrices with another sample time are another system too
    disc = cert.system.replace(dt=0.1)
    with pytest.raises(oc.VerificationError, match="different system"):
        DetectabilityCertificate.from_json(cert.to_json(), system=disc)


def test_a_tampered_embedded_system_is_rejected(certs):
    d = certs["detectable"].to_dict()
    d["system"]["A"]["hex"][0] = (5.0).hex()
    with pytest.raises(oc.ObscertError, match="fingerprint"):
        DetectabilityCertificate.from_dict(copy.deepcopy(d))
    del d["system"]["fingerprint"]  # tampered consistently inside, the outer fingerprint still binds
    with pytest.raises(oc.VerificationError, match="different system"):
        DetectabilityCertificate.from_dict(d)


def test_no_system_at_all_is_rejected(certs):
    d = certs["detectable"].to_dict()
    d["system"] = None
    with pytest.raises(oc.VerificationError, match="stores no system"):
        DetectabilityCertificate.from_dict(d)
    back = DetectabilityCertificate.from_dict(d, system=certs["detectable"].system)
    assert back.verify()


@pytest.mark.parametrize("fmt", [None, "obscert-certificate", "", 1])
def test_unknown_format_rejected(certs, fmt):
    d = certs["detectable"].to_dict()
    d["format"] = fmt
    with pytest.raises(oc.VerificationError, match="not an obscert certificate"):
        DetectabilityCertificate.from_dict(d)


@pytest.mark.parametrize("version", [0, 2, 99, -1])
def test_unknown_version_rejected(certs, version):
    d = certs["detectable"].to_dict()
    d["version"] = version
    with pytest.raises(oc.VerificationError, match=f"version {version} is not supported"):
        DetectabilityCertificate.from_dict(d)


def test_missing_version_rejected(certs):
    d = certs["detectable"].to_dict()
    del d["version"]
    with pytest.raises(oc.VerificationError, match="version None is not supported"):
        DetectabilityCertificate.from_dict(d)


@pytest.mark.parametrize("version", [1.5, True, None, "two"], ids=["1.5", "true", "null", "two"])
def test_malformed_version_rejected(certs, version):
    d = certs["detectable"].to_dict()
    d["version"] = version
    with pytest.raises(oc.VerificationError, match="version"):
        DetectabilityCertificate.from_dict(d)


@pytest.mark.parametrize("change", ["drop-fingerprint", "drop-verdict", "bad-verdict"])
def test_malformed_certificate_rejected(certs, change):
    d = certs["detectable"].to_dict()
    if change == "drop-fingerprint":
        del d["system_fingerprint"]
    elif change == "drop-verdict":
        del d["verdict"]
    else:
        d["verdict"] = "probably"
    with pytest.raises(oc.VerificationError):
        DetectabilityCertificate.from_dict(d)


def test_hand_made_inconclusive_certificate_round_trips():
    sys = oc.LinearSystem([[0.0]], [[0.0]])
    cert = DetectabilityCertificate(Verdict.INCONCLUSIVE, "nothing tried", sys,
                                    notes=("hand made",))
    back = DetectabilityCertificate.from_json(cert.to_json())
    assert back.verdict is Verdict.INCONCLUSIVE and back.reason == "nothing tried"
    assert back.notes == ("hand made",) and back.P is None and back.witness is None
    assert back.solver.method == "none" and not back.verify()
