"""Fast candidate certificates (P, L) from the Kalman decomposition, in closed form.

How a candidate is found does not matter for the verdict (only the verified inequality
does), so the fast route comes first.  In the orthogonal observability form of the
*balanced* pair, ``Z' A Z = [[A11, 0], [A21, A22]]``, ``C Z = [C1, 0]``:

1. Observable part.  Continuous time: the stabilising solution ``X`` of the filter CARE
   of the shifted pair ``(A11 + a I, C1)`` with unit weights (Laub's Schur method,
   :func:`obscert.filters.care_schur.filter_care_schur`, with SciPy's solver as the
   fallback),
       (A11 + a I) X + X (A11 + a I)' - X C1' C1 X + I = 0,    L1 = X C1',
   gives ``(F11 + a I) X + X (F11 + a I)' = -(I + L1 L1')`` for ``F11 = A11 - L1 C1``, so
   ``P1 = X^{-1}`` satisfies ``(F11 + a I)' P1 + P1 (F11 + a I) = -Q1`` with
   ``Q1 = P1 P1 + C1' C1 > 0`` -- no Lyapunov solve, no loss of accuracy to the
   non-normality of ``F11``.  Discrete time: the filter DARE of ``(A11 / rho, C1)``;
   its predictor gain ``K`` gives ``F X F' - X = -(I + K K')`` for ``F = A11 / rho - K C1``,
   hence ``F' X^{-1} F < X^{-1}``; ``P1 = X^{-1}``, ``L1 = rho K``.
2. Unobservable part: ``A22`` is left alone (``L = Z [L1; 0]``); ``P2`` solves
   ``(A22 + a I)' P2 + P2 (A22 + a I) = -I`` (Stein: ``(A22/rho)' P2 (A22/rho) - P2 = -I``),
   a small equation on the unobservable block only.
3. Coupling: ``P = diag(P1, mu P2)``.  The off-diagonal term ``mu P2 A21`` of the
   residual is dominated once ``mu <= lambda_min(Q1) / (2 ||P2 A21||^2)``
   (continuous; the discrete bound is in :func:`_coupling_weight`), by a Schur complement.
4. Map back: ``L = D Z L~ E^{-1}``, ``P = D^{-1} Z P~ Z' D^{-1}``.

This needs ``A22 + a I`` Hurwitz (``A22 / rho`` Schur): the caller checks the headroom.

When the weight ``mu`` is so small that ``P`` is positive definite only on paper (the
unobservable block then sits at rounding level of the observable one), the same gain serves
with a Lyapunov matrix of the whole closed loop (:func:`closed_loop_candidate`): ``F = A_b -
L_b C_b`` in the balanced coordinates, ``(F + a I)' P_b + P_b (F + a I) = -I`` (discrete:
``(F/rho)' P_b (F/rho) - P_b = -I``), one Lyapunov solve of the full size.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..filters.care_schur import filter_care_schur_factor
from ..structure.decomposition import orthonormal_completion
from ..structure.observability import ObservabilityReport
from ..verify.norms import spectral_norm

__all__ = ["Candidate", "lyapunov_candidate", "closed_loop_candidate", "closed_loop_lyapunov",
           "decay_headroom"]


@dataclass(frozen=True, eq=False)
class Candidate:
    """An unverified (P, L) in original coordinates, or the reason none was built."""

    P: NDArray[np.float64] | None
    L: NDArray[np.float64] | None
    note: str


def decay_headroom(report: ObservabilityReport) -> float:
    """Largest rate (continuous) / smallest factor (discrete) the unobservable part allows.

    Continuous: ``-max Re eig(A22)`` (``inf`` for an observable pair).  Discrete:
    ``max |eig(A22)|`` (0 for an observable pair).  No gain can do better: the unobservable
    eigenvalues are eigenvalues of every ``A - L C``.
    """
    eigs = report.unobservable_eigenvalues
    if report.discrete:
        return float(np.max(np.abs(eigs))) if eigs.size else 0.0
    return float(-np.max(eigs.real)) if eigs.size else float("inf")


def lyapunov_candidate(report: ObservabilityReport, rate: float) -> Candidate:
    """Build a candidate certificate for decay ``rate`` (a in CT, rho in DT).

    Parameters
    ----------
    report
        Structure of the pair (balanced coordinates, staircase basis).
    rate
        Continuous: the rate ``a >= 0``; discrete: the factor ``0 < rho <= 1``.

    Returns
    -------
    Candidate
        ``P`` and ``L`` in original coordinates, or ``None`` with a note when the
        construction itself failed (a solver exception, a singular equation).
    """
    bal = report.balancing
    As, Cs = np.asarray(bal.A), np.asarray(bal.C)
    n, r, p = As.shape[0], report.rank, Cs.shape[0]
    Z2 = _balanced_unobservable(report)
    Z1 = orthonormal_completion(Z2)
    Z = np.hstack([Z1, Z2])
    At = Z.T @ As @ Z
    A11, A21, A22 = At[:r, :r], At[r:, :r], At[r:, r:]
    C1 = Cs @ Z1
    try:
        L1, P1, Q1 = _observable_part(A11, C1, rate, report.discrete) if r else (
            np.zeros((0, p)), np.zeros((0, 0)), np.zeros((0, 0)))
        P2 = _unobservable_part(A22, rate, report.discrete)
    except (np.linalg.LinAlgError, ValueError) as exc:
        return Candidate(None, None, f"closed-form construction failed: {exc}")
    F11 = A11 - L1 @ C1
    mu = _coupling_weight(F11, A21, A22, P2, Q1, rate, report.discrete) if r and n > r else 1.0
    Pt = np.zeros((n, n))
    Pt[:r, :r] = P1
    Pt[r:, r:] = mu * P2
    Ps = Z @ Pt @ Z.T
    Ps = 0.5 * (Ps + Ps.T)
    Ls = Z1 @ L1
    if not (np.all(np.isfinite(Ps)) and np.all(np.isfinite(Ls))):
        return Candidate(None, None, "closed-form construction produced non-finite entries")
    return Candidate(bal.gram_to_original(Ps), bal.gain_to_original(Ls), "structure+riccati")


def closed_loop_candidate(report: ObservabilityReport, rate: float, L: NDArray) -> Candidate:
    """``(P, L)`` for a given gain: ``P`` the Lyapunov matrix of its closed loop (module
    docstring), solved in the balanced coordinates of ``report`` and mapped back.

    Parameters
    ----------
    report
        Structure of the pair (its balancing is used).
    rate
        Continuous: the rate ``a >= 0``; discrete: the factor ``0 < rho <= 1``.
    L : ndarray, shape (n, p)
        Gain in original coordinates (the structural candidate's).

    Returns
    -------
    Candidate
        ``P`` is ``None``, with a note, when the solve fails or is not finite.  A closed loop that is not
        stable at the rate gives a ``P`` that is not positive definite: the verification
        rejects it.
    """
    bal = report.balancing
    As, Cs = np.asarray(bal.A), np.asarray(bal.C)
    n = As.shape[0]
    Ls = (np.asarray(L, dtype=float) / bal.state_scale[:, None]) * bal.output_scale[None, :]
    F = As - Ls @ Cs
    Ps = closed_loop_lyapunov(F / rate if report.discrete else F + rate * np.eye(n),
                              report.discrete)
    if Ps is None or not np.isfinite(Ps).all():
        return Candidate(None, None, "closed-loop Lyapunov solve failed or is not finite")
    P = bal.gram_to_original(Ps)
    return Candidate(0.5 * (P + P.T), bal.gain_to_original(Ls), "structure-gain+lyapunov")


def closed_loop_lyapunov(F: NDArray, discrete: bool) -> NDArray | None:
    """Symmetrised solution ``P`` of ``F'P + P F = -I`` (discrete: ``F'P F - P = -I``), or
    ``None`` when SciPy's solver fails (a candidate only: it is verified before use)."""
    n = F.shape[0]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            P = (sla.solve_discrete_lyapunov(F.T, np.eye(n)) if discrete else
                 sla.solve_continuous_lyapunov(F.T, -np.eye(n)))
    except (np.linalg.LinAlgError, ValueError):
        return None
    return 0.5 * (P + P.T)


