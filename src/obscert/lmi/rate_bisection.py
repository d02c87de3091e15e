"""Bisection for the largest decay rate of the common-P observer LMI.

The decay family of :mod:`obscert.lmi.observer_problem` (:func:`~obscert.lmi.observer_problem.decay_parts`)
has one rate parameter ``t``: continuous ``half_plane(a)`` with ``t = a``, discrete
``disk(0, rho)`` with ``t = 1 - rho``.  Feasibility is monotone in ``t`` (a larger rate is
a smaller region), so :func:`max_rate_lmi` bisects on ``t`` with one compiled
:class:`~obscert.lmi.observer_problem.ObserverProblem`, recording every step (:class:`RateStep`)
in a :class:`RateSearch`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from ..errors import ModelError
from .observer_problem import ObserverLmiSolution, ObserverProblem
from .solver import ClarabelSettings

__all__ = ["RateStep", "RateSearch", "max_rate_lmi"]


@dataclass(frozen=True, eq=False)
class RateStep:
    """One rate parameter tried and whether its candidate was accepted."""

    t: float
    accepted: bool
    status: str


@dataclass(frozen=True, eq=False)
class RateSearch:
    """Outcome of :func:`max_rate_lmi`.

    ``best`` is the accepted solution with the largest ``t`` (``None`` when even ``lower``
    failed); ``last`` the last solution tried; ``upper`` the smallest rejected ``t`` (or the
    a-priori supremum, never solved).
    """

    best: ObserverLmiSolution | None
    last: ObserverLmiSolution
    upper: float
    steps: tuple[RateStep, ...] = field(default_factory=tuple)


def max_rate_lmi(
    problem: ObserverProblem,
    *,
    lower: float,
    upper: float,
    tol: float,
    accept: Callable[[ObserverLmiSolution], bool] | None = None,
    settings: ClarabelSettings | None = None,
) -> RateSearch:
    """Bisection for the largest accepted rate parameter ``t`` in ``[lower, upper)``.

    Feasibility of the decay family is monotone in ``t`` (a larger rate is a smaller
    region), so bisection applies.  ``upper`` is an a-priori supremum (the structural bound
    from the unobservable eigenvalues, or a cap) and is never solved.  ``accept`` decides
    a candidate (default :attr:`ObserverLmiSolution.float_feasible`); pass a verifier so
    the search runs on verified candidates.
    """
    if not (math.isfinite(lower) and math.isfinite(upper) and lower < upper):
        raise ModelError(f"rate search needs finite lower < upper, found {lower!r}, {upper!r}")
    if not tol > 0.0:
        raise ModelError(f"rate search tolerance must be positive, found {tol!r}")
    ok = accept if accept is not None else (lambda s: s.float_feasible)
    steps: list[RateStep] = []

    def trial(t: float) -> tuple[ObserverLmiSolution, bool]:
        sol = problem.solve(t, settings)
        good = bool(sol.P is not None and sol.L is not None and ok(sol))
        steps.append(RateStep(t, good, sol.outcome.status.name))
        return sol, good

    sol, good = trial(lower)
    if not good:
        return RateSearch(None, sol, lower, tuple(steps))
    best, last, lo, hi = sol, sol, lower, upper
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        last, good = trial(mid)
        if good:
            best, lo = last, mid
        else:
            hi = mid
    return RateSearch(best, last, hi, tuple(steps))
