"""The distance to non-detectability, measured: a proven bracket (``certify/`` decides).

Public: DistanceBracket, LowerBoundMethod, distance_to_non_detectability, ScaledPair, rescale, scaled_pair,
WitnessBound, witness_upper_bound, witness_from_starts, CoveringBound, covering_lower_bound, LevelSetBound,
level_set_lower_bound, BoundedRealCheck, verify_bounded_real, RobustCertificate, robust_certificate,
Perturbation, RobustEvidence.  May import: the core, verify, structure, models, filters, lmi.
"""

from __future__ import annotations

from .bounded_real import BoundedRealCheck, verify_bounded_real
from .bracket import DistanceBracket, LowerBoundMethod, distance_to_non_detectability
from .covering import CoveringBound, covering_lower_bound
from .evidence import Perturbation, RobustEvidence
from .gamma_iteration import RobustCertificate, robust_certificate
from .level_set import LevelSetBound, level_set_lower_bound
from .pair import ScaledPair, rescale, scaled_pair
from .witness_bound import WitnessBound, witness_from_starts, witness_upper_bound

__all__ = [
    "DistanceBracket",
    "LowerBoundMethod",
    "distance_to_non_detectability",
    "ScaledPair",
    "rescale",
    "scaled_pair",
    "WitnessBound",
    "witness_upper_bound",
    "witness_from_starts",
    "CoveringBound",
    "covering_lower_bound",
    "LevelSetBound",
    "level_set_lower_bound",
    "BoundedRealCheck",
    "verify_bounded_real",
    "RobustCertificate",
    "robust_certificate",
    "Perturbation",
    "RobustEvidence",
]
