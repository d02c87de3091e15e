r"""Bounded-real certificates: found by Riccati gamma-iteration, verified rigorously, one gain's radius.

**Rigorous verification (the bounded-real inequality).**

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
:mod:`obscert.distance.bounded_real` ``R = (gamma^-2 - delta^2) I`` exactly, perfectly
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

**The Riccati solutions behind the gamma-iteration.**

* :func:`hinf_riccati`: the H-infinity Riccati equation of the filtering problem at a level
  ``gamma``.  Continuous time: the stabilising ``X > 0`` of
  ``A X + X A' + X (gamma^-2 I - C'C) X + I = 0`` from the ordered real Schur form of the
  Hamiltonian ``[[A', gamma^-2 I - C'C], [-I, -A]]`` (Laub, IEEE Trans. Automat. Control
  24 (1979) 913-921), returned as ``P = X^-1 = U1 U2^-1`` with ``L = X C'`` (Doyle, Glover,
  Khargonekar and Francis, IEEE Trans. Automat. Control 34 (1989) 831-847).  Discrete time:
  the DARE with indefinite weight ``diag(-gamma^2 I, I)`` (Green and Limebeer, "Linear
  Robust Control", 1995, ch. 11), ``0 < X < gamma^2 I``, and the gain
  ``L = A X~ C' (I + C X~ C')^-1`` with ``X~ = gamma^2 X (gamma^2 I - X)^-1``.
* :func:`consistent_riccati`: the same, accepted only when its candidate satisfies the
  bounded-real inequality in floating point for ``delta >= 0.9 / gamma`` (theory: every
  ``delta < 1/gamma``).
* :func:`brl_riccati`: the bounded-real Riccati equation ``F'P + P F + P BB P + q I = 0`` of
  a fixed gain (stable invariant subspace of ``[[F, BB], [-q I, -F']]``).
* :func:`stable_basis`: the basis of the stable invariant subspace of a Hamiltonian shared
  by both.

Every solution is a candidate only; the certificate is what
:func:`~obscert.distance.bounded_real.verify_bounded_real` proves.

**The fallback: bounded-real candidates for one fixed gain.**

For a detectable pair every stabilising gain ``L`` has a positive complex stability radius
``r(L) = 1 / ||(sI - F)^{-1} B||_inf`` with ``F = A - L C``, ``B = [I, -L]`` (Hinrichsen
and Pritchard, Systems & Control Letters 7 (1986) 1-10).  When the gamma-iteration of
:mod:`obscert.distance.bounded_real` finds no verified candidate, the Kalman gain of the scaled
pair (``Q = I``, ``R = I``) is certified for its own radius:

* continuous time: with ``h = ||(sI - F)^{-1} B||_inf`` (level-set method of
  Boyd-Balakrishnan and Bruinsma-Steinbuch, :func:`obscert.filters.hinf.hinf_norm`), the
  stabilising solution of ``F'P + P F + P B B' P + q I = 0`` at ``q = 1/(kappa h)^2``
  (:func:`~obscert.distance.bounded_real.brl_riccati`) satisfies the primal bounded-real
  inequality for every ``delta^2 < q``; the Lyapunov solution ``F'P0 + P0 F = -I`` scaled
  by ``1/(2 ||P0 B||^2)`` satisfies it for ``delta < 1/(2 ||P0 B||)``;
* discrete time: ``Y = F Y F' + B B' + I`` (Stein), whose ``(1, 1)`` block of the Stein
  inequality is ``I``.

:func:`radius_probe` bounds ``r(L)`` from above cheaply: ``r(L) <= 1 / sigma_max((i w I -
F)^{-1} B)`` at every real ``w``; it is evaluated at ``w = 0`` and at the imaginary parts of
the eigenvalues of ``F`` nearest the axis.  It only decides whether the fallback is worth
its cost (the H-infinity norm); it proves nothing.

**The robust certificate (P or Y, L) by Riccati gamma-iteration.**

Goal: the gain ``L`` that maximises the complex stability radius
``r(L) = 1 / ||(sI - F)^{-1} B||_inf`` of ``F = A - L C`` under the perturbation
``F + B [dA; dC]``, ``B = [I, -L]`` (Hinrichsen and Pritchard, Systems & Control Letters
7 (1986) 1-10).  Since ``[I, -L] M(lambda) = F - lambda I`` with
``M(lambda) = [A - lambda I; C]``, ``||(lambda I - F)^{-1} B|| >= 1/sigma_min(M(lambda))``
and ``r(L) <= d``, the distance to non-detectability (:mod:`obscert.distance.witness_bound`).

**Continuous time.**  Transposed, the problem is H-infinity state feedback for
``x' = A' x + w + C' u``, ``z = [x; u]``, ``u = -L' x``.  By Doyle, Glover, Khargonekar
and Francis ("State-space solutions to standard H2 and H-infinity control problems",
IEEE Trans. Automat. Control 34 (1989) 831-847; Zhou, Doyle, Glover, "Robust and Optimal
Control", 1996, ch. 16) a gain with ``||.||_inf < gamma`` exists iff the Riccati equation

.. math:: A X + X A^T + X(\gamma^{-2} I - C^T C) X + I = 0

has a stabilising solution ``X >= 0`` (then ``X > 0``, since the constant term is
``I``); the gain is ``L = X C^T``.  It is computed from the ordered real Schur form of the
Hamiltonian ``[[A', gamma^-2 I - C'C], [-I, -A]]`` (stable invariant subspace
``[U1; U2]``, ``X = U2 U1^-1``), and ``gamma`` is located by a geometric bisection.
Substituting ``L`` gives the dual bounded-real *equality*
``F X + X F^T + B B^T + gamma^{-2} X^2 = 0``; multiplied by ``P = X^{-1}`` on both sides it
is the primal one, ``F^T P + P F + P B B^T P + gamma^{-2} I = 0``, so ``P`` satisfies the
inequality of :mod:`obscert.distance.bounded_real` for every ``delta < 1/gamma`` with the
residual ``(gamma^-2 - delta^2) I``.  ``P = U1 U2^{-1}`` is formed from the Schur basis
(no inverse of the possibly ill-conditioned ``X``).

**Discrete time.**  The analogue is the H-infinity state-feedback problem for
``x+ = A' x + w + C' u``: the Riccati equation with indefinite weight

.. math:: X = \bar A^T X \bar A + I - \bar A^T X \tilde B (\tilde R + \tilde B^T X \tilde B)^{-1}
          \tilde B^T X \bar A,\quad \bar A = A^T,\ \tilde B = [I, C^T],\
          \tilde R = \mathrm{diag}(-\gamma^2 I, I),

with ``0 < X < gamma^2 I`` and a stabilising saddle-point closed loop (Green and Limebeer,
"Linear Robust Control", Prentice Hall 1995, ch. 11; Stoorvogel, "The H-infinity Control
Problem", 1992).  Eliminating the worst disturbance, ``X~ = gamma^2 X (gamma^2 I -
X)^{-1}``, the state-feedback gain minimising ``(A' - C'L')' X~ (A' - C'L') + L L'``
is ``L = A X~ C^T (I + C X~ C^T)^{-1}``, and ``Y = X`` then satisfies the Stein
bounded-real inequality with equality in its Schur complement at ``g = gamma^2``.  Solved
by :func:`scipy.linalg.solve_discrete_are` (which accepts the indefinite weight).

**Back-off.**  Near the optimal ``gamma*`` the solution ``X`` (and ``L``) can grow without
bound; the candidates are a few multiples ``gamma = kappa gamma*`` (``kappa`` from 1.05
to 2), each verified rigorously, and the one with the largest *proven* radius is kept.
The search starts from ``gamma0 = 1/d_hint`` (``r(L) <= d <= d_hint`` makes it a lower
bound of ``gamma*``), with ``d_hint`` a witness upper bound or ``sigma_min(M(0))``
(``M(1)`` in discrete time).

**Fallback: a fixed stabilising gain.**  For a detectable pair *every* stabilising gain
has ``r(L) > 0``.  When the gamma-iteration yields no verified candidate (typically a
single output and many states: every stabilising gain is large, ``gamma*`` is far above
``1/d`` and the Riccati solution there is too ill-conditioned for binary64), the Kalman
gain of the scaled pair (``Q = I``, ``R = I``; :func:`scipy.linalg.solve_continuous_are`
resp. ``solve_discrete_are``) is certified for its own radius.  Continuous time: with
``F = A - L C``, ``B = [I, -L]`` and ``h = ||(sI - F)^{-1} B||_inf`` (level-set method of
Boyd-Balakrishnan and Bruinsma-Steinbuch, :func:`obscert.filters.hinf.hinf_norm`), the
stabilising solution of the bounded-real Riccati equation
``F'P + P F + P B B' P + q I = 0`` at ``q = 1/(kappa h)^2`` (``kappa`` slightly above 1;
stable invariant subspace ``[U1; U2]`` of ``[[F, B B'], [-q I, -F']]``, ``P = U2 U1^-1``)
satisfies the primal inequality for every ``delta^2 < q``; as a cheaper second candidate
the Lyapunov solution ``F'P0 + P0 F = -I`` scaled by ``1/(2 ||P0 B||^2)`` satisfies it for
``delta < 1/(2 ||P0 B||)``.  Discrete time: ``Y = F Y F' + B B' + I`` (Stein), for which the
``(1,1)`` block of the Stein inequality is ``I``.  Each candidate is verified rigorously;
the largest proven radius is kept.

Every solver outcome is a candidate only: the certificate is what
:func:`~obscert.distance.bounded_real.verify_bounded_real` proves.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import lapack

from ..arrays import frozen, frozen_or_none, two_by_two
from ..entry import announce_phase
from ..errors import ModelError
from ..filters.care_schur import schur_care
from ..filters.hinf import hinf_norm
from ..system import as_real_matrix, as_square_matrix
from ..verify.definiteness import DefinitenessCheck, certify_positive_definite
from ..verify.floating import abs_matmul_upper, add_up, down, matmul_error, rounding_error, symmetrised, up
from ..verify.norms import norm2_upper
from ..verify.residual import closed_loop
from .pair import ScaledPair, rescale, scaled_pair

__all__ = [
    "CAYLEY_RCOND", "GRAPH_RCOND",
    "bounded_real_candidate",
    "BoundedRealCheck", "verify_bounded_real", "continuous_brl_residual", "discrete_brl_residual",
    "best_delta_estimate", "hinf_riccati", "consistent_riccati",
    "consistent_riccati_estimate", "brl_riccati", "stable_basis",
    "FALLBACK_KAPPAS", "PROBE_FREQUENCIES", "kalman_gain", "radius_probe", "fixed_gain_candidates",
    "append_fixed_gain_candidates", "RobustCertificate", "robust_certificate", "hinf_riccati",
]


Array = NDArray[np.float64]

GRAPH_RCOND = 1e-13
"""The stable subspace ``[U1; U2]`` is used only when ``sigma_min(U1) > 1e-13 sigma_max(U1)``:
below, ``X = U2 U1^-1`` is not a meaningful solution (the subspace is not a graph in binary64)."""

CAYLEY_RCOND = 1e-8
"""The Cayley transform of the discrete Riccati pencil is used when the reciprocal condition
number (1-norm estimate) of ``M + N`` is at least this; below, the pencil itself (QZ)."""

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




def stable_basis(H: Array, n: int) -> tuple[Array, Array] | None:
    """``(U1, U2)``: the basis ``[U1; U2]`` of the stable invariant subspace of the
    Hamiltonian ``H`` (ordered real Schur form, Laub 1979), or ``None`` when ``H`` is not
    finite, the Schur form fails, or the stable part is not ``n``-dimensional."""
    if not np.all(np.isfinite(H)):
        return None
    try:
        # finite, checked above: SciPy need not scan H again
        _, Z, sdim = sla.schur(H, output="real", sort="lhp", check_finite=False)
    except (np.linalg.LinAlgError, ValueError):
        return None
    if sdim != n:
        return None
    return Z[:n, :n], Z[n:, :n]


def _care_hinf(A: Array, C: Array, gamma: float) -> tuple[Array, Array] | None:
    """``(P, L)``: ``P = X^-1`` for the stabilising ``X > 0`` of the continuous H-infinity
    Riccati equation, and ``L = X C'``."""
    n = A.shape[0]
    R = np.eye(n) / (gamma * gamma) - C.T @ C
    H = two_by_two(A.T, R, -np.eye(n), -A)
    basis = stable_basis(H, n)
    if basis is None:
        return None
    U1, U2 = basis
    s = np.linalg.svd(U1, compute_uv=False)
    if not s[-1] > GRAPH_RCOND * s[0]:
        return None
    X = np.linalg.solve(U1.T, U2.T).T
    X = 0.5 * (X + X.T)
    w = np.linalg.eigvalsh(X)
    if not (np.all(np.isfinite(w)) and w[0] > 0.0):
        return None
    try:
        P = np.linalg.solve(U2.T, U1.T).T  # X^-1 = U1 U2^-1, without inverting X
    except np.linalg.LinAlgError:
        return None
    P = 0.5 * (P + P.T)
    if not np.all(np.isfinite(P)):
        return None
    return P, X @ C.T


