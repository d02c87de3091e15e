"""Rank-free observability structure: staircase, Kalman decompositions, PBH, named states.

Public: observability, ObservabilityReport, KalmanDecomposition, Mode, pbh_modes,
balance_pair, exact_observability, segment_observability, observability_gramian.
May import: the core and verify.
"""

from __future__ import annotations

from .balance import Balancing, balance_pair
from .decomposition import FourPartDecomposition, KalmanDecomposition
from .degree import DegreeOfObservability, degree_of_observability
from .exact import ExactObservability, exact_observability
from .intervals import IntervalObservability, interval_observability
from .named import Combination
from .observability import ObservabilityReport, RankEvidence, observability, pbh_modes
from .pbh import Mode
from .segments import SegmentObservability, observability_gramian, segment_observability

__all__ = [
    "Balancing",
    "balance_pair",
    "Combination",
    "ExactObservability",
    "exact_observability",
    "FourPartDecomposition",
    "KalmanDecomposition",
    "Mode",
    "ObservabilityReport",
    "RankEvidence",
    "observability",
    "pbh_modes",
    "SegmentObservability",
    "segment_observability",
    "observability_gramian",
    "IntervalObservability",
    "interval_observability",
    "DegreeOfObservability",
    "degree_of_observability",
]
