r"""H-infinity observer gain from the bounded-real lemma.

**Problem.**  Disturbances ``d`` enter the state and the measurement,
``x' = A x + B_w d``, ``y = C x + D_w d``; the observer
``x_hat' = A x_hat + L (y - C x_hat)`` has error ``e = x - x_hat`` with

    e' = (A - L C) e + (B_w - L D_w) d,        z = E e

(discrete time: ``e[k+1] = ...`` alike).  Minimise ``gamma`` such that ``A - L C`` is
stable and ``||T_zd||_inf < gamma`` (:func:`obscert.filters.h2_norm.error_system`).

**LMI** (bounded-real lemma: S. Boyd, L. El Ghaoui, E. Feron, V. Balakrishnan, "Linear
Matrix Inequalities in System and Control Theory", SIAM 1994, sec. 7.5.1; P. Gahinet,
P. Apkarian, "A linear matrix inequality approach to H-infinity control", Int. J. Robust
Nonlinear Control 4 (1994) 421-448, Lemma 2.1 and its discrete analogue).  With
``F = A - L C``, ``B_L = B_w - L D_w`` the closed loop is stable with norm below
``gamma`` iff some ``P > 0`` satisfies (after dividing the usual form by ``gamma``)

    continuous:  [[F'P + P F,  P B_L,      E'      ],
                  [B_L' P,     -gamma I,   0       ],   <  0
                  [E,          0,          -gamma I]]

    discrete:    [[P,    0,        F'P,   E'     ],
                  [0,    gamma I,  B_L'P, 0      ],   >  0
                  [P F,  P B_L,    P,     0      ],
                  [E,    0,        0,     gamma I]]

which is linear in ``(P, Y, gamma)`` with ``Y = P L``: ``P F = P A - Y C``,
``P B_L = P B_w - Y D_w``.  The non-strict version is solved, minimising ``gamma``; at
the optimum the LMI is singular, so ``gamma`` is an infimum and the returned gain attains
it to the solver's accuracy.  ``closed_loop_norm`` re-evaluates the norm of the returned
gain without the solver (Hamiltonian level sets).

**Stability.**  ``P > 0`` and ``F'P + P F <= -E'E / gamma`` make ``F`` stable when
``E`` has full column rank.  Otherwise the LMI alone does not force the modes that
``z`` does not see to be stable, and ``E`` is augmented by ``eps ||E|| I``
(:data:`HINF_REGULARIZATION`): the returned ``gamma`` then bounds the norm of the map to
``[E e; eps ||E|| e]``, an upper bound of the original norm.

**Scaling.**  ``x = D z``, ``y = E_y y_s`` and (continuous time) ``t = T tau`` from
:func:`obscert.lmi.h2_scaling.observer_scaling`, then powers of two ``b`` on ``(B_w, D_w)`` and
``e`` on ``E``.  The scaled data ``A_s = T D^-1 A D``, ``B_s = T D^-1 B_w / b``,
``C_s = E_y^-1 C D``, ``D_s = E_y^-1 D_w / b``, ``E_s = E D / e`` has the norm
``gamma_s = gamma / (b e)`` and the gain ``L_s = T D^-1 L E_y``; the Lyapunov matrix of
the original data is ``P = (T e / b) D^-1 P_s D^-1``.  All maps are exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen
from ..errors import ModelError
from ..filters.h2_norm import error_system
from ..filters.hinf import HinfNorm, hinf_norm
from ..structure.balance import nearest_power_of_two
from ..system import as_real_matrix, as_square_matrix
from .h2_scaling import observer_scaling
from .solver import ClarabelSettings, SolveOutcome, solve

__all__ = ["HINF_BACKOFF", "HINF_REGULARIZATION", "HinfResult", "hinf_observer_lmi"]

BACKOFF_DECADES = 7
"""Back-off steps ``backoff * 10**k``, ``k = 1 .. BACKOFF_DECADES``, tried for a gain not stabilising."""

BACKOFF_SLACK = 1e-9
"""Relative slack that keeps the back-off step at :data:`HINF_MAX_BACKOFF` despite rounding of ``10**k``."""

Array = NDArray[np.float64]

HINF_REGULARIZATION = 2.0**-20
"""``eps`` of the augmentation of a column-rank-deficient ``E`` (module docstring); the
norm changes by at most a factor ``sqrt(1 + eps^2 ||E||^2 ||(sI - F)^-1 B_L||^2 / ||T||^2)``."""

HINF_BACKOFF = 1e-4
"""Default relative level increase of the second (feasibility) solve."""

HINF_MAX_BACKOFF = 1e-2
"""When the second solve gives no stabilising gain it is repeated with ten times the
backoff, up to this value."""

LARGE_GAIN = 1e4
"""A gain with ``||L_s|| ||C_s|| > LARGE_GAIN max(||A_s||, 1)`` in the scaled coordinates
is flagged in the note as a sign of a singular optimum."""

RANK_RTOL = 1e-10
"""``E`` (scaled) counts as column-rank deficient when ``sigma_min(E) <= RANK_RTOL ||E||``."""



@dataclass(frozen=True, eq=False)
class HinfResult:
    """Outcome of :func:`hinf_observer_lmi` (arrays read-only, original coordinates).

    Attributes
    ----------
    L : ndarray (n, p) or None
        Gain ``P^-1 Y``; ``None`` when no solve left a candidate.
    P : ndarray (n, n) or None
        Lyapunov matrix of the bounded-real LMI at ``level`` (original coordinates).
    gamma : float
        ``||T_zd||_inf`` of the returned gain, the upper end of the bracket of
        :func:`obscert.filters.hinf.hinf_norm` (independent of the solver); ``inf`` when
        ``A - L C`` is not stable or there is no gain.
    lmi_gamma : float
        The LMI's optimal level (first solve), ``inf`` without a solution.
    level : float
        The level at which ``L`` and ``P`` were found: ``lmi_gamma (1 + backoff)`` after a
        successful second solve, else ``lmi_gamma``.
    outcome : SolveOutcome
        The solve that supplied ``L`` (the first one when the second failed).
    first_outcome : SolveOutcome
        The minimisation of gamma.
    closed_loop_norm : HinfNorm or None
        The full result of :func:`obscert.filters.hinf.hinf_norm` for ``L``.
    regularized : bool
        Whether ``E`` was augmented (module docstring).
    discrete : bool
    note : str
        Which solve supplied the gain and why.
    reason : str
        Empty when a stabilising gain was found, else what went wrong.
    """

    L: Array | None
    P: Array | None
    gamma: float
    lmi_gamma: float
    level: float
    outcome: SolveOutcome
    first_outcome: SolveOutcome
    closed_loop_norm: HinfNorm | None
    regularized: bool
    discrete: bool
    note: str
    reason: str

    @property
    def ok(self) -> bool:
        """A stabilising gain was found."""
        return not self.reason


def _sym(X: cp.Expression) -> cp.Expression:
    return (X + X.T) / 2


def _lmi(A: Array, B: Array, C: Array, D: Array, E: Array, discrete: bool,
         level: float | None = None
         ) -> tuple[cp.Problem, cp.Variable, cp.Variable, cp.Variable | None]:
    """The bounded-real LMI; ``level None`` minimises gamma, a number fixes it (feasibility)."""
    n, p, q, m = A.shape[0], C.shape[0], E.shape[0], B.shape[1]
    P = cp.Variable((n, n), symmetric=True, name="P")
    Y = cp.Variable((n, p), name="Y")
    g: cp.Variable | None = None
    gam: cp.Variable | float
    if level is None:
        g = gam = cp.Variable(name="gamma")
    else:
        gam = float(level)
    PF = P @ A - Y @ C
    PB = P @ B - Y @ D
    Im, Iq = np.eye(m), np.eye(q)
    if discrete:
        block = cp.bmat([
            [P, np.zeros((n, m)), PF.T, E.T],
            [np.zeros((m, n)), gam * Im, PB.T, np.zeros((m, q))],
            [PF, PB, P, np.zeros((n, q))],
            [E, np.zeros((q, m)), np.zeros((q, n)), gam * Iq],
        ])
    else:
        block = -cp.bmat([
            [PF + PF.T, PB, E.T],
            [PB.T, -gam * Im, np.zeros((m, q))],
            [E, np.zeros((q, m)), -gam * Iq],
        ])
    cons = [_sym(P) >> 0, _sym(block) >> 0]
    objective = cp.Minimize(g) if g is not None else cp.Minimize(0)
    return cp.Problem(objective, cons), P, Y, g


def _gain(P: cp.Variable, Y: cp.Variable) -> tuple[Array | None, Array | None, str]:
    """``(P_s, L_s = P_s^-1 Y, "")`` from a solve, or ``(None, None, why)``."""
    if P.value is None or Y.value is None:
        return None, None, "no candidate"
    Ps = 0.5 * (np.asarray(P.value) + np.asarray(P.value).T)
    try:
        Ls = np.linalg.solve(Ps, np.asarray(Y.value))
    except np.linalg.LinAlgError:
        return None, None, "P is singular: no gain P^-1 Y"
    if not np.all(np.isfinite(Ls)):
        return None, None, "the gain P^-1 Y is not finite"
    return Ps, Ls, ""


def hinf_observer_lmi(
    A: ArrayLike,
    C: ArrayLike,
    B_w: ArrayLike,
    D_w: ArrayLike,
    E: ArrayLike,
    *,
    discrete: bool = False,
    backoff: float = HINF_BACKOFF,
    settings: ClarabelSettings | None = None,
) -> HinfResult:
    """H-infinity-optimal observer gain (bounded-real lemma, scaled data, mapped back).

    Two solves: (1) minimise ``gamma``; (2) at the fixed level ``(1 + backoff)`` times the
    optimum, a feasibility problem with zero objective, which the interior-point method
    ends inside the feasible set, away from the singular boundary of the optimum (an
    observed property of its central path, not a guarantee), so ``P`` is definite with
    margin and ``L`` moderate.  If (2) leaves no stabilising gain, the gain of (1) is
    returned when it stabilises; when it does not either, (2) is repeated with ten times
    the backoff up to :data:`HINF_MAX_BACKOFF`.

    Parameters
    ----------
    A, C : array_like, shapes (n, n), (p, n)
    B_w : array_like, shape (n, m)
        Disturbance input to the state.
    D_w : array_like, shape (p, m)
        Disturbance input to the measurement.  For a regular problem ``D_w`` has full row
        rank (every measurement is noisy).  Even then the continuous-time infimum is often
        approached only as ``||L|| -> inf`` (e.g. when a measured state is unstable, so
        that trusting the measurement completely is best); the LMI's gains then grow
        without bound near the optimum, and the solver stops inaccurate.  Discrete-time
        (predictor) problems do not have this limit.
    E : array_like, shape (q, n)
        Estimated combination ``z = E e`` of the error.
    discrete : bool
        Discrete time (predictor-form observer).
    backoff : float
        Relative level increase of the second solve, in ``[0, 0.1]``; 0 skips it.
    settings : ClarabelSettings, optional
        Solver settings; :func:`obscert.lmi.solver.solve` retries on numerical failure.

    Returns
    -------
    HinfResult
        A solver failure is a result (``reason`` set), never an exception.

    Raises
    ------
    ModelError
        For malformed matrices (shapes, non-finite entries) or a bad ``backoff``.
    """
    a = as_square_matrix("A", A)
    n = a.shape[0]
    c = as_real_matrix("C", C, (None, n))
    bw = as_real_matrix("B_w", B_w, (n, None))
    dw = as_real_matrix("D_w", D_w, (c.shape[0], bw.shape[1]))
    e_ = as_real_matrix("E", E, (None, n))
    ok_backoff = isinstance(backoff, (int, float)) and not isinstance(backoff, bool)
    if not (ok_backoff and 0.0 <= backoff <= 0.1):
        raise ModelError(f"backoff must be a number in [0, 0.1], found {backoff!r}")
    discrete = bool(discrete)
    sc = observer_scaling(a, c, discrete)
    T = sc.time_scale
    Bs, Ds, Es = T * sc.states_in(bw), sc.outputs_in(dw), e_ * sc.balancing.state_scale[None, :]
    b = nearest_power_of_two(max(float(np.linalg.norm(Bs, 2)), float(np.linalg.norm(Ds, 2))))
    e = nearest_power_of_two(float(np.linalg.norm(Es, 2)))
    Bs, Ds, Es = Bs / b, Ds / b, Es / e
    sv = np.linalg.svd(Es, compute_uv=False)
    regularized = Es.shape[0] < n or not (sv[-1] > RANK_RTOL * sv[0])
    if regularized:
        Es = np.vstack([Es, HINF_REGULARIZATION * np.eye(n)])
    problem, P, Y, g = _lmi(sc.A, Bs, sc.C, Ds, Es, discrete)
    first = solve(problem, settings=settings)
    Ps, Ls, why = _gain(P, Y)
    if Ps is None or Ls is None or g is None or g.value is None:
        return HinfResult(None, None, math.inf, math.inf, math.inf, first, first, None,
                          regularized, discrete, "", f"the LMI solve left no gain ({why}): "
                          + (first.message or "no values"))
    g_s = float(g.value)
    lmi_gamma = g_s * b * e

    def evaluate(Ps: Array, Ls: Array) -> tuple[Array, Array, HinfNorm]:
        """Original-coordinate gain, Lyapunov matrix and closed-loop norm."""
        L = sc.gain_to_original(Ls)
        P_orig = sc.balancing.gram_to_original((T * e / b) * Ps)
        norm = hinf_norm(*error_system(a, c, L, bw, dw, e_), 1.0 if discrete else None)
        return L, P_orig, norm

    L, P_orig, norm = evaluate(Ps, Ls)
    outcome, level = first, lmi_gamma
    note = "gain of the gamma minimisation" + ("" if norm.stable else " (not stabilising)")
    steps = [backoff] if backoff > 0.0 else []
    if steps and not norm.stable:
        steps += [backoff * 10.0**k for k in range(1, BACKOFF_DECADES + 1)
                  if backoff * 10.0**k <= HINF_MAX_BACKOFF * (1.0 + BACKOFF_SLACK)]
    tried = []
    for step in steps:
        level_s = g_s * (1.0 + step)
        problem2, P2, Y2, _ = _lmi(sc.A, Bs, sc.C, Ds, Es, discrete, level=level_s)
        second = solve(problem2, settings=settings)
        Ps2, Ls2, why2 = _gain(P2, Y2)
        if Ps2 is not None and Ls2 is not None:
            L2, P2_orig, norm2 = evaluate(Ps2, Ls2)
            if norm2.stable:
                L, P_orig, norm, outcome, Ls = L2, P2_orig, norm2, second, Ls2
                level = level_s * b * e
                note = f"gain of the feasibility solve at level (1 + {step:g}) * lmi_gamma"
                break
            why2 = "no stabilising gain"
        tried.append(f"{step:g}: {why2}")
    if tried:
        note += ("; backed-off solve(s) without a stabilising gain (backoff: why): "
                 + ", ".join(tried))
    gain_size = float(np.linalg.norm(Ls, 2) * np.linalg.norm(sc.C, 2))
    if norm.stable and gain_size > LARGE_GAIN * max(float(np.linalg.norm(sc.A, 2)), 1.0):
        note += ("; the gain is large compared with the dynamics: the optimum is probably "
                 "singular (approached only as ||L|| -> inf); a larger backoff trades "
                 "gamma for a smaller gain")
    reason = ""
    if not norm.stable:
        reason = "the LMI's gain does not stabilise the error dynamics"
        if first.message:
            reason += f" ({first.message})"
    return HinfResult(frozen(L), frozen(P_orig), norm.value, lmi_gamma, level, outcome, first,
                      norm, regularized, discrete, note, reason)
