"""LMI layer: the one Clarabel interface, detectability and observer-synthesis LMIs.

Public: solve, ClarabelSettings, SolveOutcome, SolveStatus, detectability_lmi,
detectability_dual, max_decay_rate_lmi, plain_detectability_sdp (observer LMIs: submodules).
May import: the core, verify, structure, models, filters; the only package importing cvxpy.
"""

from __future__ import annotations

from .detectability import (
    DUAL_PINV_RCOND,
    DecayStep,
    DualSolution,
    LmiSolution,
    MaxDecayRate,
    detectability_dual,
    detectability_lmi,
    max_decay_rate_lmi,
    plain_detectability_sdp,
)
from .solver import (
    ClarabelSettings,
    SolveAttempt,
    SolveOutcome,
    SolveStatus,
    solve,
    status_from_raw,
)

__all__ = [
    "ClarabelSettings",
    "SolveAttempt",
    "SolveOutcome",
    "SolveStatus",
    "solve",
    "status_from_raw",
    "LmiSolution",
    "DualSolution",
    "DecayStep",
    "MaxDecayRate",
    "DUAL_PINV_RCOND",
    "detectability_lmi",
    "detectability_dual",
    "max_decay_rate_lmi",
    "plain_detectability_sdp",
]
