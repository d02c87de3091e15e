"""Rigorous checks of certificates and witnesses, floating-point and exact, without any solver.

Public: verify_lyapunov, robustness_radius, verify_witness(_exact), verify_dual,
distance_estimate, certify_positive_definite, their result types and the Verification mode
(what measures the distance bracket is :mod:`obscert.distance`).
May import: the core (system, errors, tolerances, arrays) only.
"""

from __future__ import annotations

from .definiteness import DefinitenessCheck, certify_positive_definite
from .dual_certificate import DistanceEstimate, DualCheck, distance_estimate, verify_dual
from .inputs import SYMMETRY_RTOL, Verification
from .lyapunov import LyapunovCheck, robustness_radius, verify_lyapunov
from .witness import WitnessCheck, verify_witness, verify_witness_exact

__all__ = [
    "SYMMETRY_RTOL",
    "Verification",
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
]
