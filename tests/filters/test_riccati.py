"""Tests of obscert.filters.riccati: steady-state Kalman filters (CARE / DARE)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import scipy.linalg as sla

from obscert.arrays import matrix_from_json
from obscert.errors import ModelError
from obscert.filters.riccati import (
    RICCATI_RTOL,
    KalmanFilter,
    compare_kalman_methods,
    kalman_filter,
)
from obscert.system import LinearSystem


# ----------------------------------------------------------------------------- helpers
def random_problem(seed: int, n: int, *, discrete: bool, correlated: bool, p: int = 2,
                   g: int = 3):
    """A generic (hence detectable and stabilisable) random system with valid noise.

    The joint covariance ``[[Q, N], [N', R]] = H H'`` is positive definite by construction.
    Discrete systems are scaled to spectral radius 1.2 and continuous ones shifted to have
    unstable modes, so the filter must stabilise something.
    """
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    if discrete:
        A *= 1.2 / np.max(np.abs(np.linalg.eigvals(A)))
    else:
        A += 0.5 * np.eye(n)
    C = rng.normal(size=(p, n))
    G = rng.normal(size=(n, g))
    H = rng.normal(size=(g + p, g + p))
    J = H @ H.T
    Q, N, R = J[:g, :g], J[:g, g:], J[g:, g:]
    sys = LinearSystem(A, C, dt=0.1 if discrete else None)
    return sys, Q, R, G, (N if correlated else None)


def rel(a, b) -> float:
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(np.linalg.norm(b), 1e-300))


def care_residual(A, C, G, Q, R, N, X) -> float:
    K = X @ C.T + (0 if N is None else G @ N)
    terms = [A @ X, X @ A.T, -K @ np.linalg.inv(R) @ K.T, G @ Q @ G.T]
    return float(np.linalg.norm(sum(terms)) / sum(np.linalg.norm(t) for t in terms))


def dare_residual(A, C, G, Q, R, N, X) -> float:
    K = A @ X @ C.T + (0 if N is None else G @ N)
    terms = [A @ X @ A.T, -X, -K @ np.linalg.inv(C @ X @ C.T + R) @ K.T, G @ Q @ G.T]
    return float(np.linalg.norm(sum(terms)) / sum(np.linalg.norm(t) for t in terms))


def error_noise(G, Q, R, N, L):
    """Covariance of ``G w - L v`` (the noise driving the estimation error)."""
    N_ = np.zeros((Q.shape[0], R.shape[0])) if N is None else N
    M = np.hstack([G, -L])
    return M @ np.block([[Q, N_], [N_.T, R]]) @ M.T


CASES = [(seed, n) for seed, n in ((0, 2), (1, 4), (2, 6), (3, 8), (4, 5))]


# ----------------------------------------------------------------------------- residuals
@pytest.mark.parametrize("correlated", [False, True])
@pytest.mark.parametrize("seed,n", CASES)
def test_care_random_solution_verifies(seed, n, correlated):
    sys, Q, R, G, N = random_problem(seed, n, discrete=False, correlated=correlated)
    kf = kalman_filter(sys, Q, R, G, N)
    assert kf.ok and kf.stable and kf.reason == ""
    assert care_residual(sys.A, sys.C, G, Q, R, N, kf.X) < 1e-12
    assert kf.residual < 1e-12
    assert np.min(np.linalg.eigvalsh(kf.X)) > 0  # generic noise reaches every mode
    eigs = np.linalg.eigvals(sys.A - kf.L @ sys.C)
    assert np.max(eigs.real) < 0
    assert kf.stability_margin == pytest.approx(-np.max(eigs.real), rel=1e-9)
    assert kf.stability_margin > kf.required_margin > 0
    L_formula = (kf.X @ sys.C.T + (0 if N is None else G @ N)) @ np.linalg.inv(R)
    assert rel(kf.L, L_formula) < 1e-12
    assert kf.filter_gain is None and kf.posterior_covariance is None and kf.dt is None


@pytest.mark.parametrize("correlated", [False, True])
@pytest.mark.parametrize("seed,n", CASES)
def test_dare_random_solution_verifies(seed, n, correlated):
    sys, Q, R, G, N = random_problem(seed, n, discrete=True, correlated=correlated)
    kf = kalman_filter(sys, Q, R, G, N)
    assert kf.ok and kf.stable and kf.dt == sys.dt
    assert dare_residual(sys.A, sys.C, G, Q, R, N, kf.X) < 1e-12
    assert kf.residual < 1e-12
    rho = np.max(np.abs(np.linalg.eigvals(sys.A - kf.predictor_gain @ sys.C)))
    assert rho < 1
    assert kf.stability_margin == pytest.approx(1 - rho, rel=1e-9)
    assert kf.predictor_gain is kf.L and kf.prior_covariance is kf.X


@pytest.mark.parametrize("discrete", [False, True])
@pytest.mark.parametrize("correlated", [False, True])
@pytest.mark.parametrize("seed", [10, 11, 12])
def test_scipy_and_control_agree(seed, discrete, correlated):
    sys, Q, R, G, N = random_problem(seed, 5, discrete=discrete, correlated=correlated)
    cmp = compare_kalman_methods(sys, Q, R, G, N)
    assert cmp.scipy.method == "scipy" and cmp.control.method == "control"
    assert cmp.control.ok
    assert cmp.max_difference < 1e-9
    assert cmp.gain_difference == pytest.approx(rel(cmp.control.L, cmp.scipy.L), abs=1e-15)
    if discrete:
        assert cmp.filter_gain_difference < 1e-9
    else:
        assert cmp.filter_gain_difference == 0.0


# ----------------------------------------------------------------------------- meaning of X
@pytest.mark.parametrize("correlated", [False, True])
def test_continuous_covariance_is_the_error_covariance(correlated):
    """X solves the CARE and is the steady-state covariance of e = x - x_hat, i.e. of
    de/dt = (A - L C) e + G w - L v: (A - L C) X + X (A - L C)' + Cov(G w - L v) = 0."""
    sys, Q, R, G, N = random_problem(20, 6, discrete=False, correlated=correlated)
    kf = kalman_filter(sys, Q, R, G, N)
    F = sys.A - kf.L @ sys.C
    X_lyap = sla.solve_continuous_lyapunov(F, -error_noise(G, Q, R, N, kf.L))
    assert rel(kf.X, X_lyap) < 1e-10
    assert care_residual(sys.A, sys.C, G, Q, R, N, kf.X) < 1e-12


@pytest.mark.parametrize("discrete", [False, True])
def test_kalman_gain_is_optimal(discrete):
    """Any other stabilising gain gives a larger steady-state error covariance trace."""
    sys, Q, R, G, N = random_problem(21, 5, discrete=discrete, correlated=True)
    kf = kalman_filter(sys, Q, R, G, N)
    rng = np.random.default_rng(5)

    def cost(L):
        F = sys.A - L @ sys.C
        W = error_noise(G, Q, R, N, L)
        if discrete:
            return np.trace(sla.solve_discrete_lyapunov(F, W))
        return np.trace(sla.solve_continuous_lyapunov(F, -W))

    best = cost(kf.L)
    assert best == pytest.approx(np.trace(kf.X), rel=1e-9)
    for _ in range(5):
        D = rng.normal(size=kf.L.shape)
        D *= 1e-3 * np.linalg.norm(kf.L) / np.linalg.norm(D)
        assert cost(kf.L + D) > best


@pytest.mark.parametrize("seed", [30, 31, 32])
def test_discrete_predictor_and_filter_gains(seed):
    sys, Q, R, G, _ = random_problem(seed, 5, discrete=True, correlated=False)
    kf = kalman_filter(sys, Q, R, G)
    A, C, P, M = sys.A, sys.C, kf.prior_covariance, kf.filter_gain
    S = C @ P @ C.T + R
    assert rel(kf.predictor_gain, A @ M) < 1e-12  # L_p = A M when N = 0
    assert rel(M, P @ C.T @ np.linalg.inv(S)) < 1e-12
    eye = np.eye(sys.n)
    assert rel(kf.posterior_covariance, (eye - M @ C) @ P) < 1e-12
    # Joseph form gives the same a-posteriori covariance for the optimal gain
    joseph = (eye - M @ C) @ P @ (eye - M @ C).T + M @ R @ M.T
    assert rel(kf.posterior_covariance, joseph) < 1e-10
    # the time update closes the loop: P = A P_post A' + G Q G'
    assert rel(P, A @ kf.posterior_covariance @ A.T + G @ Q @ G.T) < 1e-10
    # P is the error covariance of the one-step predictor with gain L_p
    F = A - kf.predictor_gain @ C
    assert rel(P, sla.solve_discrete_lyapunov(F, error_noise(G, Q, R, None, kf.L))) < 1e-10


def test_discrete_gains_with_cross_term():
    sys, Q, R, G, N = random_problem(33, 4, discrete=True, correlated=True)
    kf = kalman_filter(sys, Q, R, G, N)
    S = sys.C @ kf.X @ sys.C.T + R
    assert rel(kf.L, sys.A @ kf.filter_gain + G @ N @ np.linalg.inv(S)) < 1e-12
    F = sys.A - kf.L @ sys.C
    assert rel(kf.X, sla.solve_discrete_lyapunov(F, error_noise(G, Q, R, N, kf.L))) < 1e-10


@pytest.mark.parametrize("discrete", [False, True])
@pytest.mark.parametrize("method", ["scipy", "control"])
def test_cross_term_matches_decorrelated_system(discrete, method):
    """w = N R^-1 v + w_bar turns the problem into (A - G N R^-1 C, Q - N R^-1 N') with
    uncorrelated noises (Anderson & Moore, Optimal Filtering, ch. 5): same X, and
    L = L_bar + G N R^-1."""
    sys, Q, R, G, N = random_problem(40, 5, discrete=discrete, correlated=True)
    kf = kalman_filter(sys, Q, R, G, N, method=method)
    K = G @ N @ np.linalg.inv(R)
    sys_bar = sys.replace(A=sys.A - K @ sys.C)
    Q_bar = Q - N @ np.linalg.inv(R) @ N.T
    ref = kalman_filter(sys_bar, 0.5 * (Q_bar + Q_bar.T), R, G, method="scipy")
    assert rel(kf.X, ref.X) < 1e-10
    assert rel(kf.L, ref.L + K) < 1e-10
    assert rel(np.sort_complex(kf.closed_loop_eigenvalues),
               np.sort_complex(ref.closed_loop_eigenvalues)) < 1e-9


def test_scalar_known_answers():
    """Scalar closed forms.  CARE 2 a X - X^2 / r + q = 0 gives X = r (a + sqrt(a^2 + q/r));
    DARE X = a^2 X r / (X + r) + q gives X^2 + (r (1 - a^2) - q) X - q r = 0."""
    a, q, r = 0.7, 2.0, 0.5
    kf = kalman_filter(LinearSystem([[a]], [[1.0]]), [[q]], [[r]])
    assert kf.X[0, 0] == pytest.approx(r * (a + np.sqrt(a * a + q / r)), rel=1e-13)
    assert kf.closed_loop_eigenvalues[0].real == pytest.approx(-np.sqrt(a * a + q / r), rel=1e-12)
    b = r * (1 - a * a) - q
    kf = kalman_filter(LinearSystem([[a]], [[1.0]], dt=1.0), [[q]], [[r]])
    assert kf.X[0, 0] == pytest.approx((-b + np.sqrt(b * b + 4 * q * r)) / 2, rel=1e-13)


def test_ill_scaled_system_verifies():
    """A diagonal similarity spanning 1e-6..1e5 (INS-like spread) must not break the solve."""
    sys, Q, R, G, N = random_problem(50, 8, discrete=False, correlated=False)
    d = 10.0 ** np.linspace(-6, 5, sys.n)
    A = sys.A * d[:, None] / d[None, :]
    C = sys.C / d[None, :]
    Gs = G * d[:, None]
    kf = kalman_filter(LinearSystem(A, C), Q, R, Gs)
    ref = kalman_filter(sys, Q, R, G)
    assert kf.ok and kf.residual <= RICCATI_RTOL
    assert rel(kf.X, d[:, None] * ref.X * d[None, :]) < 1e-6
    assert rel(np.sort_complex(kf.closed_loop_eigenvalues),
               np.sort_complex(ref.closed_loop_eigenvalues)) < 1e-6


def test_default_noise_input():
    sys, Q, R, G, _ = random_problem(60, 4, discrete=False, correlated=False)
    with_b = sys.replace(B=G)
    assert rel(kalman_filter(with_b, Q, R).X, kalman_filter(sys, Q, R, G).X) < 1e-14
    Qn = np.eye(sys.n)
    assert rel(kalman_filter(sys, Qn, R).X, kalman_filter(sys, Qn, R, np.eye(sys.n)).X) < 1e-14


def test_result_is_frozen_and_serialisable():
    sys, Q, R, G, N = random_problem(61, 3, discrete=True, correlated=True)
    kf = kalman_filter(sys, Q, R, G, N)
    assert isinstance(kf, KalmanFilter)
    for arr in (kf.L, kf.X, kf.filter_gain, kf.posterior_covariance, kf.closed_loop_eigenvalues):
        assert not arr.flags.writeable
    with pytest.raises(dataclasses.FrozenInstanceError):
        kf.method = "other"  # type: ignore[misc]
    data = json.loads(json.dumps(kf.to_dict()))
    assert np.array_equal(matrix_from_json(data["L"]), kf.L)
    assert np.array_equal(matrix_from_json(data["filter_gain"]), kf.filter_gain)
    assert float.fromhex(data["dt"]) == sys.dt and data["reason"] == ""


# ----------------------------------------------------------------------------- never trust
def _scalar():
    return LinearSystem([[1.0]], [[1.0]]), [[1.0]], [[1.0]]


def test_non_stabilising_solution_is_rejected(monkeypatch, raises_riccati):
    """2 X - X^2 + 1 = 0 has roots 1 +- sqrt(2); a solver returning 1 - sqrt(2) (the
    anti-stabilising root, residual zero) must be caught."""
    sys, Q, R = _scalar()
    monkeypatch.setattr(sla, "solve_continuous_are",
                        lambda *a, **k: np.array([[1.0 - np.sqrt(2.0)]]))
    err = raises_riccati("not_verified", sys, Q, R)
    assert "not stable with margin" in str(err) and "not positive semidefinite" in str(err)
    kf = kalman_filter(sys, Q, R, throw=False)
    assert not kf.ok and not kf.stable and kf.stability_margin < 0
    assert kf.residual < 1e-15 and "not stable" in kf.reason


def test_inaccurate_solution_is_rejected(monkeypatch, raises_riccati):
    """Checked as the solver delivered it (no Newton steps), an inaccurate X fails."""
    sys, Q, R = _scalar()
    monkeypatch.setattr(sla, "solve_continuous_are",
                        lambda *a, **k: np.array([[1.0 + np.sqrt(2.0) + 1e-5]]))
    err = raises_riccati("not_verified", sys, Q, R, max_newton_steps=0)
    assert "relative Riccati residual" in str(err)
    kf = kalman_filter(sys, Q, R, throw=False, max_newton_steps=0)
    assert kf.stable and kf.residual > RICCATI_RTOL and not kf.ok
    assert kf.newton_steps == 0 and kf.solver_residual == kf.residual


@pytest.mark.parametrize("method", ["scipy", "control"])
def test_inaccurate_solution_is_refined_by_newton_steps(monkeypatch, method):
    """2 X - X^2 + 1 = 0: from X = 1 + sqrt(2) + 1e-5 (stabilising gain, residual about
    1e-5) Newton steps reach the root 1 + sqrt(2); the result says how many."""
    sys, Q, R = _scalar()
    if method == "scipy":
        monkeypatch.setattr(sla, "solve_continuous_are",
                            lambda *a, **k: np.array([[1.0 + np.sqrt(2.0) + 1e-5]]))
    else:
        import control

        monkeypatch.setattr(control, "lqe", lambda *a, **k: (
            np.array([[1.0 + np.sqrt(2.0) + 1e-5]]), np.array([[1.0 + np.sqrt(2.0) + 1e-5]]),
            None))
    kf = kalman_filter(sys, Q, R, method=method)
    assert kf.ok and kf.solver_residual > RICCATI_RTOL and kf.residual <= 1e-15
    assert 1 <= kf.newton_steps <= 5
    assert abs(kf.X[0, 0] - (1.0 + np.sqrt(2.0))) <= 4e-16 * (1.0 + np.sqrt(2.0))
    assert abs(kf.L[0, 0] - kf.X[0, 0]) == 0.0  # L = X C' R^-1 from the refined X
    assert json.loads(json.dumps(kf.to_dict()))["newton_steps"] == kf.newton_steps


def test_newton_steps_cannot_rescue_a_non_stabilising_solution(monkeypatch):
    sys, Q, R = _scalar()
    monkeypatch.setattr(sla, "solve_continuous_are",
                        lambda *a, **k: np.array([[1.0 - np.sqrt(2.0) - 1e-3]]))
    kf = kalman_filter(sys, Q, R, throw=False)
    assert not kf.ok and kf.newton_steps == 0
    assert "Newton refinement: 0 Newton step(s)" in kf.reason
    assert "does not make A - L C stable" in kf.reason


def test_accurate_solutions_are_not_refined():
    for seed, n in CASES:
        sys, Q, R, G, N = random_problem(seed, n, discrete=seed % 2 == 1, correlated=True)
        kf = kalman_filter(sys, Q, R, G, N)
        assert kf.newton_steps == 0 and kf.solver_residual == kf.residual <= 1e-12


@pytest.mark.parametrize("bad", [True, 1.5, -1])
def test_max_newton_steps_must_be_a_count(bad):
    sys, Q, R = _scalar()
    with pytest.raises(ModelError, match="max_newton_steps must be a non-negative integer"):
        kalman_filter(sys, Q, R, max_newton_steps=bad)


def test_asymmetric_solution_is_rejected(monkeypatch):
    sys = LinearSystem(-np.eye(2), np.eye(2))
    monkeypatch.setattr(sla, "solve_continuous_are", lambda *a, **k: np.array([[1.0, 0.1],
                                                                               [0.0, 1.0]]))
    kf = kalman_filter(sys, np.eye(2), np.eye(2), throw=False, max_newton_steps=0)
    assert "X is not symmetric" in kf.reason
    refined = kalman_filter(sys, np.eye(2), np.eye(2))  # from its symmetric part
    assert refined.ok and refined.newton_steps >= 1
    assert rel(refined.X, (np.sqrt(2.0) - 1.0) * np.eye(2)) < 1e-15


@pytest.mark.parametrize("value", [np.linalg.LinAlgError("boom"), None])
def test_solver_failure_with_existence_conditions_met(monkeypatch, value, raises_riccati):
    sys, Q, R = _scalar()

    def fake(*args, **kwargs):
        if value is None:
            return np.array([[np.nan]])
        raise value

    monkeypatch.setattr(sla, "solve_continuous_are", fake)
    err = raises_riccati("solver_failed", sys, Q, R)
    assert "existence conditions appear to hold" in str(err)


# ----------------------------------------------------------------------------- bad input
def _model_error(match, *args, **kwargs):
    with pytest.raises(ModelError, match=match):
        kalman_filter(*args, **kwargs)


def test_bad_shapes():
    sys = LinearSystem([[-1.0, 1.0], [0.0, -2.0]], [[1.0, 0.0]])
    _model_error(r"matrix Q must have shape \(2, 2\), found \(3, 3\)", sys, np.eye(3), [[1.0]])
    _model_error(r"matrix Q must have shape \(1, 1\)", sys, np.eye(2), [[1.0]], G=[[1.0], [0.0]])
    _model_error(r"matrix R must have shape \(1, 1\), found \(2, 2\)", sys, np.eye(2), np.eye(2))
    _model_error(r"matrix G must have shape \(2, \*\), found \(3, 1\)", sys, [[1.0]], [[1.0]],
                 G=np.ones((3, 1)))
    _model_error(r"matrix N must have shape \(2, 1\), found \(1, 2\)", sys, np.eye(2), [[1.0]],
                 N=[[0.1, 0.1]])
    _model_error(r"matrix R must be finite", sys, np.eye(2), [[np.nan]])
    _model_error(r"expects a LinearSystem", np.eye(2), np.eye(2), [[1.0]])
    _model_error(r"method must be 'scipy' or 'control'", sys, np.eye(2), [[1.0]], method="slycot")