def _dare_cayley(A: Array, C: Array, gamma: float) -> tuple[bool, Array | None]:
    r"""``(usable, X)``: ``X`` of the discrete H-infinity DARE from the Cayley transform of
    its pencil; ``usable`` is ``False`` when the transform is ill-conditioned (the pencil
    then decides), and ``X`` is ``None`` when the stable subspace is not ``n``-dimensional
    or not a graph (no stabilising solution at this ``gamma``).

    The DARE ``X = F X F' - F X B (R + B'X B)^-1 B'X F' + I`` with ``F = A'``,
    ``B = [I, C']``, ``R = diag(-gamma^2 I, I)`` is solved by the stable deflating subspace
    of the symplectic pencil ``M - z N``, ``M = [[F, 0], [-I, I]]``,
    ``N = [[I, G], [0, F']]``, ``G = B R^-1 B' = C'C - gamma^-2 I`` (Pappas, Laub and
    Sandell, IEEE Trans. Automat. Control 25 (1980) 631-641): ``X = U2 U1^-1``.  With
    ``z = (1 + s) / (1 - s)`` the pencil becomes ``(M - N) - s (M + N)``; when ``M + N`` is
    well conditioned, ``H = (M + N)^-1 (M - N)`` is a Hamiltonian matrix whose stable
    invariant subspace (``Re s < 0``, i.e. ``|z| < 1``) is that deflating subspace, found by
    the ordered real Schur form of ``H`` (about a third of the work of the QZ algorithm on
    the pencil; Laub, "Invariant subspace methods for the numerical solution of Riccati
    equations", in "The Riccati Equation", Springer 1991).
    """
    n = A.shape[0]
    G = C.T @ C - np.eye(n) / (gamma * gamma)
    eye = np.eye(n)
    plus = two_by_two(A.T + eye, G, -eye, eye + A)
    minus = two_by_two(A.T - eye, -G, -eye, eye - A)
    if not (np.all(np.isfinite(plus)) and np.all(np.isfinite(minus))):
        return False, None
    lu, piv, info = lapack.dgetrf(plus)
    if info != 0:
        return False, None
    rcond, info = lapack.dgecon(lu, float(np.linalg.norm(plus, 1)), norm="1")
    if info != 0 or not rcond >= CAYLEY_RCOND:
        return False, None
    H, info = lapack.dgetrs(lu, piv, minus)
    if info != 0 or not np.all(np.isfinite(H)):
        return False, None
    basis = stable_basis(H, n)
    if basis is None:
        return True, None
    U1, U2 = basis
    s = np.linalg.svd(U1, compute_uv=False)
    if not s[-1] > GRAPH_RCOND * s[0]:
        return True, None
    return True, np.asarray(np.linalg.solve(U1.T, U2.T).T, dtype=np.float64)


