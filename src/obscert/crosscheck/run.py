"""Cross-checks: do the independent detectability tests of obscert agree on one system?

Side by side, on the same ``(A, C)``:

* ``default``, the headline: :func:`obscert.certify_detectability` as a user calls it, a
  verdict about every pair within ``data_rtol`` of the balanced data.  Every other item
  answers a question about the binary64 numbers as given (or is a numeric comparison) and
  says how it stands to the headline (:class:`Relation`): it agrees, answers another
  question (``detectable`` as stored beside ``not_detectable`` at ``data_rtol`` is both
  true: a pair that close is not detectable), or contradicts it (a stored
  ``not_detectable`` beside a default ``detectable``, which covers the stored pair);
* ``lmi``: :func:`obscert.certify_detectability` with ``method="lmi"`` (LMI on balanced
  data, verified; a refutation is a verified witness).  It runs when its size-based cost
  estimate is at most ``SDP_SKIP_FACTOR`` times that of the other items, or when asked
  (``sdp="always"``); otherwise the item is skipped with both estimates stated
  (:mod:`obscert.crosscheck.sdp_plan`, ``CheckItem.sdp``, relation ``NOT_RUN``);
* ``lyapunov``: the same with ``method="lyapunov"`` (Riccati on the observable part, one
  Lyapunov equation, verified);
* ``decomposition``, ``pbh``, ``riccati``: the Kalman decomposition and the spectrum of
  ``A22`` (seed paper eq. 8-11), the Popov-Belevitch-Hautus evidence per mode (Hautus 1969)
  and a stabilising solution of the filter Riccati equation with ``G = I``, ``Q = I``,
  ``R = I`` by default (Kucera 1972); built in :mod:`obscert.crosscheck.items`;
* ``exact``: the exact rational structure of the binary64 data
  (:func:`obscert.structure.exact.exact_observability`) for ``n <= EXACT_MAX_N``;
* ``h2_gain``, ``h2_bound`` (detectable systems): the H2-optimal observer of
  :func:`obscert.observer.synthesize_observer` against the Kalman filter for the same
  noise; both solve ``min trace X_L`` (Anderson & Moore, "Optimal Filtering", 1979, ch. 5),
  so the gains and ``trace X`` must agree (relative differences).

A mode that the staircase counts as observable while its PBH ``sigma_min`` is at most the
same threshold (``rank_rtol`` relative to the balanced data; ``Mode.pbh_conflict``) is a
disagreement of structure and PBH whatever the verdicts, listed with the rank, the modes,
their ``sigma_min`` and the threshold.

Definite verdicts that differ are a :class:`Disagreement`, listed with the numbers and a
likely cause found from the structure: an unobservable mode within ``BOUNDARY_FACTOR``
stability margins of the boundary, a weak rank gap (``Tolerances.gap_warn``), exact and
tolerance-based ranks that differ, an observable but not strictly stable mode whose PBH
``sigma_min`` is below ``rank_rtol * gap_warn`` (nearly unobservable), solver trouble.
An "inconclusive" that states its reason is a note, not a disagreement.

The exact verdict is a proof about the binary64 numbers as given; the floating-point
verdicts are about every pair within rounding distance.  Data that went through
floating-point arithmetic (a rotation, a product) generically lose their exact structure:
the exact rank is then larger than the tolerance-based rank, and an exact "detectable"
beside a floating-point "not_detectable" is the documented meaning of the two, not a
contradiction.  Such a difference is reported in ``CrossCheck.explained`` (and as a note)
with the ranks, the largest dropped singular value and the cause "rounding removed exact
structure"; it does not make the check inconsistent.  An exact verdict that contradicts
the floating-point ones without that explanation remains a disagreement.

A Riccati equation without a stabilising solution is ``"not_detectable"`` only beyond the
stability margin; within it the item is ``"inconclusive"`` (boundary), like the
decomposition and PBH items.

Module layout.  This module runs the tests and compares their answers; the certificate,
exact and H2 items, which call other obscert entry points, are built here too.  The result
types are in :mod:`obscert.crosscheck.result`, the decomposition, PBH and Riccati items in
:mod:`obscert.crosscheck.items`, the likely causes in :mod:`obscert.crosscheck.causes`.
:class:`CheckItem`, :class:`Disagreement`, :class:`CrossCheck` and :data:`BOUNDARY_FACTOR`
are re-exported here, so ``from obscert.crosscheck import CheckItem`` keeps working.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..certify.pipeline import EXACT_AUTO_MAX_N, certify_detectability
from ..entry import announce_phase, entry_point
from ..errors import ModelError
from ..filters.riccati import KalmanFilter
from ..structure.observability import observability
from ..system import LinearSystem
from ..tolerances import DEFAULT_TOLERANCES, Tolerances, fmt_bracket
from .causes import BOUNDARY_FACTOR, likely_causes
from .items import decomposition_item, format_complex, pbh_item, riccati_item
from .result import (  # re-exported: the names importable from here before the split
    CheckItem,
    CrossCheck,
    Disagreement,
    Question,
    Relation,
)
from .sdp_plan import SdpPlan, SdpPolicy, plan_sdp_item

__all__ = ["CheckItem", "Disagreement", "CrossCheck", "Question", "Relation", "cross_check",
           "EXACT_MAX_N",
           "H2_GAIN_RTOL", "H2_BOUND_RTOL", "BOUNDARY_FACTOR", "FLOAT_METHODS"]

#: Largest state dimension for which the exact rational structure is computed: that of
#: automatic exact certification.  Measured: the exact item costs 0.13 s on the planted
#: n = 100 benchmark system and 0.18 s on the exactly structured 100-state block model,
#: against about 20 s for the whole cross-check already at n = 60 (its two SDPs).
EXACT_MAX_N = EXACT_AUTO_MAX_N

#: Largest relative difference ``||L_h2 - L_kf||_F / max(||L_h2||_F, ||L_kf||_F)`` accepted.
#: The H2 cost is quadratic in ``L - L_opt``, so a cost accurate to ``eps`` fixes the gain
#: only to about ``sqrt(eps)`` relative to its conditioning.
H2_GAIN_RTOL = 1e-5

#: Largest relative difference of the H2 bound and ``trace(X_kalman)`` accepted.
H2_BOUND_RTOL = 1e-7

#: Items whose verdicts come from floating-point computations (compared with each other).
FLOAT_METHODS = ("lmi", "lyapunov", "decomposition", "pbh", "riccati")

_DEFINITE = ("detectable", "not_detectable")


# --------------------------------------------------------------------------- the tests
def _default_item(sys: LinearSystem, tol: Tolerances) -> CheckItem:
    """The ``default`` item: :func:`obscert.certify_detectability` as a user calls it, the
    verdict about every pair within ``data_rtol`` (the headline of the check)."""
    cert = certify_detectability(sys, tol=tol)
    b = cert.distance
    bracket = (f"relative distance to non-detectability in {fmt_bracket(b.lower, b.upper)}, "
               if b is not None else "")
    detail = f"{bracket}data_rtol = {tol.data_rtol:g} ({cert.verification})"
    if cert.verdict.value == "inconclusive":
        detail = cert.reason
    value = None if b is None else (b.upper if cert.verdict.value == "not_detectable" else b.lower)
    return CheckItem("default", cert.verdict.value, value, detail,
                     question=Question.DATA_PRECISION, relation=Relation.HEADLINE)


def _relate(item: CheckItem, headline: str | None) -> CheckItem:
    """The item's relation to the default verdict ``headline`` (see :class:`Relation`)."""
    if item.question is Question.DATA_PRECISION:
        return replace(item, relation=Relation.HEADLINE)
    if item.skipped:
        return replace(item, relation=Relation.NOT_RUN)
    if item.verdict not in _DEFINITE or headline not in _DEFINITE:
        other = item.verdict in _DEFINITE and headline == "inconclusive"
        return replace(item, relation=Relation.OTHER_QUESTION if other else Relation.NO_VERDICT)
    if item.verdict == headline:
        return replace(item, relation=Relation.AGREES)
    if headline == "detectable":
        # every pair within data_rtol is detectable, the stored one among them
        return replace(item, relation=Relation.CONTRADICTS)
    # not detectable at data_rtol, detectable as stored: both hold
    return replace(item, relation=Relation.OTHER_QUESTION)


