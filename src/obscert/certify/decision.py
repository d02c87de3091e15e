"""The decision: a proven bracket against the data's precision, shared by certificates and designs.

The decision of a proven bracket against the data's precision, shared by certificates and
designs.

A proven bracket ``lower <= d <= upper`` of a relative distance decides a statement about
every pair within the data's precision ``data_rtol`` (the verdict rules of the project):

* ``upper <= data_rtol``: within the data's precision there is a pair that is not
  detectable (a verified witness perturbation of that size exists): **refuted**;
* ``lower > data_rtol``: every pair within it is covered by the certificate: **proven**;
* otherwise the bracket **straddles** ``data_rtol`` and the data do not decide.

:func:`obscert.certify_detectability` applies it to the distance to non-detectability,
:func:`obscert.observer.synthesize_observer` to the radius proven for a design's own gain
(``lower``) and the pair's witness bound (``upper``).  The refutation is tested first: a
flawed bracket with ``lower > upper`` cannot turn it into a proof.

The robust decision of :func:`~obscert.certify.certify_detectability` (``robust=True``).

With the proven bracket ``lower <= d <= upper`` of the relative distance to
non-detectability (:func:`~obscert.distance.bracket.robust_outcome`) and the data's
precision ``data_rtol`` (docs/guide/verdicts.md, the rules): "not_detectable" when an exact witness
or a verified witness perturbation proves ``upper <= data_rtol``; "detectable" when the
robust evidence proves ``lower > data_rtol`` (then a Lyapunov ``(P, L)`` is verified for
the decay rate and the margins, :mod:`obscert.certify.lyapunov_pair`); "inconclusive" when
the bracket straddles ``data_rtol``, with the ``data_rtol`` that would decide it.
"""

from __future__ import annotations

from enum import Enum
from typing import Any

import numpy as np

from ..arrays import frozen
from ..distance.bracket import DistanceBracket, RobustOutcome, robust_outcome
from ..entry import announce_phase
from ..structure.observability import ObservabilityReport
from ..system import LinearSystem
from ..tolerances import Tolerances, fmt_lower, fmt_upper
from ..verify.floating import down
from ..verify.inputs import Verification
from .certificate import AlternativePair, DetectabilityCertificate, Verdict, Witness
from .lyapunov_pair import (
    VerifiedPair,
    certificate_margins,
    closed_loop_candidate,
    decay_headroom,
    kalman_candidate,
    lmi_candidate,
    lyapunov_candidate,
    verify_best,
)
from .witnesses import exact_witness, float_witness, witness_from_perturbation

__all__ = ['BracketDecision', 'decide_bracket', 'robust_verdict', 'straddle_reason']


class BracketDecision(str, Enum):
    """What a proven bracket says at the data's precision."""

    PROVEN = "proven"
    REFUTED = "refuted"
    STRADDLES = "straddles"

    def __str__(self) -> str:
        return self.value


def decide_bracket(lower: float, upper: float, data_rtol: float) -> BracketDecision:
    """Decide ``lower <= d <= upper`` against ``data_rtol`` (module docstring).

    Examples
    --------
    >>> decide_bracket(1e-3, 2e-3, 1e-9).value
    'proven'
    >>> decide_bracket(0.0, 1e-12, 1e-9).value
    'refuted'
    >>> decide_bracket(1e-12, 1e-3, 1e-9).value
    'straddles'
    """
    if upper <= data_rtol:
        return BracketDecision.REFUTED
    if lower > data_rtol:
        return BracketDecision.PROVEN
    return BracketDecision.STRADDLES


def straddle_reason(b: DistanceBracket, data_rtol: float) -> str:
    lo = (f"detectable for data_rtol < {fmt_lower(b.lower)}" if b.lower > 0 else
          "no lower bound above 0 was proven")
    return (f"the relative distance to non-detectability (balanced coordinates) is in "
            f"[{fmt_lower(b.lower) if b.lower > 0 else '0'}, {fmt_upper(b.upper)}], which "
            f"straddles data_rtol = {data_rtol:g}: {lo}; not detectable for data_rtol >= "
            f"{fmt_upper(b.upper)}")