def _dare_hinf(A: Array, C: Array, gamma: float) -> tuple[Array, Array] | None:
    """Stabilising ``0 < X < gamma^2 I`` of the discrete H-infinity Riccati equation and ``L``:
    from the Cayley-transformed pencil (:func:`_dare_cayley`) when that is well conditioned,
    else from SciPy's ``solve_discrete_are`` (QZ on the pencil)."""
    usable, X0 = _dare_cayley(A, C, gamma)
    if usable:
        return None if X0 is None else _dare_checked(A, C, gamma, X0)
    n, p = A.shape[0], C.shape[0]
    g2 = gamma * gamma
    Bt = np.hstack([np.eye(n), C.T])
    Rt = np.diag(np.concatenate([np.full(n, -g2), np.ones(p)]))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            X = sla.solve_discrete_are(A.T, Bt, np.eye(n), Rt)
    except (np.linalg.LinAlgError, ValueError):
        return None
    return _dare_checked(A, C, gamma, X)


def _dare_checked(A: Array, C: Array, gamma: float, X: Array) -> tuple[Array, Array] | None:
    """``(X, L)`` when ``0 < X < gamma^2 I`` and the closed loop of the DARE is stable."""
    n, p = A.shape[0], C.shape[0]
    g2 = gamma * gamma
    Bt = np.hstack([np.eye(n), C.T])
    Rt = np.diag(np.concatenate([np.full(n, -g2), np.ones(p)]))
    X = 0.5 * (X + X.T)
    w = np.linalg.eigvalsh(X) if np.all(np.isfinite(X)) else np.array([math.nan])
    if not (np.all(np.isfinite(w)) and w[0] > 0.0 and w[-1] < g2):
        return None
    try:
        K = np.linalg.solve(Rt + Bt.T @ X @ Bt, Bt.T @ X @ A.T)
        Acl = A.T - Bt @ K
        if not float(np.max(np.abs(np.linalg.eigvals(Acl)))) < 1.0:
            return None
        Xt = g2 * np.linalg.solve(g2 * np.eye(n) - X, X)
        Xt = 0.5 * (Xt + Xt.T)
        L = np.linalg.solve(np.eye(p) + C @ Xt @ C.T, C @ Xt @ A.T).T
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(L)):
        return None
    return X, np.asarray(L, dtype=np.float64)