def _observable_part(A11: NDArray, C1: NDArray, rate: float, discrete: bool
                     ) -> tuple[NDArray, NDArray, NDArray]:
    """Gain ``L1``, Lyapunov matrix ``P1`` and residual ``Q1`` of the observable block."""
    r, p = A11.shape[0], C1.shape[0]
    eye_r = np.eye(r)
    if discrete:
        As = A11 / rate
        X = sla.solve_discrete_are(As.T, C1.T, eye_r, np.eye(p))
        X = 0.5 * (X + X.T)
        K = As @ X @ C1.T @ np.linalg.inv(C1 @ X @ C1.T + np.eye(p))
        P1 = _spd_inverse(X)
        F = As - K @ C1
        Q1 = P1 - F.T @ P1 @ F
        return rate * K, P1, 0.5 * (Q1 + Q1.T)
    Ar = A11 + rate * eye_r
    found = filter_care_schur_factor(Ar, C1)
    if found is None:
        X = sla.solve_continuous_are(Ar.T, C1.T, eye_r, np.eye(p))
        X = 0.5 * (X + X.T)
        P1 = _spd_inverse(X)
    else:
        X, G = found
        P1 = _spd_inverse(X, G)
    return X @ C1.T, P1, P1 @ P1 + C1.T @ C1


