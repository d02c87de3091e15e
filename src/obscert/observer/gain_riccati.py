r"""Near-optimal bounded-real certificate matrices for one fixed observer gain.

For the scaled pair ``(A_s, C_s)`` and a gain ``L_s`` the error dynamics are ``F = A_s - L_s
C_s`` and a perturbation enters through ``B = [I, -L_s]``.  The complex stability radius is
``r(L) = 1 / h`` with ``h = ||(sI - F)^{-1} B||_inf`` (discrete time: ``z`` on the unit
circle; Hinrichsen and Pritchard, Systems & Control Letters 7 (1986) 1-10).  ``h`` is
computed first, by the level-set method of Boyd-Balakrishnan and Bruinsma-Steinbuch
(:func:`obscert.filters.hinf.hinf_norm`); a certificate is then sought at ``gamma = kappa h``
for a few ``kappa`` slightly above 1 (:data:`KAPPAS`), so that the proven radius is close to
``1 / (kappa h)``:

* continuous time: the stabilising solution of the bounded-real Riccati equation
  ``F'P + P F + P B B' P + q I = 0``, ``q = gamma^-2`` (stable invariant subspace of the
  Hamiltonian ``[[F, B B'], [-q I, -F']]``; Zhou, Doyle and Glover, "Robust and Optimal
  Control", 1996, the bounded-real lemma).  It satisfies the primal inequality of
  :func:`obscert.verify.verify_bounded_real` for every ``delta^2 < q`` with residual
  ``(q - delta^2) I``;
* discrete time: the stabilising solution ``0 < Y < g I`` of
  ``Y = F Y F' + F Y (g I - Y)^{-1} Y F' + (1 + theta) B B'`` with ``g = gamma^2
  (1 + theta)`` (the discrete bounded-real Riccati equation of ``x+ = F' x + w``,
  ``z = B' x``; de Souza and Xie, Systems & Control Letters 18 (1992) 61-71), from the DARE
  with the indefinite weight ``-g I``; the factor ``1 + theta`` (:data:`DISCRETE_SLACK`)
  leaves the slack ``theta B B' >= theta I`` in the Stein inequality at ``g``.

**Accuracy.**  Where the gain is large the Riccati solution from an invariant subspace has a
residual far above ``q`` (its backward error scales with ``||B B'||``), although the
residual itself can be evaluated to within ``u |F'| |P|``.  Each solution is therefore
refined by Newton's method (Kleinman, IEEE Trans. Automat. Control 13 (1968) 114-115):
continuous time ``(F + B B' P)' dP + dP (F + B B' P) = -Res(P)``, discrete time
``A_c dY A_c' - dY = -Res(Y)`` with ``A_c = g F (g I - Y)^{-1}``; at most
:data:`NEWTON_STEPS` steps, kept while the residual decreases.  Where even that leaves a
residual near ``q`` (the invariant subspace is too inaccurate for Newton to start from;
``h`` of ``1e7`` and more), the continuous-time solution is continued from a smaller ``q``
(a larger ``gamma``, :data:`CONTINUATION`), where Newton converges from the subspace
solution, by Newton steps.

Every matrix here is a candidate only; what certifies is the verified inequality.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..distance.hinf_riccati import brl_riccati
from ..filters.hinf import hinf_norm

__all__ = ["KAPPAS", "DISCRETE_SLACK", "NEWTON_STEPS", "radius_norm", "riccati_candidates"]

NEWTON_STOP = 1e-3
"""Newton steps stop once the residual is this fraction of the accuracy :data:`CONTINUATION_RTOL` asks."""

Array = NDArray[np.float64]

KAPPAS = (1.02, 1.1, 1.5)
"""Multiples of ``h = ||(sI - F)^{-1} B||_inf`` at which a certificate is sought."""
DISCRETE_SLACK = 2.0**-8
"""``theta`` of the discrete-time equation (module docstring)."""
NEWTON_STEPS = 6
"""Newton refinement steps of a Riccati solution (at most)."""
CONTINUATION = (1.0 / 9.0, 0.25, 0.5, 1.0 / 1.4, 1.0)
"""Levels ``q * f`` of the continuation (continuous time) when the invariant-subspace
solution at ``q`` is not accurate enough: ``gamma`` 3, 2, 1.41, 1.18, 1 times the target."""
CONTINUATION_RTOL = 0.1
"""A solution counts as accurate when its residual is below this fraction of ``q``."""
NORM_RTOL = 1e-4
"""Relative width of the level-set bracket of ``h``: the certificate is sought at
``kappa h`` with ``kappa - 1`` far larger, so more digits would cost iterations for nothing."""


def radius_norm(F: Array, L: Array, discrete: bool) -> float:
    """``h = ||(sI - F)^{-1} [I, -L]||_inf`` by the level-set method to the relative width
    :data:`NORM_RTOL` (the upper end; ``inf`` if ``F`` is not stable);
    ``1 / (h ||[A_s; C_s]||)`` is the gain's relative stability radius."""
    n = F.shape[0]
    B = np.hstack([np.eye(n), -L])
    return float(hinf_norm(F, B, np.eye(n), dt=1.0 if discrete else None, rtol=NORM_RTOL).value)


def _sym(X: Array) -> Array:
    return 0.5 * (X + X.T)


