"""What decides detectability: certify_detectability as one pipeline, the certificate, max rate.

Public: certify_detectability, DetectabilityCertificate, Verdict, Witness, SolverRecord, CertificateCheck,
check_certificate, verify_certificate, max_decay_rate, MaxDecayRate, robust_certificate, RobustCertificate,
scaled_pair, Perturbation, RobustEvidence, distance_to_non_detectability (the proven DistanceBracket).
May import: the core, verify, structure, models, filters, lmi, distance.
"""

from __future__ import annotations

from ..distance import bracket  # noqa: F401  (obscert.certify.bracket, where the bracket lived)
from ..distance.bracket import DistanceBracket, distance_to_non_detectability
from ..distance.evidence import Perturbation, RobustEvidence
from ..distance.gamma_iteration import RobustCertificate, robust_certificate
from ..distance.pair import scaled_pair
from .certificate import (
    CertificateCheck,
    DetectabilityCertificate,
    SolverRecord,
    Verdict,
    Witness,
    check_certificate,
    verify_certificate,
)
from .max_rate import MaxDecayRate, max_decay_rate
from .pipeline import certify_detectability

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
