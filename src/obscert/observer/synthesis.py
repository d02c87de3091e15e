"""``synthesize_observer``: observer gains whose properties are verified, not assumed.

Objectives (the gain ``L`` of ``x_hat' = A x_hat + L (y - C x_hat)``):

* ``"decay"``: every eigenvalue of ``A - L C`` in ``Re < -a`` (continuous) or ``|z| < rho``
  (discrete), certified by a Lyapunov (Stein) inequality (:func:`obscert.verify.verify_lyapunov`);
  ``maximize_decay`` bisects for the best rate, bounded by the unobservable eigenvalues
  (no gain moves them: they are eigenvalues of every ``A - L C``).
* ``"region"``: every eigenvalue in an LMI region (:mod:`obscert.lmi.regions`), certified by
  the Chilali-Gahinet inequality (:func:`obscert.observer.region_check.verify_region`).
* ``"h2"`` / ``"hinf"``: delegated to :mod:`obscert.lmi.h2` / :mod:`obscert.lmi.hinf_observer`; the
  H2 cost is recomputed by :func:`obscert.filters.h2_norm.h2_norm_observer`, gamma confirmed by
  :func:`obscert.filters.hinf.verify_gamma`.

``vertices=[sys_1, ..., sys_k]`` asks for ONE gain with ONE common ``P`` valid at every
vertex (decay and region).  LMIs are solved on balanced data (one common power-of-two
diagonal scaling from the elementwise maximum of the vertices, :func:`obscert.structure.
balance_pair`) and, in continuous time, a power-of-two time scale; the result is mapped
back exactly and verified on the original data of every vertex.

Verdicts (:mod:`obscert.observer.verdict_rules`, the rules of a certificate):
``"designed"`` (verified, and the radius proven for the gain above ``data_rtol``),
``"not_detectable"`` (the pair, or a vertex, is not detectable within the data's precision:
the certificate of :func:`obscert.certify_detectability` with its witness),
``"infeasible"`` (a verified obstruction: an unobservable mode outside the region, or a
checked Farkas certificate of the common-P LMI for a vertex subset), ``"inconclusive"``
(the gain's bracket straddles ``data_rtol``, or the objective was not reached; one reason).

Every designed observer also reports the robustness radius proven for its gain:
``design.distance`` (:func:`obscert.observer.design_radius.design_distance`), whose
``lower`` is that radius and ``upper`` the verified witness bound of the nominal pair, and
``design.data_rtol`` (from ``tol``), the data precision an export compares it with.

Module layout.  This module validates the request and dispatches it.  The result type is
in :mod:`obscert.observer.design`, the decay and region designs (one LMI run on balanced
data) in :mod:`obscert.observer.lmi_design`, the H2 and H-infinity designs in
:mod:`obscert.observer.h2_hinf`.  :class:`DesignVerdict`, :class:`ObserverDesign`,
:data:`DESIGN_FORMAT` and :data:`DESIGN_VERSION` are re-exported here, so
``from obscert.observer import ObserverDesign`` keeps working.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..arrays import frozen
from ..entry import entry_point
from ..errors import ModelError
from ..system import LinearSystem
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from .design import (  # re-exported: the names importable from here before the split
    DESIGN_FORMAT,
    DESIGN_VERSION,
    DesignVerdict,
    ObserverDesign,
)
from .h2_hinf import h2_design, hinf_design
from .lmi_design import lmi_design
from .verdict_rules import settle_verdict

if TYPE_CHECKING:  # obscert.lmi loads cvxpy: imported where needed, so `import obscert` stays light
    from ..lmi.regions import Region
    from ..lmi.solver import ClarabelSettings

__all__ = ["DesignVerdict", "ObserverDesign", "synthesize_observer", "OBJECTIVES",
           "OBJECTIVE_KEYWORDS",
           "DESIGN_FORMAT", "DESIGN_VERSION"]

OBJECTIVES = ("decay", "region", "h2", "hinf")


# --------------------------------------------------------------------------- validation
def _vertex_systems(sys: LinearSystem, vertices: Any) -> tuple[LinearSystem, ...]:
    if not isinstance(sys, LinearSystem):
        raise TypeError(f"synthesize_observer expects a LinearSystem, found {type(sys).__name__}")
    if vertices is None:
        return (sys,)
    if isinstance(vertices, LinearSystem) or not hasattr(vertices, "__iter__"):
        raise ModelError("vertices must be a sequence of LinearSystem")
    out = tuple(vertices)
    if not out:
        raise ModelError("vertices must list at least one system")
    for i, v in enumerate(out):
        if not isinstance(v, LinearSystem):
            raise ModelError(f"vertices[{i}] must be a LinearSystem, found {type(v).__name__}")
        if (v.n, v.p) != (sys.n, sys.p):
            raise ModelError(f"vertices[{i}] has n={v.n}, p={v.p}; every vertex must match the "
                             f"system's n={sys.n}, p={sys.p}")
        if v.dt != sys.dt:
            raise ModelError(f"vertices[{i}] has dt={v.dt!r}; every vertex must share the "
                             f"system's time domain dt={sys.dt!r}")
    if sys.fingerprint() not in {v.fingerprint() for v in out}:
        raise ModelError("sys must be one of the vertices (the nominal one): pass "
                         "vertices=[sys, ...]")
    return out


def _positive(name: str, value: Any) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ModelError(f"{name} must be a positive number, found {value!r}")
    out = float(value)
    if not (math.isfinite(out) and out > 0.0):
        raise ModelError(f"{name} must be a positive finite number, found {value!r}")
    return out


OBJECTIVE_KEYWORDS: dict[str, frozenset[str]] = {
    "decay": frozenset({"decay_rate", "vertices", "max_gain_norm", "maximize_decay"}),
    "region": frozenset({"region", "vertices", "max_gain_norm"}),
    "h2": frozenset({"Q", "R", "G", "N", "weight"}),
    "hinf": frozenset({"G", "E"}),
}
"""The optional keywords of :func:`synthesize_observer` that each objective uses; any
other one given (not None, not False) is an error."""


def _reject_unused(objective: str, **given: Any) -> None:
    bad = [k for k, v in given.items()
           if v is not None and v is not False and k not in OBJECTIVE_KEYWORDS[objective]]
    if bad:
        raise ModelError(f"objective {objective!r} does not use {', '.join(bad)}")


# --------------------------------------------------------------------------- dispatcher
@entry_point(model_lists=("vertices",))
def synthesize_observer(
    sys: LinearSystem,
    objective: str = "decay",
    *,
    decay_rate: float | None = None,
    region: Region | None = None,
    Q: ArrayLike | None = None,
    R: ArrayLike | None = None,
    G: ArrayLike | None = None,
    N: ArrayLike | None = None,
    weight: ArrayLike | None = None,
    E: ArrayLike | None = None,
    vertices: Sequence[LinearSystem] | None = None,
    max_gain_norm: float | None = None,
    maximize_decay: bool = False,
    settings: ClarabelSettings | None = None,
    tol: Tolerances | None = None,
    blas_threads: int | None = None,
) -> ObserverDesign:
    """Design an observer gain ``L`` and verify it on the original data.

    Parameters
    ----------
    sys : LinearSystem
        The system (with ``vertices``: the nominal one, which must be among them).
    objective : {"decay", "region", "h2", "hinf"}
    decay_rate : float, optional
        ``"decay"``: continuous ``a >= 0`` (default 0), discrete ``0 < rho <= 1`` (default 1).
        With ``maximize_decay`` the least rate accepted.
    region : Region
        ``"region"``: the LMI region; it must lie in the stability region of the time
        domain (:meth:`Region.stable`), e.g. intersect with ``half_plane(0)`` or use a disk
        inside the unit circle.
    Q, R, G, N, weight
        ``"h2"``: noise covariances ``Q`` (process), ``R`` (measurement), input ``G``
        (default, as in :func:`obscert.kalman_filter`: ``sys.B`` when ``Q`` is ``m x m``,
        the identity when ``Q`` is ``n x n``), cross covariance ``N``, cost weight ``W``.
    E : array_like
        ``"hinf"``: performance output ``z = E e`` (default the identity).  The disturbance
        is ``d = [w; v]``: ``B_w = [G, 0]``, ``D_w = [0, I]`` (process noise through ``G``,
        default ``sys.B``, or the identity without inputs, and noise on every measurement).
    vertices : sequence of LinearSystem, optional
        One gain and one common ``P`` for all (``"decay"``, ``"region"``).
    max_gain_norm : float, optional
        ``||L||_2 <= max_gain_norm`` (``"decay"``, ``"region"``), by a sufficient LMI
        (:mod:`obscert.lmi.observer_problem`); verified afterwards with a rigorous norm bound.
    maximize_decay : bool
        ``"decay"``: bisect for the largest certified rate, up to the supremum set by the
        unobservable modes (``verification["decay_supremum"]``; ``None`` for an observable
        pair, where the search is capped at ``8 ||A||`` after balancing and in practice
        ends where the solver can no longer certify the required large gains).
    settings : ClarabelSettings, optional
    tol : Tolerances, optional
        Rank and stability thresholds of the structural analysis (``"decay"`` and
        ``"region"``: unobservable modes, witnesses, the bound of ``maximize_decay``), and
        the data precision ``data_rtol`` stored with the design (``design.data_rtol``).
    blas_threads : int, optional
        BLAS threads for this call (default: ``OBSCERT_BLAS_THREADS``, else 1; ignored
        inside another obscert call; :mod:`obscert.entry`).

    Returns
    -------
    ObserverDesign
        ``distance`` (designed only): the proven bracket ``[radius of this gain, witness
        bound]`` of the relative distance of the nominal pair to non-detectability.
        Solver trouble is a result (``"inconclusive"``), never an exception.

    Raises
    ------
    ModelError
        For bad input: unknown objective, arguments the objective does not use,
        incompatible vertices, a region outside the stability region, bad rates.
    TypeError
        When ``sys`` is not a :class:`LinearSystem`.

    Examples
    --------
    >>> import obscert as oc
    >>> from obscert.observer import synthesize_observer
    >>> from obscert.lmi.regions import half_plane, sector
    >>> sys = oc.LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[1.0, 0.0]])
    >>> des = synthesize_observer(sys, "region", region=half_plane(1.0) & sector(0.5))
    >>> des.verdict, des.verify()
    (<DesignVerdict.DESIGNED: 'designed'>, True)
    """
    from ..lmi.regions import Region

    t0 = time.perf_counter()
    if objective not in OBJECTIVES:
        raise ModelError(f"objective must be one of {OBJECTIVES}, found {objective!r}")
    systems = _vertex_systems(sys, vertices)
    if tol is not None and not isinstance(tol, Tolerances):
        raise ModelError(f"tol must be a Tolerances, found {type(tol).__name__}")
    bound = _positive("max_gain_norm", max_gain_norm)
    if not isinstance(maximize_decay, bool):
        raise ModelError(f"maximize_decay must be True or False, found {maximize_decay!r}")
    _reject_unused(objective, decay_rate=decay_rate, region=region, Q=Q, R=R, G=G, N=N,
                   weight=weight, E=E, max_gain_norm=bound, maximize_decay=maximize_decay)
    if objective in ("decay", "region"):
        if objective == "region" and not isinstance(region, Region):
            raise ModelError("objective 'region' needs region=Region (see obscert.lmi.regions)")
        design = lmi_design(systems, objective, decay_rate=decay_rate, region=region,
                            maximize=maximize_decay, max_gain_norm=bound, settings=settings, tol=tol)
    else:
        if len(systems) > 1:
            raise ModelError(f"objective {objective!r} does not support vertices (one common "
                             "gain over several systems is available for 'decay' and 'region')")
        if objective == "h2":
            design = h2_design(sys, Q=Q, R=R, G=G, N=N, weight=weight, settings=settings)
        else:
            design = hinf_design(sys, G=G, E=E, settings=settings)
    _attach_distance(design, tol)
    if objective == "decay" and len(systems) == 1 and bound is None and not maximize_decay:
        design = _more_robust_decay(design, tol)
    undecided = not design.designed or design.distance is None or \
        not design.distance.lower > (tol or DEFAULT_TOLERANCES).data_rtol
    hint = _h2_hint(sys, Q, R, G, N, tol) if objective == "h2" and (
        undecided or _slow_mode(design)) else ""
    design = settle_verdict(design, tol or DEFAULT_TOLERANCES, hint)
    if hint and design.designed:  # the same cause as kalman_filter names, as a note
        design.verification["kalman_filter"] = hint
    object.__setattr__(design, "seconds", time.perf_counter() - t0)
    return design


SLOW_MODE_RTOL = 1e-4
"""An H2 gain whose slowest closed-loop eigenvalue lies within this fraction of the largest
modulus of the boundary is checked against the existence conditions of the Kalman filter
(a boundary mode the noise does not excite is left nearly undamped by the H2 optimum)."""


def _slow_mode(design: ObserverDesign) -> bool:
    eigs = design.closed_loop_eigenvalues
    if eigs is None or not np.size(eigs):
        return False
    z = np.asarray(eigs).ravel()
    size = float(np.max(np.abs(z)))
    depth = 1.0 - np.abs(z) if design.system.discrete else -z.real
    return bool(size > 0 and float(np.min(depth)) < SLOW_MODE_RTOL * max(size, 1.0 if
                                                                        design.system.discrete else 0.0))


def _more_robust_decay(design: ObserverDesign, tol: Tolerances | None) -> ObserverDesign:
    """A designed decay gain whose proven radius is not above ``data_rtol``: the verified
    alternatives of :func:`obscert.observer.shifted_decay.verified_decay_candidates` (the
    robust certificate's gain last), the first whose radius is above it replacing it."""
    from .shifted_decay import verified_decay_candidates

    data_rtol = (tol or DEFAULT_TOLERANCES).data_rtol
    if not design.designed or design.distance is None or design.distance.lower > data_rtol \
            or design.bound is None:
        return design
    for P, L, chk, label in verified_decay_candidates(design.system, float(design.bound), tol):
        alt = dataclasses.replace(
            design, L=frozen(L), P=frozen(P), distance=None, robust=None,
            closed_loop_eigenvalues=frozen(np.linalg.eigvals(design.system.A - L @ design.system.C)),
            verification={**design.verification, **chk.to_dict(),
                          "candidate": f"{label} (a larger robustness radius)"})
        _attach_distance(alt, tol)
        if alt.distance is not None and alt.distance.lower > data_rtol:
            return alt
    return design


def _h2_hint(sys: LinearSystem, Q: Any, R: Any, G: Any, N: Any, tol: Tolerances | None) -> str:
    """The cause :func:`obscert.kalman_filter` would name for this noise, if any (the same
    words: a mode on the stability boundary that the noise does not excite)."""
    from ..filters.kalman_data import boundary_obstruction

    try:
        err = boundary_obstruction(sys, Q, R, G, N, tol)
    except ModelError:
        return ""
    return "" if err is None else str(err)


def _attach_distance(design: ObserverDesign, tol: Tolerances | None) -> None:
    """Fill in ``distance``, ``robust``, ``vertex_robust`` and ``data_rtol`` of a fresh
    design (in place: the object is not yet shared)."""
    from .design_radius import design_distance

    object.__setattr__(design, "data_rtol", (tol or DEFAULT_TOLERANCES).data_rtol)
    if not design.designed or design.L is None:
        return
    try:
        bracket, evidence = design_distance(design.system, design.L, design.P,
                                            design.systems[1:])
    except ModelError:  # a gain that cannot be scaled exactly: no radius is proven
        return
    object.__setattr__(design, "distance", bracket)
    object.__setattr__(design, "robust", evidence[0])
    object.__setattr__(design, "vertex_robust", evidence[1:])