def gain_radius_margins(out: RobustOutcome) -> dict[str, float]:
    r"""The proven radius of the bounded-real gain ``L`` as certificate margins.

    ``gain_radius_relative``: the gain's proven radius (the bracket's lower end when that is
    the bounded-real evidence, ``out.gain_lower`` below a sharper level-set or covering
    bound), relative in the balanced coordinates (``A - L C`` at the rate stays stable for
    every ``[dA_b; dC_b]`` of norm below it times ``||[A_b; C_b]||_2``).  ``gain_radius``:
    the same guarantee for perturbations of the original ``[dA; dC]``: with ``dA_b = D^-1 dA D`` and
    ``dC_b = E^-1 dC D``, ``||[dA_b; dC_b]||_2 <= max(d) / min(min(d), min(e)) ||[dA; dC]||_2``,
    so ``r = delta_b min(min(d), min(e)) / max(d)`` (rounded down), ``delta_b`` the
    absolute balanced radius bounded below by ``lower tau ||[A_s; C_s]||_lower``.
    """
    ev, pair = out.evidence, out.pair
    assert ev is not None
    lower = float(ev.lower) if ev.kind == "bounded-real" else float(out.gain_lower)
    d, e = np.asarray(pair.state_scale), np.asarray(pair.output_scale)
    small = min(float(np.min(d)), float(np.min(e))) if e.size else float(np.min(d))
    delta_b = float(down(down(lower * pair.time_scale) * float(pair.norm_lower)))
    radius = float(down(down(delta_b * small) / float(np.max(d))))
    return {"gain_radius_relative": lower, "gain_radius": max(radius, 0.0)}


