"""``max_decay_rate(sys)``: the best decay rate any observer gain can achieve, certified.

The unobservable eigenvalues are eigenvalues of every ``A - L C`` (the Kalman
decomposition: ``L`` only acts on the observable block), so the supremum over gains of the
decay rate is set by them: continuous time ``-max Re eig(A22)`` (infinite for an
observable pair), discrete time ``max |eig(A22)|`` (0 for an observable pair).  A
certificate at a rate just inside the supremum is produced by
:func:`obscert.certify_detectability`, and an LMI bisection on the balanced, time-scaled
data cross-checks the structural supremum (solver hints, not certificates).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from ..entry import entry_point
from ..structure.balance import nearest_power_of_two
from ..structure.observability import observability
from ..system import LinearSystem
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from .certificate import DetectabilityCertificate, Verdict
from .lyapunov_pair import decay_headroom
from .pipeline import certify_detectability

__all__ = ["MaxDecayRate", "MaxRateShortfall", "max_decay_rate"]

FURTHER_INSIDE = (0.1, 0.5)
"""After ``rtol`` and ``10 rtol`` inside the supremum, the ladder of rates sought steps 10 %
and 50 % of the way inside (a weakly observable mode makes the rates near the supremum need
gains too large to verify)."""
OBSERVABLE_FACTORS = (0.5, 0.9, 0.99, 0.999, 0.9999)
"""Discrete time, an observable pair (supremum 0): the factors ``rho`` sought, best first."""
OBSERVABLE_RATES = (10.0, 1.0, 0.1, 0.01, 0.001)
"""Continuous time, an observable pair (no supremum): the rates sought, as multiples of
``||A||_2``, best first."""
CONSISTENCY_RTOL = 1e-9
"""The LMI's bracket of the supremum is consistent with the structural one within its own
width plus this (relative): floating-point agreement, reported, never a verdict."""


class MaxRateShortfall(str, Enum):
    """Why :func:`max_decay_rate` certified no rate (``MaxDecayRate.shortfall``)."""

    NOT_DETECTABLE = "not_detectable"
    """An unobservable mode on or beyond the stability boundary: no gain reaches any rate."""
    NOT_VERIFIED = "not_verified"
    """A rate below the supremum exists, but no certificate at the rates tried verified."""

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True, eq=False)
class MaxDecayRate:
    """The best decay rate any observer gain can achieve, and what certifies it.

    Attributes
    ----------
    supremum : float
        From the structure: continuous ``-max Re eig(A22)`` (``inf`` when observable);
        discrete ``max |eig(A22)|`` (0 when observable).  The unobservable eigenvalues are
        eigenvalues of every ``A - L C``, so no gain does better; the strict inequality of
        a certificate reaches any rate below it, not the supremum itself.
    certified : DetectabilityCertificate or None
        A verified certificate at a rate close to the supremum (within ``rtol``).
    lmi_bracket : (float, float) or None
        Cross-check by LMI bisection: the interval between the best rate the LMI solved
        and the first it could not (solver hints, not certificates).
    consistent : bool
        Whether the LMI bracket contains the structural supremum (within its width);
        False also when the bisection could not produce both ends.
    shortfall : MaxRateShortfall or None
        Why nothing was certified (``None`` when ``certified`` is set).
    reason : str
        Empty when a rate was certified and the cross-check agrees; otherwise what failed
        (the last certificate's reason, or the cross-check's disagreement).
    targets : tuple of float
        The rates at which a certificate was sought, in order.
    """

    supremum: float
    certified: DetectabilityCertificate | None
    lmi_bracket: tuple[float, float] | None
    consistent: bool
    shortfall: MaxRateShortfall | None = None
    reason: str = ""
    targets: tuple[float, ...] = ()


@entry_point()
def max_decay_rate(sys: LinearSystem, *, rtol: float = 1e-3, lmi_check: bool = True,
                   tol: Tolerances | None = None) -> MaxDecayRate:
    """Largest decay rate achievable by ``A - L C`` over all gains L.

    Parameters
    ----------
    sys : LinearSystem
    rtol
        The certificate is sought at ``(1 - rtol)`` times the supremum (continuous) or
        ``sup + rtol (1 - sup)`` (discrete), then further inside while none verifies
        (``targets``); ``shortfall`` and ``reason`` say why when none does.
    lmi_check
        Cross-check with an LMI bisection on the balanced, time-scaled data.
    """
    tol = DEFAULT_TOLERANCES if tol is None else tol
    rep = observability(sys, tol)
    sup = decay_headroom(rep)
    cert: DetectabilityCertificate | None = None
    tried: list[float] = []
    for target in _targets(sys, sup, rtol):
        tried.append(target)
        cert = certify_detectability(sys, decay_rate=target, tol=tol, robust=False)
        if cert.verdict is not Verdict.INCONCLUSIVE:
            break
    if not tried:  # no rate below the supremum: the plain decision says why
        cert = certify_detectability(sys, tol=tol, robust=False)
    bracket = None
    consistent = True
    if lmi_check and sup != float("inf") and (sys.discrete or sup > 0):
        from ..lmi.detectability import max_decay_rate_lmi

        bal = rep.balancing
        As, Cs = np.asarray(bal.A), np.asarray(bal.C)
        if sys.discrete:
            res = max_decay_rate_lmi(As, Cs, discrete=True)
            # lmi/ states discrete rates as a = 1 - rho
            ends = [1.0 - x for x in (res.lower, res.upper) if x is not None]
        else:
            t = nearest_power_of_two(bal.norm_A)
            res = max_decay_rate_lmi(As / t, Cs, discrete=False)
            ends = [x * t for x in (res.lower, res.upper) if x is not None]
        if len(ends) == 2:
            lo, hi = min(ends), max(ends)
            bracket = (lo, hi)
            slack = (hi - lo) + CONSISTENCY_RTOL * max(1.0, abs(sup))
            consistent = lo - slack <= sup <= hi + slack
        else:
            consistent = False
    ok_cert = cert if cert is not None and cert.verdict == Verdict.DETECTABLE else None
    shortfall, reason = None, ""
    if ok_cert is None:
        if cert is not None and cert.verdict is Verdict.NOT_DETECTABLE:
            shortfall = MaxRateShortfall.NOT_DETECTABLE
            reason = ("the pair is not detectable: an unobservable mode on or beyond the stability "
                      "boundary is an eigenvalue of every A - L C, so no gain reaches any rate"
                      + (f" ({cert.reason})" if cert is not None and cert.reason else ""))
        else:
            shortfall = MaxRateShortfall.NOT_VERIFIED
            rates = ", ".join(f"{t:.6g}" for t in tried)
            reason = (f"no certificate verified at the rates tried ({rates}); the last one: "
                      f"{cert.reason if cert is not None else 'not run'}")
    if not consistent:
        why = ("the LMI cross-check gave no bracket" if bracket is None else
               f"the LMI cross-check bracket [{bracket[0]:.6g}, {bracket[1]:.6g}] does not "
               f"contain the structural supremum {sup:.6g}")
        reason = f"{reason}; {why}" if reason else why
    return MaxDecayRate(sup, ok_cert, bracket, consistent, shortfall, reason, tuple(tried))


def _targets(sys: LinearSystem, sup: float, rtol: float) -> list[float]:
    """The rates at which a certificate is sought, best first: just inside the supremum,
    then further inside (a weakly observable mode makes the rates near the supremum need
    gains too large to verify).  An observable pair has no supremum (continuous) or the
    supremum 0 (discrete): the ladder then starts at ``10 ||A||`` (resp. ``rho = 0.5``).
    Empty when no rate is below the supremum (not detectable)."""
    if sys.discrete:
        if sup >= 1.0:
            return []
        if sup > 0:
            return [sup + f * (1.0 - sup) for f in (rtol, 10 * rtol, *FURTHER_INSIDE)]
        return list(OBSERVABLE_FACTORS)
    if math.isfinite(sup):
        if sup <= 0:
            return []
        return [(1.0 - f) * sup for f in (rtol, 10 * rtol, *FURTHER_INSIDE)]
    big = float(np.linalg.norm(sys.A, 2))
    return [f * big for f in OBSERVABLE_RATES] if big > 0 else [1.0]
