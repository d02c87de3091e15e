"""Tests of obscert.certify.certificate: parts, JSON form, re-check of stored certificates.

records: the verdict, the witness and the solver record, and their JSON forms.

certificate: the certificate object, the lossless JSON form, format version and system binding.

verify_certificate: re-checking stored certificates, tampering, wrong systems.
"""

from __future__ import annotations

import copy
import dataclasses
import json
from fractions import Fraction

import numpy as np
import pytest

import obscert as oc
from obscert.certify.certificate import (
    CERTIFICATE_FORMAT,
    CERTIFICATE_VERSION,
    CertificateCheck,
    DetectabilityCertificate,
    SolverRecord,
    Verdict,
    Witness,
    check_certificate,
    verify_certificate,
)
from obscert.models import single_channel_augmented, sins16
from obscert.testing.planted import planted_system

__all__ = []


# ----------------------------------------------------------------------------- verdict type
def test_verdict_compares_with_plain_strings():
    assert Verdict.DETECTABLE == "detectable" and str(Verdict.NOT_DETECTABLE) == "not_detectable"
    assert Verdict("inconclusive") is Verdict.INCONCLUSIVE
    assert {v.value for v in Verdict} == {"detectable", "not_detectable", "inconclusive"}


# ----------------------------------------------------------------------------- parts
def test_witness_round_trip_by_itself(certs, same_bits):
    for key in ("not_detectable", "exact_witness"):
        w = certs[key].witness
        v = Witness.from_dict(json.loads(json.dumps(w.to_dict(), allow_nan=False)))
        assert v.eigenvalue == w.eigenvalue and v.rational == w.rational and v.exact == w.exact
        assert same_bits(v.vector, np.asarray(w.vector, complex))
        assert not v.vector.flags.writeable


def test_witness_complex_eigenvalue_and_signed_zero(same_bits):
    w = Witness(complex(-0.0, 2.5), np.array([1.0 + 0.5j, -0.0j]), 1e-17, 0.0, 2e-17)
    v = Witness.from_dict(json.loads(json.dumps(w.to_dict())))
    assert v.eigenvalue == w.eigenvalue and np.signbit(v.eigenvalue.real)
    assert same_bits(v.vector, w.vector) and v.dual is None and v.rational is None


def test_solver_record_round_trip_and_defaults():
    rec = SolverRecord("lmi", ("structure: failed", "lmi: verified"), "Solved", 0.25)
    back = SolverRecord.from_dict(json.loads(json.dumps(rec.to_dict())))
    assert (back.method, back.attempts, back.raw_status, back.seconds) == (
        "lmi", ("structure: failed", "lmi: verified"), "Solved", 0.25)
    bare = SolverRecord.from_dict({"method": "none"})
    assert (bare.attempts, bare.raw_status, bare.seconds) == ((), "", 0.0)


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


NEGATIVE = dict(alpha_gyro=(-0.001, -0.04, -0.025), alpha_accel=(-0.001, -0.04, -0.025))


@pytest.fixture(scope="module")
def det() -> DetectabilityCertificate:
    cert = oc.certify_detectability(single_channel_augmented(-0.1, -0.1))
    assert cert.verdict == "detectable"
    return cert


@pytest.fixture(scope="module")
def nodet() -> DetectabilityCertificate:
    cert = oc.certify_detectability(single_channel_augmented(0.01, 0.01))
    assert cert.verdict == "not_detectable" and cert.witness.rational is None
    return cert


@pytest.fixture(scope="module")
def exact_nodet() -> DetectabilityCertificate:
    cert = oc.certify_detectability(sins16(alpha_gyro=(0.0,) * 3, alpha_accel=(0.0,) * 3))
    assert cert.verdict == "not_detectable" and cert.witness.rational is not None
    return cert


@pytest.fixture(scope="module")
def inconclusive() -> DetectabilityCertificate:
    # about the binary64 numbers (robust=False) a marginal mode stays undecided
    cert = oc.certify_detectability(planted_system(8, [0.0, -0.5], rng=np.random.default_rng(7)).system,
                                    robust=False)
    assert cert.verdict == "inconclusive"
    return cert


