"""Rigorous checks of certificates and witnesses, floating-point and exact, without any solver.

Public: verify_lyapunov, robustness_radius, verify_witness(_exact), verify_dual,
distance_estimate (float estimate), certify_positive_definite, the robust-bracket
checks (witness_upper_bound, verify_bounded_real, covering_lower_bound, ScaledPair) and their result types.
May import: the core (system, errors, tolerances, arrays) only.
"""

from __future__ import annotations

from .bounded_real import BoundedRealCheck, verify_bounded_real
from .covering import CoveringBound, covering_lower_bound
from .definiteness import DefinitenessCheck, certify_positive_definite
from .distance import DistanceEstimate, DualCheck, distance_estimate, verify_dual
from .inputs import SYMMETRY_RTOL
from .lyapunov import LyapunovCheck, robustness_radius, verify_lyapunov
from .scaled_pair import ScaledPair, rescale
from .witness import WitnessCheck, verify_witness, verify_witness_exact
from .witness_bound import WitnessBound, witness_from_starts, witness_upper_bound

__all__ = [
    "SYMMETRY_RTOL",
    "DefinitenessCheck",
    "LyapunovCheck",
    "WitnessCheck",
    "DualCheck",
    "DistanceEstimate",
    "certify_positive_definite",
    "verify_lyapunov",
    "robustness_radius",
    "verify_witness",
    "verify_witness_exact",
    "verify_dual",
    "distance_estimate",
    "ScaledPair",
    "rescale",
    "WitnessBound",
    "witness_upper_bound",
    "witness_from_starts",
    "BoundedRealCheck",
    "verify_bounded_real",
    "CoveringBound",
    "covering_lower_bound",
]
