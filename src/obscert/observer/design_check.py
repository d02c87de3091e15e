"""Independent verification of observer designs, without any solver.

Decay designs are checked by :func:`obscert.verify.verify_lyapunov` at every vertex, region
designs by the Chilali-Gahinet inequality (IEEE TAC 41(3), 1996, Theorem 2.2, observer form)

    R_j = -[L_j (x) P + M_j (x) (P F) + M_j' (x) (F' P)] > 0,      F = A - L C,

in :func:`obscert.observer.region_check.verify_region` (rigorous-float or exact).  In both cases the
computed eigenvalues of ``A - L C`` must lie in the region up to
:data:`~obscert.observer.region_check.EIGENVALUE_CONSISTENCY_RTOL` (a consistency check, not a proof).
H2 designs: ``P`` certifies stability and the cost recomputed by
:func:`obscert.filters.h2_norm.h2_norm_observer` agrees with the stored bound within
:data:`H2_BOUND_RTOL`; H-infinity designs: ``gamma`` is proven by the bounded-real certificate ``P``
(:func:`obscert.observer.gamma_certificate.verify_gamma_certificate`).

Evidence against a design: an unobservable mode ``A v = lambda v``, ``C v = 0`` outside the
region (:func:`find_obstruction`) is an eigenvalue of ``A - L C`` for every ``L``
(Hautus 1969), checked by :func:`obscert.verify.verify_witness` as a backward error; for a
vertex set, the Farkas certificate of the common-P LMI (:func:`obscert.lmi.observer_problem.
check_dual`).  :func:`check_design` re-checks a whole :class:`obscert.observer.ObserverDesign`.

Module layout.  The region residuals and :func:`verify_region` live in
:mod:`obscert.observer.region_check`; :class:`RegionCheck`, :func:`region_residual`,
:func:`region_residual_exact`, :func:`verify_region`, :func:`eigenvalue_depth` and
:data:`EIGENVALUE_CONSISTENCY_RTOL` are re-exported here, so
``from obscert.observer.design_check import verify_region`` keeps working.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen, matrix_from_json, matrix_to_json
from ..errors import ModelError
from ..lmi.regions import Region, decay_region
from ..system import LinearSystem
from ..tolerances import Tolerances
from ..verify import verify_lyapunov
from ..verify.inputs import Verification, verification_mode
from ..verify.norms import norm2_upper
from .region_check import (  # re-exported: the names importable from here before the split
    EIGENVALUE_CONSISTENCY_RTOL,
    Array,
    RegionCheck,
    eigenvalue_depth,
    region_residual,
    region_residual_exact,
    verify_region,
)

__all__ = ["RegionCheck", "region_residual", "region_residual_exact", "verify_region",
           "eigenvalue_depth", "InfeasibilityWitness", "find_obstruction", "DesignCheck",
           "check_design_data", "check_design", "EIGENVALUE_CONSISTENCY_RTOL", "H2_BOUND_RTOL"]

SCALE_FLOOR = 1e-300
"""Floor of the scale of a relative test, so that a zero bound is compared with zero."""


# --------------------------------------------------------------------------- infeasibility
@dataclass(frozen=True, eq=False)
class InfeasibilityWitness:
    """An unobservable mode outside the region: ``A v = lambda v``, ``C v = 0`` (vertex).

    ``backward_error`` bounds the relative real perturbation of ``(A, C)`` that makes the
    pair exactly have this mode (:func:`obscert.verify.verify_witness`); ``depth`` is the
    region depth of ``lambda`` (negative: outside).
    """

    vertex: int
    eigenvalue: complex
    vector: NDArray[np.complex128]
    backward_error: float
    depth: float

    def to_dict(self) -> dict[str, Any]:
        z = complex(self.eigenvalue)
        return {"vertex": self.vertex, "eigenvalue": [z.real.hex(), z.imag.hex()],
                "vector": matrix_to_json(self.vector), "backward_error": self.backward_error,
                "depth": self.depth}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> InfeasibilityWitness:
        re, im = d["eigenvalue"]
        return cls(int(d["vertex"]), complex(float.fromhex(re), float.fromhex(im)),
                   frozen(np.asarray(matrix_from_json(d["vector"]), dtype=complex)),
                   float(d["backward_error"]), float(d["depth"]))


def find_obstruction(systems: tuple[LinearSystem, ...], reports: Sequence[Any], region: Region,
                     tol: Tolerances) -> tuple[InfeasibilityWitness | None, list[str]]:
    """A verified unobservable mode outside ``region``, and notes on modes near its edge.

    ``reports`` are the :class:`~obscert.structure.ObservabilityReport` s of ``systems``.
    A mode deeper outside than the report's stability margin is checked by
    :func:`obscert.verify.verify_witness` and accepted when its real backward error is at
    most ``tol.rank_rtol`` (the level the rank decision treats as zero).
    """
    from ..verify import verify_witness

    near: list[str] = []
    for i, (s, rep) in enumerate(zip(systems, reports)):
        for m in rep.modes:
            if m.observable:
                continue
            depth = region.depth(m.value)
            if depth < -rep.stability_margin:
                chk = verify_witness(s.A, s.C, m.value, m.vector, dt=None, tolerances=tol)
                if chk.real_backward_error <= tol.rank_rtol:
                    return InfeasibilityWitness(i, complex(m.value), frozen(m.vector),
                                                chk.real_backward_error, depth), near
                near.append(f"vertex {i}: unobservable mode {m.value:.6g} lies outside the region "
                            f"but its witness has backward error {chk.real_backward_error:.2e}")
            elif depth <= rep.stability_margin:
                near.append(f"vertex {i}: unobservable mode {m.value:.6g} lies within the stability "
                            f"margin {rep.stability_margin:.2e} of the region's boundary")
    return None, near


# --------------------------------------------------------------------------- designs
@dataclass(frozen=True, eq=False)
class DesignCheck:
    """Outcome of :func:`check_design_data` / :func:`check_design`.

    Attributes
    ----------
    ok : bool
    mode : str
    vertices : tuple of dict
        Per vertex: the proven bounds (``p_lower_bound``, ``residual_lower_bound``,
        ``margin``) and ``eigenvalue_depth``.
    gain_norm_upper : float or None
        Rigorous upper bound of ``||L||_2`` (when a gain bound was asked for).
    reason : str
        Empty when ``ok``.
    """

    ok: bool
    mode: str
    vertices: tuple[dict, ...]
    gain_norm_upper: float | None
    reason: str

    def __bool__(self) -> bool:
        return self.ok

    def to_dict(self) -> dict:
        return {"mode": self.mode, "ok": self.ok, "vertices": list(self.vertices),
                "gain_norm_upper": self.gain_norm_upper, "reason": self.reason}


def _decay_check(sys: LinearSystem, P: Array, L: Array, rate: float,
                 mode: Verification | str) -> tuple[bool, dict, str]:
    chk = verify_lyapunov(sys.A, sys.C, P, L, decay_rate=rate, dt=sys.dt, mode=mode)
    depth, _ = eigenvalue_depth(sys.A, sys.C, L, decay_region(rate, sys.discrete))
    ok, reason = chk.ok, chk.reason
    scale = max(1.0, float(np.linalg.norm(sys.A - L @ sys.C, 2)))
    if ok and not depth > -EIGENVALUE_CONSISTENCY_RTOL * scale:
        ok, reason = False, (f"inconsistent: the Lyapunov inequality holds but a computed "
                             f"eigenvalue lies outside the region (depth {depth:.3e}); report this")
    info = {"p_lower_bound": chk.p_lower_bound, "residual_lower_bound": chk.residual_lower_bound,
            "margin": chk.margin, "eigenvalue_depth": depth}
    return ok, info, reason


def check_design_data(
    systems: tuple[LinearSystem, ...],
    objective: str,
    P: ArrayLike,
    L: ArrayLike,
    *,
    rate: float | None = None,
    region: Region | None = None,
    max_gain_norm: float | None = None,
    mode: Verification | str = Verification.RIGOROUS_FLOAT,
) -> DesignCheck:
    """Verify a decay or region design ``(P, L)`` at every system, and the gain bound.

    ``"decay"``: :func:`obscert.verify.verify_lyapunov` at ``rate`` (``a`` or ``rho``);
    ``"region"``: :func:`verify_region`.  With ``max_gain_norm``, ``||L||_2`` is bounded
    above rigorously (:func:`obscert.verify.norms.norm2_upper`).
    """
    if objective not in ("decay", "region"):
        raise ModelError(f"check_design_data handles 'decay' and 'region', found {objective!r}")
    P_ = np.asarray(P, dtype=float)
    L_ = np.asarray(L, dtype=float)
    infos, problems, ok = [], [], True
    for i, sys in enumerate(systems):
        if objective == "decay":
            if rate is None:
                raise ModelError("a decay design needs its rate")
            good, info, why = _decay_check(sys, P_, L_, rate, mode)
        else:
            if region is None:
                raise ModelError("a region design needs its region")
            chk = verify_region(sys.A, sys.C, P_, L_, region, mode=mode)
            good, why = chk.ok, chk.reason
            info = {"p_lower_bound": chk.p_lower_bound, "residual_lower_bound": chk.residual_lower_bound,
                    "margin": chk.margin, "eigenvalue_depth": chk.eigenvalue_depth}
        infos.append(info)
        if not good:
            ok = False
            problems.append(f"vertex {i}: {why}" if len(systems) > 1 else why)
    gnorm = None
    if max_gain_norm is not None:
        gnorm = norm2_upper(L_)
        if not gnorm <= max_gain_norm:
            ok = False
            problems.append(f"||L||_2 <= {gnorm:.6g} (rigorous upper bound) does not prove the "
                            f"requested bound {max_gain_norm:.6g}")
    return DesignCheck(ok, mode, tuple(infos), gnorm, "; ".join(problems))


#: Relative agreement required between a stored H2 cost and its recomputation.
H2_BOUND_RTOL = 1e-8


def check_design(design: Any, mode: Verification | str | None = None) -> DesignCheck:
    """Re-check an :class:`obscert.observer.ObserverDesign` without any solver.

    ``"designed"``: decay/region certificates at every vertex (:func:`check_design_data`);
    ``"h2"``: ``P`` certifies stability (:func:`obscert.verify.verify_lyapunov`) and the
    cost recomputed by :func:`obscert.filters.h2_norm.h2_norm_observer` agrees with ``bound`` within
    :data:`H2_BOUND_RTOL`; ``"hinf"``: ``gamma`` proven by the bounded-real certificate ``P``
    (:func:`obscert.observer.gamma_certificate.verify_gamma_certificate`, rigorous float).
    ``"infeasible"``: the witness (backward error at most ``rank_rtol``, eigenvalue outside
    the region) or the Farkas check of the breaking vertex subset.  ``"inconclusive"``: not ok.
    """
    mode_ = verification_mode(mode or design.verification.get("mode", Verification.RIGOROUS_FLOAT))
    verdict = str(design.verdict)
    if verdict == "inconclusive":
        return DesignCheck(False, mode_, (), None, "an inconclusive design has no evidence to check")
    if verdict == "infeasible":
        return _check_infeasible(design, mode_)
    if verdict == "not_detectable":
        return _check_not_detectable(design, mode_)
    if design.L is None or design.P is None:
        return DesignCheck(False, mode_, (), None, "the design has no gain or no P")
    if design.objective in ("decay", "region"):
        out = check_design_data(design.systems, design.objective, design.P, design.L,
                                rate=design.bound, region=design.region,
                                max_gain_norm=design.max_gain_norm, mode=mode_)
    elif design.objective == "h2":
        out = _check_h2(design, mode_)
    else:
        out = _check_hinf(design, mode_)
    return _with_radius(design, out)


def _with_radius(design: Any, out: DesignCheck) -> DesignCheck:
    """``out`` and the re-check of the design's robustness radius (``design.robust``): the
    evidence must be about the design's gain and prove at least ``distance.lower``."""
    ev = getattr(design, "robust", None)
    if ev is None:
        return out
    from .design_radius import check_gain_evidence

    dist = getattr(design, "distance", None)
    ok, why = True, ""
    pairs = [(design.system, ev)] + list(zip(design.systems[1:], getattr(design, "vertex_robust", ())))
    for i, (sys, e) in enumerate(pairs):
        where = f"vertex {i}: " if len(pairs) > 1 else ""
        if e is None:
            ok, why = False, f"{where}no evidence of the radius"
            break
        try:
            good, what, radius = check_gain_evidence(e, sys, design.L)
        except ModelError as exc:
            good, what, radius = False, f"malformed evidence: {exc}", 0.0
        if good and dist is not None and not radius >= dist.lower:
            good, what = False, (f"proves a radius {radius:.3e} below the stored distance.lower "
                                 f"{dist.lower:.3e}")
        if not good:
            ok, why = False, where + what
            break
    if ok:
        return out
    reason = "; ".join(r for r in (out.reason, f"robustness radius: {why}") if r)
    return DesignCheck(False, out.mode, out.vertices, out.gain_norm_upper, reason)