def hinf_riccati(A: ArrayLike, C: ArrayLike, gamma: float, *, discrete: bool
                 ) -> tuple[Array, Array] | None:
    """The certificate matrix and gain of the H-infinity Riccati equation at ``gamma``
    (module docstring): ``(P, L)`` with ``P = X^-1`` in continuous time, ``(X, L)`` in
    discrete time; ``None`` when no stabilising positive definite solution was found.

    Parameters
    ----------
    A : array_like, shape (n, n)
    C : array_like, shape (p, n)
    gamma : float
        Positive bound on ``||(sI - F)^{-1} [I, -L]||_inf`` (``z`` on the unit circle in
        discrete time).
    discrete : bool

    Notes
    -----
    A solution counts only if its candidate satisfies the bounded-real inequality in
    floating point for ``delta >= 0.9 / gamma`` (theory: for every ``delta < 1/gamma``).
    """
    a = as_square_matrix("A", A)
    c = as_real_matrix("C", C, (None, a.shape[0]))
    if not (isinstance(gamma, (int, float)) and math.isfinite(gamma) and gamma > 0):
        raise ModelError(f"gamma must be a finite positive number, found {gamma!r}")
    return consistent_riccati(a, c, float(gamma), discrete)


_CONSISTENCY = 0.9
"""A Riccati solution counts as feasible at ``gamma`` only if its candidate satisfies the
bounded-real inequality in floating point for ``delta >= 0.9 / gamma`` (theory: every
``delta < 1/gamma``); this rejects spurious solutions returned near or below ``gamma*``."""


def consistent_riccati(A: Array, C: Array, gamma: float, discrete: bool) -> tuple[Array, Array] | None:
    """The Riccati solution ``(Y, L)`` at ``gamma`` when it is consistent (its candidate
    satisfies the bounded-real inequality in floating point for ``delta >= 0.9 / gamma``),
    else ``None``."""
    found = consistent_riccati_estimate(A, C, gamma, discrete)
    return None if found is None else found[0]


