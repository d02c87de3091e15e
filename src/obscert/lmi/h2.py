r"""H2-optimal observer gain from an LMI, polished on the LMI's optimality conditions.

**Problem.**  For ``x' = A x + G w``, ``y = C x + v`` with white noise of covariance
``[[Q, N], [N', R]]`` (``R > 0``) the observer ``x_hat' = A x_hat + L (y - C x_hat)`` has
error ``e' = (A - L C) e + G w - L v`` (discrete time, predictor form: ``e[k+1] = ...``
alike) and steady-state covariance ``X_L`` (:func:`obscert.filters.h2_norm.h2_norm_observer`).
Minimise ``trace(W X_L)`` over stabilising ``L``: after decorrelating the noise and scaling
the data (:mod:`obscert.lmi.h2_scaling`), by an LMI in the observability-Gramian form of the
cost (Boyd, El Ghaoui, Feron & Balakrishnan, SIAM 1994, sec. 6.3.2 and 10.2;
:mod:`obscert.lmi.h2_solve`).

**Weight.**  The Kalman covariance is the least achievable covariance in the Loewner
order, so its gain minimises ``trace(W X_L)`` for *every* ``W >= 0`` at once.  The LMI is
therefore solved with ``W = I`` in scaled coordinates chosen for conditioning (balancing and
a power-of-two time scale, :mod:`obscert.lmi.h2_scaling`; covariance rescaling, below); the
user's ``weight`` enters only the reported ``bound``.

**Covariance rescaling.**  The balancing equalises the entries of ``(A, C)``, not the
error covariance, and with ``W = I`` the LMI's ``P`` is the observability Gramian of the
closed loop.  On inertial error models the Kalman covariance spans many orders of
magnitude in the balanced coordinates (the seed paper's 16-state model: ``1e-9 .. 1e3``
with ``Q = I``, ``R = I``), ``P`` then has a condition number near ``1e11`` and Clarabel
stops with ``PrimalInfeasible`` or ``AlmostSolved`` on a feasible problem.  The remedy is a
second diagonal power-of-two state scaling ``z = S z'`` with ``S_ii ~ sqrt(X_ii)`` for the
covariance ``X`` of a stabilising gain: in those coordinates the error has comparable
size in every state and ``P`` stays moderately conditioned (``cond P ~ 1e4`` on that
model).  The gain is optimal for every weight, so the change of coordinates changes the
weight, not the optimal gain.  The first ``X`` is that of the LMI gain in the balanced
coordinates or, when that solve leaves no stabilising gain, that of a gain of the
detectability LMI (:func:`obscert.lmi.detectability_lmi`) on the same data -- a
preconditioner only, never the result.  The H2 LMI is re-solved in the rescaled
coordinates (the time scale is kept) and the scaling refined from the new gain's
covariance until it no longer changes (at most :data:`RESCALE_MAX_PASSES` solves).  Of
all LMI gains found the one of least cost is polished.

**Polishing.**  The LMI's objective is flat near the optimum, so the least-cost LMI gain is
refined by Kleinman's iteration on the optimality conditions of the LMI (D.L. Kleinman,
IEEE TAC 13(1), 1968; discrete: G.A. Hewer, IEEE TAC 16(4), 1971), which solves Lyapunov
equations only (:mod:`obscert.lmi.h2_polish`).

Module layout.  :mod:`obscert.lmi.h2_scaling` holds the coordinates and the decorrelated
noise data, :mod:`obscert.lmi.h2_solve` the LMI and one solve in given coordinates,
:mod:`obscert.lmi.h2_polish` the polishing; this module validates the data, runs the
solves and assembles :class:`H2Result`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen, frozen_or_none
from ..errors import ModelError
from ..filters.discretization import COVARIANCE_RTOL, as_covariance
from ..filters.h2_norm import h2_norm_observer
from ..system import as_real_matrix, as_square_matrix
from .h2_polish import polish_gain, unit_lyapunov_solution
from .h2_scaling import ObserverScaling, observer_scaling
from .h2_solve import H2Pass, covariance_scale, seed_covariance, solve_pass
from .solver import ClarabelSettings, SolveOutcome

__all__ = ["H2Result", "h2_observer_lmi"]

Array = NDArray[np.float64]

RESCALE_MAX_PASSES = 3
"""Upper limit of LMI solves in covariance-rescaled coordinates after the first solve."""


@dataclass(frozen=True, eq=False)
class H2Result:
    """Outcome of :func:`h2_observer_lmi` (arrays read-only, original coordinates).

    Attributes
    ----------
    L : ndarray (n, p) or None
        Gain: the polished LMI gain (the LMI gain itself if no polishing step was
        accepted); ``None`` when the LMI left no stabilising gain.
    X : ndarray (n, n) or None
        Error covariance of ``L`` (Lyapunov equation, :func:`obscert.filters.h2_norm.h2_norm_observer`):
        the steady-state covariance (discrete: a-priori), and so a bound on nothing less.
    P : ndarray (n, n) or None
        Lyapunov matrix of the error dynamics: ``(A-LC)'P + P(A-LC) = -D^-2``
        (discrete ``P - (A-LC)'P(A-LC) = D^-2``) with ``D`` the balancing scale, so
        ``P > 0`` and a definite residual certify stability
        (:func:`obscert.verify.verify_lyapunov`).
    bound : float
        ``trace(W X)`` (``inf`` without a stabilising gain).
    lmi_L, lmi_bound : ndarray or None, float
        The LMI's own gain ``P^-1 Y`` (mapped back) and its cost ``trace(W X_(lmi_L))``.
    outcome : SolveOutcome
        The solve whose gain was polished (the first solve when none left a stabilising
        gain).
    polished : bool
        Whether at least one polishing step was accepted.
    polish_note : str
        What the polishing did and why it stopped.
    iterations : int
        Accepted polishing steps.
    discrete : bool
    reason : str
        Empty when a stabilising gain was found, else what went wrong.
    rescale_note : str
        The LMI solves (balanced, then covariance-rescaled coordinates): raw solver status,
        iterations and cost of each, and which gain was polished.
    """

    L: Array | None
    X: Array | None
    P: Array | None
    bound: float
    lmi_L: Array | None
    lmi_bound: float
    outcome: SolveOutcome
    polished: bool
    polish_note: str
    iterations: int
    discrete: bool
    reason: str
    rescale_note: str = ""

    @property
    def ok(self) -> bool:
        """A stabilising gain with a finite cost was found."""
        return not self.reason


def _validate(A: ArrayLike, C: ArrayLike, G: ArrayLike, Q: ArrayLike, R: ArrayLike,
              N: ArrayLike | None, weight: ArrayLike | None
              ) -> tuple[Array, Array, Array, Array, Array, Array | None, Array | None]:
    a = as_square_matrix("A", A)
    n = a.shape[0]
    c = as_real_matrix("C", C, (None, n))
    p = c.shape[0]
    g = as_real_matrix("G", G, (n, None))
    q = as_covariance("Q", Q, g.shape[1], what=f"process noise covariance, {g.shape[1]} x "
                      f"{g.shape[1]} as G has {g.shape[1]} columns")
    r = as_covariance("R", R, p, definite=True, what=f"measurement noise covariance, {p} x {p}")
    nn = None
    if N is not None:
        nn = as_real_matrix("N", N, (g.shape[1], p))
        RinvNt = np.linalg.solve(r, nn.T)
        schur = q - 0.5 * (nn @ RinvNt + (nn @ RinvNt).T)
        low = float(np.linalg.eigvalsh(schur)[0])
        scale = float(np.linalg.norm(q, 2) + np.linalg.norm(nn @ RinvNt, 2))
        if low < -COVARIANCE_RTOL * scale:
            raise ModelError("the joint noise covariance [[Q, N], [N', R]] must be positive "
                             f"semidefinite; Q - N R^-1 N' has eigenvalue {low:.6g} "
                             f"(scale {scale:.6g})")
    w = None if weight is None else as_covariance("weight", weight, n, what="weight W")
    return a, c, g, q, r, nn, w


def h2_observer_lmi(
    A: ArrayLike,
    C: ArrayLike,
    G: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    N: ArrayLike | None = None,
    *,
    discrete: bool = False,
    weight: ArrayLike | None = None,
    settings: ClarabelSettings | None = None,
) -> H2Result:
    """H2-optimal observer gain: LMI on scaled data, then Kleinman polishing.

    Parameters
    ----------
    A, C : array_like, shapes (n, n), (p, n)
    G : array_like, shape (n, g)
        Process-noise input matrix.
    Q, R : array_like, shapes (g, g), (p, p)
        Noise covariances (spectral densities in continuous time); ``Q >= 0``, ``R > 0``.
    N : array_like, shape (g, p), optional
        Cross covariance ``E[w v']``; ``[[Q, N], [N', R]] >= 0`` is required.
    discrete : bool
        Discrete time (predictor form ``x_hat[k+1] = A x_hat[k] + L (y[k] - C x_hat[k])``).
    weight : array_like, shape (n, n), optional
        ``W >= 0`` of the cost ``trace(W X)``; default the identity.  It does not change the
        optimal gain (see the module docstring), only ``bound``.
    settings : ClarabelSettings, optional
        Solver settings; :func:`obscert.lmi.solver.solve` retries on numerical failure.

    Returns
    -------
    H2Result
        A solver failure is a result (``reason`` set), never an exception.

    Raises
    ------
    ModelError
        Malformed matrices, ``Q`` or ``weight`` not symmetric positive semidefinite, ``R``
        not positive definite, ``[[Q, N], [N', R]]`` indefinite.
    """
    a, c, g, q, r, nn, w = _validate(A, C, G, Q, R, N, weight)
    discrete = bool(discrete)
    dt = 1.0 if discrete else None

    def attempt(sc: ObserverScaling) -> H2Pass:
        return solve_pass(sc, a, c, g, q, r, nn, w, discrete, settings)

    sc0 = observer_scaling(a, c, discrete)
    passes = [attempt(sc0)]
    X = passes[0].X
    if X is None:  # precondition with a detectability-LMI gain; it is never the result
        X = seed_covariance(passes[0].data, discrete, settings)
    s = np.ones(a.shape[0])
    for _ in range(RESCALE_MAX_PASSES):
        step = None if X is None else covariance_scale(X)
        if step is None or np.all(step == 1.0):
            break
        s = s * step
        passes.append(attempt(sc0.rescaled(s)))
        X = passes[-1].X
        if X is None:
            break
    good = [(p, stab) for p in passes if (stab := p.stabilising()) is not None]
    note = "; ".join(f"solve {k} ({'balanced' if k == 0 else 'covariance-rescaled'}): "
                     f"{p.summary()}" for k, p in enumerate(passes))
    if not good:
        first = passes[0]
        tries = ("" if len(passes) == 1 else
                 f"; {len(passes) - 1} covariance-rescaled solve(s) failed too")
        hint = ("; try: check detectability (obscert.certify_detectability), give every "
                "unstable or slow mode process noise, state the model in physical units, or "
                "pass ClarabelSettings(direct_solve_method='qdldl')")
        return H2Result(None, None, None, math.inf, frozen_or_none(first.lmi_L), math.inf,
                        first.outcome, False, "not polished: no stabilising LMI gain", 0,
                        discrete, first.reason + tries + hint, note)
    best, gain = min(good, key=lambda pair: pair[1].lmi_cov.value)
    note += f"; polished: solve {passes.index(best)}"
    sc, d, outcome, Lt_lmi = best.scaling, best.data, best.outcome, gain.Lt
    lmi_L, lmi_cov = gain.lmi_L, gain.lmi_cov
    Lt, steps, polish_note = polish_gain(d, Lt_lmi, discrete)
    L = lmi_L if steps == 0 else sc.gain_to_original(Lt + d.cross)
    cov = lmi_cov if steps == 0 else h2_norm_observer(a, c, L, g, q, r, nn, dt, w)
    F_bal = (sc.A - (Lt + d.cross) @ sc.C) / sc.time_scale
    if steps == 0 or not cov.stable:
        L, cov = lmi_L, lmi_cov
        F_bal = (sc.A - (Lt_lmi + d.cross) @ sc.C) / sc.time_scale
    P_orig = sc.balancing.gram_to_original(unit_lyapunov_solution(F_bal, discrete))
    return H2Result(frozen(L), cov.X, frozen(P_orig), cov.value, frozen(lmi_L), lmi_cov.value,
                    outcome, steps > 0, polish_note, steps, discrete, "", note)
