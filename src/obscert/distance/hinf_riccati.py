r"""The Riccati equations whose solutions are the bounded-real candidates of the gamma-iteration.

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

**The H-infinity filtering Riccati equation, continuous time.**  Transposed, the problem
is H-infinity state feedback for ``x' = A' x + w + C' u``, ``z = [x; u]``, ``u = -L' x``.
By Doyle, Glover, Khargonekar and Francis ("State-space solutions to standard H2 and
H-infinity control problems", IEEE Trans. Automat. Control 34 (1989) 831-847; Zhou, Doyle,
Glover, "Robust and Optimal Control", 1996, ch. 16) a gain with ``||.||_inf < gamma``
exists iff the Riccati equation

.. math:: A X + X A^T + X(\gamma^{-2} I - C^T C) X + I = 0

has a stabilising solution ``X >= 0`` (then ``X > 0``, since the constant term is
``I``); the gain is ``L = X C^T``.  It is computed from the ordered real Schur form of the
Hamiltonian ``[[A', gamma^-2 I - C'C], [-I, -A]]`` (stable invariant subspace
``[U1; U2]``, ``X = U2 U1^-1``); :mod:`obscert.distance.gamma_iteration` locates ``gamma``
by a geometric bisection.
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
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import lapack

from ..arrays import two_by_two
from ..errors import ModelError
from ..system import as_real_matrix, as_square_matrix
from .bounded_real import best_delta_estimate

__all__ = [
    "CAYLEY_RCOND", "GRAPH_RCOND", "hinf_riccati", "consistent_riccati",
    "consistent_riccati_estimate", "brl_riccati", "stable_basis",
]


Array = NDArray[np.float64]

GRAPH_RCOND = 1e-13
"""The stable subspace ``[U1; U2]`` is used only when ``sigma_min(U1) > 1e-13 sigma_max(U1)``:
below, ``X = U2 U1^-1`` is not a meaningful solution (the subspace is not a graph in binary64)."""

CAYLEY_RCOND = 1e-8
"""The Cayley transform of the discrete Riccati pencil is used when the reciprocal condition
number (1-norm estimate) of ``M + N`` is at least this; below, the pencil itself (QZ)."""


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
