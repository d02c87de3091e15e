"""Detectability certificates: certify_detectability, candidates, the certificate object, max rate.

Public: certify_detectability, DetectabilityCertificate, Verdict, Witness, SolverRecord,
CertificateCheck, check_certificate, verify_certificate, max_decay_rate, MaxDecayRate.
May import: the core, verify, structure, models, filters, lmi.
"""

from __future__ import annotations

from .certificate import (
    CertificateCheck,
    DetectabilityCertificate,
    SolverRecord,
    Verdict,
    Witness,
    check_certificate,
)
from .detectability import certify_detectability
from .max_rate import MaxDecayRate, max_decay_rate
from .stored import verify_certificate

__all__ = [
    "certify_detectability",
    "DetectabilityCertificate",
    "Verdict",
    "Witness",
    "SolverRecord",
    "CertificateCheck",
    "check_certificate",
    "verify_certificate",
    "max_decay_rate",
    "MaxDecayRate",
]