def consistent_riccati_estimate(A: Array, C: Array, gamma: float, discrete: bool
                                ) -> tuple[tuple[Array, Array], float] | None:
    """:func:`consistent_riccati` with the radius estimate that admitted the solution:
    ``((Y, L), best_delta_estimate(A, C, Y, L, discrete))``, or ``None``."""
    sol = (_dare_hinf if discrete else _care_hinf)(A, C, gamma)
    if sol is None:
        return None
    estimate = best_delta_estimate(A, C, sol[0], sol[1], discrete)
    if not estimate * gamma >= _CONSISTENCY:
        return None
    return sol, estimate


def brl_riccati(F: Array, BB: Array, q: float) -> Array | None:
    """Stabilising ``P`` of ``F'P + P F + P BB P + q I = 0`` (``None`` if not found)."""
    n = F.shape[0]
    H = two_by_two(F, BB, -q * np.eye(n), -F.T)
    basis = stable_basis(H, n)
    if basis is None:
        return None
    U1, U2 = basis
    try:
        P = np.linalg.solve(U1.T, U2.T).T
    except np.linalg.LinAlgError:
        return None
    P = 0.5 * (P + P.T)
    return P if np.all(np.isfinite(P)) else None



FALLBACK_KAPPAS = (1.05, 1.5)
"""Multiples of ``||(sI - F)^{-1} B||_inf`` at which the fixed-gain bounded-real Riccati
equation is solved."""
PROBE_FREQUENCIES = 8
"""Eigenvalues of ``F`` nearest the imaginary axis whose frequencies :func:`radius_probe`
evaluates (besides ``w = 0``)."""


def kalman_gain(A: Array, C: Array, discrete: bool) -> tuple[Array, Array] | None:
    """``(L, F)``: the Kalman gain of the scaled pair (``Q = I``, ``R = I``) and ``A - L C``,
    or ``None`` when no stabilising gain was found."""
    n, p = A.shape[0], C.shape[0]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if discrete:
                X = sla.solve_discrete_are(A.T, C.T, np.eye(n), np.eye(p))
                L = np.linalg.solve(np.eye(p) + C @ X @ C.T, C @ X @ A.T).T
            else:
                # Laub's Schur method first (about half a QZ's cost at n = 100); SciPy's
                # QZ only where it may give a candidate that can be verified
                found = schur_care(A, C)
                if found.X is not None:
                    X = found.X
                elif found.other_solver_useful:
                    X = sla.solve_continuous_are(A.T, C.T, np.eye(n), np.eye(p))
                else:
                    return None
                L = X @ C.T
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not np.all(np.isfinite(L)):
        return None
    F = A - L @ C
    ev = np.linalg.eigvals(F)
    if not (np.all(np.abs(ev) < 1.0) if discrete else np.all(ev.real < 0.0)):
        return None
    return np.asarray(L, dtype=np.float64), np.asarray(F, dtype=np.float64)


def radius_probe(F: Array, L: Array) -> float:
    """Upper estimate of the continuous-time radius ``r(L)`` of a stable ``F`` (module
    docstring): ``min 1/sigma_max((i w I - F)^{-1} [I, -L])`` over the probed ``w``."""
    n = F.shape[0]
    ev = np.linalg.eigvals(F)
    near = ev[np.argsort(np.abs(ev.real), kind="stable")[:PROBE_FREQUENCIES]]
    w = np.unique(np.concatenate([[0.0], np.abs(near.imag)]))
    B = np.hstack([np.eye(n), -L]).astype(complex)
    Mw = 1j * w[:, None, None] * np.eye(n)[None] - F[None]
    try:
        X = np.linalg.solve(Mw, np.broadcast_to(B, (w.size,) + B.shape))
    except np.linalg.LinAlgError:
        return 0.0  # a pole on the axis: radius 0
    s = float(np.max(np.linalg.svd(X, compute_uv=False)[:, 0]))
    return 1.0 / s if s > 0 and math.isfinite(s) else 0.0


def fixed_gain_candidates(A: Array, C: Array, discrete: bool, *,
                          kalman: tuple[Array, Array] | None = None
                          ) -> list[tuple[str, Array, Array]]:
    """Fallback candidates ``(label, Y, L)`` for the Kalman gain of the scaled pair (module
    docstring); an empty list when no stabilising Kalman gain was found.

    Parameters
    ----------
    A : ndarray, shape (n, n)
    C : ndarray, shape (p, n)
        The scaled pair.
    discrete : bool
    kalman : tuple, optional
        ``(L, F)`` of :func:`kalman_gain` if already computed.
    """
    out: list[tuple[str, Array, Array]] = []
    kal = kalman if kalman is not None else kalman_gain(A, C, discrete)
    if kal is None:
        return out
    L, F = kal
    B = np.hstack([np.eye(A.shape[0]), -L])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            append_fixed_gain_candidates(F, B, B @ B.T, L, discrete, out)
    except (np.linalg.LinAlgError, ValueError, ModelError):
        pass
    return out