def _check_h2(design: Any, mode: Verification) -> DesignCheck:
    from ..filters.h2_norm import h2_norm_observer

    sys = design.system
    chk = verify_lyapunov(sys.A, sys.C, design.P, design.L, dt=sys.dt, mode=mode)
    nz = design.noise
    cov = h2_norm_observer(sys.A, sys.C, design.L, nz["G"], nz["Q"], nz["R"], nz.get("N"),
                           sys.dt, nz.get("weight"))
    problems = [] if chk.ok else [f"stability certificate: {chk.reason}"]
    agree = cov.stable and design.bound is not None and \
        abs(cov.value - design.bound) <= H2_BOUND_RTOL * max(abs(design.bound), SCALE_FLOOR)
    if not agree:
        problems.append(f"recomputed H2 cost {cov.value:.12g} does not match the stored bound "
                        f"{design.bound!r}")
    info = {"p_lower_bound": chk.p_lower_bound, "residual_lower_bound": chk.residual_lower_bound,
            "margin": chk.margin, "h2_cost": cov.value, "lyapunov_residual": cov.residual}
    return DesignCheck(not problems, mode, (info,), None, "; ".join(problems))


def _check_hinf(design: Any, mode: Verification) -> DesignCheck:
    from .gamma_certificate import verify_gamma_certificate

    sys = design.system
    nz = design.noise
    chk = verify_lyapunov(sys.A, sys.C, design.P, design.L, dt=sys.dt, mode=mode)
    good, why = (False, "no level stored") if design.bound is None else verify_gamma_certificate(
        sys.A, sys.C, design.L, nz["B_w"], nz["D_w"], nz["E"], design.P, float(design.bound),
        discrete=sys.discrete)
    problems = [] if chk.ok else [f"stability certificate: {chk.reason}"]
    if not good:
        problems.append(f"gamma = {design.bound!r} is not proven an upper bound of the error "
                        f"system's H-infinity norm: {why}")
    info = {"p_lower_bound": chk.p_lower_bound, "residual_lower_bound": chk.residual_lower_bound,
            "margin": chk.margin, "gamma_confirmed": bool(good)}
    return DesignCheck(not problems, mode, (info,), None, "; ".join(problems))


