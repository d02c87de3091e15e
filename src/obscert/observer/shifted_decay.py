r"""A decay design by the shifted Riccati route, for where the LMI fails.

Continuous time: the certificate of :func:`obscert.certify_detectability` at the rate (the
detectability of ``(A + a I, C)``, proven by its Riccati route on the observable part) is a
decay design.  Discrete time, in addition:

Every eigenvalue of ``A - L C`` lies in ``|z| < rho`` exactly when ``A / rho - (L / rho) C``
is Schur stable, so a gain for the rate is a stabilising gain of the shifted pair
``(A / rho, C)``: its Kalman gain (``Q = I``, ``R = I``; discrete algebraic Riccati
equation) on the balanced pair (:func:`obscert.structure.balance_pair`).  The certificate
of the design is the Stein inequality ``(A - L C)' P (A - L C) < rho^2 P`` (verified by
:func:`obscert.observer.design_check.check_design_data`), with ``P = X^-1`` for the Riccati
solution ``X`` or the solution of ``F' P F - P = -I`` for ``F = (A_b - L_b C_b) / rho``.

Sampled models with a short step have ``A`` close to ``I`` and slow modes close to the
unit circle; the Stein equation is then ill-conditioned (about ``1 / (1 - |lambda|^2)``)
and the inequality is a small difference of nearly equal terms.  ``P`` is therefore refined
by iterative refinement of the Stein equation (the residual ``F' P F - P + I`` solved for a
correction, at most :data:`REFINEMENT_STEPS` times while it decreases), which the plain
conic solve cannot do: on such models the decay LMI may be reported infeasible at rates
this route certifies.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..structure.balance import balance_pair
from ..system import LinearSystem

__all__ = ["REFINEMENT_STEPS", "shifted_decay_candidates", "verified_decay_candidates",
           "verified_shifted_decay"]

REFINEMENT_STEPS = 3

Array = NDArray[np.float64]


def _stein(F: Array) -> Array:
    n = F.shape[0]
    P = sla.solve_discrete_lyapunov(F.T, np.eye(n))
    P = 0.5 * (P + P.T)
    res = F.T @ P @ F - P + np.eye(n)
    size = float(np.max(np.abs(res)))
    for _ in range(REFINEMENT_STEPS):
        P2 = P + sla.solve_discrete_lyapunov(F.T, res)
        P2 = 0.5 * (P2 + P2.T)
        res2 = F.T @ P2 @ F - P2 + np.eye(n)
        size2 = float(np.max(np.abs(res2)))
        if not (np.all(np.isfinite(P2)) and size2 < size):
            break
        P, res, size = P2, res2, size2
    return P


def shifted_decay_candidates(sys: LinearSystem, rho: float) -> list[tuple[Array, Array]]:
    """Candidates ``(P, L)`` in the original coordinates for the factor ``rho`` of a
    discrete-time system (module docstring): ``P = X^-1`` from the Riccati solution ``X``
    (``X = F X F' + L L' + I`` makes ``F' X^-1 F < X^-1``), then the refined Stein solution;
    empty when no stabilising gain of the shifted pair was found.  Candidates only: the
    caller verifies them."""
    bal = balance_pair(np.asarray(sys.A), np.asarray(sys.C))
    Ab, Cb = np.asarray(bal.A) / rho, np.asarray(bal.C)
    n, p = Ab.shape[0], Cb.shape[0]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            X = sla.solve_discrete_are(Ab.T, Cb.T, np.eye(n), np.eye(p))
            Lr = np.linalg.solve(np.eye(p) + Cb @ X @ Cb.T, Cb @ X @ Ab.T).T
            F = Ab - Lr @ Cb
            if not float(np.max(np.abs(np.linalg.eigvals(F)))) < 1.0:
                return []
            X = 0.5 * (X + X.T)
            grams = [np.linalg.solve(X, np.eye(n)), _stein(F)]
    except (np.linalg.LinAlgError, ValueError):
        return []
    if not np.all(np.isfinite(Lr)):
        return []
    L = np.asarray(bal.gain_to_original(rho * Lr))
    out = []
    for Pb in grams:
        if np.all(np.isfinite(Pb)):
            P = np.asarray(bal.gram_to_original(0.5 * (Pb + Pb.T)))
            out.append((0.5 * (P + P.T), L))
    return out


def verified_decay_candidates(sys: LinearSystem, rate: float, tol: Any = None) -> Iterator[Any]:
    """``(P, L, check, label)`` of every candidate that verifies as a decay design at
    ``rate`` (:func:`obscert.observer.design_check.check_design_data`), in this order: the
    certificate of :func:`obscert.certify_detectability` at the rate (``robust=False``: its
    Riccati route on the shifted pair), in discrete time the candidates of
    :func:`shifted_decay_candidates`, then the robust certificate's ``(P, L)`` (a gain chosen
    for its robustness radius).  Generated lazily."""
    from ..certify.certificate import Verdict
    from ..certify.pipeline import certify_detectability
    from .design_check import check_design_data

    def certified(robust: bool) -> list[tuple[Array, Array, str]]:
        cert = certify_detectability(sys, decay_rate=rate, robust=robust, tol=tol)
        if cert.verdict is Verdict.DETECTABLE and cert.P is not None and cert.L is not None:
            return [(np.asarray(cert.P), np.asarray(cert.L),
                     f"certify_detectability(robust={robust}) at the rate")]
        return []

    def shifted() -> list[tuple[Array, Array, str]]:
        return [(P, L, "shifted Riccati route")
                for P, L in (shifted_decay_candidates(sys, rate) if sys.discrete else [])]

    for source in (lambda: certified(False), shifted, lambda: certified(True)):
        for P, L, label in source():
            chk = check_design_data((sys,), "decay", P, L, rate=rate)
            if chk.ok:
                yield P, L, chk, label


def verified_shifted_decay(sys: LinearSystem, rate: float, tol: Any = None) -> Any:
    """The first of :func:`verified_decay_candidates` (label ending in "(the LMI gave
    none)"), else ``None``."""
    for P, L, chk, label in verified_decay_candidates(sys, rate, tol):
        return P, L, chk, f"{label} (the LMI gave none)"
    return None