def _certificate_item(name: str, sys: LinearSystem, method: str, tol: Tolerances
                      ) -> tuple[CheckItem, Any]:
    """The ``lmi`` or ``lyapunov`` item from :func:`obscert.certify_detectability`."""
    # the routes are compared on the binary64 numbers, as the exact item is
    cert = certify_detectability(sys, method=method, tol=tol, robust=False)
    v = cert.verdict.value
    route = f"route {cert.solver.method}"
    if v == "detectable":
        what = "rho" if sys.discrete else "a"
        detail = (f"certified {what} = {cert.decay_rate:.6g} ({cert.verification}, margin "
                  f"{cert.margins.get('margin', math.nan):.3g}, {route})")
        return CheckItem(name, v, cert.decay_rate, detail), cert
    w = cert.witness
    if v == "not_detectable" and w is not None:
        detail = (f"witness lambda = {format_complex(w.eigenvalue)}, backward error "
                  f"{w.backward_error:.3g}{', exact' if w.exact else ''} ({route})")
        val = abs(w.eigenvalue) if sys.discrete else w.eigenvalue.real
        return CheckItem(name, v, float(val), detail), cert
    return CheckItem(name, v, None, cert.reason), cert


def _sdp_item(sys: LinearSystem, plan: SdpPlan, tol: Tolerances) -> tuple[CheckItem, Any]:
    """The ``lmi`` item when ``plan`` runs it, else the skipped item stating the estimates."""
    if plan.run:
        item, cert = _certificate_item("lmi", sys, "lmi", tol)
        return replace(item, sdp=plan), cert
    detail = (f"not run (sdp='never'): {plan.describe()}" if plan.policy is SdpPolicy.NEVER
              else f"not run: {plan.describe()}; sdp='always' runs it")
    return CheckItem("lmi", None, None, detail, sdp=plan), None


