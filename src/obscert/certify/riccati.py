r"""Riccati solutions behind the robust certificate (:mod:`obscert.certify.robust`).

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
:func:`~obscert.verify.bounded_real.verify_bounded_real` proves.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from ..errors import ModelError
from ..system import as_real_matrix
from ..verify.bounded_real import best_delta_estimate

__all__ = ["hinf_riccati", "consistent_riccati", "brl_riccati", "stable_basis"]

Array = NDArray[np.float64]


def stable_basis(H: Array, n: int) -> tuple[Array, Array] | None:
    """``(U1, U2)``: the basis ``[U1; U2]`` of the stable invariant subspace of the
    Hamiltonian ``H`` (ordered real Schur form, Laub 1979), or ``None`` when ``H`` is not
    finite, the Schur form fails, or the stable part is not ``n``-dimensional."""
    if not np.all(np.isfinite(H)):
        return None
    try:
        _, Z, sdim = sla.schur(H, output="real", sort="lhp")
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
    H = np.block([[A.T, R], [-np.eye(n), -A]])
    basis = stable_basis(H, n)
    if basis is None:
        return None
    U1, U2 = basis
    s = np.linalg.svd(U1, compute_uv=False)
    if not s[-1] > 1e-13 * s[0]:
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


def _dare_hinf(A: Array, C: Array, gamma: float) -> tuple[Array, Array] | None:
    """Stabilising ``0 < X < gamma^2 I`` of the discrete H-infinity Riccati equation and ``L``."""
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
    a = as_real_matrix("A", A)
    if a.shape[0] != a.shape[1]:
        raise ModelError(f"matrix A must be square, found shape {a.shape}")
    c = as_real_matrix("C", C, (None, a.shape[0]))
    if not (isinstance(gamma, (int, float)) and math.isfinite(gamma) and gamma > 0):
        raise ModelError(f"gamma must be a finite positive number, found {gamma!r}")
    return consistent_riccati(a, c, float(gamma), discrete)


_CONSISTENCY = 0.9
"""A Riccati solution counts as feasible at ``gamma`` only if its candidate satisfies the
bounded-real inequality in floating point for ``delta >= 0.9 / gamma`` (theory: every
``delta < 1/gamma``); this rejects spurious solutions returned near or below ``gamma*``."""


def consistent_riccati(A: Array, C: Array, gamma: float, discrete: bool) -> tuple[Array, Array] | None:
    sol = (_dare_hinf if discrete else _care_hinf)(A, C, gamma)
    if sol is None:
        return None
    if not best_delta_estimate(A, C, sol[0], sol[1], discrete) * gamma >= _CONSISTENCY:
        return None
    return sol


def brl_riccati(F: Array, BB: Array, q: float) -> Array | None:
    """Stabilising ``P`` of ``F'P + P F + P BB P + q I = 0`` (``None`` if not found)."""
    n = F.shape[0]
    H = np.block([[F, BB], [-q * np.eye(n), -F.T]])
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
