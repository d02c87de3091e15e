r"""Newton (Kleinman / Hewer) steps on the filter Riccati equations.

For the decorrelated filter data ``A``, ``C``, ``W = G Q G' >= 0`` and ``R > 0``, the
error covariance of a gain ``L`` with ``F = A - L C`` stable solves one Lyapunov (Stein)
equation::

    continuous:  F X + X F' + W + L R L' = 0
    discrete:    X = F X F' + W + L R L'

and the gain that is stationary for ``X`` is::

    continuous:  L(X) = X C' R^-1
    discrete:    L(X) = A X C' (C X C' + R)^-1

A Newton step on the Riccati equation ``Ric(X) = 0`` is ``X_(k+1) = X_L`` with
``L = L(X_k)``: Kleinman's iteration (D.L. Kleinman, "On an iterative technique for
Riccati equation computations", IEEE TAC 13(1), 1968), discrete: G.A. Hewer ("An iterative
technique for the computation of the steady state gains for the discrete optimal
regulator", IEEE TAC 16(4), 1971), here in the dual (filter) form.  From any stabilising
gain the iterates stay stabilising, decrease monotonically (``X_(k+1) <= X_k`` from the
second iterate on) and converge quadratically to the stabilising solution.  Each step
solves one Lyapunov equation and never a Riccati equation; so a step can refine a
solution that a Riccati solver delivered with a poor residual.

With ``F = A - L(X_k) C`` the same step is the correction (defect-correction) form

    continuous:  F D + D F' + Ric(X_k) = 0,   Ric(X) = A X + X A' - X C' R^-1 C X + W
    discrete:    D = F D F' + Ric(X_k),       Ric(X) = A X A' - X - L(X) S L(X)' + W

with ``S = C X C' + R`` and ``X_(k+1) = X_k + D`` (both follow from
``Ric(X) = F X + X F' + W + L R L'``, discrete ``F X F' - X + W + L R L'``, at
``L = L(X)``).  :func:`newton_refine` uses this form: the Lyapunov solve then errs
relative to the small correction ``D``, not to ``X``, so the refined residual is limited
by the rounding of ``Ric(X_k)`` itself rather than by the conditioning of the Lyapunov
equation (V. Mehrmann, E. Tan, "Defect correction methods for the solution of algebraic
Riccati equations", IEEE TAC 33(7), 1988).  In continuous time the new residual is
``Ric(X_(k+1)) = -D C' R^-1 C D`` plus rounding, which is why the iteration is stopped by
the residual rather than by a fixed step count.

Two users share these functions: :func:`obscert.filters.riccati.kalman_filter` refines the
solver's ``X`` (:func:`newton_refine`), and :mod:`obscert.lmi.h2_polish` polishes the gain
of the H2 LMI (the same step, with its own acceptance test on ``trace X``).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

__all__ = ["NEWTON_MAX_STEPS", "NewtonRefinement", "gain_covariance", "newton_correction",
           "newton_refine", "riccati_residual", "stationary_gain"]

Array = NDArray[np.float64]

NEWTON_MAX_STEPS = 20
"""Upper limit of Newton steps in :func:`newton_refine` (from a solver's answer, quadratic
convergence needs 1-5)."""


def _stable(F: Array, discrete: bool) -> bool:
    eig = np.linalg.eigvals(F)
    return bool(np.max(np.abs(eig)) < 1.0) if discrete else bool(np.max(eig.real) < 0.0)


def gain_covariance(A: Array, C: Array, W: Array, R: Array, L: Array,
                    discrete: bool) -> Array | None:
    """Error covariance ``X_L`` of the gain ``L``; ``None`` if ``A - L C`` is not stable.

    Solves ``F X + X F' + W + L R L' = 0`` (discrete ``X = F X F' + W + L R L'``) with
    ``F = A - L C`` and returns the symmetric part, or ``None`` when ``F`` has an
    eigenvalue with ``Re >= 0`` (discrete ``|lambda| >= 1``), the Lyapunov equation is
    singular to working precision, or a number is not finite.
    """
    F = A - L @ C
    if not (np.all(np.isfinite(F)) and _stable(F, discrete)):
        return None
    return _lyapunov(F, W + L @ R @ L.T, discrete)


def _lyapunov(F: Array, M: Array, discrete: bool) -> Array | None:
    """Symmetric ``X`` with ``F X + X F' + M = 0`` (discrete ``X = F X F' + M``), or ``None``.

    ``None`` also when SciPy warns that the equation is singular to working precision (two
    eigenvalues of ``F`` with ``lambda_i + lambda_j`` about zero, discrete
    ``lambda_i lambda_j`` about one): it then perturbs the data, and the step is void.
    """
    M = 0.5 * (M + M.T)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        try:
            X = (sla.solve_discrete_lyapunov(F, M) if discrete
                 else sla.solve_continuous_lyapunov(F, -M))
        except (RuntimeWarning, ValueError, np.linalg.LinAlgError):
            return None
    X = 0.5 * (X + X.T)
    return X if np.all(np.isfinite(X)) else None


def stationary_gain(A: Array, C: Array, R: Array, X: Array, discrete: bool) -> Array:
    """``L(X) = X C' R^-1`` (discrete ``A X C' (C X C' + R)^-1``)."""
    if discrete:
        S = C @ X @ C.T + R
        return np.asarray(np.linalg.solve(S, C @ X @ A.T).T, dtype=np.float64)
    return np.asarray(np.linalg.solve(R, C @ X).T, dtype=np.float64)


def riccati_residual(A: Array, C: Array, W: Array, R: Array, X: Array,
                     discrete: bool) -> Array:
    """``Ric(X)``, symmetrised: ``A X + X A' - X C' R^-1 C X + W`` (discrete
    ``A X A' - X - A X C' (C X C' + R)^-1 C X A' + W``)."""
    if discrete:
        K = A @ X @ C.T
        Res = A @ X @ A.T - X - K @ np.linalg.solve(C @ X @ C.T + R, K.T) + W
    else:
        K = X @ C.T
        Res = A @ X + X @ A.T - K @ np.linalg.solve(R, K.T) + W
    return 0.5 * (Res + Res.T)


def newton_correction(A: Array, C: Array, W: Array, R: Array, X: Array,
                      discrete: bool) -> Array | None:
    """The Newton correction ``D`` at ``X`` (module docstring), ``None`` when the gain
    ``L(X)`` does not make ``A - L C`` stable, its Lyapunov equation is singular to
    working precision, or a number is not finite."""
    F = A - stationary_gain(A, C, R, X, discrete) @ C
    if not (np.all(np.isfinite(F)) and _stable(F, discrete)):
        return None
    return _lyapunov(F, riccati_residual(A, C, W, R, X, discrete), discrete)


@dataclass(frozen=True, eq=False)
class NewtonRefinement:
    """Outcome of :func:`newton_refine`.

    Attributes
    ----------
    X : ndarray
        The accepted iterate with the smallest residual (the start when ``steps == 0``).
    steps : int
        Accepted Newton steps.
    residuals : tuple of float
        Residual of the start and of every accepted iterate.
    note : str
        Why the iteration stopped.
    """

    X: Array
    steps: int
    residuals: tuple[float, ...]
    note: str


def newton_refine(A: Array, C: Array, W: Array, R: Array, X0: Array, discrete: bool,
                  residual: Callable[[Array], float], *,
                  max_steps: int = NEWTON_MAX_STEPS) -> NewtonRefinement:
    """Refine an approximate stabilising solution ``X0`` by Newton (Kleinman) steps.

    Parameters
    ----------
    A, C, W, R : ndarray
        Decorrelated filter data (see the module docstring), ``W`` symmetric.
    X0 : ndarray
        Starting point; its gain ``L(X0)`` must make ``A - L C`` stable, else nothing is
        done.
    discrete : bool
    residual : callable
        The relative Riccati residual of an iterate, evaluated by the caller on its own
        (original) data; it alone decides acceptance.
    max_steps : int
        Upper limit of steps (0: no refinement).

    Returns
    -------
    NewtonRefinement
        A step is accepted when its iterate exists (stabilising gain, finite) and lowers
        the residual.  The iteration stops at the first step that is not accepted, at the
        first accepted step that does not halve the residual (rounding level: quadratic
        convergence has ended), when the residual is exactly zero, or after
        ``max_steps`` steps.
    """
    X = 0.5 * (X0 + X0.T)
    res = residual(X)
    history = [res]
    steps, why = 0, f"step limit {max_steps} reached"
    while steps < max_steps:
        if res == 0.0:
            why = "the residual is zero"
            break
        D = newton_correction(A, C, W, R, X, discrete)
        X_next = None if D is None else X + D
        if X_next is None:
            why = ("the gain of the " + ("start" if steps == 0 else "last iterate")
                   + " does not make A - L C stable, or its Lyapunov equation is singular "
                   "to working precision")
            break
        res_next = residual(X_next)
        if not res_next < res:
            why = f"the next step does not lower the residual ({res:.3g} -> {res_next:.3g})"
            break
        halved = res_next <= 0.5 * res
        X, res, steps = X_next, res_next, steps + 1
        history.append(res)
        if not halved:
            why = "rounding level reached: the last step did not halve the residual"
            break
    return NewtonRefinement(X=X, steps=steps, residuals=tuple(history),
                            note=f"{steps} Newton step(s); stopped: {why}")