def _edit(cert: DetectabilityCertificate, change) -> str:
    """JSON text of ``cert`` after ``change(d)`` edited its dictionary."""
    d = json.loads(cert.to_json())
    change(d)
    return json.dumps(d)


# ----------------------------------------------------------------------------- good certificates
@pytest.mark.parametrize("name", ["det", "nodet", "exact_nodet"])
def test_good_certificates_verify_in_every_form(request, name):
    cert = request.getfixturevalue(name)
    for form in (cert, cert.to_dict(), cert.to_json()):
        chk = verify_certificate(form)
        assert isinstance(chk, CertificateCheck) and chk.ok and bool(chk) and chk.reason == ""
    chk = verify_certificate(cert.to_json(), oc.LinearSystem.from_dict(cert.system.to_dict()))
    assert chk.ok


def test_modes(det, exact_nodet):
    assert verify_certificate(det).mode == "rigorous-float"
    # the mode is that of the Lyapunov part; the robust evidence (bounded-real inequality)
    # is checked in rigorous floating point only, which the certificate's proofs say
    chk = verify_certificate(det, mode="exact")
    assert chk.ok and chk.mode == "exact"
    assert ("rigorous-float" in {how for claim, how in det.proofs if "distance" in claim})
    assert det.verify(mode="exact")
    plain = oc.certify_detectability(det.system, robust=False)
    chk = verify_certificate(plain, mode="exact")
    assert chk.ok and chk.mode == "exact"
    assert verify_certificate(exact_nodet).mode == "exact"


def test_discrete_certificates_verify():
    rng = np.random.default_rng(2)
    ok = oc.certify_detectability(planted_system(6, [0.5, -0.3], dt=0.1, rng=rng).system)
    bad = oc.certify_detectability(planted_system(6, [1.5], dt=0.1, rng=rng).system)
    assert ok.verdict == "detectable" and verify_certificate(ok.to_json())
    assert bad.verdict == "not_detectable" and verify_certificate(bad.to_json())
    # the claimed factor rho is part of the proof: 0.1 is beyond the planted mode 0.5
    assert not verify_certificate(_edit(ok, lambda d: d.update(decay_rate=(0.1).hex())))


def test_inconclusive_has_nothing_to_verify(inconclusive):
    chk = verify_certificate(inconclusive.to_json())
    assert not chk and chk.mode == "none" and "nothing to verify" in chk.reason
    assert not inconclusive.verify()


# ----------------------------------------------------------------------------- wrong system
def test_another_system(det):
    other = det.system.replace(A=np.array(det.system.A) * 2.0)
    chk = verify_certificate(det, other)
    assert not chk and chk.mode == "none" and "different system" in chk.reason
    assert not check_certificate(det, other)
    with pytest.raises(oc.VerificationError, match="different system"):
        verify_certificate(det.to_json(), other)
    with pytest.raises(oc.VerificationError, match="different system"):
        verify_certificate(det.to_dict(), other)


# ----------------------------------------------------------------------------- malformed input
def test_malformed_input(det):
    with pytest.raises(oc.VerificationError, match="not JSON"):
        verify_certificate("{not json")
    with pytest.raises(oc.VerificationError, match="expected a certificate, found int"):
        verify_certificate(42)
    with pytest.raises(oc.VerificationError, match="version 7 is not supported"):
        verify_certificate(_edit(det, lambda d: d.update(version=7)))
    with pytest.raises(oc.VerificationError, match="not an obscert certificate"):
        verify_certificate(_edit(det, lambda d: d.update(format="other")))


def test_incomplete_evidence(det, nodet):
    no_p = DetectabilityCertificate(Verdict.DETECTABLE, "", det.system, None, det.L, det.decay_rate)
    chk = verify_certificate(no_p)
    assert not chk and "without P, L or decay rate" in chk.reason
    no_rate = DetectabilityCertificate(Verdict.DETECTABLE, "", det.system, det.P, det.L, None)
    assert not verify_certificate(no_rate)
    no_w = DetectabilityCertificate(Verdict.NOT_DETECTABLE, "", nodet.system)
    chk = verify_certificate(no_w)
    assert not chk and "without a witness" in chk.reason