def _exact_item(sys: LinearSystem) -> tuple[CheckItem, Any]:
    """The ``exact`` item: rank and stability of the exact rational structure."""
    from ..structure.exact import exact_observability

    ex = exact_observability(sys.A, sys.C, sys.dt)
    detail = (f"exact rank {ex.rank} of {ex.n} of the binary64 data; unobservable block "
              f"{'stable' if ex.stable else 'not stable'} "
              f"({'Schur-Cohn' if ex.discrete else 'Routh-Hurwitz'}, {ex.elapsed:.2g} s)")
    if ex.witness is not None:
        detail += f"; exact witness lambda = {ex.witness[0]}"
    return CheckItem("exact", ex.verdict, float(ex.rank), detail), ex


def _rel(a: Any, b: Any) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = max(float(np.linalg.norm(a)), float(np.linalg.norm(b)))
    return 0.0 if scale == 0.0 else float(np.linalg.norm(a - b)) / scale


def _h2_items(sys: LinearSystem, kf: KalmanFilter, Q: Any, R: Any, G: Any, N: Any,
              tol: Tolerances) -> tuple[list[CheckItem], list[Disagreement]]:
    """The ``h2_gain`` and ``h2_bound`` comparisons of the H2 observer with the filter ``kf``."""
    from ..observer.synthesis import synthesize_observer

    des = synthesize_observer(sys, "h2", Q=Q, R=R, G=G, N=N, tol=tol)
    if not des.designed:
        item = CheckItem("h2_gain", None, None, f"H2 design {des.verdict.value}: {des.reason}",
                         H2_GAIN_RTOL)
        failed = Disagreement("H2 observer design vs Kalman filter",
                              {"h2": des.verdict.value, "riccati": "detectable"},
                              "solver inaccuracy: the Riccati equation has a stabilising solution "
                              f"but the H2 design failed ({des.reason})")
        return [item], [failed]
    trace_x = float(np.trace(kf.X))
    dg, db = _rel(des.L, kf.L), _rel(des.bound, trace_x)
    items = [CheckItem("h2_gain", None, dg, "||L_h2 - L_kalman||_F / max(||L_h2||_F, "
                       "||L_kalman||_F)", H2_GAIN_RTOL),
             CheckItem("h2_bound", None, db, f"H2 bound {des.bound:.10g} vs trace X_kalman "
                       f"{trace_x:.10g}", H2_BOUND_RTOL)]
    dis: list[Disagreement] = []
    cond_x = float(np.linalg.cond(kf.X))
    for it in items:
        if it.value is not None and it.limit is not None and not it.value <= it.limit:
            dis.append(Disagreement(
                f"{it.name}: H2 observer vs Kalman filter",
                {it.name: it.value, "limit": it.limit, "cond_X": cond_x},
                f"solver inaccuracy: the H2 objective is flat near its optimum (cond(X) = "
                f"{cond_x:.3g}); {getattr(des.details, 'polish_note', '')}".rstrip("; ")))
    return items, dis