def robust_verdict(sys: LinearSystem, rep: ObservabilityReport, rate: float, tol: Tolerances,
                    method: str, mode: Verification, ex: Any, plain_rate: bool, attempts: list[str],
                    notes: list[str], result: Any, lmi_settings: Any, clearly_bad: bool = False
                    ) -> DetectabilityCertificate:
    """The robust decision of the module docstring (``robust=True``)."""
    data_rtol = tol.data_rtol
    out: RobustOutcome = robust_outcome(sys, rate, data_rtol,
                                        covering_evaluations=tol.covering_evaluations,
                                        refine_evaluations=tol.refine_evaluations,
                                        level_set_evaluations=tol.level_set_evaluations,
                                        level_set_refine_evaluations=tol.level_set_refine_evaluations)
    attempts.extend(out.attempts)
    b = out.bracket
    common = dict(distance=b, data_rtol=data_rtol)
    if ex is not None and plain_rate and ex.verdict == "not_detectable":
        wit = exact_witness(sys, ex)
        attempts.append("exact-witness: " + ("verified" if wit else
                                             "none found (irrational boundary eigenvalue)"))
        if wit is not None:
            return result(Verdict.NOT_DETECTABLE, witness=wit, verification=Verification.EXACT,
                          route="exact-witness", **common)
    decision = decide_bracket(b.lower, b.upper, data_rtol)
    if decision is BracketDecision.REFUTED:
        wit = witness_from_perturbation(sys, rate, out.perturbation)
        if clearly_bad:
            # the structure's mode is shown (as on the fast route: its residuals do not move
            # with rounding-level changes of the data); the perturbation proves the bound
            mode_wit, _ = float_witness(sys, rep, rate, tol)
            if mode_wit is not None:
                wit = Witness(mode_wit.eigenvalue, mode_wit.vector, mode_wit.residual_eig,
                              mode_wit.residual_output, out.perturbation.size, False,
                              mode_wit.dual, None, out.perturbation)
        return result(Verdict.NOT_DETECTABLE, witness=wit, verification=Verification.RIGOROUS_FLOAT,
                      route="witness-perturbation", **common)
    if decision is BracketDecision.STRADDLES:
        return result(Verdict.INCONCLUSIVE, straddle_reason(b, data_rtol), **common)
    assert out.evidence is not None
    # ---- detectable: a verified Lyapunov (P, L) for the decay rate and the margins
    found: VerifiedPair | None = None
    alternative: AlternativePair | None = None
    certified_rate = rate
    raw_status = ""
    tries: list[str] = []
    # the pair the guarantee is about first: when the bracket's lower end is a bounded-real
    # certificate, its gain (mapped to the original coordinates) is cert.L, and the
    # structural pair is kept as the named alternative if it certifies a higher rate; the
    # same when the level sets sharpen the lower end beyond a verified bounded-real gain (the
    # most robust single gain found).  With the covering's bound and no bounded-real gain:
    # the structural pair, the structural gain with a Lyapunov matrix of the whole closed
    # loop (when the block-diagonal P is definite only on paper), then the Kalman gain of
    # the scaled pair
    by_gain = out.evidence.kind in ("bounded-real", "level-set") and out.P is not None
    if method == "lmi":
        tries.append("lmi")
    elif by_gain:
        tries.extend(["robust", "structure+riccati", "structure-gain", "kalman"])
    else:
        tries.extend(["structure+riccati"] + (["robust"] if out.P is not None else [])
                     + ["structure-gain", "kalman"])
    structural = None
    for i, route in enumerate(tries):
        if found is not None and not (found.route == "robust" and route == "structure+riccati"):
            break
        announce_phase(f"Lyapunov pair for the decay rate: candidate {route} ({i + 1} of at most "
                       f"{len(tries)}) and its verification")
        if route == "robust":  # only tried when the bounded-real certificate gave (P, L)
            P, L, why0 = out.P, out.L, ""
        elif route == "kalman":
            P, L = kalman_candidate(out.pair, out.rate)
            why0 = "no stabilising Kalman gain of the scaled pair"
        elif route == "lmi":
            P, L, raw_status, status = lmi_candidate(rep, rate, lmi_settings)
            why0 = status
        elif route == "structure-gain":
            cand = (closed_loop_candidate(rep, rate, structural.L)
                    if structural is not None and structural.L is not None else None)
            P, L = (cand.P, cand.L) if cand is not None else (None, None)
            why0 = cand.note if cand is not None else "no structural gain"
        else:
            room = decay_headroom(rep)
            has_room = room < rate if sys.discrete else room > rate
            structural = lyapunov_candidate(rep, rate) if has_room else None
            P, L = (structural.P, structural.L) if structural is not None else (None, None)
            why0 = (structural.note if structural is not None else
                    "no headroom above the requested rate")
        if P is None or L is None:
            attempts.append(f"lyapunov-{route}: {why0}")
            continue
        # the bounded-real gain is verified at the requested rate, the rate its radius is
        # about (the faster rate a gain seems to prove moves with the candidate the
        # gamma-iteration picks, which can flip at rounding level); a structural pair's best
        # rate is continuous in the data
        chk, why, got = verify_best(sys, P, L, rate, mode, push=route != "robust")
        ok = chk is not None and chk.ok
        if ok and found is not None:  # the structural pair beside the bounded-real gain
            faster = got < certified_rate if sys.discrete else got > certified_rate
            attempts.append(f"lyapunov-{route}: verified" + (
                ", kept as the alternative (a higher certified rate)" if faster else
                ", not kept (no higher certified rate than the bounded-real gain)"))
            if faster:
                alternative = AlternativePair(route, frozen(P), frozen(L), got)
            continue
        attempts.append(f"lyapunov-{route}: " + ("verified" if ok else why))
        if ok:
            found, certified_rate = VerifiedPair(P, L, chk, route), got
    if out.evidence.kind in ("covering", "level-set"):
        how = ("the covering of the unstable region" if out.evidence.kind == "covering" else
               "the level sets over the closed right half-plane")
        notes.append(f"the bracket's lower end is proven by {how}, which no single gain "
                     "carries: (P, L) is a verified Lyapunov pair of the stored numbers, with "
                     "its own robustness radius in margins")
    if found is None:
        notes.append("no Lyapunov (P, L) verified for the decay rate; the verdict rests on the "
                     "robust evidence alone")
        return result(Verdict.DETECTABLE, decay_rate=rate, verification=Verification.RIGOROUS_FLOAT,
                      route=f"robust-{out.evidence.kind}", robust=out.evidence,
                      raw_status=raw_status, **common)
    announce_phase("margins of the verified pair")
    margins = certificate_margins(sys, found, certified_rate)
    if found.route == "robust" and (out.evidence.kind == "bounded-real" or out.gain_lower > 0):
        margins.update(gain_radius_margins(out))
    # exact=True: (P, L) were verified in exact rational arithmetic (cert.proofs: the robust
    # evidence is rigorous floating point)
    return result(Verdict.DETECTABLE, P=frozen(found.P), L=frozen(found.L),
                  decay_rate=certified_rate, margins=margins,
                  verification=mode,
                  route=f"robust-{out.evidence.kind}, P and L by {found.route}",
                  robust=out.evidence, raw_status=raw_status, alternative=alternative,
                  **common)
