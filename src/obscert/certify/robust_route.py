r"""The robust route of :func:`~obscert.certify.certify_detectability`: a proven bracket of
the distance to non-detectability and the evidence that decides the verdict.

With ``data_rtol`` the relative precision of the data (:class:`~obscert.tolerances.Tolerances`)
and ``[lower, upper]`` the proven bracket of the relative distance ``d / ||[A_b; C_b]||_2``
of the balanced (at a requested rate: shifted, :func:`~obscert.certify.balanced_pair.shifted_matrix`)
pair, the steps stop as soon as the verdict is decided:

1. the witness search (:func:`~obscert.verify.witness_bound.witness_upper_bound`): when
   ``upper <= data_rtol`` the pair is not detectable within the data's precision (a marginal
   mode, ``lambda = 0`` or ``1`` up to rounding, lands here);
2. the robust certificate (:func:`~obscert.certify.robust.robust_certificate`: Riccati
   gamma-iteration, bounded-real inequality verified rigorously): when its proven radius
   exceeds ``data_rtol`` the pair is detectable, and every pair within that radius too;
3. continuous time: the level-set bound (:func:`~obscert.verify.level_set.level_set_lower_bound`,
   converging to ``d``), whose best points also restart the witness search, whenever the
   bracket is looser than ``LEVEL_SET_TARGET`` (one gain's radius ``r(L)`` can be far below
   ``d``), with a budget of evaluations (eigenvalue solves and SVDs), up to
   ``LEVEL_SET_MAX_STATES`` states;
4. the global covering (:func:`~obscert.verify.covering.covering_lower_bound`), whose best
   centres also restart the witness search, where the level sets did not reach their
   target (and always in discrete time): with a budget of seconds when nothing decided,
   and, after a decided verdict whose bracket is loose (``lower < REFINE_RATIO upper``),
   with a small budget of evaluations that only sharpens the bracket.

The rounding of the shift is subtracted from ``lower`` and added to ``upper``
(:func:`~obscert.certify.balanced_pair.shift_error_bound`), so the bracket is one of the
exact shifted pair, relative to the norm of the computed one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from .._arrays import frozen
from ..entry import announce_phase
from ..system import LinearSystem
from ..tolerances import DEFAULT_TOLERANCES, ROUNDING_LEVEL, fmt_lower, fmt_small, fmt_upper
from ..verify.covering import covering_lower_bound
from ..verify.floating import down, up
from ..verify.level_set import LevelSetStop, level_set_lower_bound, lines_lower_bound
from ..verify.scaled_pair import ScaledPair
from ..verify.witness_bound import WitnessBound, witness_upper_bound
from .balanced_pair import scaled_pair, shift_error_bound, shifted_matrix
from .bracket import (
    DistanceBracket,
    bracket_from_parts,
    pair_scales,
    steady_level_set_lower,
    witness_after_covering,
    witness_after_level_set,
)
from .candidate_finder import bounded_real_candidate, kalman_candidate
from .evidence import (
    CoveringRun,
    Perturbation,
    RobustEvidence,
    check_perturbation,
    check_robust_evidence,
    claimed_lower,
)
from .lower_method import LowerBoundMethod
from .robust import RobustCertificate, robust_certificate

__all__ = ["RobustOutcome", "robust_outcome", "COVERING_TARGET", "REFINE_RATIO", "CERT_FLOOR",
           "DECIDE_TARGET_MAX", "LEVEL_SET_TARGET", "LEVEL_SET_MAX_STATES"]

Array = NDArray[np.float64]

CERT_FLOOR = 0.025
"""First pass of the certificate: only radii above ``0.025 upper`` (and ``data_rtol``) are
sought; the Riccati search stops there (a weaker certificate would be refined by the
covering, which then gives the bound).  Only when the covering does not decide is every
radius above ``data_rtol`` sought."""
COVERING_TARGET = 0.25
"""Covering target: ``lower >= 0.25 upper`` (or the budget) ends it; when the certificate
did not decide, raised up to ``DECIDE_TARGET_MAX`` where ``upper`` is within a factor 5 of
``data_rtol`` (deciding needs ``lower > data_rtol``, a fraction ``data_rtol / upper``)."""
DECIDE_TARGET_MAX = 0.9

LEVEL_SET_TARGET = 0.9
"""Continuous time: the level sets run while ``lower < 0.9 upper``."""
LEVEL_SET_MAX_STATES = 40
"""The level sets run up to 40 states (each line is an eigenvalue problem of size 2n,
about the cost of a Riccati solve); beyond, the covering (whose Cholesky threshold tests
are cheaper per point at large n) decides and sharpens as before."""

REFINE_RATIO = 0.1
"""A decided bracket with ``lower < 0.1 upper`` is sharpened by the covering, within
``Tolerances.refine_evaluations`` (default 2000 centres, each a small SVD below 32 states
and mostly a Cholesky threshold test above: a fraction of a second for n <= 30, about a
second at n = 100, where it is seldom needed); an undecided one within
``Tolerances.covering_evaluations``."""


@dataclass(frozen=True, eq=False)
class RobustOutcome:
    """Bracket and evidence of the robust route.

    Attributes
    ----------
    bracket : DistanceBracket
        ``lower``/``upper`` are the shift-corrected proven bounds.
    evidence : RobustEvidence or None
        Proves ``bracket.lower`` (``None`` when ``lower = 0``).
    perturbation : Perturbation
        Proves ``bracket.upper``.
    P, L : ndarray or None
        A Lyapunov candidate for the *original* coordinates from the bounded-real
        certificate (``L`` for ``A``, already multiplied back by ``rho`` in discrete time);
        ``None`` when no bounded-real certificate was proven (:meth:`kalman_candidate`
        then gives one).
    attempts : tuple of str
    riccati_solves : int
    pair : ScaledPair
        The scaled (at a requested rate: shifted) pair of the computations.
    rate : float
        The requested rate.
    gain_lower : float
        The relative radius proven for the bounded-real gain ``L`` (its stored evidence's
        ``lower``; 0 without one): the bracket's lower end when that is the bounded-real
        evidence, below it when the level sets or the covering sharpen it.
    """

    bracket: DistanceBracket
    evidence: RobustEvidence | None
    perturbation: Perturbation
    P: Array | None
    L: Array | None
    attempts: tuple[str, ...]
    riccati_solves: int
    pair: ScaledPair
    rate: float
    gain_lower: float = 0.0

    def kalman_candidate(self) -> tuple[Array | None, Array | None]:
        """A Lyapunov ``(P, L)`` for the original coordinates from the Kalman gain of the
        scaled pair (:func:`~obscert.certify.candidate_finder.kalman_candidate`; ``(None,
        None)`` when none was found)."""
        return kalman_candidate(self.pair, self.rate)


def _shown(x: float, upper: bool) -> str:
    """A proven relative bound as attempt text: rounded in the safe direction to 2 digits,
    or ``"below 1e-12"`` at rounding level (shown output carries no rounding-level digits)."""
    if 0.0 < x <= ROUNDING_LEVEL:
        return fmt_small(x)
    return fmt_upper(x, 2) if upper else fmt_lower(x, 2)


def _perturbation(sys: LinearSystem, rate: float, w: WitnessBound, pair: ScaledPair
                  ) -> Perturbation:
    tau = pair.time_scale
    lam = complex(w.eigenvalue.real / tau, w.eigenvalue.imag / tau)  # exact: tau = 2^k
    p = Perturbation(lam, frozen(np.asarray(w.vector, dtype=complex)), pair.state_scale,
                     pair.output_scale, tau, math.inf)
    ok, why, size = check_perturbation(p, sys, rate)
    if not ok:  # a flaw in the witness construction, never a verdict
        raise RuntimeError(f"internal error: the witness perturbation does not verify: {why}")
    return replace(p, size=size)


def _storable(sys: LinearSystem, rate: float, cert: RobustCertificate, pair: ScaledPair
              ) -> RobustEvidence | None:
    """The bounded-real evidence at a radius that re-verifies as stored.

    The proven radius of :func:`~obscert.verify.bounded_real.verify_bounded_real` may extend
    beyond the level it was checked at (by the proven margin of ``R``); a check *at* that
    extended radius can fail by rounding.  The stored ``delta`` is therefore the first of the
    proven radius and the levels just inside the estimate at which an explicit check passes,
    and ``lower`` what that check proves (re-checking repeats it exactly).
    """
    chk = cert.check
    assert chk is not None and cert.Y is not None and cert.L is not None
    levels = [float(chk.delta_scaled)] + [chk.estimate * math.sqrt(1.0 - s)
                                          for s in (2.0**-16, 2.0**-10, 2.0**-6, 2.0**-2)]
    for delta in levels:
        if not (delta > 0 and math.isfinite(delta)) or delta > chk.delta_scaled:
            continue
        ev = RobustEvidence("bounded-real", cert.Y, cert.L, pair.state_scale,
                            pair.output_scale, pair.time_scale, float(delta), 0.0)
        ok, _, lower = check_robust_evidence(ev, sys, rate)
        if ok and lower > 0:
            return replace(ev, lower=claimed_lower(lower))
    return None


def robust_outcome(sys: LinearSystem, rate: float, data_rtol: float, *,
                   covering_evaluations: int = DEFAULT_TOLERANCES.covering_evaluations,
                   refine_evaluations: int = DEFAULT_TOLERANCES.refine_evaluations,
                   level_set_evaluations: int = DEFAULT_TOLERANCES.level_set_evaluations,
                   level_set_refine_evaluations: int = DEFAULT_TOLERANCES.level_set_refine_evaluations
                   ) -> RobustOutcome:
    """Run the steps of the module docstring.

    Parameters
    ----------
    sys : LinearSystem
    rate : float
        Requested rate (continuous ``a >= 0``, discrete ``0 < rho <= 1``).
    data_rtol : float
        The data's relative precision: the level that decides.
    covering_evaluations, refine_evaluations : int
        Budgets of the covering step (evaluated centres, :class:`~obscert.tolerances.Tolerances`)
        when the certificate does not decide, and when it decides but the bracket is loose.
    level_set_evaluations, level_set_refine_evaluations : int
        Budgets of the continuous-time level sets (eigenvalue solves plus SVDs), likewise.
    """
    discrete = sys.discrete
    shifted = shifted_matrix(sys.A, rate, discrete)
    pair = scaled_pair(shifted, sys.C, discrete=discrete)
    err = shift_error_bound(sys.A, shifted, rate, pair)
    nu_up = float(up(pair.time_scale * pair.norm_upper))
    err_rel = float(up(err / nu_up)) if err else 0.0
    attempts: list[str] = []

    announce_phase("witness search (upper end of the distance bracket)")
    witness = witness_upper_bound(pair)
    pert = _perturbation(sys, rate, witness, pair)
    attempts.append(f"witness-search: upper {_shown(pert.size, True)}")
    if pert.size <= data_rtol:
        bracket = DistanceBracket(0.0, pert.size, pair.norm, frozen(pair.state_scale),
                                  complex(witness.eigenvalue), "not computed: the witness "
                                  "decides (upper <= data_rtol)", witness.method,
                                  **pair_scales(pair), rate=float(rate))
        return RobustOutcome(bracket, None, pert, None, None, tuple(attempts), 0, pair, rate)

    hint = witness.upper_abs / pair.time_scale
    hint_arg = hint if math.isfinite(hint) and hint > 0 else None
    # first pass: only a certificate within CERT_FLOOR of the witness is sought, without the
    # fixed-gain fallback (a weaker one would be replaced by the covering's bound anyway)
    floor = max(data_rtol, CERT_FLOOR * pert.size)
    announce_phase(f"robust certificate (Riccati gamma-iteration), witness upper end "
                   f"{_shown(pert.size, True)}")
    cert = robust_certificate(shifted, sys.C, dt=sys.dt, pair=pair, distance_hint=hint_arg,
                              min_radius=floor, fallback=floor <= data_rtol)
    solves = cert.riccati_solves
    evidence, cert_lower = _cert_evidence(sys, rate, cert, pair)
    attempts.append(_cert_attempt(cert_lower, evidence, floor > data_rtol))
    covering = level_set = None
    decided = cert_lower > data_rtol
    ls_lower = 0.0
    nu_s = float(pair.norm_upper)
    if not discrete and sys.n <= LEVEL_SET_MAX_STATES and cert_lower < LEVEL_SET_TARGET * pert.size:
        target = max(LEVEL_SET_TARGET, min(0.99, 1.25 * data_rtol / pert.size))
        level_set = level_set_lower_bound(
            pair, witness.upper_abs, target_ratio=target,
            max_evaluations=level_set_refine_evaluations if decided else level_set_evaluations,
            starts=[witness.eigenvalue / pair.time_scale])
        better = witness_after_level_set(pair, witness, level_set)
        if better is not witness:
            witness = better
            pert = _perturbation(sys, rate, witness, pair)
        # the claim is what a re-check computes: the proven lines over the stored witness's region
        lower_s = lines_lower_bound(pair, float(up(pert.size * nu_up)),
                                    [ln.x for ln in level_set.lines],
                                    [ln.level for ln in level_set.lines])
        ls_lower = max(float(down(float(down(lower_s / nu_s)) - err_rel)), 0.0) \
            if lower_s > 0 and nu_s > 0 else 0.0
        # the claim does not move with the search's path (data at rounding level)
        ls_lower = steady_level_set_lower(ls_lower, target, pert.size)
        level_set = replace(level_set, lower=steady_level_set_lower(level_set.lower, target,
                                                                    pert.size))
        attempts.append(f"level-set: lower {_shown(ls_lower, False)}, stopped by "
                        f"{level_set.stopped.value}")
        decided = decided or ls_lower > data_rtol
    level_done = level_set is not None and level_set.stopped is LevelSetStop.TARGET
    best_lower = max(cert_lower, ls_lower)
    cov_lower = 0.0
    if not level_done and (not decided or best_lower < REFINE_RATIO * pert.size):
        target = (COVERING_TARGET if decided else
                  min(DECIDE_TARGET_MAX, max(COVERING_TARGET, 1.25 * data_rtol / pert.size)))
        run = CoveringRun(float(witness.upper_abs), float(target),
                          refine_evaluations if decided else covering_evaluations)
        announce_phase(f"covering (lower end), budget {run.max_evaluations} centres, target "
                       f"lower >= {run.target_ratio:.2g} upper")
        covering = covering_lower_bound(pair, run.upper_abs, target_ratio=run.target_ratio,
                                        max_evaluations=run.max_evaluations)
        attempts.append(f"covering: lower {_shown(covering.lower, False)}, stopped by "
                        f"{covering.stopped}")
        better = witness_after_covering(pair, witness, covering)
        if better is not witness:
            witness = better
            pert = _perturbation(sys, rate, witness, pair)
        cov_lower = max(float(down(covering.lower - err_rel)), 0.0)
    if max(cov_lower, ls_lower) <= data_rtol and cert_lower <= data_rtol and floor > data_rtol:
        # undecided: every certificate above data_rtol counts now
        announce_phase("robust certificate, every radius above data_rtol")
        deep = robust_certificate(shifted, sys.C, dt=sys.dt, pair=pair,
                                  distance_hint=hint_arg, min_radius=data_rtol)
        solves += deep.riccati_solves
        deep_ev, deep_lower = _cert_evidence(sys, rate, deep, pair)
        attempts.append(_cert_attempt(deep_lower, deep_ev, False))
        if deep_lower > cert_lower:
            cert, evidence, cert_lower = deep, deep_ev, deep_lower
    kind = LowerBoundMethod.BOUNDED_REAL if evidence is not None else LowerBoundMethod.NONE
    if covering is not None and cov_lower > cert_lower and cov_lower >= ls_lower:
        kind = LowerBoundMethod.COVERING
        evidence = RobustEvidence("covering", None, None, pair.state_scale,
                                  pair.output_scale, pair.time_scale, 0.0,
                                  claimed_lower(cov_lower), pert, run)
    elif level_set is not None and ls_lower > cert_lower and ls_lower > cov_lower:
        kind = LowerBoundMethod.LEVEL_SET
        evidence = RobustEvidence("level-set", None, None, pair.state_scale,
                                  pair.output_scale, pair.time_scale, 0.0,
                                  claimed_lower(ls_lower), pert, None,
                                  frozen(np.array([ln.x for ln in level_set.lines])),
                                  frozen(np.array([ln.q for ln in level_set.lines])))
    P, L = bounded_real_candidate(cert, rate, discrete)
    bracket = bracket_from_parts(witness, cert, covering, level_set)
    lower = evidence.lower if evidence is not None else 0.0
    if lower > pert.size:
        raise RuntimeError(f"internal error: proven lower bound {lower!r} exceeds proven upper "
                           f"bound {pert.size!r} of the distance to non-detectability")
    bracket = replace(bracket, lower=lower, upper=pert.size, rate=float(rate), lower_kind=kind)
    gain_lower = cert_lower if P is not None else 0.0
    return RobustOutcome(bracket, evidence, pert, P, L, tuple(attempts), solves, pair, rate,
                         gain_lower)


def _cert_evidence(sys: LinearSystem, rate: float, cert: RobustCertificate, pair: ScaledPair
                   ) -> tuple[RobustEvidence | None, float]:
    """The storable bounded-real evidence of ``cert`` and the lower bound it proves."""
    if cert.ok and cert.check is not None and cert.Y is not None and cert.L is not None:
        ev = _storable(sys, rate, cert, pair)
        return ev, (ev.lower if ev is not None else 0.0)
    return None, 0.0


def _cert_attempt(lower: float, evidence: RobustEvidence | None, floored: bool) -> str:
    if evidence is not None:
        return f"robust-certificate: radius {_shown(lower, False)} proven"
    return ("robust-certificate: none proven" + (" near the witness" if floored else "")
            + " (the details are in distance.lower_method)")