def _pbh_conflict(rep: Any, items: list[CheckItem], tol: Tolerances, cause: str
                  ) -> Disagreement | None:
    """Modes the staircase counts as observable but the PBH test finds unobservable.

    Both tests judge zero by the same threshold (``rank_rtol`` relative to the balanced
    data), so such a mode contradicts the rank: the staircase's rank says no unobservable
    mode at that eigenvalue, ``sigma_min([A - lambda I; C]) <= rank_rtol`` says a
    perturbation that small makes one (Hautus 1969).
    """
    bad = sorted((m for m in rep.modes if m.pbh_conflict), key=lambda m: m.sigma_min)
    if not bad:
        return None
    ev = rep.rank_evidence
    values: dict[str, Any] = {
        "rank": rep.rank,
        "pbh_unobservable_modes": [m.value for m in bad],
        "sigma_min": [m.sigma_min for m in bad],
        "threshold": tol.rank_rtol,
        "stable": [m.stable for m in bad],
        "fragile": ev.fragile, "deciding_ratio": ev.deciding_ratio,
        "alternative_rank": ev.alternative_rank,
        **{i.name: i.verdict for i in items if i.verdict is not None},
    }
    where = "unit circle" if rep.discrete else "imaginary axis"
    position = {True: "stable", False: "unstable", None: f"marginal: on the {where} within "
                f"the stability margin {rep.stability_margin:.3g}"}
    kinds = ", ".join(f"{format_complex(m.value)} ({position[m.stable]}, sigma_min "
                      f"{m.sigma_min:.3g} <= threshold {m.threshold:.3g})" for m in bad[:6])
    return Disagreement(
        f"structure vs PBH: the staircase rank {rep.rank} counts mode(s) {kinds} as "
        "observable, the PBH test finds them unobservable", values, cause)


