"""Every numerical threshold of obscert, in one documented place.

Two decisions are kept strictly apart:

* **Rank** (is a singular value zero?): relative to the norm of the balanced data,
  ``sigma <= rank_rtol * max(||A||_2, ||C||_2)`` means zero.  Scale-invariant: multiplying
  ``A`` and ``C`` by a common factor or applying a diagonal state scaling (undone by the
  balancing step) does not change the decision.
* **Stability** (is an eigenvalue safely inside the stable region?): an eigenvalue whose
  distance to the boundary is below the stability margin gives ``"inconclusive"``.
  Continuous time: ``|Re(lambda)| <= max(stability_atol, stability_rtol * ||A||_2)``;
  discrete time: ``||lambda| - 1| <= max(stability_atol, stability_rtol)``.

Verification of certificates uses no tolerance from here: it derives a rigorous bound on
the rounding error of each evaluation (see :mod:`obscert.verify.lyapunov`) and demands a margin
above it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .errors import ModelError

__all__ = ["Tolerances", "DEFAULT_TOLERANCES"]


@dataclass(frozen=True)
class Tolerances:
    """Numerical thresholds.

    Parameters
    ----------
    rank_rtol
        Relative rank tolerance (see module docstring).  Default ``1e-9``: far above the
        ``~n * eps`` rounding level of the orthogonal staircase on balanced data, far below
        the smallest physical coupling of the INS models after balancing (``g / R ~ 1.5e-6``
        before balancing becomes O(1e-3) or larger after it).
    gap_warn
        A rank decision whose gap ``sigma_r / sigma_(r+1)`` is below this ratio is flagged
        as weak evidence in the report (``ObservabilityReport.rank_evidence.weak``); one
        whose deciding ratio (smallest kept singular value over the threshold, or the
        threshold over the largest dropped one) is below it is flagged as fragile
        (``rank_evidence.fragile``, with the rank of the neighbouring decision).
    stability_rtol
        Relative stability margin (fraction of ``||A||_2`` in continuous time; absolute
        distance to the unit circle in discrete time).
    stability_atol
        Absolute stability margin (1/time units in continuous time).
    """

    rank_rtol: float = 1e-9
    gap_warn: float = 1e3
    stability_rtol: float = 1e-8
    stability_atol: float = 0.0

    def __post_init__(self) -> None:
        for name in ("rank_rtol", "gap_warn", "stability_rtol", "stability_atol"):
            value = getattr(self, name)
            if not isinstance(value, (int, float, np.integer, np.floating)) or isinstance(
                    value, (bool, np.bool_)):
                raise ModelError(f"tolerance {name} must be a real number, found {value!r}")
            value = float(value)
            object.__setattr__(self, name, value)
            if not (value >= 0.0) or value == float("inf"):
                raise ModelError(f"tolerance {name} must be finite and >= 0, found {value!r}")
        if self.rank_rtol >= 1.0:
            raise ModelError(f"tolerance rank_rtol must be < 1, found {self.rank_rtol!r}")

    def stability_margin(self, norm_a: float, discrete: bool) -> float:
        """Absolute width of the inconclusive band around the stability boundary."""
        if discrete:
            return max(self.stability_atol, self.stability_rtol)
        return max(self.stability_atol, self.stability_rtol * norm_a)

    def with_(self, **changes: float) -> "Tolerances":
        """Return a copy with some thresholds changed."""
        return replace(self, **changes)


DEFAULT_TOLERANCES = Tolerances()
