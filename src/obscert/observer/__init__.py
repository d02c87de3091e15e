"""Observer synthesis: synthesize_observer, the design object, design and LMI-region checks.

Public: synthesize_observer, ObserverDesign, DesignVerdict, OBJECTIVES, OBJECTIVE_KEYWORDS,
check_design, DesignCheck, verify_region, RegionCheck.
May import: the core, verify, structure, models, filters, lmi, certify.
"""

from __future__ import annotations

from .design import DESIGN_FORMAT, DESIGN_VERSION, DesignVerdict, ObserverDesign
from .design_check import DesignCheck, check_design
from .region_check import RegionCheck, verify_region
from .synthesis import OBJECTIVE_KEYWORDS, OBJECTIVES, synthesize_observer

__all__ = [
    "synthesize_observer",
    "ObserverDesign",
    "DesignVerdict",
    "OBJECTIVES",
    "OBJECTIVE_KEYWORDS",
    "DESIGN_FORMAT",
    "DESIGN_VERSION",
    "DesignCheck",
    "check_design",
    "RegionCheck",
    "verify_region",
]
