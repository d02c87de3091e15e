r"""Bounded-real candidates for one fixed gain: the fallback of the robust certificate.

For a detectable pair every stabilising gain ``L`` has a positive complex stability radius
``r(L) = 1 / ||(sI - F)^{-1} B||_inf`` with ``F = A - L C``, ``B = [I, -L]`` (Hinrichsen
and Pritchard, Systems & Control Letters 7 (1986) 1-10).  When the gamma-iteration of
:mod:`obscert.certify.robust` finds no verified candidate, the Kalman gain of the scaled
pair (``Q = I``, ``R = I``) is certified for its own radius:

* continuous time: with ``h = ||(sI - F)^{-1} B||_inf`` (level-set method of
  Boyd-Balakrishnan and Bruinsma-Steinbuch, :func:`obscert.filters.hinf.hinf_norm`), the
  stabilising solution of ``F'P + P F + P B B' P + q I = 0`` at ``q = 1/(kappa h)^2``
  (:func:`~obscert.certify.riccati.brl_riccati`) satisfies the primal bounded-real
  inequality for every ``delta^2 < q``; the Lyapunov solution ``F'P0 + P0 F = -I`` scaled
  by ``1/(2 ||P0 B||^2)`` satisfies it for ``delta < 1/(2 ||P0 B||)``;
* discrete time: ``Y = F Y F' + B B' + I`` (Stein), whose ``(1, 1)`` block of the Stein
  inequality is ``I``.

:func:`radius_probe` bounds ``r(L)`` from above cheaply: ``r(L) <= 1 / sigma_max((i w I -
F)^{-1} B)`` at every real ``w``; it is evaluated at ``w = 0`` and at the imaginary parts of
the eigenvalues of ``F`` nearest the axis.  It only decides whether the fallback is worth
its cost (the H-infinity norm); it proves nothing.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..errors import ModelError
from ..filters.care_schur import filter_care_schur
from ..filters.hinf import hinf_norm
from .riccati import brl_riccati

__all__ = ["FALLBACK_KAPPAS", "PROBE_FREQUENCIES", "kalman_gain", "radius_probe",
           "fixed_gain_candidates", "append_fixed_gain_candidates"]

Array = NDArray[np.float64]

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
                # Laub's Schur method first (about half a QZ's cost at n = 100)
                X = filter_care_schur(A, C)
                if X is None:
                    X = sla.solve_continuous_are(A.T, C.T, np.eye(n), np.eye(p))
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