def _continuous_residual(F: Array, BB: Array, P: Array, q: float) -> Array:
    R = F.T @ P + P @ F + P @ BB @ P
    R[np.diag_indices_from(R)] += q
    return _sym(R)


def _refine_continuous(F: Array, BB: Array, P: Array, q: float) -> Array:
    """Newton steps from ``P``, the solution of the smallest residual kept (a step may
    raise the residual before the iteration settles)."""
    res = _continuous_residual(F, BB, P, q)
    best, size = P, float(np.max(np.abs(res)))
    for _ in range(NEWTON_STEPS):
        P = _sym(P + sla.solve_continuous_lyapunov((F + BB @ P).T, -res))
        res = _continuous_residual(F, BB, P, q)
        if not np.all(np.isfinite(res)):
            break
        now = float(np.max(np.abs(res)))
        if now < size:
            best, size = P, now
        if size < NEWTON_STOP * CONTINUATION_RTOL * q:
            break
    return best


def _accurate(F: Array, BB: Array, P: Array, q: float) -> bool:
    """The residual of ``P`` is well below ``q`` (the margin the certificate lives on)."""
    res = _continuous_residual(F, BB, P, q)
    return bool(np.all(np.isfinite(res)) and float(np.max(np.abs(res))) < CONTINUATION_RTOL * q)


def _continuation(F: Array, BB: Array, q: float) -> Array | None:
    """The solution at ``q`` by Newton's method continued from a smaller ``q`` (a larger
    ``gamma``, farther from the norm): the invariant-subspace solution at
    ``q * CONTINUATION[0]``, refined, then Newton at each level of :data:`CONTINUATION` from
    the previous solution."""
    P = brl_riccati(F, BB, q * CONTINUATION[0])
    if P is None:
        return None
    for f in CONTINUATION:
        P = _refine_continuous(F, BB, P, q * f)
        if not _accurate(F, BB, P, q * f):
            return None
    return P


def _discrete_residual(F: Array, Q: Array, Y: Array, g: float) -> tuple[Array, Array]:
    """``Res(Y)`` and ``A_c = g F (g I - Y)^{-1}``."""
    n = F.shape[0]
    S = g * np.eye(n) - Y
    Ac = g * np.linalg.solve(S.T, F.T).T
    R = Ac @ Y @ F.T - Y + Q  # g F (gI - Y)^-1 Y F' = F Y F' + F Y (gI - Y)^-1 Y F'
    return _sym(R), Ac


def _refine_discrete(F: Array, Q: Array, Y: Array, g: float) -> Array:
    res, Ac = _discrete_residual(F, Q, Y, g)
    size = float(np.max(np.abs(res)))
    for _ in range(NEWTON_STEPS):
        dY = sla.solve_discrete_lyapunov(Ac, res)
        Y2 = _sym(Y + dY)
        res2, Ac2 = _discrete_residual(F, Q, Y2, g)
        size2 = float(np.max(np.abs(res2)))
        if not (np.all(np.isfinite(Y2)) and size2 < size):
            break
        Y, res, Ac, size = Y2, res2, Ac2, size2
    return Y


def _discrete_solution(F: Array, BB: Array, gamma: float) -> Array | None:
    n = F.shape[0]
    g = gamma * gamma * (1.0 + DISCRETE_SLACK)
    Q = (1.0 + DISCRETE_SLACK) * BB
    Y = sla.solve_discrete_are(F.T, np.eye(n), Q, -g * np.eye(n))
    Y = _sym(Y)
    if not np.all(np.isfinite(Y)):
        return None
    return _refine_discrete(F, Q, Y, g)


def riccati_candidates(F: Array, L: Array, discrete: bool, h: float | None = None
                       ) -> Iterator[tuple[str, Array]]:
    """Certificate candidates ``(label, Y)`` for the fixed gain ``L`` (module docstring).

    Parameters
    ----------
    F : ndarray, shape (n, n)
        ``A_s - L C_s`` of the scaled pair, stable.
    L : ndarray, shape (n, p)
        The scaled gain.
    discrete : bool
    h : float, optional
        ``||(sI - F)^{-1} [I, -L]||_inf`` if already computed (:func:`radius_norm`).

    Yields
    ------
    (str, ndarray)
        Exactly symmetric matrices, best expected radius first (computed as they are
        asked for); none when ``F`` is not stable or no Riccati solution was found.
    """
    n = F.shape[0]
    B = np.hstack([np.eye(n), -L])
    BB = B @ B.T
    hh = radius_norm(F, L, discrete) if h is None else float(h)
    if not (math.isfinite(hh) and hh > 0):
        return
    for kappa in KAPPAS:
        gamma = kappa * hh
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                if discrete:
                    Y = _discrete_solution(F, BB, gamma)
                else:
                    q = 1.0 / (gamma * gamma)
                    Y = brl_riccati(F, BB, q)
                    if Y is not None:
                        Y = _refine_continuous(F, BB, Y, q)
                    if Y is None or not _accurate(F, BB, Y, q):
                        Y = _continuation(F, BB, q)
        except (np.linalg.LinAlgError, ValueError):
            Y = None
        if Y is not None and np.all(np.isfinite(Y)):
            yield f"bounded-real Riccati at gamma = {kappa:g} ||.||_inf, refined", _sym(Y)
