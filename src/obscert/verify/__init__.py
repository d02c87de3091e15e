"""Rigorous checks of certificates and witnesses, floating-point and exact, without any solver.

Public: verify_lyapunov, robustness_radius, verify_witness(_exact), verify_dual,
distance_to_non_detectability, certify_positive_definite and their result types.
May import: the core (system, errors, tolerances, _arrays) only.
"""

from __future__ import annotations

from .distance import DistanceEstimate, DualCheck, distance_to_non_detectability, verify_dual
from .definiteness import DefinitenessCheck, certify_positive_definite
from .inputs import SYMMETRY_RTOL
from .lyapunov import LyapunovCheck, robustness_radius, verify_lyapunov
from .witness import WitnessCheck, verify_witness, verify_witness_exact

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
    "distance_to_non_detectability",
]
