"""The Lyapunov (P, L) of a detectable verdict: candidates, one finder for both routes, margins.

**Candidates in closed form from the Kalman decomposition.**

How a candidate is found does not matter for the verdict (only the verified inequality
does), so the fast route comes first.  In the orthogonal observability form of the
*balanced* pair, ``Z' A Z = [[A11, 0], [A21, A22]]``, ``C Z = [C1, 0]``:

1. Observable part.  Continuous time: the stabilising solution ``X`` of the filter CARE
   of the shifted pair ``(A11 + a I, C1)`` with unit weights (Laub's Schur method,
   :func:`obscert.filters.care_schur.schur_care`, with SciPy's solver as the
   fallback unless the Schur basis is singular to the candidate's needs),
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

**Verification and margins.**

A pair ``(P, L)`` proves detectability at the rate ``a`` (continuous) when ``P > 0`` and
``(A - LC)'P + P(A - LC) + 2aP < 0``, and at the factor ``rho`` (discrete) when
``(A - LC)'P(A - LC) < rho^2 P`` (Lyapunov; e.g. Boyd, El Ghaoui, Feron, Balakrishnan,
"Linear Matrix Inequalities in System and Control Theory", SIAM 1994, ch. 5);
:func:`obscert.verify.verify_lyapunov` proves both with rigorous rounding-error bounds.
A backend failure of the LMI (:class:`~obscert.errors.SolverError`) is never trusted or
passed on: :func:`lmi_candidate` returns no candidate with the reason.

**One candidate finder for both routes of certify_detectability.**

How a candidate is found does not matter for the verdict (only the verified inequality
does), so the cheap closed-form candidates come first and a semidefinite program last.
:func:`find_verified_pair` tries the routes it is given, in order, verifying each
candidate on the original data (:func:`~obscert.certify.lyapunov_pair.verify_best`) and
stopping at the first that passes:

* ``"structure+riccati"``: the Kalman decomposition with a Riccati solve on the observable
  part and a block-diagonal ``P`` (:func:`~obscert.certify.lyapunov_pair.lyapunov_candidate`);
* ``"structure-gain"``: the same gain with a Lyapunov matrix of the whole closed loop
  (:func:`~obscert.certify.lyapunov_pair.closed_loop_candidate`), for when the block-diagonal
  ``P`` is definite only on paper;
* ``"kalman"``: the Kalman gain of the balanced, time-scaled pair and its closed-loop
  Lyapunov matrix (:func:`kalman_candidate`);
* ``"robust"``: the gain and matrix of a bounded-real certificate
  (:func:`~obscert.distance.gamma_iteration.bounded_real_candidate`, Riccati gamma-iteration);
* ``"lmi"``: the detectability LMI on balanced, time-scaled data (an SDP solver).

The fast route (``robust=False``) tries all five in this order, so the SDP runs only when
every Riccati and closed-loop candidate failed verification; the robust route uses the
same finder (``step=Step.LYAPUNOV``) with its own bounded-real ``(P, L)`` and order.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..arrays import frozen
from ..distance.gamma_iteration import bounded_real_candidate, kalman_gain, robust_certificate
from ..distance.pair import ScaledPair, scaled_pair, shifted_matrix
from ..entry import announce_phase
from ..errors import ModelError, SolverError
from ..filters.care_schur import schur_care
from ..structure.balance import nearest_power_of_two
from ..structure.decomposition import orthonormal_completion
from ..structure.observability import ObservabilityReport
from ..system import LinearSystem
from ..verify.inputs import Verification, certificate_data, time_domain
from ..verify.lyapunov import robustness_radius_data, verify_lyapunov_data
from ..verify.norms import spectral_norm
from .certificate import AlternativePair, Attempt, CandidateRoute, Route, Step

__all__ = [
    "Candidate", "lyapunov_candidate", "closed_loop_candidate", "closed_loop_lyapunov",
    "decay_headroom", "VerifiedPair", "lmi_candidate", "rate_estimate", "verify_best", "spd_condition",
    "certificate_margins", "RATE_ESTIMATE_REACH", "RATE_ESTIMATE_SLACK", "ROUTES", "NO_HEADROOM",
    "FoundPair", "find_verified_pair", "kalman_candidate",
]

RATE_ESTIMATE_REACH = 0.9
"""The rate a ``(P, L)`` is pushed to covers 90 % of the way from the requested rate to its
floating-point estimate (:func:`rate_estimate`): the estimate's own rounding is left as room
for the rigorous verification to pass."""
RATE_ESTIMATE_SLACK = 0.1
"""Discrete time, the same: ``rho`` stays 10 % of the way from the estimate to the requested
factor."""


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
    found = schur_care(Ar, C1)
    if found.X is not None and found.G is not None:
        X = found.X
        P1 = _spd_inverse(X, found.G)
    elif found.other_solver_useful:
        X = sla.solve_continuous_are(Ar.T, C1.T, eye_r, np.eye(p))
        X = 0.5 * (X + X.T)
        P1 = _spd_inverse(X)
    else:
        raise ValueError(f"{found.refusal} (cond {found.basis_cond:.1e}); no other Riccati "
                         "solver is tried")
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


@dataclass(frozen=True)
class VerifiedPair:
    """A Lyapunov ``(P, L)`` that passed verification, its check and the route that found it."""

    P: NDArray
    L: NDArray
    check: Any
    route: CandidateRoute


def lmi_candidate(rep: ObservabilityReport, rate: float, settings: Any
                   ) -> tuple[NDArray | None, NDArray | None, str, str]:
    """Solve the detectability LMI on balanced, time-scaled data; map back.

    Returns ``(P, L, raw_status, status)``; ``P`` and ``L`` are ``None`` when the LMI gave
    no solution, and also when its backend raised :class:`~obscert.errors.SolverError`
    (missing, misconfigured or failing): the failure is reported in ``status``, never
    passed on, and the verdict rests on the evidence that does verify.
    """
    from ..lmi import detectability as lmi_detectability  # the attribute is looked up per call

    bal = rep.balancing
    As, Cs = np.asarray(bal.A), np.asarray(bal.C)
    t = 1.0 if rep.discrete else nearest_power_of_two(bal.norm_A)
    try:
        if rep.discrete:
            # lmi/ states discrete rates as a = 1 - rho
            sol = lmi_detectability.detectability_lmi(As, Cs, decay_rate=1.0 - rate,
                                                      discrete=True, settings=settings)
        else:
            sol = lmi_detectability.detectability_lmi(As / t, Cs, decay_rate=rate / t,
                                                      discrete=False, settings=settings)
    except SolverError as exc:
        return None, None, "", f"LMI backend failed (SolverError: {exc})"
    raw = sol.outcome.raw_status
    if sol.P is None or sol.L is None:
        return None, None, raw, f"LMI gave no solution ({sol.outcome.status.name}: {sol.outcome.message})"
    Ls = np.asarray(sol.L) * t
    return bal.gram_to_original(np.asarray(sol.P)), bal.gain_to_original(Ls), raw, sol.outcome.status.name


def rate_estimate(sys: LinearSystem, P: NDArray, L: NDArray, rate: float) -> float | None:
    """A rate within 10 % of the best one ``(P, L)`` can prove, if better than ``rate``.

    Continuous: the best ``a`` with ``F'P + PF + 2aP < 0`` (``F = A - LC``) is
    ``-lambda_max(P^-1/2 (F'P + PF) P^-1/2) / 2``; discrete: the best ``rho`` with
    ``F'PF < rho^2 P`` is ``lambda_max(P^-1/2 F'PF P^-1/2)^(1/2)``.  Floating-point
    estimates only: whatever rate is returned is then verified.
    """
    F = sys.A - L @ sys.C
    try:
        Li = np.linalg.inv(np.linalg.cholesky(P))
    except np.linalg.LinAlgError:
        return None
    if sys.discrete:
        M = Li @ F.T @ P @ F @ Li.T
        est = math.sqrt(max(float(np.max(np.linalg.eigvalsh(0.5 * (M + M.T)))), 0.0))
        better = est + RATE_ESTIMATE_SLACK * (rate - est)
        return better if better < rate else None
    M = Li @ (F.T @ P + P @ F) @ Li.T
    est = -0.5 * float(np.max(np.linalg.eigvalsh(0.5 * (M + M.T))))
    better = rate + RATE_ESTIMATE_REACH * (est - rate)
    return better if better > rate else None


def verify_best(sys: LinearSystem, P: NDArray | None, L: NDArray | None, rate: float,
                 mode: Verification, push: bool = True) -> tuple[Any, str, float]:
    """Verify ``(P, L)`` at the best rate it seems to prove, else at the requested one.

    A certificate at a faster rate is one at every slower rate (the residual grows by
    ``2 (a - a') P > 0``), so one verification usually settles both; only when the pushed
    rate fails is the requested rate verified on its own.  ``push=False`` verifies at the
    requested rate only.
    """
    if P is None or L is None:
        return None, "no candidate", rate
    if not (np.isfinite(P).all() and np.isfinite(L).all()):
        return None, "candidate has non-finite entries", rate
    a, c, p, l_ = _certificate_arrays(sys, P, L)

    def check(at: float) -> Any:
        return verify_lyapunov_data(a, c, p, l_, *time_domain(sys.dt, at), mode)

    better = rate_estimate(sys, P, L, rate) if push else None
    if better is not None:
        chk = check(better)
        if chk.ok:
            return chk, "", better
    chk = check(rate)
    return chk, ("" if chk.ok else chk.reason), rate


def spd_condition(P: NDArray) -> float:
    """2-norm condition number of a symmetric positive definite ``P`` (from its spectrum)."""
    w = np.linalg.eigvalsh(P)
    return float(w[-1] / w[0]) if w[0] > 0 else math.inf


def certificate_margins(sys: LinearSystem, found: VerifiedPair, rate: float) -> dict[str, float]:
    chk = found.check
    out = {
        "p_lower_bound": float(chk.p_lower_bound),
        "residual_lower_bound": float(chk.residual_lower_bound),
        "evaluation_bound": float(chk.evaluation_bound),
        "margin": float(chk.margin),
        "cond_P": spd_condition(found.P),
        "gain_norm": spectral_norm(found.L),
    }
    try:
        a, c, p, l_ = _certificate_arrays(sys, found.P, found.L)
        out["robustness_radius"] = float(robustness_radius_data(
            a, c, p, l_, *time_domain(sys.dt, rate), check=chk))
    except (ValueError, np.linalg.LinAlgError):
        pass
    return out


def _certificate_arrays(sys: LinearSystem, P: Any, L: Any) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """``(A, C, P, L)`` as :func:`~obscert.verify.inputs.certificate_data` returns them.

    The system's ``A`` and ``C`` were validated when it was built; a finite binary64 ``P``
    (exactly symmetric) and ``L`` of the right shapes, as the candidates are, are taken as
    they are, anything else goes through the full validation.
    """
    n, p = sys.n, sys.C.shape[0]
    if (type(P) is np.ndarray and type(L) is np.ndarray and P.dtype == np.float64
            and L.dtype == np.float64 and P.shape == (n, n) and L.shape == (n, p)
            and np.isfinite(P).all() and np.isfinite(L).all() and np.array_equal(P, P.T)):
        return sys.A, sys.C, P, L
    return certificate_data(sys.A, sys.C, P, L)


Array = NDArray[np.float64]


ROUTES: tuple[CandidateRoute, ...] = tuple(CandidateRoute)
"""Every route, in the order of the fast route."""


@dataclass(frozen=True, eq=False)
class FoundPair:
    """Outcome of :func:`find_verified_pair`.

    Attributes
    ----------
    pair : VerifiedPair or None
        The pair found (the first that verified).
    rate : float
        The rate it proves (the requested one when none verified).
    raw_status : str
        The LMI solver's status when the LMI ran, else ``""``.
    attempts : tuple of Attempt
        Every route tried, in order, with its outcome.
    alternative : AlternativePair or None
        After a robust verdict: the structural pair, verified beside a bounded-real gain
        when it certifies a higher rate.
    """

    pair: VerifiedPair | None
    rate: float
    raw_status: str
    attempts: tuple[Attempt, ...] = ()
    alternative: AlternativePair | None = None


def kalman_candidate(pair: ScaledPair, rate: float) -> tuple[Array | None, Array | None]:
    """A Lyapunov ``(P, L)`` for the original coordinates from the Kalman gain of the scaled
    pair: ``F = A_s - L_s C_s``, ``F'P_s + P_s F = -I`` (discrete: ``F'P_s F - P_s = -I``),
    ``P = D^-1 P_s D^-1``, ``L = D L_s E^-1`` (times ``rho`` in discrete time).  A candidate
    only: it is verified before use; ``(None, None)`` when none was found."""
    As, Cs = np.asarray(pair.A), np.asarray(pair.C)
    kal = kalman_gain(As, Cs, pair.discrete)
    if kal is None:
        return None, None
    Ls, F = kal
    Ps = closed_loop_lyapunov(F, pair.discrete)
    if Ps is None:
        return None, None
    d = np.asarray(pair.state_scale)
    P = (Ps / d[None, :]) / d[:, None]
    P = 0.5 * (P + P.T)
    L = (d[:, None] * Ls) / np.asarray(pair.output_scale)[None, :]
    L = L * (rate if pair.discrete else 1.0)
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(L))):
        return None, None
    return P, L




def find_verified_pair(sys: LinearSystem, rep: ObservabilityReport, rate: float, mode: Verification,
                       routes: Sequence[CandidateRoute | str], *, step: Step = Step.CANDIDATE,
                       pair: ScaledPair | None = None,
                       robust_pair: tuple[Array | None, Array | None] | None = None,
                       lmi_settings: Any = None) -> FoundPair:
    """Try ``routes`` in order (module docstring) and return the first verified pair.

    Parameters
    ----------
    sys, rep, rate, mode
        The system, its structure report, the requested rate and the verification mode.
    routes : sequence of CandidateRoute
        Routes from :data:`ROUTES`, in the order to try.
    step : {Step.CANDIDATE, Step.LYAPUNOV}
        ``CANDIDATE``: the fast route, whose pair decides the verdict.  ``LYAPUNOV``: the
        pair shown beside a robust verdict (the bracket decided): the bounded-real gain is
        verified at the requested rate (the rate its radius is about; the faster rate a
        gain seems to prove moves with the candidate the gamma-iteration picks, which can
        flip at rounding level), and after it the structural pair, when it is the next
        route, is verified too and kept as :attr:`FoundPair.alternative` if it certifies
        a higher rate.  Each step names its attempts as in ``SolverRecord`` (the texts of
        the two steps differ where the stored certificates do).
    pair : ScaledPair, optional
        The scaled (shifted) pair of the Kalman route; built here (with the structure's
        balancing at the plain rate) when not given.
    robust_pair : (P, L), optional
        The bounded-real ``(P, L)`` of the robust route; computed here (one Riccati
        gamma-iteration on the scaled pair) when not given.
    lmi_settings : optional
        Solver settings of the LMI.

    Raises
    ------
    ModelError
        For a route name not in :data:`ROUTES`.
    """
    shown = step is Step.LYAPUNOV
    structural: Candidate | None = None
    raw_status = ""
    found: VerifiedPair | None = None
    certified = rate
    alternative: AlternativePair | None = None
    attempts: list[Attempt] = []
    scaled = pair
    for i, name in enumerate(routes):
        try:
            route = CandidateRoute(name)
        except ValueError:
            raise ModelError(f"unknown candidate route {name!r}; expected one of "
                             f"{tuple(str(r) for r in ROUTES)}") from None
        if found is not None and not (found.route is CandidateRoute.ROBUST
                                      and route is CandidateRoute.STRUCTURE_RICCATI):
            break
        if shown:
            announce_phase(f"Lyapunov pair for the decay rate: candidate {route} ({i + 1} of at "
                           f"most {len(routes)}) and its verification")
        P: Array | None
        L: Array | None
        if route is CandidateRoute.STRUCTURE_RICCATI:
            room = decay_headroom(rep)
            has_room = room < rate if sys.discrete else room > rate
            structural = lyapunov_candidate(rep, rate) if has_room else None
            P, L = (structural.P, structural.L) if structural is not None else (None, None)
            why0 = (structural.note if structural is not None else
                    NO_HEADROOM if shown else f"skipped ({NO_HEADROOM})")
        elif route is CandidateRoute.STRUCTURE_GAIN:
            cand = (closed_loop_candidate(rep, rate, structural.L)
                    if structural is not None and structural.L is not None else None)
            P, L = (cand.P, cand.L) if cand is not None else (None, None)
            why0 = cand.note if cand is not None else "no structural gain"
        elif route is CandidateRoute.KALMAN:
            scaled = scaled or _scaled_pair(sys, rep, rate)
            P, L = kalman_candidate(scaled, rate)
            why0 = "no stabilising Kalman gain of the scaled pair"
        elif route is CandidateRoute.ROBUST:
            if robust_pair is None:
                scaled = scaled or _scaled_pair(sys, rep, rate)
                cert = robust_certificate(shifted_matrix(sys.A, rate, sys.discrete), sys.C,
                                          dt=sys.dt, pair=scaled)
                robust_pair = bounded_real_candidate(cert, rate, sys.discrete)
            P, L = robust_pair
            why0 = "" if shown else "no bounded-real certificate gave a candidate"
        else:
            P, L, raw_status, status = lmi_candidate(rep, rate, lmi_settings)
            why0 = status
        here = Route(step, route)
        if P is None or L is None:
            attempts.append(Attempt(here, why0))
            continue
        chk, why, got = verify_best(sys, P, L, rate, mode,
                                    push=not (shown and route is CandidateRoute.ROBUST))
        ok = chk is not None and chk.ok
        if ok and found is not None:  # the structural pair beside the bounded-real gain
            faster = got < certified if sys.discrete else got > certified
            attempts.append(Attempt(here, "verified" + (
                ", kept as the alternative (a higher certified rate)" if faster else
                ", not kept (no higher certified rate than the bounded-real gain)")))
            if faster:
                alternative = AlternativePair(str(route), frozen(P), frozen(L), got)
            continue
        msg = "verified" if ok else why
        attempts.append(Attempt(here, f"{why0}, {msg}" if route is CandidateRoute.LMI and not shown
                                else msg))
        if ok and chk is not None:
            found, certified = VerifiedPair(P, L, chk, route), got
            if not shown:
                break
    return FoundPair(found, certified, raw_status, tuple(attempts), alternative)


NO_HEADROOM = "no headroom above the requested rate"
"""Why the structural route builds no candidate: the unobservable part decays no faster
than the requested rate (``decay_headroom``), so no gain can."""


def _scaled_pair(sys: LinearSystem, rep: ObservabilityReport, rate: float) -> ScaledPair:
    """The scaled pair of the shifted data; at the plain rate the structure step's balancing
    of ``(A, C)`` is that of the shifted pair."""
    plain = rate == (1.0 if sys.discrete else 0.0)
    return scaled_pair(shifted_matrix(sys.A, rate, sys.discrete), sys.C, discrete=sys.discrete,
                       balancing=rep.balancing if plain else None)