def append_fixed_gain_candidates(F: Array, B: Array, BB: Array, L: Array, discrete: bool,
                                 out: list[tuple[str, Array, Array]]) -> None:
    """Append the fixed-gain candidates of the module docstring for ``(F, B = [I, -L])`` to
    ``out`` (``BB = B B'``)."""
    n = F.shape[0]
    if discrete:
        Y = sla.solve_discrete_lyapunov(F, BB + np.eye(n))
        out.append(("Stein", 0.5 * (Y + Y.T), L))
        return
    h = float(hinf_norm(F, B, np.eye(n)).value)
    if math.isfinite(h) and h > 0:
        for kappa in FALLBACK_KAPPAS:
            P = brl_riccati(F, BB, 1.0 / (kappa * h) ** 2)
            if P is not None:
                out.append((f"bounded-real Riccati at gamma = {kappa:g} ||.||_inf", P, L))
    P0 = sla.solve_continuous_lyapunov(F.T, -np.eye(n))
    P0 = 0.5 * (P0 + P0.T)
    w = float(np.linalg.norm(P0 @ B, 2))
    if w > 0 and math.isfinite(w):
        out.append(("scaled Lyapunov", P0 / (2.0 * w * w), L))



BACKOFFS = (1.05, 1.15, 1.4, 2.0)
"""Multiples of the located ``gamma*`` tried as candidates."""

_BRACKET = 2.0 ** (1.0 / 16.0)
"""Geometric bisection stops when the bracket of ``gamma*`` is this narrow."""
_GAMMA_LIMIT = 1e15
"""Largest ``gamma ||[A_s; C_s]||`` tried: a radius below ``1e-15`` relative is at
rounding level and cannot be proven."""


@dataclass(frozen=True, eq=False)
class RobustCertificate:
    """A robust detectability certificate (or why none was found).

    Attributes
    ----------
    ok : bool
        ``check.ok``: the bounded-real inequality was proven.
    Y, L : ndarray or None
        Certificate matrix (the primal ``P`` in continuous time, the dual ``Y`` in discrete
        time, see :mod:`obscert.distance.bounded_real`) and gain of the *scaled* pair
        (``None`` when no candidate).
    L_original : ndarray or None
        The gain for the original coordinates, ``D L E^-1``.
    gamma : float
        The Riccati parameter of the chosen candidate (``nan`` without one, and for the
        fixed-gain fallback).
    check : BoundedRealCheck or None
        The rigorous verification of the chosen candidate.
    pair : ScaledPair
    riccati_solves : int
    verifications : int
    method : str
    reason : str
        Empty when ``ok``.
    """

    ok: bool
    Y: Array | None
    L: Array | None
    L_original: Array | None
    gamma: float
    check: BoundedRealCheck | None
    pair: ScaledPair
    riccati_solves: int
    verifications: int
    method: str
    reason: str

    def __bool__(self) -> bool:
        """Truth value is ``ok``."""
        return self.ok



# --------------------------------------------------------------------------- gamma search
def _sigma_min_at(A: Array, C: Array, lam: float) -> float:
    M = np.vstack([A - lam * np.eye(A.shape[0]), C])
    return float(np.linalg.svd(M, compute_uv=False)[-1])


class _Solver:
    """Counts and caches Riccati solves at given ``gamma`` (within one gamma search), with
    the radius estimate of each consistent solution."""

    def __init__(self, A: Array, C: Array, discrete: bool) -> None:
        self.A, self.C, self.discrete = A, C, discrete
        self.solves = 0
        self.cache: dict[float, tuple[tuple[Array, Array], float] | None] = {}

    def solution(self, gamma: float) -> tuple[tuple[Array, Array], float] | None:
        """The consistent solution at ``gamma`` and its ``best_delta_estimate``, or ``None``."""
        if gamma not in self.cache:
            self.solves += 1
            announce_phase(f"robust certificate: Riccati solve {self.solves} (gamma {gamma:.3g})")
            self.cache[gamma] = consistent_riccati_estimate(self.A, self.C, gamma, self.discrete)
        return self.cache[gamma]

    def __call__(self, gamma: float) -> tuple[Array, Array] | None:
        found = self.solution(gamma)
        return None if found is None else found[0]


def _locate(solve: _Solver, gamma0: float, limit: float) -> float | None:
    """An estimate ``g`` of ``gamma*`` with ``1.05 g`` feasible (``None``: none up to ``limit``).

    ``gamma0 <= gamma*`` is assumed.  From ``g1 = 1.05 gamma0`` growing steps bracket
    ``gamma*`` (``4 g1``, then factors of 16 up to the limit, which is tried itself; ``2 g1``
    and ``4 g1`` when ``4 g1`` is beyond the limit), then geometric bisections narrow the
    bracket to a factor ``2**(1/16)``.  The first bisection of ``[g1, 4 g1]`` is exactly
    ``2 g1`` (``sqrt(fl(x^2)) = x`` in binary64), so the solves are those of doubling twice,
    except that ``2 g1`` is not solved when ``4 g1`` already fails.
    """
    first = BACKOFFS[0] * gamma0
    if solve(first) is not None:
        return gamma0  # gamma* in [gamma0, 1.05 gamma0]
    lo, hi = first, (4.0 if 4.0 * first <= limit else 2.0) * first
    while solve(hi) is None:
        if hi >= limit:
            return None
        # accelerate: few solves to the limit
        lo, hi = hi, min(hi * (2.0 if hi < 4.0 * first else 16.0), limit)
    while hi / lo > _BRACKET:
        mid = math.sqrt(lo * hi)
        if solve(mid) is not None:
            hi = mid
        else:
            lo = mid
    return hi / BACKOFFS[0]


