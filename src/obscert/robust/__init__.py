"""Robust detectability: a proven bracket of the distance to non-detectability.

* :mod:`.scaled_pair` -- the exactly balanced and time-scaled pair the bounds refer to;
* :mod:`.witness` -- upper bound: a verified witness perturbation;
* :mod:`.bounded_real` -- rigorous verification of the bounded-real inequality;
* :mod:`.synthesis` -- a robust ``(Y, L)`` candidate by Riccati gamma-iteration;
* :mod:`.covering` -- global lower bound: Lipschitz branch and bound over the region;
* :mod:`.bracket` -- :class:`DistanceBracket` and :func:`distance_to_non_detectability`.
"""

from __future__ import annotations

from .bounded_real import BoundedRealCheck, verify_bounded_real
from .bracket import DistanceBracket, distance_to_non_detectability
from .covering import CoveringBound, covering_lower_bound
from .scaled_pair import ScaledPair, scaled_pair
from .synthesis import RobustCertificate, robust_certificate
from .witness import WitnessBound, witness_upper_bound

__all__ = [
    "BoundedRealCheck", "verify_bounded_real", "CoveringBound", "covering_lower_bound",
    "DistanceBracket",
    "distance_to_non_detectability", "ScaledPair", "scaled_pair", "RobustCertificate",
    "robust_certificate", "WitnessBound", "witness_upper_bound",
]
