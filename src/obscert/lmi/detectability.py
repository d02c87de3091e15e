"""Detectability LMIs, their Farkas alternative, and decay-rate bisection.

Data are expected ALREADY BALANCED and time-scaled (entries of order one, see
:mod:`obscert.structure.balance`); nothing here rescales.  Every result is a *candidate*:
the certificate is what :mod:`obscert.verify.lyapunov` re-checks on the original data.

Primal (observer) form, with ``Y = P L`` so that ``P (A - L C) = P A - Y C``:

* continuous, decay rate ``a``:  ``P >= I``,  ``He(P A - Y C) + 2 a P <= -I``
  (``He(X) = X + X'``), hence ``(A - LC)' P + P (A - LC) <= -2 a P - I < -2 a P``;
* discrete, contraction ``rho = 1 - a`` (``a`` in ``(-inf, 1)``, so ``a`` is the distance
  of the spectrum to the unit circle exactly as in :class:`obscert.tolerances.Tolerances`):
  ``P >= I`` and ``[[rho^2 P - I, M'], [M, P]] >= 0`` with ``M = P A - Y C``.  By the Schur
  complement (``P > 0``) this is ``rho^2 P - I - M' P^{-1} M >= 0``, i.e.
  ``(A - LC)' P (A - LC) <= rho^2 P - I < rho^2 P``.

Both are homogeneous normalisations of the strict LMIs ``P > 0, He(P(A-LC)) + 2aP < 0``
(resp. ``(A-LC)'P(A-LC) < rho^2 P``): any strictly feasible ``(P, Y)`` scaled by a large
``t > 0`` satisfies them, so they are feasible exactly when some ``L`` places every
eigenvalue of ``A - L C`` in ``Re < -a`` (resp. ``|lambda| < rho``), i.e. when every
unobservable eigenvalue of ``(A, C)`` lies there (Boyd, El Ghaoui, Feron, Balakrishnan,
"Linear Matrix Inequalities in System and Control Theory", SIAM 1994, sections 2.2 and 5.2).

Dual (Farkas) alternative (Balakrishnan & Vandenberghe, "Semidefinite programming duality
and linear time-invariant systems", IEEE TAC 48(1), 2003): the pair is *not* detectable at
rate ``a`` exactly when some ``W >= 0``, ``W != 0`` has ``C W = 0`` and
``A W + W A' + 2 a W >= 0`` (discrete ``A W A' - rho^2 W >= 0``).  Sufficiency: for any
``L``, ``C W = 0`` gives ``(A-LC) W + W (A-LC)' = A W + W A'`` (resp.
``(A-LC) W (A-LC)' = A W A'``), which contradicts ``W = -int e^{(A_L + a)t} Q e^{..} dt <= 0``
(resp. ``W <= rho^{-2k} A_L^k W A_L'^k -> 0``).  An unobservable eigenvector ``v`` with
``Re lambda >= -a`` gives ``W = Re(v v*)``.  obscert imposes ``C W = 0`` rather than
``C W C' = 0``: the two are equivalent for ``W >= 0`` (``C W C' = 0 <=> C W^{1/2} = 0``) but
a residual ``||C W C'|| = e`` only bounds ``||C W||`` by ``sqrt(e ||W||)``, so the linear form
keeps the certificate's accuracy at the solver's tolerance instead of its square root.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen_or_none
from ..errors import ModelError
from ..system import as_real_matrix, as_square_matrix
from .sdp_cost import SdpCostEstimate, sdp_cost_estimate
from .solver import ClarabelSettings, SolveOutcome, solve

__all__ = ["LmiSolution", "DualSolution", "DecayStep", "MaxDecayRate", "detectability_lmi",
           "detectability_dual", "max_decay_rate_lmi", "plain_detectability_sdp",
           "detectability_lmi_cost"]

#: Relative cut-off of the pseudo-inverse in the discrete dual extraction (see LmiSolution).
#: A heuristic for *extracting* a candidate W; the candidate is verified afterwards.
DUAL_PINV_RCOND = 1e-6


@dataclass(frozen=True, eq=False)
class LmiSolution:
    """Outcome of a primal detectability LMI.

    Attributes
    ----------
    outcome
        What the solver did (:class:`obscert.lmi.SolveOutcome`).
    P, Y, L
        Candidate ``P``, ``Y`` and gain ``L = P^{-1} Y`` (read-only), ``None`` when the
        solver left no primal point.  Present also after iteration/time limits: only
        verification decides.
    decay_rate, discrete
        The rate ``a`` imposed and the time domain.
    dual_W
        After an infeasibility claim: the Farkas candidate ``W`` (trace 1) read from the
        multipliers.  Continuous time: the multiplier of the Lyapunov constraint; from the
        Lagrangian it satisfies ``C W = 0`` (the ``Y`` terms) and
        ``A W + W A' + 2 a W = Z_1 >= 0`` (``Z_1`` the multiplier of ``P >= I``).  Discrete
        time: with the block multiplier ``[[W11, X'], [X, V]]``, the Lagrangian gives
        ``X C' = 0`` and ``Z_1 + rho^2 W11 + V + A X' + X A' = 0``; then ``W = X' V^+ X``
        satisfies ``C W = 0`` and ``A W A' - rho^2 W >= (A K + I) V (A K + I)' >= 0`` with
        ``K = X' V^+`` (``V^+`` taken with relative cut-off :data:`DUAL_PINV_RCOND`).
    p_min_eig, residual_min_eig
        Plain numpy diagnostics (not rigorous): ``lambda_min(P)`` and ``lambda_min(R)`` with
        ``R = -(He(P (A - L C)) + 2 a P)`` or ``rho^2 P - (A-LC)' P (A-LC)``.
    """

    outcome: SolveOutcome
    P: NDArray[np.float64] | None
    Y: NDArray[np.float64] | None
    L: NDArray[np.float64] | None
    decay_rate: float
    discrete: bool
    dual_W: NDArray[np.float64] | None = None
    p_min_eig: float | None = None
    residual_min_eig: float | None = None

    @property
    def float_feasible(self) -> bool:
        """Solver solved-like and both numpy diagnostics positive (a hint, not a proof)."""
        return (self.outcome.status.solved_like and self.p_min_eig is not None
                and self.residual_min_eig is not None
                and self.p_min_eig > 0.0 and self.residual_min_eig > 0.0)


@dataclass(frozen=True, eq=False)
class DualSolution:
    """Outcome of :func:`detectability_dual`: ``W`` (trace 1, read-only) or ``None``."""

    outcome: SolveOutcome
    W: NDArray[np.float64] | None
    decay_rate: float
    discrete: bool


@dataclass(frozen=True, eq=False)
class DecayStep:
    """One rate tried by :func:`max_decay_rate_lmi` and whether it counted as feasible."""

    decay_rate: float
    feasible: bool
    status: str


@dataclass(frozen=True, eq=False)
class MaxDecayRate:
    """Bracket of the largest decay rate of :func:`max_decay_rate_lmi`.

    ``lower`` is the largest rate with a solved-like, float-feasible candidate
    (``lower_solution``), ``None`` if the smallest rate tried failed.  ``upper`` is the
    smallest rate found infeasible or failed (``upper_solution``; in discrete time the
    a-priori end ``a = 1``, ``rho = 0``, is not solved), ``None`` when every rate up to the
    cap was feasible (``bounded`` False).  The verified value is the caller's job.
    """

    lower: float | None
    upper: float | None
    lower_solution: LmiSolution | None
    upper_solution: LmiSolution | None
    steps: tuple[DecayStep, ...]
    discrete: bool
    tol: float

    @property
    def bounded(self) -> bool:
        """Whether an infeasible-or-failed upper end was found."""
        return self.upper is not None


def _pair(A: ArrayLike, C: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    a = as_square_matrix("A", A)
    return a, as_real_matrix("C", C, (None, a.shape[0]))


def _rate(decay_rate: float, discrete: bool) -> float:
    if isinstance(decay_rate, bool) or not isinstance(decay_rate, (int, float, np.number)):
        raise ModelError(f"decay_rate must be a real number, found {decay_rate!r}")
    a = float(decay_rate)
    if not math.isfinite(a):
        raise ModelError(f"decay_rate must be finite, found {decay_rate!r}")
    if discrete and a >= 1.0:
        raise ModelError(
            f"discrete decay_rate a must be < 1 (contraction rho = 1 - a > 0), found {a!r}")
    return a


def _sym(X: cp.Expression) -> cp.Expression:
    """Symmetric part; cvxpy's ``>>`` would constrain only this, silently."""
    return (X + X.T) / 2


class _Primal:
    """The primal LMI with the rate as a DPP parameter (re-solved without recompiling)."""

    def __init__(self, A: NDArray, C: NDArray, discrete: bool) -> None:
        n, p = A.shape[0], C.shape[0]
        self.A, self.C, self.discrete = A, C, discrete
        self.P = cp.Variable((n, n), symmetric=True, name="P")
        self.Y = cp.Variable((n, p), name="Y")
        self.rate = cp.Parameter(nonneg=discrete, name="rho2" if discrete else "two_a")
        eye = np.eye(n)
        M = self.P @ A - self.Y @ C
        self.p_con = _sym(self.P - eye) >> 0
        if discrete:
            block = cp.bmat([[self.rate * self.P - eye, M.T], [M, self.P]])
            self.lmi_con = _sym(block) >> 0
        else:
            self.lmi_con = _sym(-(M + M.T) - self.rate * self.P - eye) >> 0
        self.problem = cp.Problem(cp.Minimize(0), [self.p_con, self.lmi_con])

    def solve(self, a: float, settings: ClarabelSettings | None) -> LmiSolution:
        self.rate.value = (1.0 - a) ** 2 if self.discrete else 2.0 * a
        outcome = solve(self.problem, settings=settings)
        W = self._dual_candidate() if outcome.status.infeasible_like else None
        return _solution(outcome, self.A, self.C, self.P, self.Y, a, self.discrete, W)

    def _dual_candidate(self) -> NDArray | None:
        Z = self.lmi_con.dual_value
        if Z is None:
            return None
        Z = (np.asarray(Z, dtype=float) + np.asarray(Z, dtype=float).T) / 2
        if self.discrete:
            n = self.A.shape[0]
            X, V = Z[n:, :n], Z[n:, n:]
            W = X.T @ np.linalg.pinv(V, rcond=DUAL_PINV_RCOND, hermitian=True) @ X
        else:
            W = Z
        return _unit_trace(W)


def _unit_trace(W: NDArray) -> NDArray | None:
    W = (W + W.T) / 2
    tr = float(np.trace(W))
    if not math.isfinite(tr) or tr <= 0.0:
        return None
    return W / tr


def _solution(outcome: SolveOutcome, A: NDArray, C: NDArray, Pvar: cp.Variable,
              Yvar: cp.Variable, a: float, discrete: bool, W: NDArray | None) -> LmiSolution:
    """Read the candidate, form ``L = P^{-1} Y`` and the numpy diagnostics."""
    P = Y = L = None
    p_eig = r_eig = None
    if Pvar.value is not None and Yvar.value is not None:
        P = (Pvar.value + Pvar.value.T) / 2
        Y = np.array(Yvar.value, dtype=float)
        try:
            L = np.linalg.solve(P, Y)
        except np.linalg.LinAlgError:
            L = None
    if P is not None and L is not None and np.all(np.isfinite(L)):
        AL = A - L @ C
        R = (1.0 - a) ** 2 * P - AL.T @ P @ AL if discrete else -(AL.T @ P + P @ AL + 2 * a * P)
        p_eig = float(np.linalg.eigvalsh(P)[0])
        r_eig = float(np.linalg.eigvalsh((R + R.T) / 2)[0])
    return LmiSolution(outcome, frozen_or_none(P), frozen_or_none(Y), frozen_or_none(L), a,
                       discrete, frozen_or_none(W), p_eig, r_eig)


def detectability_lmi(A: ArrayLike, C: ArrayLike, *, decay_rate: float = 0.0,
                      discrete: bool = False,
                      settings: ClarabelSettings | None = None) -> LmiSolution:
    """Solve the normalised primal detectability LMI (see the module docstring).

    Parameters
    ----------
    A, C
        Balanced, time-scaled pair, shapes ``(n, n)`` and ``(p, n)``.
    decay_rate
        ``a``: continuous ``Re lambda(A - LC) < -a``; discrete ``|lambda| < rho = 1 - a``
        with ``a < 1``.  Negative rates are allowed (a growth bound).
    discrete
        Time domain.
    settings
        Clarabel settings (:class:`ClarabelSettings`).

    Returns
    -------
    LmiSolution
        Candidate ``(P, Y, L)`` or, after an infeasibility claim, the Farkas candidate.
    """
    a_, c_ = _pair(A, C)
    return _Primal(a_, c_, bool(discrete)).solve(_rate(decay_rate, bool(discrete)), settings)


def detectability_lmi_cost(n: int, p: int, *, discrete: bool = False) -> SdpCostEstimate:
    """The size-based cost of :func:`detectability_lmi` for ``n`` states and ``p`` outputs,
    before anything is built.

    The compiled problem has the ``n (n + 1) / 2`` entries of ``P`` and the ``n p`` of ``Y``
    as variables and two PSD cones: of sizes ``n`` and ``n`` (continuous: ``P >= I`` and the
    Lyapunov inequality) or ``n`` and ``2 n`` (discrete: the Schur-complement block); the
    estimate is :func:`obscert.lmi.sdp_cost.sdp_cost_estimate` of those sizes, the one the
    solver announces when the problem is compiled.

    Raises
    ------
    ModelError
        For ``n < 1`` or ``p < 0``.
    """
    if isinstance(n, bool) or isinstance(p, bool) or int(n) != n or int(p) != p or n < 1 or p < 0:
        raise ModelError(f"n must be an integer >= 1 and p an integer >= 0, found n={n!r}, p={p!r}")
    n, p = int(n), int(p)
    return sdp_cost_estimate(n * (n + 1) // 2 + n * p, [n, 2 * n] if discrete else [n, n])


def detectability_dual(A: ArrayLike, C: ArrayLike, *, decay_rate: float = 0.0,
                       discrete: bool = False,
                       settings: ClarabelSettings | None = None) -> DualSolution:
    """Search a Farkas certificate of non-detectability.

    Finds ``W = W' >= 0`` with ``trace W = 1``, ``C W = 0`` and ``A W + W A' + 2 a W >= 0``
    (discrete: ``A W A' - rho^2 W >= 0``, ``rho = 1 - a``).  Feasible exactly when some
    unobservable eigenvalue has ``Re lambda >= -a`` (``|lambda| >= rho``); for a detectable
    pair the solver should report infeasibility.  Parameters as :func:`detectability_lmi`.
    """
    a_, c_ = _pair(A, C)
    discrete = bool(discrete)
    a = _rate(decay_rate, discrete)
    n = a_.shape[0]
    W = cp.Variable((n, n), symmetric=True, name="W")
    growth = (a_ @ W @ a_.T - (1.0 - a) ** 2 * W if discrete
              else a_ @ W + W @ a_.T + 2.0 * a * W)
    cons = [W >> 0, cp.trace(W) == 1, c_ @ W == 0, _sym(growth) >> 0]
    outcome = solve(cp.Problem(cp.Minimize(0), cons), settings=settings)
    value = None if W.value is None else _unit_trace(np.asarray(W.value, dtype=float))
    return DualSolution(outcome, frozen_or_none(value), a, discrete)


def max_decay_rate_lmi(A: ArrayLike, C: ArrayLike, *, discrete: bool = False,
                       tol: float = 1e-3, lower: float = 0.0, upper: float | None = None,
                       settings: ClarabelSettings | None = None) -> MaxDecayRate:
    """Bracket the largest decay rate by bisection (the LMI is affine in P for fixed a).

    One DPP problem is compiled once; each rate only changes a cvxpy Parameter.  A rate
    counts as feasible when the status is solved-like *and* the numpy diagnostics of the
    candidate are positive (:attr:`LmiSolution.float_feasible`); anything else (infeasible,
    failed) ends the bracket from above.  Near the optimum ``P`` grows like ``1 / (a* - a)``.

    Parameters
    ----------
    A, C
        Balanced pair.  For a pair whose unobservable eigenvalues are known the supremum is
        ``-max Re lambda_unobs`` (continuous) or ``1 - max |lambda_unobs|`` (discrete); for an
        observable pair it is unbounded (continuous) or 1 (discrete, not attained).
    discrete
        Time domain (rate convention of :func:`detectability_lmi`).
    tol
        Stop when ``upper - lower <= tol`` (absolute: the data are O(1)).
    lower
        Smallest rate tried (default 0: detectability itself).
    upper
        Continuous: the cap of the search; default ``8 max(1, ||A||_2, lower)``, reached by
        doubling from 1.  Rates well above ``||A||`` need large gains: ``P`` becomes
        ill-conditioned (``cond(P) ~ 3e7`` at ``a = 3.5`` for a random observable pair with
        ``n = 4, p = 1``) and Clarabel starts to claim infeasibility or to fail, so on an
        observable pair the bracket ends where the solver gives up, not at infinity.
        Discrete: default 1 (``rho = 0``, infeasible a priori, not solved); ``rho -> 0``
        needs near-deadbeat gains, so there too the bracket ends where the solver gives up
        (about 0.94-0.98 for random well-observable pairs with ``n = 4, p = 2``).
    settings
        Clarabel settings.

    Returns
    -------
    MaxDecayRate
        The bracket, its two solutions and every step.
    """
    a_, c_ = _pair(A, C)
    discrete = bool(discrete)
    lo = _rate(lower, discrete)
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (0.0 < tol < math.inf):
        raise ModelError(f"tol must be a positive finite number, found {tol!r}")
    if upper is None:
        cap = 1.0 if discrete else 8.0 * max(1.0, float(np.linalg.norm(a_, 2)), lo)
    elif discrete and upper == 1.0:
        cap = 1.0
    else:
        cap = _rate(upper, discrete)
    if cap <= lo:
        raise ModelError(f"upper must exceed lower, found upper={cap!r}, lower={lo!r}")
    primal = _Primal(a_, c_, discrete)
    steps: list[DecayStep] = []

    def trial(a: float) -> LmiSolution:
        sol = primal.solve(a, settings)
        steps.append(DecayStep(a, sol.float_feasible, sol.outcome.status.name))
        return sol

    def result(lo_: float | None, lo_sol: LmiSolution | None, hi_: float | None,
               hi_sol: LmiSolution | None) -> MaxDecayRate:
        return MaxDecayRate(lo_, hi_, lo_sol, hi_sol, tuple(steps), discrete, float(tol))

    lo_sol = trial(lo)
    if not lo_sol.float_feasible:
        return result(None, None, lo, lo_sol)
    hi: float | None = 1.0 if discrete and cap == 1.0 else None
    hi_sol: LmiSolution | None = None
    if hi is None:
        probe = cap if discrete else max(1.0, 2.0 * lo)
        while hi is None:
            probe = min(probe, cap)
            sol = trial(probe)
            if not sol.float_feasible:
                hi, hi_sol = probe, sol
            elif probe >= cap:
                return result(probe, sol, None, None)
            else:
                lo, lo_sol = probe, sol
                probe *= 2.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        sol = trial(mid)
        if sol.float_feasible:
            lo, lo_sol = mid, sol
        else:
            hi, hi_sol = mid, sol
    return result(lo, lo_sol, hi, hi_sol)


def plain_detectability_sdp(A: ArrayLike, C: ArrayLike, *, eps: float = 1e-6) -> LmiSolution:
    """The detectability SDP as a user would naively write it: the benchmark baseline.

    ``P >> eps I`` and ``A'P + P A - C'Y' - Y C << -eps I`` on the data as given (no
    balancing, no homogeneous normalisation, no symmetrisation beyond cvxpy's), solved once
    with Clarabel's installed defaults (:meth:`ClarabelSettings.clarabel_defaults`) and no
    retry -- what ``problem.solve(solver=cp.CLARABEL)`` does.  Continuous time only.
    """
    a_, c_ = _pair(A, C)
    if isinstance(eps, bool) or not isinstance(eps, (int, float)) or not 0.0 < eps < math.inf:
        raise ModelError(f"eps must be a positive finite number, found {eps!r}")
    n, p = a_.shape[0], c_.shape[0]
    P = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, p))
    cons = [P >> eps * np.eye(n), a_.T @ P + P @ a_ - c_.T @ Y.T - Y @ c_ << -eps * np.eye(n)]
    outcome = solve(cp.Problem(cp.Minimize(0), cons),
                    settings=ClarabelSettings.clarabel_defaults(), retry=False)
    return _solution(outcome, a_, c_, P, Y, 0.0, False, None)