def _fallback(a: Array, c: Array, pair: ScaledPair, dt: float | None, solves: int,
              method: str, why: str, useless_below: float = 0.0) -> RobustCertificate:
    """Certificate of the Kalman gain's own radius (module docstring), or the failure.

    ``useless_below`` (absolute, scaled pair): skip the candidates when a frequency probe
    bounds the Kalman gain's radius above by it (:func:`~obscert.distance.bounded_real.radius_probe`).
    """
    As, Cs = np.asarray(pair.A), np.asarray(pair.C)
    discrete = dt is not None
    best: tuple[str, Array, Array, BoundedRealCheck] | None = None
    last: BoundedRealCheck | None = None
    runs = 0
    kal = kalman_gain(As, Cs, discrete)
    skipped = ""
    cands: list[tuple[str, Array, Array]] = []
    if kal is not None:
        L, F = kal
        probe = radius_probe(F, L) if useless_below > 0 and not discrete else math.inf
        if probe <= useless_below:
            skipped = (f"skipped: a frequency probe bounds the Kalman gain's radius by "
                       f"{probe / float(pair.norm_lower):.1e} relative, too small to decide")
        else:
            cands = fixed_gain_candidates(As, Cs, discrete, kalman=kal)
    for label, Y, L in cands:
        runs += 1
        chk = verify_bounded_real(a, c, Y, L, state_scale=pair.state_scale,
                                  output_scale=pair.output_scale, time_scale=pair.time_scale,
                                  dt=dt)
        last = chk
        if chk.ok and (best is None or chk.delta_scaled > best[3].delta_scaled):
            best = (label, Y, L, chk)
    if best is None:
        detail = skipped or (last.reason if last is not None else "no stabilising Kalman gain")
        return RobustCertificate(False, None, None, None, math.nan, last, pair, solves, runs,
                                 method, f"{why}; fallback (Kalman gain, fixed-gain "
                                 f"certificate) not proven either: {detail}")
    label, Y, L, chk = best
    L_orig = (pair.state_scale[:, None] * L) / pair.output_scale[None, :]
    fmethod = (f"fallback: Kalman gain (Q = I, R = I) of the scaled pair certified for its own "
               f"stability radius ({label} candidate), after the gamma-iteration failed ({why})")
    return RobustCertificate(True, frozen(Y), frozen(L), frozen_or_none(L_orig), math.nan, chk,
                             pair, solves, runs, fmethod, "")


