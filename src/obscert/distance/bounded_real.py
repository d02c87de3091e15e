r"""Bounded-real certificates: the inequality that proves one gain's radius, verified rigorously.

**The bounded-real inequality.**

Let ``(A, C)`` be the scaled pair (:mod:`obscert.distance.pair`), ``L`` an observer
gain, ``F = A - L C`` and ``B = [I, -L]``: a perturbation ``[dA; dC] = Delta`` of the pair
changes the error dynamics to ``F + B Delta``.  The certificate is a symmetric ``Y`` and
a radius ``delta``.

**Continuous time** (primal form).  ``P > 0`` and

.. math:: R = -\big(F^T P + P F + \delta^2 I + P B B^T P\big) > 0,\qquad
          B B^T = I + L L^T.

For every complex ``Delta`` with ``||Delta||_2 <= delta``, Young's inequality
``Delta^H B^T P + P B Delta <= P B B^T P + Delta^H Delta <= P B B^T P + delta^2 I`` gives
``(F + B Delta)^H P + P (F + B Delta) <= -R < 0``, so ``F + B Delta`` is Hurwitz with the
common Lyapunov matrix ``P``: every pair within ``delta`` of ``(A, C)`` is detectable (the
same ``L`` is an observer gain for all of them).  Equivalently ``||(sI - F)^{-1} B||_inf <
1/delta`` (the bounded-real lemma), so ``delta`` is below the complex stability radius
``r(L)`` of Hinrichsen and Pritchard ("Stability radii of linear systems", Systems &
Control Letters 7 (1986) 1-10).  With ``P' = P / delta^2`` this is the form
``[[F'P' + P'F + I, delta P'B], [delta B'P', -I]] < 0`` by a Schur complement (Zhou, Doyle,
Glover, "Robust and Optimal Control", Prentice Hall 1996, bounded-real lemma).  The
primal form is the one verified because at the Riccati candidate of
:mod:`obscert.distance.hinf_riccati` ``R = (gamma^-2 - delta^2) I`` exactly, perfectly
conditioned, whereas the dual form ``-(F Y + Y F' + B B' + delta^2 Y^2)`` with
``Y = P^-1`` is proportional to ``Y^2`` and has the squared condition number.

**Discrete time.**  ``Y > 0`` and, with ``g = 1/delta^2``,

.. math:: R = -\begin{bmatrix} F Y F^T - Y + B B^T & F Y \\ Y F^T & Y - g I\end{bmatrix} > 0,

the Stein bounded-real inequality of the transposed system ``x+ = F^T x + w``,
``z = B^T x`` (the discrete-time bounded-real lemma: Zhou-Doyle-Glover 1996, the
discrete-time chapter; de Souza and Xie, "On the discrete-time bounded real lemma with
application in the characterization of static state feedback H-infinity controllers",
Systems & Control Letters 18 (1992) 61-71).  It gives ``F`` Schur stable and
``||(zI - F)^{-1} B||_inf < 1/delta`` on the unit circle, hence by the small-gain theorem
``F + B Delta`` is Schur stable for every ``||Delta||_2 <= delta``.

**Rigour.**  ``R`` is evaluated in binary64 with an entrywise bound of its rounding error
(the model and helpers of :mod:`obscert.verify.floating`: ``gamma_k`` bounds of products,
one rounding per elementwise operation), and positive definiteness of every symmetric
matrix in that error ball is proven by the shifted Cholesky test
(:func:`~obscert.verify.floating.certify_positive_definite`, Rump 2006).  ``Y > 0`` is
proven the same way.  The scaled pair is rebuilt from the original data and checked to be
exact (:func:`~obscert.distance.pair.rescale`).  The largest ``delta`` for the given
``(Y, L)`` is estimated by a symmetric-definite generalised eigenvalue problem and then
verified just inside it; the proven lower bound of ``lambda_min(R)`` extends it further
(``R`` is monotone in ``delta^2``, resp. ``g``).

The candidates ``(Y, L)`` come from the Riccati equations of
:mod:`obscert.distance.hinf_riccati` and the gamma-iteration of
:mod:`obscert.distance.gamma_iteration` (with its fixed-gain fallback); whatever their
source, the certificate is what :func:`verify_bounded_real` proves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from ..arrays import two_by_two
from ..errors import ModelError
from ..system import as_real_matrix, as_square_matrix
from ..verify.definiteness import DefinitenessCheck, certify_positive_definite
from ..verify.floating import abs_matmul_upper, add_up, down, matmul_error, rounding_error, symmetrised, up
from ..verify.norms import norm2_upper
from ..verify.residual import closed_loop
from .pair import rescale

__all__ = [
    "BoundedRealCheck", "verify_bounded_real", "continuous_brl_residual", "discrete_brl_residual",
    "best_delta_estimate",
]


Array = NDArray[np.float64]

_INSIDE = (2.0**-16, 2.0**-10, 2.0**-6, 2.0**-4, 2.0**-2, 0.5)
"""Relative steps inside the estimated best ``delta^2`` (resp. above the best ``g``) at
which the rigorous check is tried, in this order."""


@dataclass(frozen=True, eq=False)
class BoundedRealCheck:
    """Outcome of :func:`verify_bounded_real`.

    Attributes
    ----------
    ok : bool
        ``Y > 0`` and ``R > 0`` proven for ``delta_scaled > 0``
        (``Y`` is ``P`` in continuous time).
    discrete : bool
    delta_scaled : float
        Proven radius for the scaled pair ``(A_s, C_s)`` (0 when not ``ok``).
    delta_abs : float
        ``tau * delta_scaled``: proven radius in ``||[dA_b; dC_b]||_2`` of the balanced pair.
    delta_rel : float
        ``delta_scaled`` divided by a proven upper bound of ``||[A_s; C_s]||_2``: the proven
        lower bound of the relative distance to non-detectability.
    y_lower_bound, residual_lower_bound : float
        Proven lower bounds of ``lambda_min(Y)`` and ``lambda_min(R)`` (``nan`` if not
        proven).
    estimate : float
        Floating-point estimate of the best ``delta`` for this ``(Y, L)`` (scaled pair).
    norm_upper : float
        Proven upper bound of ``||[A_s; C_s]||_2``.
    checks : int
        Rigorous definiteness checks of ``R`` that were run.
    reason : str
        Empty when ``ok``; otherwise what failed, with the numbers.
    """

    ok: bool
    discrete: bool
    delta_scaled: float
    delta_abs: float
    delta_rel: float
    y_lower_bound: float
    residual_lower_bound: float
    estimate: float
    norm_upper: float
    checks: int
    reason: str

    def __bool__(self) -> bool:
        """Truth value is ``ok``."""
        return self.ok


# --------------------------------------------------------------------------- residuals
def _add(X: Array, EX: Array, Y: Array, EY: Array, sign: float = 1.0) -> tuple[Array, Array]:
    Z = X + sign * Y
    return Z, add_up(EX, EY, rounding_error(Z))


def continuous_brl_residual(A: Array, C: Array, P: Array, L: Array, q: float
                            ) -> tuple[Array, Array]:
    """``fl(R)`` and ``E >= |fl(R) - R|`` for ``R = -(F'P + P F + q I + P P + (P L)(P L)')``.

    ``F = fl(A - L C)`` errs by ``E_K`` (:func:`~obscert.verify.residual.closed_loop`);
    ``Q = fl(P K)`` by ``gamma_n |P||K| + |P| E_K``; ``W = fl(P L)`` by
    ``E_W = gamma_n |P||L|`` and ``fl(W W')`` by ``gamma_p |W||W'| + E_W |W'| + |W| E_W' +
    E_W E_W'``; ``fl(P P)`` by ``gamma_n |P||P|``; every sum by one rounding.  The result
    is symmetrised exactly (:func:`~obscert.verify.floating.symmetrised`).
    """
    n = A.shape[0]
    K, EK = closed_loop(A, C, L)
    absP = np.abs(P)
    Q = P @ K
    EQ = add_up(matmul_error(absP, np.abs(K)), abs_matmul_upper(absP, EK))
    T1 = Q + Q.T
    E1 = add_up(EQ, EQ.T, rounding_error(T1))
    W = P @ L
    EW = matmul_error(absP, np.abs(L)) if L.shape[1] else np.zeros((n, 0))
    absW = np.abs(W)
    G = W @ W.T
    if L.shape[1]:
        EG = add_up(matmul_error(absW, absW.T), abs_matmul_upper(EW, absW.T),
                    abs_matmul_upper(absW, EW.T), abs_matmul_upper(EW, EW.T))
    else:
        EG = np.zeros((n, n))
    S = P @ P
    ES = matmul_error(absP, absP)
    Z, EZ = _add(T1, E1, G, EG)
    Z, EZ = _add(Z, EZ, S, ES)
    idx = np.arange(n)
    Z[idx, idx] = Z[idx, idx] + q
    EZ[idx, idx] = add_up(EZ[idx, idx], rounding_error(Z[idx, idx]))
    return symmetrised(-Z, EZ)


def discrete_brl_residual(A: Array, C: Array, Y: Array, L: Array, g: float
                          ) -> tuple[Array, Array]:
    """``fl(R)`` and ``E >= |fl(R) - R|`` for the discrete-time block matrix ``R`` (module
    docstring) with ``g = 1/delta^2``.

    With ``F = K + Dl``, ``|Dl| <= E_K``: ``W = fl(K Y)``, ``V = fl(W K')``, and
    ``|V - F Y F'| <= gamma_n |W||K'| + E_W |K'| + E_K |Y||K'| + |K||Y| E_K' + E_K |Y| E_K'``
    with ``E_W = gamma_n |K||Y|``; the off-diagonal block ``F Y`` errs by
    ``E_W + E_K |Y|``; ``fl(L L')`` by ``gamma_p |L||L'|``; each sum by one rounding.
    """
    n = A.shape[0]
    K, EK = closed_loop(A, C, L)
    absY, absK = np.abs(Y), np.abs(K)
    W = K @ Y
    EW0 = matmul_error(absK, absY)
    V = W @ K.T
    KY = abs_matmul_upper(absK, absY)
    EV = add_up(matmul_error(np.abs(W), absK.T), abs_matmul_upper(EW0, absK.T),
                abs_matmul_upper(abs_matmul_upper(EK, absY), absK.T),
                abs_matmul_upper(KY, EK.T),
                abs_matmul_upper(abs_matmul_upper(EK, absY), EK.T))
    EW = add_up(EW0, abs_matmul_upper(EK, absY))
    absL = np.abs(L)
    G = L @ L.T
    EG = matmul_error(absL, absL.T) if L.shape[1] else np.zeros((n, n))
    # N11 = Y - V - G - I
    Z, EZ = _add(Y, np.zeros_like(Y), V, EV, -1.0)
    Z, EZ = _add(Z, EZ, G, EG, -1.0)
    idx = np.arange(n)
    Z[idx, idx] = Z[idx, idx] - 1.0
    EZ[idx, idx] = add_up(EZ[idx, idx], rounding_error(Z[idx, idx]))
    # N22 = g I - Y
    N22 = -Y.copy()
    N22[idx, idx] = g - Y[idx, idx]
    E22 = np.zeros_like(Y)
    E22[idx, idx] = rounding_error(N22[idx, idx])
    R = two_by_two(Z, -W, -W.T, N22)
    E = two_by_two(EZ, EW, EW.T, E22)
    return symmetrised(R, E)


# --------------------------------------------------------------------------- estimate
def best_delta_estimate(A: Array, C: Array, Y: Array, L: Array, discrete: bool) -> float:
    """Floating-point estimate of the largest ``delta`` for which ``(Y, L)`` satisfies the
    inequality (0 when it holds for none).

    Continuous (``Y`` is ``P``): ``delta^2 = lambda_min(N)`` with
    ``N = -(F'P + P F + P B B' P)``.  Discrete: with
    ``N11 = Y - F Y F' - B B' > 0``, ``1/delta^2 = lambda_max(Y + Y F' N11^-1 F Y)``
    (Schur complement of the block matrix).
    """
    n = A.shape[0]
    F = A - L @ C
    BB = np.eye(n) + L @ L.T
    try:
        if not discrete:
            N = -(F.T @ Y + Y @ F + Y @ BB @ Y)
            q = float(np.linalg.eigvalsh(0.5 * (N + N.T))[0])
            return math.sqrt(q) if q > 0 and math.isfinite(q) else 0.0
        N11 = Y - F @ Y @ F.T - BB
        N11 = 0.5 * (N11 + N11.T)
        c = sla.cholesky(N11, lower=True)
        T = sla.solve_triangular(c, F @ Y, lower=True)
        H = Y + T.T @ T
        g = float(np.linalg.eigvalsh(0.5 * (H + H.T))[-1])
        return 1.0 / math.sqrt(g) if g > 0 and math.isfinite(g) else 0.0
    except (np.linalg.LinAlgError, ValueError):
        return 0.0


# --------------------------------------------------------------------------- verification
def _fail(discrete: bool, estimate: float, norm_up: float, checks: int, reason: str,
          y_lb: float = math.nan) -> BoundedRealCheck:
    return BoundedRealCheck(False, discrete, 0.0, 0.0, 0.0, y_lb, math.nan, estimate, norm_up,
                            checks, reason)


def _symmetric(name: str, value: ArrayLike, n: int) -> Array:
    m = as_real_matrix(name, value, (n, n))
    if not np.array_equal(m, m.T):
        i, j = (int(x) for x in np.argwhere(m != m.T)[0])
        raise ModelError(f"matrix {name} must be exactly symmetric: {name}[{i}, {j}] = "
                         f"{m[i, j]!r} != {name}[{j}, {i}] = {m[j, i]!r}")
    return m


def verify_bounded_real(
    A: ArrayLike,
    C: ArrayLike,
    Y: ArrayLike,
    L: ArrayLike,
    *,
    state_scale: ArrayLike | None = None,
    output_scale: ArrayLike | None = None,
    time_scale: float = 1.0,
    dt: float | None = None,
    delta: float | None = None,
) -> BoundedRealCheck:
    """Prove the bounded-real inequality of a robust certificate and its radius.

    Parameters
    ----------
    A : array_like, shape (n, n)
    C : array_like, shape (p, n)
        The original data (binary64).
    Y : array_like, shape (n, n)
        Exactly symmetric certificate matrix of the *scaled* pair: the primal ``P`` in
        continuous time, the dual ``Y`` in discrete time (module docstring).
    L : array_like, shape (n, p)
        Observer gain of the scaled pair (``L_original = D L E^-1``; time scaling leaves
        it unchanged).
    state_scale, output_scale : array_like, optional
        Diagonals of ``D`` and ``E`` (powers of two; default ones).
    time_scale : float
        ``tau`` (a power of two; continuous time only, 1 in discrete time).
    dt : float, optional
        ``None`` for continuous time, a positive sample time for discrete time.
    delta : float, optional
        Claimed radius for the scaled pair; default: the largest one that verifies (an
        estimate, checked just inside it).

    Returns
    -------
    BoundedRealCheck
        The proven radius, absolute and relative (see the module docstring).

    Raises
    ------
    ModelError
        For malformed matrices, a non-symmetric ``Y``, an inexact scaling, a bad ``dt``,
        ``time_scale`` or ``delta``.
    """
    a = as_square_matrix("A", A)
    n = a.shape[0]
    c = as_real_matrix("C", C, (None, n))
    p = c.shape[0]
    if dt is not None and not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ModelError(f"dt must be None (continuous time) or a finite positive number, found {dt!r}")
    discrete = dt is not None
    if discrete and time_scale != 1.0:
        raise ModelError(f"time_scale must be 1 in discrete time, found {time_scale!r}")
    d = np.ones(n) if state_scale is None else state_scale
    e = np.ones(p) if output_scale is None else output_scale
    a_s, c_s = rescale(a, c, d, e, time_scale)
    y = _symmetric("Y", Y, n)
    l_ = as_real_matrix("L", L, (n, p))
    if delta is not None and not (isinstance(delta, (int, float)) and math.isfinite(delta)
                                  and delta > 0):
        raise ModelError(f"delta must be a finite positive number, found {delta!r}")
    stacked = np.vstack([a_s, c_s])
    norm_up = norm2_upper(stacked)
    estimate = best_delta_estimate(a_s, c_s, y, l_, discrete)
    y_chk = certify_positive_definite(y)
    if not y_chk.ok:
        name = "Y" if discrete else "P"
        return _fail(discrete, estimate, norm_up, 0, f"{name} > 0 not proven: {y_chk.reason}")
    if delta is not None:
        targets = [float(delta)]
    elif estimate > 0.0:
        targets = [estimate * math.sqrt(1.0 - s) for s in _INSIDE]
    else:
        return _fail(discrete, estimate, norm_up, 0, "no positive radius: the inequality fails "
                     "for every delta (closed loop not robustly stable with this (Y, L))",
                     y_chk.lower_bound)
    last: DefinitenessCheck | None = None
    for k, target in enumerate(targets, start=1):
        # the parameter is rounded so that a pass proves at least ``target``
        if discrete:
            param = float(down(1.0 / float(up(target * target))))
            R, E = discrete_brl_residual(a_s, c_s, y, l_, param)
        else:
            param = float(up(target * target))
            R, E = continuous_brl_residual(a_s, c_s, y, l_, param)
        last = certify_positive_definite(R, E)
        if last.ok:
            proven = max(target, _radius(discrete, param, last.lower_bound, y))
            rel = float(down(proven / norm_up)) if norm_up > 0 else 0.0
            return BoundedRealCheck(True, discrete, proven, float(down(proven * time_scale)),
                                    rel, y_chk.lower_bound, last.lower_bound, estimate,
                                    norm_up, k, "")
    what = "-(FYF' - Y + BB', FY; YF', Y - gI)" if discrete else "-(F'P + PF + delta^2 I + PBB'P)"
    return _fail(discrete, estimate, norm_up, len(targets),
                 f"R = {what} > 0 not proven at delta = {targets[-1]:.6e} "
                 f"(estimate {estimate:.6e}): {last.reason if last else ''}", y_chk.lower_bound)


def _radius(discrete: bool, param: float, r_lower: float, y: Array) -> float:
    """Proven radius from a verified ``R(param)`` with ``lambda_min(R) >= r_lower``.

    Continuous: ``R(q') = R(q) - (q' - q) I > 0`` while ``q' - q < r_lower``.
    Discrete: ``R(g') = R(g) - (g - g') diag(0, I) > 0`` while ``g - g' < r_lower``.
    Half of each admissible step is taken, so rounding cannot reach the limit.
    """
    if discrete:
        # g' > g - r_lower strictly (rounded up); never below g / 2 (g > lambda_max(Y) > 0)
        g = float(up(param - float(down(0.5 * r_lower)))) if r_lower > 0 else param
        g = min(param, max(g, float(up(param * 0.5))))
        return float(down(1.0 / float(up(math.sqrt(g)))))
    # half the admissible step keeps the inequality strict after rounding
    extra = float(down(0.5 * r_lower)) if r_lower > 0 else 0.0
    q = max(param, float(down(param + extra)))
    return float(down(math.sqrt(q)))
