"""Likely causes of cross-check disagreements, found from the structure of the system.

A disagreement of definite verdicts is explained, where the numbers allow, by

* ``boundary``: an unobservable mode within :data:`BOUNDARY_FACTOR` stability margins of
  the imaginary axis (unit circle): tests with different margins decide it differently;
* ``rank_gap``: a weak rank gap ``sigma_r / sigma_(r+1) < Tolerances.gap_warn``;
* ``fragile``: a rank decided within a factor ``gap_warn`` of its threshold
  (``RankEvidence.fragile``), with the rank of the neighbouring decision;
* ``rounding``: exact and tolerance-based ranks that differ.  Data that went through
  floating-point arithmetic generically lose their exact structure, so the exact rank of
  the binary64 data exceeds the tolerance-based rank; the exact verdict is about the
  numbers as stored, the floating-point verdicts about every pair within rounding distance;
* ``weak_mode``: an observable but not strictly stable mode whose PBH ``sigma_min`` is at
  most ``rank_rtol * gap_warn`` (nearly unobservable; Hautus 1969);
* ``solver``: solver trouble in the LMI or Riccati attempts.

:meth:`Causes.text` lists the causes in the order that fits the floating-point or the
exact comparison, or says that none was found.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..filters.riccati import RiccatiError
from ..structure.observability import ObservabilityReport
from ..system import LinearSystem
from ..tolerances import Tolerances
from .items import boundary_distance, format_complex

__all__ = ["Causes", "likely_causes", "BOUNDARY_FACTOR"]

#: An unobservable eigenvalue within this many stability margins of the boundary is
#: named as the likely cause of a disagreement.
BOUNDARY_FACTOR = 100.0


@dataclass(frozen=True, eq=False)
class Causes:
    """Explanations found in the structure (keyed by kind), their numbers, and notes."""

    found: dict[str, str]
    numbers: dict[str, Any]
    evidence: list[str]

    _ORDER = {"float": ("boundary", "fragile", "rank_gap", "weak_mode", "solver"),
              "exact": ("rounding", "boundary", "fragile", "rank_gap")}

    def text(self, kind: str) -> str:
        parts = [self.found[k] for k in self._ORDER[kind] if k in self.found]
        return "; ".join(parts) or (
            "no structural cause found (no mode near the stability boundary, a clear rank gap, "
            "exact and tolerance-based ranks agree): possibly a defect; report this")


def likely_causes(sys: LinearSystem, rep: ObservabilityReport, ex: Any, certs: tuple[Any, ...],
                  ric_err: RiccatiError | None, tol: Tolerances) -> Causes:
    """The structural explanations available for a disagreement on ``sys``.

    Parameters
    ----------
    sys : LinearSystem
    rep : ObservabilityReport
        Rank evidence, modes and stability margin of ``sys``.
    ex : ExactObservability or None
        The exact rational structure, when it was computed.
    certs : tuple of DetectabilityCertificate
        The certificates whose solver attempts are searched for trouble.
    ric_err : RiccatiError or None
        The failure of the Riccati test, if any.
    tol : Tolerances

    Returns
    -------
    Causes
        ``found`` by kind (``boundary``, ``fragile``, ``rank_gap``, ``rounding``,
        ``weak_mode``, ``solver``), the numbers behind them, and PBH evidence worth a note.
    """
    found: dict[str, str] = {}
    evidence: list[str] = []
    m = rep.stability_margin
    where = "unit circle" if sys.discrete else "imaginary axis"
    dist = [(complex(z), boundary_distance(z, sys.discrete)) for z in rep.unobservable_eigenvalues]
    near = [(z, d) for z, d in dist if d <= BOUNDARY_FACTOR * max(m, np.finfo(float).tiny)]
    numbers: dict[str, Any] = {"stability_margin": m, "rank": rep.rank,
                               "unobservable_eigenvalues": [z for z, _ in dist]}
    if near:
        z, d = min(near, key=lambda t: t[1])
        rel = "within" if d <= m else f"{d / m:.3g} times"
        found["boundary"] = (f"boundary: the unobservable mode {format_complex(z)} lies {d:.3g} from the "
                             f"{where}, {rel} the stability margin {m:.3g}; tests with different "
                             "margins (or none) decide such a mode differently")
    ev = rep.rank_evidence
    if ev.weak:
        found["rank_gap"] = (f"weak rank gap: sigma_r / sigma_(r+1) = {ev.gap:.3g} < gap_warn "
                             f"{tol.gap_warn:g} at rank {rep.rank}: the rank depends on scaling "
                             "and on rank_rtol")
    if ev.fragile:
        numbers["deciding_ratio"] = ev.deciding_ratio
        numbers["alternative_rank"] = ev.alternative_rank
        found["fragile"] = ev.describe(rep.rank, tol.gap_warn)
    if ex is not None:
        numbers["exact_rank"] = ex.rank
        if ex.rank > rep.rank:
            numbers["largest_dropped"] = ev.largest_dropped
            numbers["rank_rtol"] = tol.rank_rtol
            found["rounding"] = (
                f"rounding removed exact structure: the binary64 data have exact rank "
                f"{ex.rank}{' (observable)' if ex.rank == rep.n else ''}, the tolerance-based "
                f"rank is {rep.rank} (largest dropped singular value {ev.largest_dropped:.3g} "
                f"<= rank_rtol {tol.rank_rtol:g}, relative); the exact verdict is about the "
                "numbers as stored, the floating-point verdicts about every pair that close")
        elif ex.rank < rep.rank:
            found["rounding"] = (
                f"the tolerance-based rank {rep.rank} exceeds the exact rank {ex.rank}: a "
                f"singular value that is exactly zero was kept (smallest kept "
                f"{ev.smallest_kept:.3g}, relative); the data are ill-conditioned: rescale or "
                "raise rank_rtol")
    # an observable eigenvalue that coincides with an unobservable one (to the sqrt(eps)
    # splitting of a defective eigenvalue) shares its PBH kernel: not evidence of weakness
    close = math.sqrt(np.finfo(float).eps) * max(ev.scale, 1.0)
    unobs = [complex(z) for z in rep.unobservable_eigenvalues]
    weak = [mo for mo in rep.modes if mo.observable and mo.stable is not True
            and mo.sigma_min <= tol.rank_rtol * tol.gap_warn
            and all(abs(mo.value - z) > close for z in unobs)]
    if weak:
        mo = min(weak, key=lambda x: x.sigma_min)
        found["weak_mode"] = (f"nearly unobservable mode: {format_complex(mo.value)} is observable but its "
                              f"PBH sigma_min is only {mo.sigma_min:.3g}, so the pair is close to "
                              "a non-detectable one")
        numbers["weak_mode_sigma_min"] = mo.sigma_min
    for mo in rep.modes:
        if not mo.observable and mo.sigma_min > tol.rank_rtol:
            evidence.append(f"PBH evidence: the unobservable mode {format_complex(mo.value)} has sigma_min "
                            f"{mo.sigma_min:.3g} > rank_rtol {tol.rank_rtol:g} at the computed "
                            "eigenvalue (defective eigenvalue or weak rank gap)")
    trouble = [a for c in certs for a in c.solver.attempts if a.startswith("lmi:")
               and not ("verified" in a or "INFEASIBLE:" in a)]
    if ric_err is not None and ric_err.kind in ("solver_failed", "not_verified"):
        trouble.append(f"Riccati: {ric_err.kind}")
    if trouble:
        found["solver"] = "solver inaccuracy: " + "; ".join(t[:160] for t in trouble)
    return Causes(found, numbers, evidence)