def _unobservable_part(A22: NDArray, rate: float, discrete: bool) -> NDArray:
    k = A22.shape[0]
    if k == 0:
        return np.zeros((0, 0))
    if discrete:
        P2 = sla.solve_discrete_lyapunov((A22 / rate).T, np.eye(k))
    else:
        P2 = sla.solve_continuous_lyapunov((A22 + rate * np.eye(k)).T, -np.eye(k))
    return 0.5 * (P2 + P2.T)


def _coupling_weight(F11: NDArray, A21: NDArray, A22: NDArray, P2: NDArray, Q1: NDArray,
                     rate: float, discrete: bool) -> float:
    """Weight ``mu`` of ``P2`` that keeps the block residual definite (Schur complement).

    Continuous: residual ``[[Q1, -mu A21' P2], [-mu P2 A21, mu I]]`` is positive definite
    when ``mu ||P2 A21||^2 < lambda_min(Q1)``.  Discrete (data divided by rho): residual
    ``[[Q1 - mu A21' P2 A21, -mu A21' P2 A22], [., mu I]]`` is positive definite when
    ``mu (||A21' P2 A21|| + ||A21' P2 A22||^2) < lambda_min(Q1)``.  Half of each bound.
    """
    q = float(np.min(np.linalg.eigvalsh(Q1)))
    if discrete:
        A21s, A22s = A21 / rate, A22 / rate
        c = float(spectral_norm(A21s.T @ P2 @ A21s) + spectral_norm(A21s.T @ P2 @ A22s) ** 2)
    else:
        c = float(spectral_norm(P2 @ A21) ** 2)
    return 1.0 if c == 0.0 else 0.5 * q / c


def _spd_inverse(X: NDArray, factor: NDArray | None = None) -> NDArray:
    """Inverse of a symmetric positive definite matrix via Cholesky (raises if not SPD).

    ``factor``: ``numpy.linalg.cholesky(X)`` when the caller has computed it already.
    """
    Lc = np.linalg.cholesky(X) if factor is None else factor
    Li = sla.solve_triangular(Lc, np.eye(X.shape[0]), lower=True)
    Pi = Li.T @ Li
    return 0.5 * (Pi + Pi.T)


def _balanced_unobservable(report: ObservabilityReport) -> NDArray:
    """Orthonormal basis of ker O in balanced coordinates."""
    V = report.unobservable_basis
    if V.shape[1] == 0:
        return np.zeros((V.shape[0], 0))
    Q, _ = np.linalg.qr(V / report.balancing.state_scale[:, None])
    return Q