def _check_not_detectable(design: Any, mode: Verification) -> DesignCheck:
    """The detectability certificate behind a ``"not_detectable"`` design: about one of the
    design's systems, itself ``"not_detectable"``, and re-verified."""
    cert = getattr(design, "detectability", None)
    if cert is None:
        return DesignCheck(False, mode, (), None, "no detectability certificate to check")
    fingerprints = [s.fingerprint() for s in design.systems]
    if cert.system.fingerprint() not in fingerprints:
        return DesignCheck(False, mode, (), None, "the detectability certificate is about "
                           "another system than the design's")
    if str(cert.verdict) != "not_detectable":
        return DesignCheck(False, mode, (), None, f"the detectability certificate says "
                           f"{cert.verdict}, not 'not_detectable'")
    ok = bool(cert.verify())
    return DesignCheck(ok, mode, ({"vertex": fingerprints.index(cert.system.fingerprint())},),
                       None, "" if ok else "the detectability certificate does not re-verify")


def _check_infeasible(design: Any, mode: Verification) -> DesignCheck:
    from ..tolerances import DEFAULT_TOLERANCES
    from ..verify import verify_witness

    w = design.witness
    if w is not None:
        sys = design.systems[w.vertex]
        chk = verify_witness(sys.A, sys.C, w.eigenvalue, w.vector, dt=None)
        depth = design.region.depth(w.eigenvalue) if design.region is not None else math.nan
        limit = float(design.verification.get("rank_rtol", DEFAULT_TOLERANCES.rank_rtol))
        ok = chk.real_backward_error <= limit and depth < 0.0
        why = "" if ok else (f"witness: backward error {chk.real_backward_error:.3e}, region "
                             f"depth {depth:.3e} (need <= {limit:g} and < 0)")
        return DesignCheck(ok, mode, ({"backward_error": chk.real_backward_error, "depth": depth},),
                           None, why)
    duals = design.details.get("duals") if isinstance(design.details, dict) else None
    if duals is None or design.breaking_vertices is None or design.region is None:
        return DesignCheck(False, mode, (), None, "no witness and no Farkas certificate to check")
    from ..lmi.observer_problem import common_scaling, region_parts
    from ..lmi.vertex_duals import check_dual

    sc = common_scaling([(s.A, s.C) for s in design.systems], design.system.discrete)
    pairs = [sc.pairs[i] for i in design.breaking_vertices]
    dual = check_dual(pairs, region_parts(design.region, sc.time_scale), 0.0, duals)
    return DesignCheck(dual.ok, mode, ({"residual_y": dual.residual_y, "residual_psd": dual.residual_psd},),
                       None, dual.reason)