def robust_certificate(A: ArrayLike, C: ArrayLike, *, dt: float | None = None,
                       pair: ScaledPair | None = None,
                       distance_hint: float | None = None,
                       min_radius: float = 0.0, fallback: bool = True) -> RobustCertificate:
    """Find and rigorously verify a robust detectability certificate.

    Parameters
    ----------
    A : array_like, shape (n, n)
    C : array_like, shape (p, n)
        Original data.
    dt : float, optional
        ``None`` for continuous time, a positive sample time for discrete time.
    pair : ScaledPair, optional
        The scaled pair of ``(A, C)`` if already computed (:func:`scaled_pair`).
    distance_hint : float, optional
        An upper bound of the distance to non-detectability of the *scaled* pair (a
        witness); it starts the gamma search at its reciprocal.
    min_radius : float
        A relative radius at or below which a certificate is of no use (the data's
        precision ``data_rtol``; 0: every radius counts).  The gamma search stops at
        ``gamma = 1 / (min_radius ||[A_s; C_s]||)`` (a gain with ``r(L) > min_radius`` needs
        ``gamma* < 1/r(L)``), and the fallback is skipped when a frequency probe bounds the
        Kalman gain's radius by ``min_radius``.
    fallback : bool
        Try the fixed-gain fallback when the gamma-iteration gives no verified candidate.

    Returns
    -------
    RobustCertificate
        ``ok`` with the proven radius in ``check``, or the reason no certificate was
        proven (``"no stabilising Riccati solution ..."`` when the pair is numerically not
        detectable).
    """
    a = as_square_matrix("A", A)
    c = as_real_matrix("C", C, (None, a.shape[0]))
    discrete = dt is not None
    if pair is None:
        pair = scaled_pair(a, c, discrete=discrete)
    elif pair.discrete != discrete or pair.A.shape != a.shape or pair.C.shape != c.shape:
        raise ModelError("pair does not match the data: scaled pair of another system or "
                         "time domain")
    As, Cs = np.asarray(pair.A), np.asarray(pair.C)
    nu = float(pair.norm_upper)
    solve = _Solver(As, Cs, discrete)
    method = (("dual (Stein) bounded-real certificate from the H-infinity DARE (indefinite "
               "weight)") if discrete else
              "primal bounded-real certificate from the H-infinity Riccati (Hamiltonian Schur)")
    method = (method
              + " gamma-iteration on the balanced"
              + ("" if discrete else ", time-scaled") + " pair")
    hint = distance_hint if distance_hint is not None and distance_hint > 0 else None
    if hint is None:
        hint = _sigma_min_at(As, Cs, 1.0 if discrete else 0.0)
    if not (hint > 0 and math.isfinite(hint)) or nu == 0.0:
        return RobustCertificate(False, None, None, None, math.nan, None, pair, 0, 0, method,
                                 "the pair has an exactly unobservable mode on the boundary "
                                 "(sigma_min = 0): no certificate exists")
    useful = min(_GAMMA_LIMIT, 1.0 / min_radius) if min_radius > 0 else _GAMMA_LIMIT
    limit = useful / nu
    # on the grid 2^(k/16): data that differ at rounding level start the same search
    gamma0 = 2.0 ** (math.floor(16.0 * math.log2(1.0 / hint)) / 16.0)
    if gamma0 > limit:
        return RobustCertificate(False, None, None, None, math.nan, None, pair, 0, 0, method,
                                 f"the distance bound {hint / nu:.3e} (relative) is at rounding "
                                 "level or below min_radius: no useful certificate can be proven")
    best_gamma = _locate(solve, gamma0, limit)
    if best_gamma is None and not fallback:
        return RobustCertificate(False, None, None, None, math.nan, None, pair, solve.solves, 0,
                                 method, "no stabilising Riccati solution X > 0 with a "
                                 f"consistent candidate for any gamma up to {limit * nu:.1e} / "
                                 "||[A_s; C_s]|| (fallback not tried)")
    if best_gamma is None:
        return _fallback(a, c, pair, dt, solve.solves, method,
                         "no stabilising Riccati solution X > 0 with a consistent candidate for "
                         f"any gamma up to {limit * nu:.1e} / ||[A_s; C_s]||",
                         min_radius * nu)
    cands = []
    for kappa in BACKOFFS:
        found = solve.solution(kappa * best_gamma)
        if found is None:
            continue
        (X, L), estimate = found  # best_delta_estimate(As, Cs, X, L, discrete)
        cands.append((estimate, kappa * best_gamma, X, L))
    cands.sort(key=lambda t: -t[0])
    chosen: tuple[float, Array, Array, BoundedRealCheck] | None = None
    last: BoundedRealCheck | None = None
    runs = 0
    for est, gamma, X, L in cands:
        if est <= 0.0 or (chosen is not None and est <= chosen[3].delta_scaled):
            continue
        runs += 1
        chk = verify_bounded_real(a, c, X, L, state_scale=pair.state_scale,
                                  output_scale=pair.output_scale, time_scale=pair.time_scale,
                                  dt=dt)
        last = chk
        if chk.ok and (chosen is None or chk.delta_scaled > chosen[3].delta_scaled):
            chosen = (gamma, X, L, chk)
    if chosen is None:
        why = last.reason if last is not None else "no candidate with a positive radius estimate"
        if not fallback:
            return RobustCertificate(False, None, None, None, math.nan, last, pair, solve.solves,
                                     runs, method, f"no candidate verified: {why} (fallback not "
                                     "tried)")
        return _fallback(a, c, pair, dt, solve.solves, method, f"no candidate verified: {why}",
                         min_radius * nu)
    gamma, X, L, chk = chosen
    L_orig = (pair.state_scale[:, None] * L) / pair.output_scale[None, :]
    return RobustCertificate(True, frozen(X), frozen(L), frozen_or_none(L_orig), gamma, chk,
                             pair, solve.solves, runs, method, "")


def bounded_real_candidate(cert: RobustCertificate, rate: float, discrete: bool
                           ) -> tuple[Array | None, Array | None]:
    """``(P, L)`` for the original coordinates from a bounded-real certificate: ``P = D^-1
    P_s D^-1`` with ``P_s`` the primal certificate (continuous) or ``Y^-1`` (discrete:
    ``F Y F' < Y`` iff ``F' Y^-1 F < Y^-1``); ``L`` times ``rho`` in discrete time."""
    if not cert.ok or cert.Y is None or cert.L_original is None:
        return None, None
    d = np.asarray(cert.pair.state_scale)
    Y = np.asarray(cert.Y)
    try:
        Ps = np.linalg.inv(Y) if discrete else Y.copy()
    except np.linalg.LinAlgError:
        return None, None
    Ps = 0.5 * (Ps + Ps.T)
    P = (Ps / d[None, :]) / d[:, None]
    P = 0.5 * (P + P.T)
    L = np.asarray(cert.L_original) * (rate if discrete else 1.0)
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(L))):
        return None, None
    return P, L
