"""Filters and norms: discretisation, the steady-state Kalman filter, H2 and H-infinity norms.

Public: discretize, kalman_filter, KalmanFilter, RiccatiError, h2_norm_observer, hinf_norm,
verify_gamma, error_system and their result types.
May import: the core, verify, structure, models.
"""

from __future__ import annotations

from .discretization import discretize
from .h2_norm import ObserverCovariance, error_system, h2_norm_observer
from .hinf import FrequencyPeak, HinfNorm, hinf_lower_bound_sweep, hinf_norm, verify_gamma
from .riccati import KalmanComparison, KalmanFilter, RiccatiError, compare_kalman_methods, kalman_filter

__all__ = [
    "discretize",
    "kalman_filter",
    "KalmanFilter",
    "KalmanComparison",
    "RiccatiError",
    "compare_kalman_methods",
    "ObserverCovariance",
    "HinfNorm",
    "FrequencyPeak",
    "h2_norm_observer",
    "hinf_norm",
    "hinf_lower_bound_sweep",
    "verify_gamma",
    "error_system",
]
