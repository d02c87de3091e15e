"""Detectability certificates: certify_detectability, candidates, the certificate object, max rate.

Public: certify_detectability, DetectabilityCertificate, Verdict, Witness, SolverRecord,
CertificateCheck, check_certificate, verify_certificate, max_decay_rate, MaxDecayRate, DistanceBracket,
distance_to_non_detectability (the proven bracket), robust_certificate, RobustCertificate, scaled_pair, Perturbation, RobustEvidence.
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
from .balanced_pair import scaled_pair
from .bracket import DistanceBracket, distance_to_non_detectability
from .detectability import certify_detectability
from .evidence import Perturbation, RobustEvidence
from .max_rate import MaxDecayRate, max_decay_rate
from .robust import RobustCertificate, robust_certificate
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
    "DistanceBracket",
    "distance_to_non_detectability",
    "RobustCertificate",
    "robust_certificate",
    "scaled_pair",
    "Perturbation",
    "RobustEvidence",
]
