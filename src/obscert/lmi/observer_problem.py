"""Observer-synthesis LMIs: decay rate, LMI regions, common-P vertex sets, gain bound.

Data are the *solver's* coordinates: balanced and (continuous time) time-scaled by the
caller (:mod:`obscert.observer.synthesis`) with :func:`common_scaling`; the LMIs themselves do not
rescale, and every result is a candidate that :mod:`obscert.observer.design_check` checks on
the original data.

For vertex pairs ``(A_i, C_i)``, ``i = 1..k``, and region parts ``j`` with characteristic
data ``(L_j(t), M_j)``, ``L_j(t) = L0_j + t L1_j`` (``t`` a rate parameter, fixed regions
have ``L1_j = 0``), one common ``P`` and ``Y = P L`` must satisfy (Chilali & Gahinet,
IEEE TAC 41(3), 1996, Theorem 2.2, in the observer form of :mod:`obscert.lmi.regions`)

    P >= I,     Phi_ij(P, Y) = L_j(t) (x) P + M_j (x) N_i + M_j' (x) N_i'  <=  -I,
    N_i = P A_i - Y C_i = P (A_i - L C_i).

The strict LMIs ``P > 0, Phi_ij < 0`` are homogeneous in ``(P, Y)``, so this normalisation
loses nothing.  With one common ``P`` the vertex condition is *sufficient* for one gain to
place every vertex's spectrum in the region (quadratic D-stability; Chilali & Gahinet,
section 3); a common gain with vertex-dependent Lyapunov matrices may exist when it fails.

Decay families: continuous ``half_plane(a)`` is ``L(t) = 2 t``, ``M = 1`` with ``t = a``;
discrete ``disk(0, rho)`` is ``L(t) = -(1 - t) I_2``, ``M = [[0, 1], [0, 0]]`` with
``t = 1 - rho``; by a Schur complement the latter is ``(A-LC)' P (A-LC) < rho^2 P``.

Gain bound ``||L||_2 <= mu`` (original coordinates).  The textbook LMI
``[[mu I, Y'], [Y, mu I]] >= 0`` with ``P >= I`` is sufficient, because
``||L|| = ||P^{-1} Y|| <= ||P^{-1}|| ||Y|| <= ||Y||``, but it fixes the scale of the
homogeneous pair and pays a factor up to ``lambda_max(P)``.  Used here instead, with a free
scalar ``c >= 0`` (all constraints stay homogeneous in ``(P, Y, c)``):

    P >= c I,      [[mu^2 c I, Y'], [Y, P]] >= 0      (Schur: Y' P^{-1} Y = L' P L <= mu^2 c I)

which gives ``c L'L <= L' P L <= mu^2 c I``, i.e. ``||L|| <= mu``.  It is implied by the
textbook form (``P >= I`` and ``Y'Y <= mu^2 I`` give ``Y'P^{-1}Y <= mu^2 I`` with ``c = 1``),
so it is never more conservative; its own conservatism is the gap between ``L'PL`` and
``lambda_min(P) L'L`` (at most ``cond(P)``).  In the solver's coordinates
(``P = D^{-1} P_s D^{-1}``, ``L = tau D L_s E^{-1}``) it reads ``P_s >= c D^2`` and
``Y_s' P_s^{-1} Y_s <= (mu / tau)^2 c E^2``.

Module layout.  The decay-rate bisection over these problems is in
:mod:`obscert.lmi.rate_bisection`, the Farkas certificate of infeasibility and the search
for a small infeasible vertex subset in :mod:`obscert.lmi.vertex_duals`; both build on this
module.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen, frozen_or_none
from ..errors import ModelError
from ..structure.balance import nearest_power_of_two
from .regions import Region
from .solver import ClarabelSettings, SolveOutcome, solve

__all__ = [
    "LmiPart",
    "GainScaling",
    "ObserverLmiSolution",
    "ObserverProblem",
    "region_parts",
    "decay_parts",
    "SolverScaling",
    "common_scaling",
]

Array = NDArray[np.float64]

@dataclass(frozen=True, eq=False)
class LmiPart:
    """One region part as an affine family ``L(t) = L0 + t L1`` with fixed ``M``."""

    L0: Array
    L1: Array
    M: Array

    def L(self, t: float) -> Array:
        """``L0 + t L1``."""
        return self.L0 + t * self.L1


def region_parts(region: Region, time_scale: float = 1.0) -> tuple[LmiPart, ...]:
    """Parts of a fixed region for data scaled as ``A / time_scale``.

    ``z`` is an eigenvalue of ``A`` iff ``z / tau`` is one of ``A / tau``, and
    ``f_D(tau w) < 0 <=> L_D / tau + M_D w + M_D' conj(w) < 0``: only ``L_D`` scales.
    """
    return tuple(LmiPart(frozen(p.L / time_scale), frozen(np.zeros_like(p.L)), frozen(p.M))
                 for p in region.parts)


def decay_parts(discrete: bool, time_scale: float = 1.0) -> tuple[LmiPart, ...]:
    """The decay family: ``t = a`` (continuous, ``half_plane``), ``t = 1 - rho`` (discrete)."""
    if discrete:
        eye = np.eye(2)
        return (LmiPart(frozen(-eye), frozen(eye), frozen(np.array([[0.0, 1.0], [0.0, 0.0]]))),)
    return (LmiPart(frozen(np.zeros((1, 1))), frozen(np.array([[2.0 / time_scale]])),
                    frozen(np.ones((1, 1)))),)


@dataclass(frozen=True, eq=False)
class GainScaling:
    """``||L||_2 <= bound`` in original coordinates, seen from the solver's coordinates.

    ``state_scale`` (``D``), ``output_scale`` (``E``) and ``time_scale`` (``tau``) map the
    solver's gain back: ``L = tau D L_s E^{-1}``.
    """

    bound: float
    state_scale: Array
    output_scale: Array
    time_scale: float = 1.0


@dataclass(frozen=True, eq=False)
class ObserverLmiSolution:
    """One solve of an :class:`ObserverProblem` (solver coordinates).

    Attributes
    ----------
    outcome : SolveOutcome
    t : float
        The rate parameter used (0 for fixed regions).
    P, Y, L : ndarray or None
        Candidate (read-only); ``L = P^{-1} Y``.  ``None`` when the solver left no point.
    duals : tuple or None
        After an infeasibility claim: the multipliers ``W_ij`` (``[vertex][part]``).
    p_min_eig, lmi_max_eig : float or None
        Plain numpy diagnostics (not rigorous): ``lambda_min(P)`` and
        ``max_ij lambda_max(Phi_ij) / ||P||`` (negative when the candidate looks feasible).
    """

    outcome: SolveOutcome
    t: float
    P: Array | None
    Y: Array | None
    L: Array | None
    duals: tuple[tuple[Array, ...], ...] | None = None
    p_min_eig: float | None = None
    lmi_max_eig: float | None = None

    @property
    def float_feasible(self) -> bool:
        """Solved-like status and both diagnostics of the right sign (a hint only)."""
        return (self.outcome.status.solved_like and self.p_min_eig is not None
                and self.lmi_max_eig is not None and self.p_min_eig > 0.0
                and self.lmi_max_eig < 0.0)


def _sym(X: cp.Expression) -> cp.Expression:
    """Symmetric part (cvxpy's ``>>`` would silently constrain only this)."""
    return (X + X.T) / 2


def _lmi_value(part: LmiPart, t: float, P: Array, N: Array) -> Array:
    """Numeric ``Phi = L(t) (x) P + M (x) N + M' (x) N'`` (used for diagnostics)."""
    return np.kron(part.L(t), P) + np.kron(part.M, N) + np.kron(part.M.T, N.T)


class ObserverProblem:
    """The common-P observer LMI over vertex pairs (module docstring), compiled once.

    Parameters
    ----------
    pairs : sequence of (A_i, C_i)
        Solver-coordinate data, same ``n`` and ``p``.
    parts : sequence of LmiPart
    gain : GainScaling, optional
        Adds the gain-bound constraints.
    """

    def __init__(self, pairs: Sequence[tuple[Array, Array]], parts: Sequence[LmiPart],
                 gain: GainScaling | None = None) -> None:
        if not pairs or not parts:
            raise ModelError("ObserverProblem needs at least one vertex pair and one region part")
        n, p = pairs[0][1].shape[1], pairs[0][1].shape[0]
        self.pairs = [(np.asarray(A, float), np.asarray(C, float)) for A, C in pairs]
        self.parts = tuple(parts)
        self.n, self.p = n, p
        self.P = cp.Variable((n, n), symmetric=True, name="P")
        self.Y = cp.Variable((n, p), name="Y")
        self.t = cp.Parameter(name="t")
        eye = np.eye(n)
        cons: list[cp.Constraint] = [_sym(self.P - eye) >> 0]
        self.region_cons: list[list[cp.Constraint]] = []
        for A, C in self.pairs:
            N = self.P @ A - self.Y @ C
            row = []
            for part in self.parts:
                Phi = self._block(part, N)
                row.append(_sym(-Phi - np.eye(Phi.shape[0])) >> 0)
            self.region_cons.append(row)
            cons.extend(row)
        if gain is not None:
            cons.extend(self._gain_constraints(gain))
        self.gain = gain
        self.problem = cp.Problem(cp.Minimize(0), cons)

    def _block(self, part: LmiPart, N: cp.Expression) -> cp.Expression:
        k, n = part.L0.shape[0], self.n
        rows = []
        for r in range(k):
            row = []
            for s in range(k):
                terms: list[cp.Expression] = []
                if part.L0[r, s] != 0.0:
                    terms.append(part.L0[r, s] * self.P)
                if part.L1[r, s] != 0.0:
                    terms.append((part.L1[r, s] * self.t) * self.P)
                if part.M[r, s] != 0.0:
                    terms.append(part.M[r, s] * N)
                if part.M[s, r] != 0.0:
                    terms.append(part.M[s, r] * N.T)
                row.append(sum(terms[1:], terms[0]) if terms else np.zeros((n, n)))
            rows.append(row)
        return cp.bmat(rows)

    def _gain_constraints(self, gain: GainScaling) -> list[cp.Constraint]:
        d = np.asarray(gain.state_scale, dtype=float)
        e = np.asarray(gain.output_scale, dtype=float)
        if d.shape != (self.n,) or e.shape != (self.p,):
            raise ModelError(f"gain scaling must have {self.n} state and {self.p} output factors")
        dmax = float(d.max())
        c = cp.Variable(nonneg=True, name="c")
        dn2 = (d / dmax) ** 2
        g = (gain.bound / (gain.time_scale * dmax)) ** 2 * e ** 2
        block = cp.bmat([[c * np.diag(g), self.Y.T], [self.Y, self.P]])
        return [_sym(self.P - c * np.diag(dn2)) >> 0, _sym(block) >> 0]

    def solve(self, t: float = 0.0, settings: ClarabelSettings | None = None) -> ObserverLmiSolution:
        """Solve at rate parameter ``t`` (ignored by fixed regions)."""
        self.t.value = float(t)
        outcome = solve(self.problem, settings=settings)
        P = Y = L = None
        p_eig = lmi_eig = None
        if self.P.value is not None and self.Y.value is not None:
            P = 0.5 * (self.P.value + self.P.value.T)
            Y = np.array(self.Y.value, dtype=float)
            try:
                L = np.linalg.solve(P, Y)
            except np.linalg.LinAlgError:
                L = None
            if L is not None and np.all(np.isfinite(L)) and np.all(np.isfinite(P)):
                p_eig = float(np.linalg.eigvalsh(P)[0])
                norm_p = float(np.linalg.norm(P, 2)) or 1.0
                worst = -math.inf
                for A, C in self.pairs:
                    N = P @ (A - L @ C)
                    for part in self.parts:
                        Phi = _lmi_value(part, float(t), P, N)
                        worst = max(worst, float(np.linalg.eigvalsh(0.5 * (Phi + Phi.T))[-1]))
                lmi_eig = worst / norm_p
        duals = None
        if outcome.status.infeasible_like:
            duals = self._duals()
        return ObserverLmiSolution(outcome, float(t), frozen_or_none(P), frozen_or_none(Y),
                                   frozen_or_none(L), duals, p_eig, lmi_eig)

    def _duals(self) -> tuple[tuple[Array, ...], ...] | None:
        out = []
        for row in self.region_cons:
            vals = []
            for con in row:
                W = con.dual_value
                if W is None:
                    return None
                W = np.asarray(W, dtype=float)
                vals.append(frozen(0.5 * (W + W.T)))
            out.append(tuple(vals))
        return tuple(out)



# --------------------------------------------------------------------------- scaling
@dataclass(frozen=True, eq=False)
class SolverScaling:
    """Common coordinates of the solver for a vertex set: ``x = D z``, ``y = E w``,
    continuous time also ``t = tau s``.

    ``pairs`` holds ``(D^{-1} A_i D / tau, E^{-1} C_i D)``; every factor is a power of two,
    so the maps are exact: ``L = tau D L_s E^{-1}``, ``P = D^{-1} P_s D^{-1}``.
    """

    state_scale: Array
    output_scale: Array
    time_scale: float
    pairs: tuple[tuple[Array, Array], ...]

    def gain_to_original(self, L_s: Array) -> Array:
        """``L = tau D L_s E^{-1}``."""
        return (self.state_scale[:, None] * (self.time_scale * np.asarray(L_s))) / self.output_scale[None, :]

    def gram_to_original(self, P_s: Array) -> Array:
        """``P = D^{-1} P_s D^{-1}``."""
        inv = 1.0 / self.state_scale
        return inv[:, None] * np.asarray(P_s) * inv[None, :]


def common_scaling(pairs: Sequence[tuple[Array, Array]], discrete: bool) -> SolverScaling:
    """One balancing for all vertices, from the elementwise maximum ``(max |A_i|, max |C_i|)``.

    :func:`obscert.structure.balance_pair` of that pair gives ``D`` and ``E`` (for one
    vertex exactly its own balancing); continuous time adds ``tau = 2^round(log2 max_i
    ||A_s,i||_2)`` so the scaled data have norm about one.  A region is mapped by
    :func:`region_parts` with the same ``tau``.
    """
    from ..structure.balance import balance_pair

    Amax = np.max([np.abs(A) for A, _ in pairs], axis=0)
    Cmax = np.max([np.abs(C) for _, C in pairs], axis=0)
    bal = balance_pair(Amax, Cmax)
    d = np.asarray(bal.state_scale, dtype=float)
    e = np.asarray(bal.output_scale, dtype=float)
    scaled = [((A * d[None, :]) / d[:, None], (C * d[None, :]) / e[:, None]) for A, C in pairs]
    tau = 1.0
    if not discrete:
        norm = max(float(np.linalg.norm(A, 2)) for A, _ in scaled)
        tau = nearest_power_of_two(norm)
    return SolverScaling(frozen(d), frozen(e), tau,
                         tuple((frozen(A / tau), frozen(C)) for A, C in scaled))