def test_exact_witness_only_for_the_plain_rate(exact_nodet):
    forged = DetectabilityCertificate(Verdict.NOT_DETECTABLE, "", exact_nodet.system,
                                      witness=exact_nodet.witness, requested_rate=0.5,
                                      verification="exact")
    chk = verify_certificate(forged)
    assert not chk and "plain rate only" in chk.reason


# ----------------------------------------------------------------------------- tampered JSON text
def _set_hex(field, index, value):
    def change(d):
        d[field]["hex"][index] = float(value).hex()
    return change


def test_tampered_P_in_json_rejected(det):
    P = np.asarray(det.P)
    n = P.shape[0]
    assert not verify_certificate(_edit(det, _set_hex("P", 0, -abs(P[0, 0]))))      # P not > 0
    assert not verify_certificate(_edit(det, _set_hex("P", n * n - 1, 0.0)))
    # an asymmetric P is malformed evidence: the check fails and names the defect
    chk = verify_certificate(_edit(det, _set_hex("P", 1, P[0, 1] + 1.0)))
    assert not chk and "malformed evidence" in chk.reason and "symmetric" in chk.reason


def test_tampered_L_in_json_rejected(det):
    def negate_L(d):
        d["L"]["hex"] = [float(-float.fromhex(h)).hex() for h in d["L"]["hex"]]
    assert not verify_certificate(_edit(det, negate_L))

    def zero_L(d):
        d["L"]["hex"] = [(0.0).hex() for _ in d["L"]["hex"]]
    assert not verify_certificate(_edit(det, zero_L))   # A itself is not stable enough


def test_tampered_decay_rate_in_json_rejected(det):
    assert not verify_certificate(_edit(det, lambda d: d.update(decay_rate=(10.0).hex())))
    assert not verify_certificate(_edit(det, lambda d: d.update(decay_rate=(0.2).hex())))
    # a smaller claimed rate is weaker and stays true
    assert verify_certificate(_edit(det, lambda d: d.update(decay_rate=(0.0).hex())))


def test_tampered_float_witness_in_json_rejected(nodet):
    def stable_eigenvalue(d):
        d["witness"]["eigenvalue"][0] = (-0.5).hex()
    assert not verify_certificate(_edit(nodet, stable_eigenvalue))

    def measured_vector(d):
        d["witness"]["vector"]["hex"][1] = [(1e-3).hex(), (0.0).hex()]  # velocity is measured
    assert not verify_certificate(_edit(nodet, measured_vector))

    def zero_vector(d):
        d["witness"]["vector"]["hex"] = [[(0.0).hex(), (0.0).hex()] for _ in d["witness"]["vector"]["hex"]]
    # a zero vector is malformed evidence: the check fails and names the defect
    chk = verify_certificate(_edit(nodet, zero_vector))
    assert not chk and "malformed evidence" in chk.reason and "nonzero" in chk.reason


def test_tampered_exact_witness_in_json_rejected(exact_nodet):
    def eigenvalue(d):
        d["witness"]["rational"]["eigenvalue"] = "1/2"
    assert not verify_certificate(_edit(exact_nodet, eigenvalue))

    def vector(d):
        vec = d["witness"]["rational"]["vector"]
        k = next(i for i, x in enumerate(vec) if Fraction(x) != 0)
        vec[(k + 1) % len(vec)] = str(Fraction(vec[(k + 1) % len(vec)]) + 1)
    assert not verify_certificate(_edit(exact_nodet, vector))


def test_tampered_verdict_in_json_rejected(det, nodet):
    # a detectable certificate relabelled not_detectable carries no witness
    assert not verify_certificate(_edit(det, lambda d: d.update(verdict="not_detectable")))
    assert not verify_certificate(_edit(nodet, lambda d: d.update(verdict="detectable")))


