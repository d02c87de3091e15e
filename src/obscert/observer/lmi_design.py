"""Decay and region observer designs: one LMI run on balanced data, verified on the original.

A single-system decay design at a fixed rate without a gain bound first tries the shifted
Riccati route (:func:`obscert.observer.riccati_designs.decay_candidate`: the filter CARE of
``(A + a I, C)``, the DARE of ``(A / rho, C)``), checked by the same
:func:`~obscert.observer.design_check.check_design_data` as the LMI's candidate; the LMI runs
only when it fails (``verification["structured"]`` says what it did).  Pole regions, vertex
sets, gain bounds and ``maximize_decay`` go to the LMI directly.

For ``x_hat' = A x_hat + L (y - C x_hat)`` the objectives are

* ``"decay"``: every eigenvalue of ``A - L C`` in ``Re < -a`` (continuous) or ``|z| < rho``
  (discrete), the regions ``half_plane(a)`` / ``disk(0, rho)``, certified by a Lyapunov
  (Stein) inequality (:func:`obscert.verify.verify_lyapunov`);
* ``"region"``: every eigenvalue in an LMI region (:mod:`obscert.lmi.regions`), certified by
  the Chilali-Gahinet inequality (IEEE TAC 41(3), 1996, Theorem 2.2;
  :func:`obscert.observer.region_check.verify_region`).

With several vertices ``(A_i, C_i)`` one gain and one common ``P`` must serve every vertex
(:mod:`obscert.lmi.observer_problem`).  The LMIs are solved on balanced data: one common
power-of-two diagonal scaling from the elementwise maximum of the vertices
(:func:`obscert.lmi.observer_problem.common_scaling`, :func:`obscert.structure.balance_pair`) and,
in continuous time, a power-of-two time scale; a candidate is mapped back exactly and
verified on the original data of every vertex (:func:`obscert.observer.design_check.check_design_data`).

Before any solve, an unobservable mode outside the region is looked for
(:func:`obscert.observer.design_check.find_obstruction`): it is an eigenvalue of ``A - L C`` for
every gain ``L`` (Hautus 1969), so its verified witness makes the design ``"infeasible"``.
For the same reason the best decay rate any gain allows is ``a* = -max Re lambda``
(``rho* = max |lambda|``) over the unobservable modes; ``maximize_decay`` bisects on verified
candidates up to that supremum (:func:`obscert.lmi.rate_bisection.max_rate_lmi`), stopping at the
relative width :data:`DECAY_RTOL`.  When no candidate verifies, an infeasible common-P LMI of
a vertex subset is confirmed by its Farkas certificate
(:func:`obscert.lmi.vertex_duals.check_dual`), else the design is ``"inconclusive"`` with the
reason and the raw solver status.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..arrays import frozen
from ..errors import ModelError
from ..system import LinearSystem
from ..tolerances import fmt_small
from .design import DesignVerdict, ObserverDesign

if TYPE_CHECKING:  # obscert.lmi loads cvxpy: imported where needed, so `import obscert` stays light
    from ..lmi.regions import Region

__all__ = ["lmi_design", "DECAY_RTOL"]

#: Relative width at which ``maximize_decay`` stops bisecting (of the a-priori supremum).
DECAY_RTOL = 1e-3


def _structural_sup(reports: list[Any], discrete: bool) -> float:
    """Best rate parameter any gain allows: ``a*`` (continuous) or ``1 - rho*`` (discrete)."""
    sup = math.inf
    for rep in reports:
        eigs = np.asarray(rep.unobservable_eigenvalues)
        if eigs.size:
            sup = min(sup, 1.0 - float(np.max(np.abs(eigs))) if discrete else -float(np.max(eigs.real)))
    return sup


class _LmiRun:
    """One decay/region design: solver coordinates, candidate evaluation, failure analysis."""

    def __init__(self, systems: tuple[LinearSystem, ...], objective: str, region: Region,
                 max_gain_norm: float | None, settings: Any) -> None:
        from ..lmi import observer_problem as syn

        self.syn, self.systems, self.objective = syn, systems, objective
        self.discrete = systems[0].discrete
        self.region, self.max_gain_norm, self.settings = region, max_gain_norm, settings
        self.sc = syn.common_scaling([(s.A, s.C) for s in systems], self.discrete)
        self.gain = None if max_gain_norm is None else syn.GainScaling(
            max_gain_norm, self.sc.state_scale, self.sc.output_scale, self.sc.time_scale)

    def rate_of(self, t: float) -> float:
        """Decay rate of the bisection parameter (``a = t``; discrete ``rho = 1 - t``)."""
        return 1.0 - t if self.discrete else t

    def evaluate(self, sol: Any, rate: float | None, region: Region) -> tuple[Any, Any, Any]:
        """Map a candidate back and verify it on the original data of every vertex."""
        from .design_check import check_design_data

        P, L = self.sc.gram_to_original(sol.P), self.sc.gain_to_original(sol.L)
        if not (np.all(np.isfinite(P)) and np.all(np.isfinite(L))):
            return P, L, None
        return P, L, check_design_data(self.systems, self.objective, P, L, rate=rate,
                                       region=region, max_gain_norm=self.max_gain_norm)

    def fixed(self, rate: float | None) -> tuple[Any, Any]:
        """Solve for the fixed region; ``(solution, (P, L, check) or None)``."""
        parts = self.syn.region_parts(self.region, self.sc.time_scale)
        sol = self.syn.ObserverProblem(self.sc.pairs, parts, self.gain).solve(0.0, self.settings)
        if sol.P is None or sol.L is None:
            return sol, None
        P, L, chk = self.evaluate(sol, rate, self.region)
        return sol, ((P, L, chk) if chk is not None and chk.ok else None)

    def maximize(self, rate: float, reports: list[Any]) -> tuple[Any, Any, float, tuple]:
        """Bisect on verified candidates; ``(solution, found, certified rate, steps)``."""
        from ..lmi.rate_bisection import max_rate_lmi
        from ..lmi.regions import decay_region

        lower = 1.0 - rate if self.discrete else rate
        sup = _structural_sup(reports, self.discrete)
        upper = sup if math.isfinite(sup) else (1.0 if self.discrete else 8.0 * self.sc.time_scale)
        problem = self.syn.ObserverProblem(self.sc.pairs, self.syn.decay_parts(
            self.discrete, self.sc.time_scale), self.gain)
        if not upper > lower:
            return problem.solve(lower, self.settings), None, rate, ()
        cache: dict[float, tuple[Any, Any, Any]] = {}

        def accept(sol: Any) -> bool:
            r = self.rate_of(sol.t)
            cache[sol.t] = self.evaluate(sol, r, decay_region(r, self.discrete))
            return cache[sol.t][2] is not None and cache[sol.t][2].ok

        search = max_rate_lmi(problem, lower=lower, upper=upper, settings=self.settings,
                              tol=DECAY_RTOL * max(abs(upper), abs(lower)), accept=accept)
        steps = tuple((self.rate_of(s.t), s.accepted, s.status) for s in search.steps)
        if search.best is None:
            return search.last, None, rate, steps
        return search.best, cache[search.best.t], self.rate_of(search.best.t), steps

    def explain(self, sol: Any, rate: float | None, notes: list[str], base: dict[str, Any],
                verification: dict[str, Any]) -> ObserverDesign:
        """The verdict when no candidate verified: a checked Farkas subset, or inconclusive."""
        from ..lmi.vertex_duals import check_dual, infeasible_subset

        syn, out = self.syn, sol.outcome
        if sol.P is not None and sol.L is not None:
            chk = self.evaluate(sol, rate, self.region)[2]
            notes.append("candidate failed verification: " + (chk.reason if chk else "non-finite entries"))
        if out.status.infeasible_like and self.gain is None and len(self.systems) > 1:
            parts = syn.region_parts(self.region, self.sc.time_scale)
            subset, sub, count = infeasible_subset(list(self.sc.pairs), parts, settings=self.settings)
            if subset is not None and sub is not None and sub.duals is not None:
                dual = check_dual([self.sc.pairs[i] for i in subset], parts, 0.0, sub.duals)
                verification["dual"] = {"residual_y": dual.residual_y,
                                        "residual_psd": dual.residual_psd, "solves": count}
                text = (f"no common P exists for vertices {list(subset)}: the common-Lyapunov "
                        "region LMI is infeasible for that subset")
                base["breaking_vertices"] = subset
                if dual.ok:
                    return ObserverDesign(
                        verdict=DesignVerdict.INFEASIBLE, verification=verification,
                        details={"duals": sub.duals}, **base,
                        reason=(f"{text} (Farkas certificate checked: residuals "
                                f"{dual.residual_y:.1e}, {dual.residual_psd:.1e}); a common gain "
                                "with vertex-dependent P may still exist"))
                notes.append(f"{text} by the solver's claim, but {dual.reason}")
        if out.status.infeasible_like and self.gain is not None:
            notes.append("the gain-bound LMI is only sufficient (conservative up to cond(P)): its "
                         "infeasibility does not prove that no gain with that norm exists")
        notes.append(f"solver: {out.message or out.status.name} (raw status {out.raw_status!r})")
        return ObserverDesign(verdict=DesignVerdict.INCONCLUSIVE, verification=verification,
                              reason="no verified design: " + "; ".join(notes), **base)


def lmi_design(systems: tuple[LinearSystem, ...], objective: str, *, decay_rate: float | None,
               region: Region | None, maximize: bool, max_gain_norm: float | None,
               settings: Any, tol: Any) -> ObserverDesign:
    """A ``"decay"`` or ``"region"`` design for validated vertices, with its verdict.

    Parameters
    ----------
    systems : tuple of LinearSystem
        The vertices (one system for a single design), sharing ``n``, ``p`` and ``dt``.
    objective : {"decay", "region"}
    decay_rate : float or None
        ``"decay"``: ``a`` (continuous) or ``rho`` (discrete), checked by
        :func:`obscert.verify.inputs.time_domain`; with ``maximize`` the least rate accepted.
    region : Region or None
        ``"region"``: the region; it must lie in the stability region of the time domain.
    maximize : bool
        Bisect for the largest certified decay rate.
    max_gain_norm : float or None
        Bound on ``||L||_2`` (a sufficient LMI, verified afterwards).
    settings : ClarabelSettings or None
    tol : Tolerances or None
        Rank and stability thresholds of the structural analysis.

    Returns
    -------
    ObserverDesign
        Without ``seconds`` (set by the caller).

    Raises
    ------
    ModelError
        For a region that is not provably inside the stability region.
    """
    from ..lmi.regions import decay_region
    from ..structure.observability import observability
    from ..tolerances import DEFAULT_TOLERANCES
    from ..verify.inputs import time_domain
    from .design_check import find_obstruction

    tol = DEFAULT_TOLERANCES if tol is None else tol
    discrete = systems[0].discrete
    rate = None
    if objective == "decay":
        _, rate = time_domain(systems[0].dt, decay_rate)
        region = decay_region(rate, discrete)
    assert region is not None
    if not region.stable(discrete):
        where = "the open unit disk" if discrete else "the open left half-plane"
        hint = "a disk(c, r) with |c| + r <= 1" if discrete else "an intersection with half_plane(0)"
        raise ModelError(f"region {region.describe()} is not provably inside {where}; use {hint}")
    multi = len(systems) > 1
    base: dict[str, Any] = dict(objective=objective, systems=systems, max_gain_norm=max_gain_norm,
                                region=region)
    verification: dict[str, Any] = {"mode": "rigorous-float", "rank_rtol": tol.rank_rtol}
    reports = [observability(s, tol) for s in systems]
    witness, near = find_obstruction(systems, reports, region, tol)
    if witness is not None:
        where = f"vertex {witness.vertex}: " if multi else ""
        return ObserverDesign(
            verdict=DesignVerdict.INFEASIBLE, witness=witness, verification=verification,
            breaking_vertices=(witness.vertex,) if multi else None, **base,
            reason=(f"{where}the unobservable mode {witness.eigenvalue:.6g} lies outside the region "
                    f"{region.describe()} (depth {witness.depth:.3g}); it is an eigenvalue of A - L C "
                    f"for every gain L (witness backward error {fmt_small(witness.backward_error)})"))
    # --- structured route: shifted CARE / scaled DARE, verified as the SDP's result is
    # (obscert.observer.riccati_designs); the SDP below only when it fails or does not apply
    if objective == "decay" and not maximize and not multi and max_gain_norm is None:
        from .riccati_designs import decay_candidate

        assert rate is not None
        cand, cand_chk = decay_candidate(systems[0], reports[0], rate)
        verification["structured"] = cand.to_dict()
        if cand_chk is not None and cand_chk.ok and cand.L is not None and cand.P is not None:
            verification.update(cand_chk.to_dict())
            eig0 = np.linalg.eigvals(systems[0].A - cand.L @ systems[0].C)
            return ObserverDesign(verdict=DesignVerdict.DESIGNED, reason="", L=frozen(cand.L),
                                  P=frozen(cand.P), closed_loop_eigenvalues=frozen(eig0),
                                  bound=rate, verification=verification, details=cand, **base)
    # --- end of the structured route
    run = _LmiRun(systems, objective, region, max_gain_norm, settings)
    if maximize:
        assert rate is not None
        sol, found, rate_found, steps = run.maximize(rate, reports)
        base["steps"] = steps
        sup = _structural_sup(reports, discrete)
        # what no gain can beat: a* = -max Re, rho* = max |.| of the unobservable modes
        verification["decay_supremum"] = None if not math.isfinite(sup) else run.rate_of(sup)
        if found is not None:
            rate, base["region"] = rate_found, decay_region(rate_found, discrete)
    else:
        sol, found = run.fixed(rate)
        if (found is None and objective == "decay" and not multi and max_gain_norm is None
                and rate is not None):
            from .shifted_decay import verified_shifted_decay

            got = verified_shifted_decay(systems[0], rate, tol)
            if got is not None:
                found, verification["candidate"] = got[:3], got[3]
    base["outcome"] = sol.outcome
    if found is None:
        return run.explain(sol, run.rate_of(sol.t) if maximize else rate, list(near), base,
                           verification)
    P, L, chk = found
    verification.update(chk.to_dict())
    eigs = np.array([np.linalg.eigvals(s.A - L @ s.C) for s in systems])
    return ObserverDesign(verdict=DesignVerdict.DESIGNED, reason="", L=frozen(L), P=frozen(P),
                          closed_loop_eigenvalues=frozen(eigs if multi else eigs[0]),
                          bound=rate, verification=verification, **base)