# --------------------------------------------------------------------------- main entry
@entry_point()
def cross_check(sys: LinearSystem, *, Q: ArrayLike | None = None, R: ArrayLike | None = None,
                G: ArrayLike | None = None, N: ArrayLike | None = None,
                tol: Tolerances | None = None, h2: bool = True,
                sdp: SdpPolicy | str = "auto") -> CrossCheck:
    """Run the independent detectability tests on ``sys`` and compare their answers.

    Parameters
    ----------
    sys : LinearSystem
    Q, R, G, N : array_like, optional
        Noise model of the Riccati (and H2) test: process noise covariance ``Q`` (default
        identity), measurement noise covariance ``R`` (default identity), noise input ``G``
        (default identity, so that a stabilising solution exists iff the pair is
        detectable), cross covariance ``N`` (default none).
    tol : Tolerances, optional
        Rank and stability thresholds for every test.
    h2 : bool
        Compare the H2-optimal observer with the Kalman filter (detectable systems only).
    sdp : {"auto", "always", "never"} or SdpPolicy
        When the ``lmi`` item (an SDP) runs: ``"auto"`` (default) unless its size-based cost
        estimate exceeds ``SDP_SKIP_FACTOR`` (10) times that of the other items (about
        ``n >= 50``; :mod:`obscert.crosscheck.sdp_plan`), ``"always"``, or ``"never"``.  A
        skipped item has no verdict; ``item("lmi").sdp`` holds both estimates.

    Returns
    -------
    CrossCheck

    Raises
    ------
    ModelError
        For a non-LinearSystem, malformed noise matrices or an unknown ``sdp``.
    """
    t0 = time.perf_counter()
    if not isinstance(sys, LinearSystem):
        raise ModelError(f"cross_check expects a LinearSystem, found {type(sys).__name__}")
    tol = DEFAULT_TOLERANCES if tol is None else tol
    G_ = np.eye(sys.n) if G is None else G
    g = np.asarray(G_).shape[1] if np.ndim(G_) == 2 else sys.n
    Q_ = np.eye(g) if Q is None else Q
    R_ = np.eye(sys.p) if R is None else R

    plan = plan_sdp_item(sys, sdp)
    rep = observability(sys, tol)
    announce_phase("cross-check: the default certificate")
    default = _default_item(sys, tol)
    announce_phase("cross-check: lmi item" + ("" if plan.run else " (skipped by its estimate)"))
    lmi, lmi_cert = _sdp_item(sys, plan, tol)
    announce_phase("cross-check: Lyapunov certificate")
    lyap, lyap_cert = _certificate_item("lyapunov", sys, "lyapunov", tol)
    announce_phase("cross-check: Riccati filter")
    ric, kf, ric_err = riccati_item(sys, rep, Q_, R_, G_, N, tol)
    announce_phase("cross-check: Kalman decomposition")
    decomposition = decomposition_item(rep)
    announce_phase(f"cross-check: PBH test at {sys.n} eigenvalues")
    items = [lmi, lyap, decomposition, pbh_item(rep), ric]
    notes: list[str] = []
    ex = None
    if sys.n <= EXACT_MAX_N:
        announce_phase("cross-check: exact structure")
        ex_item, ex = _exact_item(sys)
        items.append(ex_item)
    else:
        notes.append(f"exact structure skipped: n = {sys.n} > {EXACT_MAX_N}")

    if lmi.skipped:
        notes.append(f"lmi: {lmi.detail}")
    certs = tuple(c for c in (lmi_cert, lyap_cert) if c is not None)
    causes = likely_causes(sys, rep, ex, certs, ric_err, tol)
    disagreements: list[Disagreement] = []
    floats = {i.name: i.verdict for i in items
              if i.name in FLOAT_METHODS and i.verdict in _DEFINITE}
    if len(set(floats.values())) > 1:
        disagreements.append(Disagreement(
            "the floating-point tests reach different verdicts",
            {**{i.name: i.verdict for i in items}, **causes.numbers}, causes.text("float")))
    conflict = _pbh_conflict(rep, items, tol, causes.text("float"))
    if conflict is not None:
        disagreements.append(conflict)
    explained: list[Disagreement] = []
    if ex is not None and floats and any(v != ex.verdict for v in floats.values()):
        values = {**{i.name: i.verdict for i in items}, **causes.numbers}
        # rounding removed exact structure: the exact rank is larger, so the exact block is
        # a part of the tolerance-based one; its "detectable" against a floating-point
        # "not_detectable" is the documented meaning of the two (docs/guide/verdicts.md)
        rounding = (ex.rank > rep.rank and ex.verdict == "detectable"
                    and all(v == "not_detectable" for v in floats.values()
                            if v != ex.verdict))
        if rounding:
            explained.append(Disagreement(
                "the exact structure of the binary64 data differs from the floating-point "
                "verdicts", values, causes.found["rounding"]))
        else:
            disagreements.append(Disagreement(
                "the exact structure of the binary64 data contradicts a floating-point verdict",
                values, causes.text("exact")))
    definite = any(i.verdict in _DEFINITE for i in items)
    for it in items:
        if it.verdict == "inconclusive":
            if it.detail:
                notes.append(f"{it.name}: inconclusive: {it.detail}")
            elif definite:
                disagreements.append(Disagreement(
                    f"{it.name} is inconclusive without a reason while other tests are definite",
                    {i.name: i.verdict for i in items}, causes.text("float")))
    notes.extend(causes.evidence)
    if rep.rank_evidence.fragile and rep.verdict in _DEFINITE:
        notes.append(f"decomposition: {causes.found['fragile']}")
    if "rounding" in causes.found and not any("exact" in d.what for d in disagreements):
        notes.append(causes.found["rounding"]
                     + (f"; exact verdict {ex.verdict}, floating-point verdicts "
                        f"{', '.join(sorted(set(floats.values())))}: explained, not an "
                        "inconsistency" if explained and ex is not None else ""))

    items = [default] + [_relate(it, default.verdict) for it in items]
    against = [it for it in items if it.relation is Relation.CONTRADICTS]
    if against:
        disagreements.append(Disagreement(
            f"the default verdict ({default.verdict}, every pair within data_rtol = "
            f"{tol.data_rtol:g}) is contradicted on the stored numbers by "
            f"{', '.join(it.name for it in against)}",
            {**{i.name: i.verdict for i in items}, **causes.numbers}, causes.text("float")))

    if h2 and "not_detectable" not in floats.values():
        if kf is None:
            notes.append("H2 comparison skipped: the Riccati test found no Kalman filter")
        else:
            announce_phase("cross-check: H2 observer against the Kalman filter")
            h2_items, h2_dis = _h2_items(sys, kf, Q_, R_, G_, N, tol)
            items += [replace(it, question=Question.COMPARISON) for it in h2_items]
            disagreements += h2_dis
    return CrossCheck(consistent=not disagreements, items=tuple(items),
                      disagreements=tuple(disagreements), notes=tuple(notes), system=sys,
                      seconds=time.perf_counter() - t0, explained=tuple(explained))