# ----------------------------------------------------------------------------- moved from test_certify.py
def test_tampered_certificates_fail():
    cert = oc.certify_detectability(sins16(**NEGATIVE))
    assert cert.verify()
    d = cert.to_dict()
    good = DetectabilityCertificate.from_dict(d)
    assert good.verify() and good.verify(mode="exact")
    # a gain that destabilises the observer
    bad_L = np.asarray(cert.L) * -1.0
    forged = DetectabilityCertificate(cert.verdict, "", cert.system, cert.P, bad_L, cert.decay_rate)
    assert not forged.verify()
    # an indefinite P
    P = np.array(cert.P)
    w, V = np.linalg.eigh(P)
    P_bad = P - 2 * w[-1] * np.outer(V[:, -1], V[:, -1])
    assert not DetectabilityCertificate(cert.verdict, "", cert.system, P_bad, cert.L,
                                        cert.decay_rate).verify()
    # a claimed rate the pair cannot reach
    assert not DetectabilityCertificate(cert.verdict, "", cert.system, cert.P, cert.L, 10.0).verify()


def test_tampered_witness_fails():
    cert = oc.certify_detectability(single_channel_augmented(0.01, 0.01))
    assert cert.verdict == "not_detectable"
    w = cert.witness
    v = np.array(w.vector)
    v[1] += 1e-3  # the velocity error is measured: C v != 0
    forged = oc.Witness(w.eigenvalue, v, 0, 0, 0)
    bad = DetectabilityCertificate(cert.verdict, "", cert.system, witness=forged,
                                   requested_rate=cert.requested_rate)
    assert not bad.verify()


# ----------------------------------------------------------------- typed route and attempts
def test_routes_render_the_stored_names() -> None:
    from obscert.certify.certificate import Attempt, CandidateRoute, Route, Step
    from obscert.distance.bracket import LowerBoundMethod, Measurement, MeasureStep

    cases = [
        (Route(Step.STRUCTURE), "structure"),
        (Route(Step.EXACT_WITNESS), "exact-witness"),
        (Route(Step.WITNESS_PERTURBATION), "witness-perturbation"),
        (Route(Step.CANDIDATE, CandidateRoute.STRUCTURE_RICCATI), "structure+riccati"),
        (Route(Step.LYAPUNOV, CandidateRoute.KALMAN), "lyapunov-kalman"),
        (Route(Step.ROBUST, None, LowerBoundMethod.COVERING), "robust-covering"),
        (Route(Step.ROBUST, CandidateRoute.ROBUST, LowerBoundMethod.BOUNDED_REAL),
         "robust-bounded-real, P and L by robust"),
        (Route(Measurement.LEVEL_SET), "level-set"),
    ]
    for route, text in cases:
        assert str(route) == text
        assert str(Attempt(route, "verified")) == f"{text}: verified"
    step = MeasureStep(Measurement.COVERING, "lower 1.2e-03, stopped by target")
    assert str(Attempt.of(step)) == str(step) == "covering: lower 1.2e-03, stopped by target"


@pytest.mark.parametrize("robust", [True, False])
def test_the_record_is_the_text_of_the_typed_attempts(robust: bool) -> None:
    """Each stored attempt names its route as the route field does (no text to parse)."""
    sys = oc.models.sins16()
    cert = oc.certify_detectability(sys, robust=robust)
    names = [a.split(": ", 1)[0] for a in cert.solver.attempts]
    assert cert.solver.method.split(",")[0] in {*names, "robust-bounded-real", "robust-covering",
                                                "robust-level-set"}
    assert all(isinstance(a, str) and type(a) is str for a in cert.solver.attempts)
    assert type(cert.solver.method) is str


def test_verification_is_a_string_enum() -> None:
    from obscert.verify import Verification

    cert = oc.certify_detectability(oc.models.sins16(), exact=True)
    assert cert.verification is Verification.EXACT and cert.verification == "exact"
    assert json.loads(cert.to_json())["verification"] == "exact"
    assert repr(Verification.RIGOROUS_FLOAT) == "'rigorous-float'"  # results print as before
    back = DetectabilityCertificate.from_json(cert.to_json())
    assert back.verification is Verification.EXACT
    with pytest.raises(oc.ModelError, match="mode must be"):
        cert.verify(mode="none")
