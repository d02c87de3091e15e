"""Cross-checks: agreement of the LMI, decomposition, PBH, Riccati and exact results.

Public: cross_check, CrossCheck, CheckItem, Disagreement, Question, Relation, SdpPlan,
SdpPolicy.
May import: the core, verify, structure, models, filters, lmi, certify, observer.
"""

from __future__ import annotations

from .result import CheckItem, CrossCheck, Disagreement, Question, Relation
from .run import cross_check
from .sdp_plan import SdpPlan, SdpPolicy

__all__ = ["cross_check", "CrossCheck", "CheckItem", "Disagreement", "Question", "Relation",
           "SdpPlan", "SdpPolicy"]
