"""Whether the cross-check's SDP item runs: a decision from the problem's size alone.

The ``lmi`` item solves the detectability LMI (an SDP with the ``n (n + 1) / 2 + n p``
unknowns of ``P`` and ``Y``; :func:`obscert.lmi.detectability.detectability_lmi_cost`).  An
interior-point solve of it costs about ``n^6`` flops, every other item of the cross-check
(the default certificate, the Lyapunov route, decomposition, PBH, Riccati, H2 observer
against Kalman filter) dense ``n^3`` linear algebra.  Both are estimated from the sizes
``n`` and ``p`` only, never from a clock, so the decision is the same on every machine and
in every run:

* the SDP: :func:`obscert.lmi.sdp_cost.sdp_cost_estimate` of the compiled problem's sizes;
* the other items: :data:`OTHER_ITEMS_RICCATI_SOLVES` Riccati solves of the same size, each
  a QZ step on the ``(2 n + p)``-order pencil of the filter Riccati equation at
  :data:`QZ_FLOPS` ``(2 n + p)^3`` flops (QZ with both transformations, G.H. Golub,
  C.F. Van Loan, "Matrix Computations", 4th ed., 2013, sec. 7.7.7).

With ``sdp="auto"`` (the default of :func:`obscert.crosscheck.cross_check`) the item runs
unless its estimate exceeds :data:`SDP_SKIP_FACTOR` times that of the other items; a
skipped item states both estimates (:class:`SdpPlan`).  ``sdp="always"`` runs it whatever
its size, ``sdp="never"`` never.

Calibration (a 2-core machine, one BLAS thread): the CD player benchmark (``n = 120``,
``p = 2``) has an SDP estimate 1e2 times that of the other items, which took 2.4-4.2 s,
about 35-60 bare CARE solves of 0.07 s, while its LMI item ran for more than 13 minutes at
12 GB; a planted 64-state model (``p = 21``) has a ratio of 21 and its LMI item took 12 s
against 0.8 s for the rest; the 16-state model of the paper a ratio of 0.5 (0.12 s against
0.1 s).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Any

from ..errors import ModelError
from ..lmi.detectability import detectability_lmi_cost
from ..lmi.sdp_cost import SdpCostEstimate
from ..system import LinearSystem

__all__ = ["SdpPolicy", "SdpPlan", "plan_sdp_item", "other_items_flops", "SDP_SKIP_FACTOR",
           "OTHER_ITEMS_RICCATI_SOLVES", "QZ_FLOPS"]

SDP_SKIP_FACTOR = 10.0
"""With ``sdp="auto"`` an SDP item whose estimate exceeds this many times that of the other
items is not run."""

OTHER_ITEMS_RICCATI_SOLVES = 50
"""The other items' dense work, counted in Riccati solves of the same size (measured on the
CD player benchmark: 35-60)."""

QZ_FLOPS = 66
"""Flops of a QZ decomposition with both transformations, per cubed order (Golub and Van
Loan, sec. 7.7.7)."""


class SdpPolicy(Enum):
    """When :func:`obscert.crosscheck.cross_check` runs its SDP item."""

    AUTO = "auto"
    """Unless its size-based estimate exceeds :data:`SDP_SKIP_FACTOR` times that of the
    other items."""
    ALWAYS = "always"
    """Whatever its size."""
    NEVER = "never"
    """Never."""


@dataclass(frozen=True)
class SdpPlan:
    """The size-based decision about one SDP item of the cross-check.

    Attributes
    ----------
    estimate : SdpCostEstimate
        The SDP's cost from its size.
    others_flops : float
        The other items' cost from the size (:func:`other_items_flops`).
    limit : float
        :data:`SDP_SKIP_FACTOR`.
    policy : SdpPolicy
    run : bool
        Whether the item runs.
    """

    estimate: SdpCostEstimate
    others_flops: float
    limit: float
    policy: SdpPolicy
    run: bool

    @property
    def factor(self) -> float:
        """The SDP's estimate over that of the other items."""
        return self.estimate.flops / self.others_flops

    def describe(self) -> str:
        """One line: both estimates, their ratio and the limit."""
        return (f"the SDP ({self.estimate.describe()}) is estimated by size at {self.factor:.3g}x "
                f"the other tests ({self.others_flops:.1e} flops; limit {self.limit:g}x)")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        return {"run": self.run, "policy": self.policy.value, "estimate": self.estimate.to_dict(),
                "others_flops": self.others_flops, "factor": self.factor, "limit": self.limit}


def other_items_flops(n: int, p: int) -> float:
    """The size-based cost of the cross-check's items other than the SDP:
    :data:`OTHER_ITEMS_RICCATI_SOLVES` ``*`` :data:`QZ_FLOPS` ``* (2 n + p)^3``."""
    return float(OTHER_ITEMS_RICCATI_SOLVES * QZ_FLOPS * (2 * n + p) ** 3)


def sdp_policy(value: SdpPolicy | str) -> SdpPolicy:
    """``value`` as an :class:`SdpPolicy` (its member or its value).

    Raises
    ------
    ModelError
        For anything else.
    """
    if isinstance(value, SdpPolicy):
        return value
    for member in SdpPolicy:
        if value == member.value:
            return member
    raise ModelError(f"sdp must be one of {[m.value for m in SdpPolicy]}, found {value!r}")


def plan_sdp_item(sys: LinearSystem, policy: SdpPolicy | str = SdpPolicy.AUTO) -> SdpPlan:
    """Whether the ``lmi`` item runs on ``sys`` under ``policy`` (module docstring).

    Parameters
    ----------
    sys : LinearSystem
    policy : SdpPolicy or {"auto", "always", "never"}

    Returns
    -------
    SdpPlan

    Raises
    ------
    ModelError
        For an unknown policy.
    """
    policy = sdp_policy(policy)
    estimate = detectability_lmi_cost(sys.n, sys.p, discrete=sys.discrete)
    others = other_items_flops(sys.n, sys.p)
    run = {SdpPolicy.ALWAYS: True, SdpPolicy.NEVER: False,
           SdpPolicy.AUTO: estimate.flops <= SDP_SKIP_FACTOR * others}[policy]
    return SdpPlan(estimate, others, SDP_SKIP_FACTOR, policy, run)
