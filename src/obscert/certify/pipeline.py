"""``certify_detectability`` as one pipeline: request, facts, bracket, decision, certificate.

A verdict stands only on verified evidence.  The stages hand typed values on, each once:
the validated :class:`~obscert.certify.decision.Request`, the structure
:class:`~obscert.certify.decision.Facts` (:func:`structure_facts`), on the robust route the
bracket of the one driver :func:`~obscert.distance.bracket.measure_bracket` with the
tolerances' :class:`~obscert.distance.bracket.BracketBudget`, the verdict and its evidence
(:class:`~obscert.certify.decision.Outcome`: :func:`~obscert.certify.decision.robust_verdict`,
or :func:`fast_verdict` for ``robust=False``), and the certificate (:func:`assemble`).

**Robust verdicts (default, ``robust=True``).**  The verdict is a statement about every
pair within the data's precision ``Tolerances.data_rtol`` of the balanced data (docs/guide/verdicts.md,
the rules), decided by the proven bracket ``lower <= d <= upper`` of the relative
distance to non-detectability (:mod:`obscert.distance.bracket`):

* "detectable" when a verified robust certificate (bounded-real inequality, or the global
  covering bound) proves ``lower > data_rtol`` (the evidence is ``cert.robust``).
  ``cert.P``/``cert.L`` are a Lyapunov certificate verified by
  :func:`obscert.verify.verify_lyapunov` (so ``decay_rate`` and ``margins`` keep their
  meaning): the structural candidate below, else the robust ``(P, L)`` mapped to the
  original coordinates (the structural one comes first because it is continuous in the
  data; the gamma-iteration's choice of candidate is not);
* "not_detectable" when a verified witness perturbation proves ``upper <= data_rtol``
  (marginal modes, ``lambda = 0`` or ``1`` up to rounding, are not detectable within the
  data's precision), or when the exact procedure proves it for the numbers given (an exact
  rational witness);
* "inconclusive" only when ``lower <= data_rtol < upper``; the reason gives the bracket and
  the ``data_rtol`` that would decide it.

At a requested rate ``a > 0`` (continuous) or ``rho < 1`` (discrete) the bracket is that of
the shifted pair ``(A + a I, C)`` resp. ``(A / rho, C)``: its distance to non-detectability
is the distance of ``(A, C)`` to the nearest pair for which no gain achieves the rate.  The
exact procedure's facts (``cert.exact``, ``notes``) are shown beside the robust verdict.
No LMI runs unless ``method="lmi"`` (then it supplies the Lyapunov ``(P, L)`` only).

**Fast verdicts about the binary64 numbers (``robust=False``).**
Decision procedure (docs/guide/verdicts.md, the rules before data precision):

1. Structure (:func:`obscert.structure.observability`): rank, unobservable spectrum, and a
   tolerance-based structural verdict.  This only chooses what to try.
2. Not detectable at the requested rate (an unobservable mode with ``Re lambda >= -a`` in
   continuous time, ``|lambda| >= rho`` in discrete time): build the witness from that
   mode and verify it (:func:`obscert.verify.verify_witness`; accepted when its backward
   error is below ``Tolerances.rank_rtol``, the same relative size the rank decision
   treats as zero).  Where the data have exact structure, the exact procedure
   (:mod:`obscert.structure.exact`) gives a rational witness, which is a proof.
3. Otherwise: candidates (P, L) in the order of :mod:`obscert.certify.lyapunov_pair`
   (Riccati on the observable part with a block-diagonal ``P``, the same gain with a
   closed-loop Lyapunov matrix, the Kalman gain of the scaled pair, a bounded-real
   certificate's gain), each verified on the original data
   (:func:`obscert.verify.verify_lyapunov`); only if every one fails, the LMI on balanced,
   time-scaled data (:mod:`obscert.lmi.detectability`), verified the same way, when its
   size-based cost is below that of a large SDP (:func:`large_lmi_fallback`; beyond,
   ``method="lmi"`` runs it).
4. Anything unverified is "inconclusive", with every attempt and its outcome in the reason.

A rank decided within ``Tolerances.gap_warn`` of its threshold (``rank_evidence.fragile``)
is named in ``notes`` (and in the reason of an inconclusive verdict) with the rank of the
neighbouring decision; it never changes a verified verdict, which rests on its own evidence.
When the neighbouring decision puts a mode on or beyond the boundary, step 1 treats the
structure as near the boundary (the exact procedure runs for small ``n``).

The certified decay rate is then pushed up to what the verified (P, L) actually proves
(one more verification; the requested rate is kept if that fails).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..arrays import frozen
from ..distance.bracket import BracketBudget, measure_bracket, plain_bracket
from ..entry import announce_phase, entry_point
from ..errors import ModelError
from ..lmi.detectability import detectability_lmi_cost
from ..lmi.sdp_cost import LARGE_SDP_FLOPS
from ..structure.observability import observability
from ..structure.pbh import stability_of
from ..system import LinearSystem
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from ..verify.inputs import Verification
from .certificate import (
    Attempt,
    CandidateRoute,
    DetectabilityCertificate,
    Route,
    SolverRecord,
    Step,
    Verdict,
)
from .decision import Facts, Outcome, Request, robust_verdict
from .lyapunov_pair import ROUTES, certificate_margins, find_verified_pair
from .witnesses import exact_witness, float_witness, shift_eig

__all__ = ["certify_detectability", "requested_rate", "large_lmi_fallback", "EXACT_AUTO_MAX_N"]

#: Largest n for which the exact procedure runs automatically (near the boundary).
EXACT_AUTO_MAX_N = 100

_METHODS = ("auto", "lyapunov", "lmi")


def requested_rate(decay_rate: float | None, discrete: bool) -> float:
    """The rate asked for, validated: ``decay_rate`` (default 0, resp. 1 in discrete time).

    Raises
    ------
    ModelError
        If it is not a number, or out of range (continuous: finite and ``>= 0``; discrete:
        in ``(0, 1]``).
    """
    if decay_rate is None:
        return 1.0 if discrete else 0.0
    if isinstance(decay_rate, bool) or not isinstance(decay_rate, (int, float, np.floating)):
        raise ModelError(f"decay_rate must be a number or None, found {decay_rate!r}")
    r = float(decay_rate)
    if discrete:
        if not (0.0 < r <= 1.0):
            raise ModelError(f"decay_rate of a discrete-time system is a factor rho in (0, 1], found {r!r}")
    elif not (math.isfinite(r) and r >= 0.0):
        raise ModelError(f"decay_rate of a continuous-time system must be finite and >= 0, found {r!r}")
    return r


# --------------------------------------------------------------------------- main entry
@entry_point()
def certify_detectability(
    sys: LinearSystem,
    decay_rate: float | None = None,
    method: str = "auto",
    exact: bool = False,
    *,
    robust: bool = True,
    tol: Tolerances | None = None,
    lmi_settings: Any = None,
    blas_threads: int | None = None,
) -> DetectabilityCertificate:
    """Certify detectability of ``(A, C)`` (at a decay rate), or refute it with a witness.

    Parameters
    ----------
    sys : LinearSystem
    decay_rate : float, optional
        Continuous time: the rate ``a >= 0`` asked for (default 0: plain detectability,
        strict); discrete time: the factor ``0 < rho <= 1`` (default 1).
    method : {"auto", "lyapunov", "lmi"}
        ``robust=False``: "lyapunov": the closed-form and Riccati candidates only; "lmi":
        the LMI only; "auto": those candidates, then the LMI if every one fails
        verification.  ``robust=True``: the
        bracket decides; "lmi" makes the LMI supply the Lyapunov ``(P, L)``, otherwise the
        robust ``(P, L)`` (then the structural candidate) do.
    exact : bool
        Verify in exact rational arithmetic on the binary64 data (a proof about the given
        numbers) and run the exact structure procedure beside the floating-point one.  The
        robust evidence (bounded-real, covering, witness perturbation) is verified in
        rigorous floating point.
    robust : bool
        ``True`` (default): the verdict is about every pair within ``tol.data_rtol`` (module
        docstring).  ``False``: the fast route, a verdict about the binary64 numbers
        (``distance.lower`` is then the plain certificate's tiny own radius).
    tol : Tolerances, optional
        Rank, stability and data-precision thresholds.
    lmi_settings : obscert.lmi.solver.ClarabelSettings, optional
    blas_threads : int, optional
        BLAS threads for this call (default: ``OBSCERT_BLAS_THREADS``, else 1; ignored
        inside another obscert call; :mod:`obscert.entry`).

    Returns
    -------
    DetectabilityCertificate
        ``verdict`` "detectable" with a verified (P, L), "not_detectable" with a verified
        witness, or "inconclusive" with the reason; ``distance`` the proven bracket.

    Examples
    --------
    >>> import obscert as oc, numpy as np
    >>> sys = oc.LinearSystem([[0.0, 1.0], [0.0, -1.0]], [[1.0, 0.0]])
    >>> oc.certify_detectability(sys).verdict
    <Verdict.DETECTABLE: 'detectable'>
    """
    t0 = time.perf_counter()
    request = _request(sys, decay_rate, method, exact, robust, tol)
    announce_phase("observability structure")
    facts = structure_facts(request)
    if robust:
        # an exact witness is preferred where the structure is near the boundary, as on the
        # fast route (a clearly unstable mode gets the floating-point perturbation witness)
        announce_phase("distance bracket and robust certificate")
        measured = measure_bracket(sys, request.rate, request.tol.data_rtol,
                                   BracketBudget.from_tolerances(request.tol))
        outcome = robust_verdict(request, facts, measured, lmi_settings)
    else:
        outcome = fast_verdict(request, facts, lmi_settings)
    return assemble(request, facts, outcome, time.perf_counter() - t0)


def _request(sys: Any, decay_rate: Any, method: Any, exact: bool, robust: Any, tol: Any) -> Request:
    """The arguments of :func:`certify_detectability`, validated."""
    if not isinstance(sys, LinearSystem):
        raise TypeError(f"certify_detectability expects a LinearSystem, found {type(sys).__name__}")
    if method not in _METHODS:
        raise ModelError(f"method must be one of {_METHODS}, found {method!r}")
    if not isinstance(robust, bool):
        raise ModelError(f"robust must be True or False, found {robust!r}")
    if tol is not None and not isinstance(tol, Tolerances):
        raise ModelError(f"tol must be a Tolerances, found {type(tol).__name__}")
    tol = DEFAULT_TOLERANCES if tol is None else tol
    rate = requested_rate(decay_rate, sys.discrete)
    mode = Verification.EXACT if exact else Verification.RIGOROUS_FLOAT
    return Request(sys, rate, method, mode, robust, tol)


def structure_facts(request: Request) -> Facts:
    """The structure step: the floating-point structure, where its unobservable spectrum
    lies relative to the rate, and the exact structure when asked for (``exact=True``) or, for
    small ``n``, when the structure is near the boundary."""
    exact = request.mode is Verification.EXACT
    sys, rate, tol = request.system, request.rate, request.tol
    rep = observability(sys, tol)
    attempts: list[Attempt] = []
    notes: list[str] = []
    # structural position of the unobservable spectrum relative to the requested rate
    shifted = [stability_of(shift_eig(complex(z), rate, sys.discrete), rep.stability_margin, sys.discrete)
               for z in rep.unobservable_eigenvalues]
    clearly_bad = any(s is False for s in shifted)
    near = any(s is None for s in shifted)
    if rep.rank_evidence.weak and rep.rank < rep.n:
        near = True
        notes.append(rep.reason or "weak rank evidence")
    fragile = rep.rank_evidence.describe(rep.rank, tol.gap_warn)
    if fragile:
        # a verified verdict stands on its own evidence; the note says what it was computed on
        notes.append(fragile)
        alt = [stability_of(shift_eig(complex(z), rate, sys.discrete), rep.stability_margin,
                            sys.discrete) for z in rep.rank_evidence.alternative_eigenvalues]
        near = near or any(c is not True for c in alt)
    ex = None
    if exact or (near and not clearly_bad and sys.n <= EXACT_AUTO_MAX_N):
        from ..structure.exact import exact_observability

        announce_phase("exact structure (rational arithmetic)")
        ex = exact_observability(sys.A, sys.C, sys.dt)
        attempts.append(Attempt(Route(Step.EXACT_STRUCTURE), f"rank {ex.rank}, {ex.verdict}"))
        if ex.rank != rep.rank:
            notes.append(
                f"exact rank {ex.rank} of the binary64 data differs from the tolerance-based "
                f"rank {rep.rank}: rounding has removed (or tolerance has added) structure")
        notes.append(f"exact procedure (the binary64 numbers as given): rank {ex.rank}, "
                     f"{ex.verdict.replace('_', ' ')}")
    wit, tried = None, None
    if ex is not None and not clearly_bad and request.plain_rate and ex.verdict == "not_detectable":
        wit = exact_witness(sys, ex)
        tried = Attempt(Route(Step.EXACT_WITNESS), "verified" if wit else
                        "none found (irrational boundary eigenvalue)")
    return Facts(rep, ex, clearly_bad, near, fragile, wit, tuple(attempts), tried, tuple(notes))


def fast_verdict(request: Request, facts: Facts, lmi_settings: Any = None) -> Outcome:
    """The fast route (``robust=False``, module docstring): a verdict about the binary64
    numbers, decided by a verified witness or a verified Lyapunov ``(P, L)``."""
    sys, rate, rep, ex = request.system, request.rate, facts.report, facts.exact
    attempts: list[Attempt] = []
    # ---- refutation
    if facts.clearly_bad:
        wit, why = float_witness(sys, rep, rate, request.tol)
        if wit is None and ex is not None and request.plain_rate:
            wit = exact_witness(sys, ex)
        attempts.append(Attempt(Route(Step.WITNESS), "verified" if wit else why))
        if wit is not None:
            return Outcome(Verdict.NOT_DETECTABLE, Route(Step.WITNESS), tuple(attempts), witness=wit,
                           verification=Verification.EXACT if wit.exact else Verification.RIGOROUS_FLOAT)
        return Outcome(Verdict.INCONCLUSIVE, None, tuple(attempts),
                       "an unobservable mode looks unstable but " + why)
    if facts.exact_attempt is not None:
        attempts.append(facts.exact_attempt)
        if facts.exact_witness is not None:
            return Outcome(Verdict.NOT_DETECTABLE, Route(Step.EXACT_WITNESS), tuple(attempts),
                           witness=facts.exact_witness, verification=Verification.EXACT)
    # ---- certificate (P, L): the closed-form and Riccati candidates, the SDP last
    announce_phase("certificate (P, L) and its verification")
    routes = {"auto": ROUTES, "lyapunov": ROUTES[:-1], "lmi": ROUTES[-1:]}[request.method]
    skipped = large_lmi_fallback(sys) if request.method == "auto" else None
    if skipped is not None:
        routes = ROUTES[:-1]
    got = find_verified_pair(sys, rep, rate, request.mode, routes, lmi_settings=lmi_settings)
    attempts.extend(got.attempts)
    if skipped is not None and got.pair is None:
        attempts.append(skipped)
    found = got.pair
    if found is None:
        hint = ("the structure puts an unobservable mode within the stability margin; "
                if facts.near else "")
        return Outcome(Verdict.INCONCLUSIVE, None, tuple(attempts),
                       hint + "no candidate passed verification ("
                       + "; ".join(map(str, facts.attempts + tuple(attempts)))
                       + ("); try exact=True, or check the model's scaling"
                          if request.method == "lmi" else
                          "); try method='lmi', exact=True, or check the model's scaling"),
                       raw_status=got.raw_status)
    return Outcome(Verdict.DETECTABLE, Route(Step.CANDIDATE, found.route), tuple(attempts),
                   P=frozen(found.P), L=frozen(found.L), decay_rate=got.rate,
                   margins=certificate_margins(sys, found, got.rate),
                   verification=found.check.mode, raw_status=got.raw_status)


def large_lmi_fallback(sys: LinearSystem) -> Attempt | None:
    """The record of the fast route's LMI fallback when it is too large to start unasked:
    ``None`` when the detectability LMI's size-based estimate
    (:func:`~obscert.lmi.detectability.detectability_lmi_cost`) is below
    :data:`~obscert.lmi.sdp_cost.LARGE_SDP_FLOPS`, else the attempt that says it was not run.

    An interior-point solve of the LMI costs about ``n^6`` flops against ``n^3`` for each
    candidate before it (:mod:`obscert.lmi.sdp_cost`); from the size at which obscert warns
    of a large SDP (about 60 states, seconds) it grows to years and terabytes at 1,000
    states, so ``method="auto"`` does not start it on its own: ``method="lmi"`` does.  The
    decision reads the sizes only, never a clock.
    """
    estimate = detectability_lmi_cost(sys.n, sys.p, discrete=sys.discrete)
    if estimate.flops < LARGE_SDP_FLOPS:
        return None
    return Attempt(Route(Step.CANDIDATE, CandidateRoute.LMI),
                   f"not run: a large SDP ({estimate.describe()}; obscert starts an SDP of "
                   f"{LARGE_SDP_FLOPS:.0e} flops or more only when asked, method='lmi')")


ROBUST_FALSE_NOTE = ("robust=False: the verdict is about the binary64 numbers as given, not "
                     "about the data within its precision")


def assemble(request: Request, facts: Facts, outcome: Outcome, seconds: float
             ) -> DetectabilityCertificate:
    """The certificate of a decided verdict: its record of what ran (the typed route and
    attempts as text), the notes, and on the fast route the cheap bracket."""
    sys = request.system
    reason = outcome.reason
    if facts.fragile and outcome.verdict is Verdict.INCONCLUSIVE:
        reason = f"{reason}; {facts.fragile}"
    attempts = facts.attempts + outcome.attempts
    route = outcome.route or (attempts[-1].route if attempts else Route(Step.STRUCTURE))
    notes = facts.notes + outcome.notes
    distance = outcome.distance
    if not request.robust and distance is None:
        mode = (None if outcome.witness is None or outcome.witness.exact else
                (complex(outcome.witness.eigenvalue), np.asarray(outcome.witness.vector)))
        distance = plain_bracket(sys, request.rate, outcome.margins.get("robustness_radius", 0.0),
                                 mode, facts.report.balancing,
                                 outcome.verdict is Verdict.DETECTABLE)
        if not any(n.startswith("robust=False") for n in notes):
            notes = notes + (ROBUST_FALSE_NOTE,)
    solver = SolverRecord(str(route), tuple(str(a) for a in attempts), outcome.raw_status, seconds)
    return DetectabilityCertificate(
        verdict=outcome.verdict, reason=reason, system=sys, P=outcome.P, L=outcome.L,
        decay_rate=outcome.decay_rate, margins=outcome.margins, witness=outcome.witness,
        verification=outcome.verification, solver=solver, requested_rate=request.rate,
        notes=notes, structure=facts.report, distance=distance, robust=outcome.robust,
        data_rtol=outcome.data_rtol, exact=facts.exact, alternative=outcome.alternative)
