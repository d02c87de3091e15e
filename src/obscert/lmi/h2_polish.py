r"""Kleinman polishing of an H2 observer gain on the optimality conditions of its LMI.

The objective of :func:`obscert.lmi.h2.h2_observer_lmi` is flat near the optimum (the cost
is quadratic in ``L - L_opt``), so an interior-point solution with a ``1e-8`` relative gap
fixes the gain only to about ``1e-4``.  Stationarity of ``trace X_L`` subject to the
Lyapunov equation of the error gives

    continuous:  L~ = X C' R^-1                         (L = (X C' + G N) R^-1)
    discrete:    L~ = A~ X C' (C X C' + R)^-1           (L = (A X C' + G N)(C X C' + R)^-1)

with ``X = X_L`` (decorrelated data ``A~``, ``L~`` of :mod:`obscert.lmi.h2_scaling`).
Starting from the LMI gain, the fixed-point iteration ``L~_(k+1) = L~(X_(L_k))``,
``X_(L_k)`` from one Lyapunov (Stein) equation per step, is Kleinman's iteration (D.L.
Kleinman, "On an iterative technique for Riccati equation computations", IEEE TAC 13(1),
1968; discrete: G.A. Hewer, IEEE TAC 16(4), 1971) in its dual (filter) form: a Newton
method whose iterates stay stabilising with ``X_(k+1) <= X_k``, converging quadratically.
It solves Lyapunov equations only, never a Riccati equation; the step itself
(:func:`obscert.filters.riccati_newton.gain_covariance`,
:func:`obscert.filters.riccati_newton.stationary_gain`) is shared with the refinement of
:func:`obscert.kalman_filter`.  A step is accepted only while the closed loop stays stable
and ``trace X`` decreases (up to the estimated evaluation error of the traces,
:func:`_cost_error`); the first rejected step ends the iteration.

Also here: the error covariance of a gain in scaled coordinates (:func:`scaled_gain_covariance`) and
the unit Lyapunov solution of a closed loop (:func:`unit_lyapunov_solution`).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..filters.riccati_newton import gain_covariance, stationary_gain
from .h2_scaling import ScaledNoise

__all__ = ["POLISH_MAX_STEPS", "POLISH_STEP_RTOL", "POLISH_STALL_RTOL"]

Array = NDArray[np.float64]

POLISH_MAX_STEPS = 30
"""Upper limit of polishing steps (quadratic convergence needs 2-5 from an LMI gain)."""

POLISH_STEP_RTOL = 4.0 * np.finfo(float).eps
"""Polishing stops once a step changes the gain by less than this (relative, Frobenius)."""

POLISH_STALL_RTOL = 1e-8
"""Below this relative step size, a step that does not halve the previous one means the
iteration has reached the rounding level of the Lyapunov solves, and polishing stops."""


def scaled_gain_covariance(d: ScaledNoise, Lt: Array, discrete: bool) -> Array | None:
    """``X`` of the gain ``L~`` in scaled coordinates, ``None`` if ``A~ - L~ C`` is unstable."""
    return gain_covariance(d.A, d.C, d.Bw @ d.Bw.T, d.R, Lt, discrete)


def _cost_error(d: ScaledNoise, Lt: Array, X: Array, discrete: bool) -> float:
    """Estimated error of ``trace X`` as computed for the gain ``L~``.

    The error ``E = X_hat - X`` of a computed solution solves ``F E + E F' = Res``
    (discrete ``E - F E F' = -Res``) for the residual ``Res`` of ``X_hat``, so
    ``trace E = -trace(P_I Res)`` with ``F' P_I + P_I F = -I`` (discrete
    ``P_I - F' P_I F = I``).  Added: ``n u ||P_I||`` times the size of the terms of the
    residual, the rounding of its own evaluation.
    """
    F = d.A - Lt @ d.C
    M = d.Bw @ d.Bw.T + Lt @ d.R @ Lt.T
    PI = unit_lyapunov_solution(F, discrete)
    nF, nX = float(np.linalg.norm(F, 2)), float(np.linalg.norm(X, 2))
    if discrete:
        res = F @ X @ F.T - X + M
        size = nF * nF * nX + nX + float(np.linalg.norm(M, 2))
    else:
        res = F @ X + X @ F.T + M
        size = 2.0 * nF * nX + float(np.linalg.norm(M, 2))
    n = F.shape[0]
    unit = np.finfo(float).eps / 2.0
    return abs(float(np.sum(PI * res))) + n * unit * float(np.linalg.norm(PI, 2)) * size


def polish_gain(d: ScaledNoise, Lt: Array, discrete: bool) -> tuple[Array, int, str]:
    """Kleinman/Hewer iteration from ``L~``; returns the gain, accepted steps and a note.

    A step is accepted when the closed loop stays stable and ``trace X`` does not increase
    by more than the estimated evaluation error of the two traces (:func:`_cost_error`);
    mathematically every step decreases it.  The iteration stops at the first rejected
    step, when a step changes the gain by at most :data:`POLISH_STEP_RTOL`, or when the
    change no longer halves (quadratic convergence has reached the rounding level).
    """
    X = scaled_gain_covariance(d, Lt, discrete)
    if X is None:
        return Lt, 0, "not polished: the LMI gain does not stabilise the error dynamics"
    start = cost = float(np.trace(X))
    err = _cost_error(d, Lt, X, discrete)
    steps, why, previous = 0, f"step limit {POLISH_MAX_STEPS} reached", math.inf
    for _ in range(POLISH_MAX_STEPS):
        L_next = stationary_gain(d.A, d.C, d.R, X, discrete)
        X_next = scaled_gain_covariance(d, L_next, discrete)
        if X_next is None:
            why = "next step rejected: it does not stabilise the error dynamics"
            break
        cost_next = float(np.trace(X_next))
        err_next = _cost_error(d, L_next, X_next, discrete)
        if cost_next > cost + err + err_next:
            why = (f"next step rejected: trace X would increase ({cost:.17g} -> "
                   f"{cost_next:.17g}, beyond the evaluation error {err + err_next:.2g})")
            break
        change = float(np.linalg.norm(L_next - Lt)) / max(float(np.linalg.norm(L_next)),
                                                          np.finfo(float).tiny)
        Lt, X, cost, err, steps = L_next, X_next, cost_next, err_next, steps + 1
        if change <= POLISH_STEP_RTOL:
            why = f"converged: last step changed the gain by {change:.2g} (relative)"
            break
        if change <= POLISH_STALL_RTOL and change > 0.5 * previous:
            why = (f"rounding level reached: the last step changed the gain by {change:.2g} "
                   f"(relative), not less than half the previous change {previous:.2g}")
            break
        previous = change
    rel = (start - cost) / start if start > 0 else 0.0
    note = (f"{steps} Kleinman step(s) accepted; trace X (scaled) {start:.17g} -> {cost:.17g} "
            f"(relative decrease {rel:.3g}); {why}")
    return Lt, steps, note


def unit_lyapunov_solution(F: Array, discrete: bool) -> Array:
    """``F' P + P F = -I`` (discrete ``P - F' P F = I``), symmetrised."""
    n = F.shape[0]
    P = (sla.solve_discrete_lyapunov(F.T, np.eye(n)) if discrete
         else sla.solve_continuous_lyapunov(F.T, -np.eye(n)))
    return 0.5 * (P + P.T)
