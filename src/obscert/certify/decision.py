"""The decision: facts and a proven bracket against the data's precision (shared with designs).

A proven bracket ``lower <= d <= upper`` of a relative distance decides a statement about
every pair within the data's precision ``data_rtol`` (the verdict rules of the project):

* ``upper <= data_rtol``: within the data's precision there is a pair that is not
  detectable (a verified witness perturbation of that size exists): **refuted**;
* ``lower > data_rtol``: every pair within it is covered by the certificate: **proven**;
* otherwise the bracket **straddles** ``data_rtol`` and the data do not decide.

:func:`decide_bracket` is that rule; :func:`obscert.observer.synthesize_observer` applies it
to the radius proven for a design's own gain (``lower``) and the pair's witness bound
(``upper``).  The refutation is tested first: a flawed bracket with ``lower > upper``
cannot turn it into a proof.

:func:`decide` is the robust verdict of :func:`~obscert.certify.certify_detectability`, a
pure function of the :class:`Facts` (an exact rational witness refutes whatever the
bracket says), the bracket of :func:`~obscert.distance.bracket.measure_bracket` and
``data_rtol``.  :func:`robust_verdict` then shows the evidence of that verdict: the exact
witness or the witness perturbation for "not_detectable", the straddled bracket for
"inconclusive", and for "detectable" a Lyapunov ``(P, L)`` verified for the decay rate and
the margins (:func:`~obscert.certify.lyapunov_pair.find_verified_pair`) beside the robust
evidence.  Every step hands back typed values (:class:`Outcome`); nothing is appended to a
caller's list.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen
from ..distance.bracket import DistanceBracket, LowerBoundMethod, RobustOutcome
from ..distance.evidence import EvidenceKind, RobustEvidence
from ..entry import announce_phase
from ..structure.observability import ObservabilityReport
from ..system import LinearSystem
from ..tolerances import Tolerances, fmt_lower, fmt_upper
from ..verify.floating import down
from ..verify.inputs import Verification
from .certificate import AlternativePair, Attempt, CandidateRoute, Route, Step, Verdict, Witness
from .lyapunov_pair import certificate_margins, find_verified_pair
from .witnesses import float_witness, witness_from_perturbation

if TYPE_CHECKING:  # the exact structure (FLINT) is imported where it runs
    from ..structure.exact import ExactObservability

__all__ = ["BracketDecision", "decide_bracket", "Request", "Facts", "Outcome", "decide",
           "robust_verdict", "straddle_reason", "gain_radius_margins"]

Array = NDArray[np.float64]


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
    lower = float(ev.lower) if ev.kind is EvidenceKind.BOUNDED_REAL else float(out.gain_lower)
    d, e = np.asarray(pair.state_scale), np.asarray(pair.output_scale)
    small = min(float(np.min(d)), float(np.min(e))) if e.size else float(np.min(d))
    delta_b = float(down(down(lower * pair.time_scale) * float(pair.norm_lower)))
    radius = float(down(down(delta_b * small) / float(np.max(d))))
    return {"gain_radius_relative": lower, "gain_radius": max(radius, 0.0)}


@dataclass(frozen=True, eq=False)
class Request:
    """What :func:`~obscert.certify.certify_detectability` was asked, validated.

    Attributes
    ----------
    system : LinearSystem
    rate : float
        The requested rate (continuous ``a >= 0``, discrete ``0 < rho <= 1``).
    method : {"auto", "lyapunov", "lmi"}
    mode : Verification
        How ``(P, L)`` and witnesses are verified.
    robust : bool
    tol : Tolerances
    """

    system: LinearSystem
    rate: float
    method: str
    mode: Verification
    robust: bool
    tol: Tolerances

    @property
    def plain_rate(self) -> bool:
        """Plain detectability: the rate 0 (continuous) or 1 (discrete)."""
        return self.rate == (1.0 if self.system.discrete else 0.0)


@dataclass(frozen=True, eq=False)
class Facts:
    """The facts of the structure step, before any bracket.

    Attributes
    ----------
    report : ObservabilityReport
        The floating-point structure (rank, unobservable spectrum, balancing).
    exact : ExactObservability or None
        The exact structure of the binary64 numbers, when it ran.
    clearly_bad : bool
        An unobservable mode is clearly on the unstable side of the rate.
    near : bool
        The structure is near the boundary (a mode within the stability margin, weak or
        fragile rank evidence).
    fragile : str
        The rank decision's fragility, for the reason of an inconclusive verdict (``""``).
    exact_witness : Witness or None
        The exact rational witness, where the exact structure refutes at the plain rate.
    attempts : tuple of Attempt
        The exact structure's attempt, when it ran.
    exact_attempt : Attempt or None
        The exact witness's attempt, when one was sought (shown after the route's own steps).
    notes : tuple of str
    """

    report: ObservabilityReport
    exact: ExactObservability | None
    clearly_bad: bool
    near: bool
    fragile: str
    exact_witness: Witness | None
    attempts: tuple[Attempt, ...]
    exact_attempt: Attempt | None
    notes: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class Outcome:
    """A decided verdict and its evidence, before the certificate is assembled.

    ``route`` ``None`` means the route of the last attempt (an inconclusive verdict names
    what it tried last).  The other fields are those of the certificate.
    """

    verdict: Verdict
    route: Route | None
    attempts: tuple[Attempt, ...] = ()
    reason: str = ""
    notes: tuple[str, ...] = ()
    witness: Witness | None = None
    P: Array | None = None
    L: Array | None = None
    decay_rate: float | None = None
    margins: dict[str, float] = field(default_factory=dict)
    verification: Verification = Verification.NONE
    robust: RobustEvidence | None = None
    alternative: AlternativePair | None = None
    distance: DistanceBracket | None = None
    data_rtol: float | None = None
    raw_status: str = ""


def decide(facts: Facts, bracket: DistanceBracket, data_rtol: float) -> Verdict:
    """The robust verdict (module docstring): a pure function of its arguments.

    Examples
    --------
    >>> from obscert.distance import DistanceBracket
    >>> b = DistanceBracket(1e-3, 2e-3, 1.0, np.ones(1), 0j, "", "")
    >>> facts = Facts(None, None, False, False, "", None, (), None, ())
    >>> decide(facts, b, 1e-9).value, decide(facts, b, 1e-2).value
    ('detectable', 'not_detectable')
    """
    if facts.exact_witness is not None:
        return Verdict.NOT_DETECTABLE
    return _VERDICT_OF[decide_bracket(bracket.lower, bracket.upper, data_rtol)]


_VERDICT_OF = {BracketDecision.REFUTED: Verdict.NOT_DETECTABLE,
               BracketDecision.PROVEN: Verdict.DETECTABLE,
               BracketDecision.STRADDLES: Verdict.INCONCLUSIVE}


def robust_verdict(request: Request, facts: Facts, measured: RobustOutcome,
                   lmi_settings: Any = None) -> Outcome:
    """The verdict of :func:`decide` with its evidence (module docstring; ``robust=True``)."""
    sys, rate, data_rtol = request.system, request.rate, request.tol.data_rtol
    b = measured.bracket
    attempts = [Attempt.of(s) for s in measured.steps]
    if facts.exact_attempt is not None:
        attempts.append(facts.exact_attempt)
    common: dict[str, Any] = dict(distance=b, data_rtol=data_rtol)
    verdict = decide(facts, b, data_rtol)
    if verdict is Verdict.NOT_DETECTABLE:
        if facts.exact_witness is not None:
            return Outcome(verdict, Route(Step.EXACT_WITNESS), tuple(attempts),
                           witness=facts.exact_witness, verification=Verification.EXACT, **common)
        wit = witness_from_perturbation(sys, rate, measured.perturbation)
        if facts.clearly_bad:
            # the structure's mode is shown (as on the fast route: its residuals do not move
            # with rounding-level changes of the data); the perturbation proves the bound
            mode_wit, _ = float_witness(sys, facts.report, rate, request.tol)
            if mode_wit is not None:
                wit = Witness(mode_wit.eigenvalue, mode_wit.vector, mode_wit.residual_eig,
                              mode_wit.residual_output, measured.perturbation.size, False,
                              mode_wit.dual, None, measured.perturbation)
        return Outcome(verdict, Route(Step.WITNESS_PERTURBATION), tuple(attempts), witness=wit,
                       verification=Verification.RIGOROUS_FLOAT, **common)
    if verdict is Verdict.INCONCLUSIVE:
        return Outcome(verdict, None, tuple(attempts), straddle_reason(b, data_rtol), **common)
    evidence = measured.evidence
    assert evidence is not None
    kind = LowerBoundMethod(evidence.kind)
    # ---- detectable: a verified Lyapunov (P, L) for the decay rate and the margins.  The pair
    # the guarantee is about first: when the bracket's lower end is a bounded-real
    # certificate, its gain (mapped to the original coordinates) is cert.L, and the
    # structural pair is kept as the named alternative if it certifies a higher rate; the
    # same when the level sets sharpen the lower end beyond a verified bounded-real gain (the
    # most robust single gain found).  With the covering's bound and no bounded-real gain:
    # the structural pair, the structural gain with a Lyapunov matrix of the whole closed
    # loop (when the block-diagonal P is definite only on paper), then the Kalman gain of
    # the scaled pair
    has_gain = measured.P is not None
    if request.method == "lmi":
        routes = [CandidateRoute.LMI]
    elif kind in (LowerBoundMethod.BOUNDED_REAL, LowerBoundMethod.LEVEL_SET) and has_gain:
        routes = [CandidateRoute.ROBUST, CandidateRoute.STRUCTURE_RICCATI,
                  CandidateRoute.STRUCTURE_GAIN, CandidateRoute.KALMAN]
    else:
        routes = ([CandidateRoute.STRUCTURE_RICCATI] + ([CandidateRoute.ROBUST] if has_gain else [])
                  + [CandidateRoute.STRUCTURE_GAIN, CandidateRoute.KALMAN])
    got = find_verified_pair(sys, facts.report, rate, request.mode, routes, step=Step.LYAPUNOV,
                             pair=measured.pair, robust_pair=(measured.P, measured.L),
                             lmi_settings=lmi_settings)
    attempts.extend(got.attempts)
    notes: list[str] = []
    if kind in (LowerBoundMethod.COVERING, LowerBoundMethod.LEVEL_SET):
        how = ("the covering of the unstable region" if kind is LowerBoundMethod.COVERING else
               "the level sets over the closed right half-plane")
        notes.append(f"the bracket's lower end is proven by {how}, which no single gain "
                     "carries: (P, L) is a verified Lyapunov pair of the stored numbers, with "
                     "its own robustness radius in margins")
    found = got.pair
    if found is None:
        notes.append("no Lyapunov (P, L) verified for the decay rate; the verdict rests on the "
                     "robust evidence alone")
        return Outcome(verdict, Route(Step.ROBUST, None, kind), tuple(attempts), notes=tuple(notes),
                       decay_rate=rate, verification=Verification.RIGOROUS_FLOAT, robust=evidence,
                       raw_status=got.raw_status, **common)
    announce_phase("margins of the verified pair")
    margins = certificate_margins(sys, found, got.rate)
    if found.route is CandidateRoute.ROBUST and (kind is LowerBoundMethod.BOUNDED_REAL
                                                 or measured.gain_lower > 0):
        margins.update(gain_radius_margins(measured))
    # exact=True: (P, L) were verified in exact rational arithmetic (cert.proofs: the robust
    # evidence is rigorous floating point)
    return Outcome(verdict, Route(Step.ROBUST, found.route, kind), tuple(attempts),
                   notes=tuple(notes), P=frozen(found.P), L=frozen(found.L), decay_rate=got.rate,
                   margins=margins, verification=request.mode, robust=evidence,
                   alternative=got.alternative, raw_status=got.raw_status, **common)
