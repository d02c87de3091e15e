"""Farkas certificates of an infeasible common-P observer LMI and small infeasible vertex sets.

The common-P region LMI of :mod:`obscert.lmi.observer_problem`, for vertex pairs ``(A_i, C_i)``
and region parts ``j`` with characteristic data ``(L_j(t), M_j)``,

    P >= I,     Phi_ij(P, Y) = L_j(t) (x) P + M_j (x) N_i + M_j' (x) N_i'  <=  -I,
    N_i = P A_i - Y C_i,

may be infeasible.  :func:`check_dual` checks the solver's certificate of that claim and
:func:`infeasible_subset` looks for a small vertex subset that is already infeasible.

Dual (Farkas) certificate of infeasibility: multipliers ``W_ij >= 0`` (not all zero) with
blocks ``W^{rs}``, ``H_i = sum_j sum_rs L_j[r,s] W_ij^{rs}``, ``G_i = 2 sum_j sum_rs
M_j[r,s] W_ij^{rs}``, such that ``sum_i G_i C_i' = 0`` and
``Z = sum_i (H_i + sym(G_i A_i')) >= 0``.  Then ``sum <W_ij, Phi_ij(P, Y)> = <Z, P> >= 0``
for every ``P > 0`` and ``Y``, which contradicts ``Phi_ij < 0``.  With residuals
``R_Y = sum G_i C_i'`` and ``delta = max(0, -lambda_min(Z))`` (``sum tr W = 1``), any design
has ``min_ij -lambda_max(Phi_ij) / lambda_min(P) <= cond(P) (n delta + ||R_Y||_F ||L||_F)``
(:func:`check_dual`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .observer_problem import GainScaling, LmiPart, ObserverLmiSolution, ObserverProblem
from .solver import ClarabelSettings

__all__ = ["DualCheck", "check_dual", "infeasible_subset", "DUAL_RTOL", "PAIR_SEARCH_MAX"]

Array = NDArray[np.float64]

#: Relative residual below which a Farkas certificate is accepted (:func:`check_dual`).
DUAL_RTOL = 1e-6

#: Largest vertex count for which every pair is tried before the greedy deletion.
PAIR_SEARCH_MAX = 12


@dataclass(frozen=True, eq=False)
class DualCheck:
    """Numerical check of a Farkas certificate (module docstring; not interval-rigorous).

    Attributes
    ----------
    ok : bool
        Both relative residuals at most :data:`DUAL_RTOL`.
    residual_y : float
        ``||sum_i G_i C_i'||_F / sum_i ||G_i||_F ||C_i||_2``.
    residual_psd : float
        ``max(0, -lambda_min(Z)) / sum_i (||H_i||_2 + ||G_i||_2 ||A_i||_2)``.
    clipped : float
        Negative eigenvalue mass removed from the multipliers, relative to their trace.
    absolute_y, absolute_psd : float
        ``||R_Y||_F`` and ``max(0, -lambda_min(Z))`` for ``sum tr W = 1``: the numbers in
        the bound ``margin <= cond(P) (n delta + ||R_Y||_F ||L||_F)``.
    reason : str
    """

    ok: bool
    residual_y: float
    residual_psd: float
    clipped: float
    absolute_y: float
    absolute_psd: float
    reason: str


def check_dual(pairs: Sequence[tuple[Array, Array]], parts: Sequence[LmiPart], t: float,
               duals: Sequence[Sequence[Array]]) -> DualCheck:
    """Check the Farkas certificate of the common-P region LMI (module docstring)."""
    n = pairs[0][0].shape[0]
    projected: list[list[Array]] = []
    clipped = total = 0.0
    for row in duals:
        prow = []
        for W in row:
            w, V = np.linalg.eigh(0.5 * (W + W.T))
            clipped += float(-w[w < 0].sum())
            total += float(w[w > 0].sum())
            prow.append((V * np.maximum(w, 0.0)) @ V.T)
        projected.append(prow)
    if not total > 0.0:
        return DualCheck(False, math.inf, math.inf, math.inf, math.inf, math.inf,
                         "the multipliers are zero after projection onto the PSD cone")
    RY = np.zeros((n, pairs[0][1].shape[0]))
    Z = np.zeros((n, n))
    scale_y = scale_z = 0.0
    for (A, C), prow in zip(pairs, projected):
        H = np.zeros((n, n))
        G = np.zeros((n, n))
        for part, W in zip(parts, prow):
            Lt = part.L(t)
            k = Lt.shape[0]
            for r in range(k):
                for s in range(k):
                    blk = W[r * n:(r + 1) * n, s * n:(s + 1) * n] / total
                    H += Lt[r, s] * blk
                    G += 2.0 * part.M[r, s] * blk
        GA = G @ A.T
        RY += G @ C.T
        Z += H + 0.5 * (GA + GA.T)
        scale_y += float(np.linalg.norm(G)) * float(np.linalg.norm(C, 2))
        scale_z += float(np.linalg.norm(H, 2)) + float(np.linalg.norm(G, 2)) * float(np.linalg.norm(A, 2))
    abs_y = float(np.linalg.norm(RY))
    abs_z = max(0.0, -float(np.linalg.eigvalsh(0.5 * (Z + Z.T))[0]))
    rel_y = abs_y / scale_y if scale_y > 0 else (0.0 if abs_y == 0 else math.inf)
    rel_z = abs_z / scale_z if scale_z > 0 else (0.0 if abs_z == 0 else math.inf)
    ok = rel_y <= DUAL_RTOL and rel_z <= DUAL_RTOL
    reason = "" if ok else (f"Farkas residuals too large: C-part {rel_y:.2e}, PSD part {rel_z:.2e} "
                            f"(accepted up to {DUAL_RTOL:g})")
    return DualCheck(ok, rel_y, rel_z, clipped / total, abs_y, abs_z, reason)


def infeasible_subset(
    pairs: Sequence[tuple[Array, Array]],
    parts: Sequence[LmiPart],
    *,
    t: float = 0.0,
    gain: GainScaling | None = None,
    settings: ClarabelSettings | None = None,
) -> tuple[tuple[int, ...] | None, ObserverLmiSolution | None, int]:
    """A small vertex subset whose common-P LMI the solver already calls infeasible.

    Tries every single vertex, then every pair (up to :data:`PAIR_SEARCH_MAX` vertices),
    then greedy deletion from the full set (drop a vertex whenever the rest stays
    infeasible), which ends at a subset none of whose vertices can be dropped.  Returns
    ``(indices, solution of that subset, number of solves)``; ``indices`` is ``None`` when
    no subset (not even the full set) is claimed infeasible.  Infeasibility here is the
    solver's claim; :func:`check_dual` checks its certificate.
    """
    count = 0

    def claim(idx: Sequence[int]) -> ObserverLmiSolution | None:
        nonlocal count
        count += 1
        sol = ObserverProblem([pairs[i] for i in idx], parts, gain).solve(t, settings)
        return sol if sol.outcome.status.infeasible_like else None

    k = len(pairs)
    for i in range(k):
        sol = claim([i])
        if sol is not None:
            return (i,), sol, count
    if k <= PAIR_SEARCH_MAX:
        for i in range(k):
            for j in range(i + 1, k):
                sol = claim([i, j])
                if sol is not None:
                    return (i, j), sol, count
    keep = list(range(k))
    sol = claim(keep)
    if sol is None:
        return None, None, count
    floor = 3 if k <= PAIR_SEARCH_MAX else 1  # pairs already passed: nothing smaller
    for i in list(keep):
        if len(keep) <= floor:
            break
        trial = [j for j in keep if j != i]
        smaller = claim(trial)
        if smaller is not None:
            keep, sol = trial, smaller
    return tuple(keep), sol, count
