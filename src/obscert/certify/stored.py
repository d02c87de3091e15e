"""Re-check a stored detectability certificate against a system, without any solver.

``verify_certificate(cert_or_json, sys)`` accepts a :class:`DetectabilityCertificate`, its
dictionary or its JSON text, and re-derives the verdict's evidence from the raw numbers
with :mod:`obscert.verify`:

* detectable: ``P > 0`` and the Lyapunov (Stein) inequality at the stored rate, rigorously
  in floating point or exactly;
* not detectable: the witness identities ``A v = lambda v``, ``C v = 0`` (exactly for a
  rational witness; otherwise with the backward error recomputed and required to stay
  below ``rank_rtol``) and ``lambda`` on the unstable side of the requested rate;
* inconclusive: there is nothing to verify (``ok`` is False).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from fractions import Fraction
from typing import Any


from .certificate import DetectabilityCertificate, Verdict
from .errors import ModelError, VerificationError
from .system import LinearSystem
from .tolerances import DEFAULT_TOLERANCES, Tolerances
from . import verify as _verify

__all__ = ["CertificateCheck", "check_certificate", "verify_certificate"]


@dataclass(frozen=True)
class CertificateCheck:
    """Outcome of re-checking a certificate: ``ok`` and, when not ok, why."""

    ok: bool
    mode: str
    reason: str = ""

    def __bool__(self) -> bool:
        return self.ok


def check_certificate(cert: DetectabilityCertificate, sys: LinearSystem, *,
                      mode: str | None = None, tol: Tolerances | None = None) -> CertificateCheck:
    """Re-check ``cert`` on ``sys`` (see the module docstring).

    Malformed evidence (an asymmetric ``P``, a zero witness vector, matrices of the wrong
    shape) fails the check with the defect named in ``reason``; it is never passed.
    """
    try:
        return _check(cert, sys, mode=mode, tol=tol)
    except ModelError as exc:
        return CertificateCheck(False, mode or cert.verification, f"malformed evidence: {exc}")


def _check(cert: DetectabilityCertificate, sys: LinearSystem, *,
           mode: str | None, tol: Tolerances | None) -> CertificateCheck:
    tol = DEFAULT_TOLERANCES if tol is None else tol
    if sys.fingerprint() != cert.system.fingerprint():
        return CertificateCheck(False, "none", "the certificate is about a different system")
    mode = mode or (cert.verification if cert.verification in ("exact", "rigorous-float") else "rigorous-float")
    if cert.verdict is Verdict.DETECTABLE:
        if cert.P is None or cert.L is None or cert.decay_rate is None:
            return CertificateCheck(False, mode, "detectable certificate without P, L or decay rate")
        chk = _verify.verify_lyapunov(sys.A, sys.C, cert.P, cert.L, decay_rate=cert.decay_rate,
                                      dt=sys.dt, mode=mode)
        return CertificateCheck(chk.ok, mode, "" if chk.ok else chk.reason)
    if cert.verdict is Verdict.NOT_DETECTABLE:
        w = cert.witness
        if w is None:
            return CertificateCheck(False, mode, "not_detectable certificate without a witness")
        rate = cert.requested_rate
        if w.rational is not None:
            lam = Fraction(w.rational[0])
            vec = [Fraction(x) for x in w.rational[1]]
            plain = rate == (1.0 if sys.discrete else 0.0)
            if not plain:
                return CertificateCheck(False, "exact", "exact witnesses are stored for the plain rate only")
            ok = _verify.verify_witness_exact(sys.A, sys.C, lam, vec, dt=sys.dt)
            return CertificateCheck(bool(ok), "exact", "" if ok else "exact witness identities fail")
        margin = 1.0 - rate if sys.discrete else rate
        chk = _verify.verify_witness(sys.A, sys.C, w.eigenvalue, w.vector, dt=sys.dt,
                                     margin=margin, tolerances=tol)
        return CertificateCheck(chk.ok, "rigorous-float", chk.reason)
    return CertificateCheck(False, "none", "an inconclusive certificate carries nothing to verify")


def verify_certificate(obj: DetectabilityCertificate | dict | str, sys: LinearSystem | None = None,
                       *, mode: str | None = None, tol: Tolerances | None = None) -> CertificateCheck:
    """Re-check a certificate given as object, dictionary or JSON text.

    Parameters
    ----------
    obj
        The certificate.
    sys
        The system it must certify; default the system embedded in the certificate.
        A certificate about another system (fingerprint mismatch) raises
        :class:`VerificationError` when loaded from text, and fails the check otherwise.
    mode
        "rigorous-float" or "exact"; default: the certificate's own.
    """
    if isinstance(obj, str):
        try:
            obj = json.loads(obj)
        except json.JSONDecodeError as exc:
            raise VerificationError(f"certificate text is not JSON: {exc}") from None
    if isinstance(obj, dict):
        obj = DetectabilityCertificate.from_dict(obj, sys)
    if not isinstance(obj, DetectabilityCertificate):
        raise VerificationError(f"expected a certificate, found {type(obj).__name__}")
    return check_certificate(obj, sys if sys is not None else obj.system, mode=mode, tol=tol)
