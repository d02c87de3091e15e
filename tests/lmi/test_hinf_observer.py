"""Tests of obscert.lmi.hinf_observer: the H-infinity observer LMI (bounded-real lemma).

Every gamma is confirmed without the solver: the Hamiltonian test of
:func:`obscert.filters.hinf.verify_gamma` passes at ``gamma (1 + 1e-6)`` and fails at
``gamma (1 - 1e-3)`` for the returned gain, and a dense frequency sweep stays below it.
Global optimality (continuous time) is checked against the H-infinity filtering Riccati
equation of K.M. Nagpal, P.P. Khargonekar, "Filtering and smoothing in an H-infinity
setting", IEEE TAC 36(2), 1991: with ``x' = A x + G w``, ``y = C x + V v``,
``R = V V'``, a filter with ``||T_zd|| < gamma`` exists iff

    A Y + Y A' + Y (E'E / gamma^2 - C' R^-1 C) Y + G G' = 0

has a stabilising solution ``Y >= 0`` (its central filter is an observer, so the
observer optimum is the filter optimum).  Scalar known answers are derived in the tests.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import minimize_scalar

from obscert.errors import ModelError
from obscert.filters.h2_norm import error_system
from obscert.filters.hinf import hinf_lower_bound_sweep, verify_gamma
from obscert.lmi import ClarabelSettings
from obscert.lmi.hinf_observer import HinfResult, hinf_observer_lmi
from obscert.testing.planted import planted_system


def filter_riccati_solvable(A, C, G, V, E, gamma):
    """Stabilising ``Y >= 0`` of the H-infinity filtering Riccati equation exists."""
    n = A.shape[0]
    M = E.T @ E / gamma**2 - C.T @ np.linalg.solve(V @ V.T, C)
    H = np.block([[A.T, M], [-G @ G.T, -A]])
    if np.min(np.abs(np.linalg.eigvals(H).real)) <= 1e-9 * np.linalg.norm(H, 2):
        return False                                   # imaginary-axis eigenvalues
    _, Z, sdim = sla.schur(H, sort="lhp")
    U1, U2 = Z[:n, :n], Z[n:, :n]
    if sdim != n or np.linalg.cond(U1) > 1e12:
        return False
    Y = U2 @ np.linalg.inv(U1)
    Y = 0.5 * (Y + Y.T)
    return bool(np.linalg.eigvalsh(Y)[0] >= -1e-9 * np.linalg.norm(Y, 2))


def check_gamma(A, C, Bw, Dw, E, res: HinfResult, dt=None):
    assert res.ok, res.reason
    F, B, Cz, Dz = error_system(A, C, res.L, Bw, Dw, E)
    assert verify_gamma(F, B, Cz, Dz, res.gamma * (1 + 1e-6), dt)
    assert not verify_gamma(F, B, Cz, Dz, res.gamma * (1 - 1e-3), dt)
    assert hinf_lower_bound_sweep(F, B, Cz, Dz, dt).value <= res.gamma
    # the LMI optimum is a lower bound of every achievable norm; the gain found at the
    # backed-off level cannot exceed that level (both up to the solver's accuracy)
    assert res.lmi_gamma * (1 - 1e-6) <= res.gamma <= res.level * (1 + 1e-6)
    assert res.level <= res.lmi_gamma * (1 + 1e-4) * (1 + 1e-12)
    check_lmi(F, B, Cz, res.P, res.level * (1 + 1e-6), dt is not None)


def check_lmi(F, B, E, P, gamma, discrete):
    """The bounded-real LMI holds for the returned P in the original coordinates."""
    n, m, q = F.shape[0], B.shape[1], E.shape[0]
    if discrete:
        M = np.block([[P, np.zeros((n, m)), F.T @ P, E.T],
                      [np.zeros((m, n)), gamma * np.eye(m), B.T @ P, np.zeros((m, q))],
                      [P @ F, P @ B, P, np.zeros((n, q))],
                      [E, np.zeros((q, m)), np.zeros((q, n)), gamma * np.eye(q)]])
    else:
        M = -np.block([[F.T @ P + P @ F, P @ B, E.T],
                       [B.T @ P, -gamma * np.eye(m), np.zeros((m, q))],
                       [E, np.zeros((q, m)), -gamma * np.eye(q)]])
    M = 0.5 * (M + M.T)
    assert np.linalg.eigvalsh(M)[0] >= -1e-7 * np.linalg.norm(M, 2)
    assert np.linalg.eigvalsh(0.5 * (P + P.T))[0] > 0


def regular_ct_case(seed, n, full_E):
    """Stable, ill-scaled (factor 100) data with a finite optimum.

    The measurement noise (``V`` of size 5..10) dominates the process noise, so trusting
    the measurements completely (``||L|| -> inf``, error ``~ V v``) is worse than a finite
    gain: the infimum is attained.  With ``V ~ 1..3`` about one case in ten is singular.
    """
    rng = np.random.default_rng(seed)
    p, g = max(1, n // 4), n // 2
    A = rng.standard_normal((n, n)) / math.sqrt(n)
    A -= (np.max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
    s = 10.0 ** rng.uniform(0, 2, n)
    A = A * s[None, :] / s[:, None]
    C = rng.standard_normal((p, n)) * s[None, :]
    G = rng.standard_normal((n, g)) / s[:, None]
    V = np.diag(rng.uniform(5.0, 10.0, p))
    E = np.eye(n) if full_E else rng.standard_normal((2, n)) * s[None, :]
    Bw = np.hstack([G, np.zeros((n, p))])
    Dw = np.hstack([np.zeros((p, g)), V])
    return A, C, G, V, Bw, Dw, E


@pytest.mark.parametrize("n", [4, 8, 16])
@pytest.mark.parametrize("full_E", [True, False])
def test_continuous_optimum_confirmed(n, full_E):
    A, C, G, V, Bw, Dw, E = regular_ct_case(n + 100 * full_E, n, full_E)
    res = hinf_observer_lmi(A, C, Bw, Dw, E)
    check_gamma(A, C, Bw, Dw, E, res)
    assert res.regularized is (not full_E)
    assert "singular" not in res.note
    # global optimality: no filter at all reaches gamma (1 - 1e-3); one reaches 1 + 1e-3
    assert not filter_riccati_solvable(A, C, G, V, E, res.gamma * (1 - 1e-3))
    assert filter_riccati_solvable(A, C, G, V, E, res.gamma * (1 + 1e-3))


@pytest.mark.slow
@pytest.mark.parametrize("n", [4, 8, 16])
@pytest.mark.parametrize("full_E", [True, False])
def test_discrete_planted(n, full_E):
    rng = np.random.default_rng(300 + n + full_E)
    ps = planted_system(n, [0.6], dt=0.1, rng=rng, spread=1e2)
    A, C = ps.system.A, ps.system.C
    p, g = C.shape[0], n // 2
    Bw = np.hstack([rng.standard_normal((n, g)), np.zeros((n, p))])
    Dw = np.hstack([np.zeros((p, g)), np.diag(rng.uniform(0.2, 1.0, p))])
    E = np.eye(n) if full_E else rng.standard_normal((2, n))
    res = hinf_observer_lmi(A, C, Bw, Dw, E, discrete=True)
    check_gamma(A, C, Bw, Dw, E, res, dt=0.1)
    # the unobservable eigenvalue 0.6 is an eigenvalue of every A - L C
    eig = np.linalg.eigvals(A - res.L @ C)
    assert np.min(np.abs(eig - 0.6)) < 1e-6


def test_scalar_continuous_known_answer():
    # e' = -(l - a) e + g w - l r v, peak at w = 0: gamma(l)^2 = (g^2 + l^2 r^2) / (l - a)^2,
    # minimal at l* = -g^2 / (a r^2) for a < 0; a = -1, g = r = 1: l* = 1, gamma = 1/sqrt(2)
    res = hinf_observer_lmi([[-1.0]], [[1.0]], [[1.0, 0.0]], [[0.0, 1.0]], [[1.0]],
                            backoff=0.0)
    assert res.gamma == pytest.approx(1 / math.sqrt(2), rel=1e-6)
    assert res.L[0, 0] == pytest.approx(1.0, rel=1e-3)
    assert res.level == res.lmi_gamma and "minimisation" in res.note


def test_scalar_discrete_known_answer():
    # e[k+1] = c e + w - l v with c = a - l: gamma(l) = sqrt(1 + l^2) / (1 - |c|)
    a = 0.5
    best = minimize_scalar(lambda l_: math.hypot(1.0, l_) / (1 - abs(a - l_)),
                           bounds=(a - 1 + 1e-9, a + 1 - 1e-9), method="bounded",
                           options={"xatol": 1e-12})
    res = hinf_observer_lmi([[a]], [[1.0]], [[1.0, 0.0]], [[0.0, 1.0]], [[1.0]],
                            discrete=True)
    assert res.lmi_gamma == pytest.approx(best.fun, rel=1e-6)
    assert res.gamma == pytest.approx(best.fun, rel=2e-4)


def test_singular_optimum_is_flagged():
    # a = 1 (unstable, measured): gamma(l)^2 = (1 + l^2) / (l - 1)^2 decreases to the
    # infimum 1 as l -> inf, which no finite gain attains
    res = hinf_observer_lmi([[1.0]], [[1.0]], [[1.0, 0.0]], [[0.0, 1.0]], [[1.0]])
    assert res.ok
    assert 1.0 < res.gamma < 1.0 + 1e-2
    assert res.gamma == pytest.approx(math.hypot(1.0, res.L[0, 0]) / (res.L[0, 0] - 1.0),
                                      rel=1e-9)
    assert res.lmi_gamma == pytest.approx(1.0, rel=1e-4)
    assert "singular" in res.note


def test_not_detectable_is_a_result():
    rng = np.random.default_rng(8)
    ps = planted_system(4, [0.5], rng=rng)
    A, C = ps.system.A, ps.system.C
    res = hinf_observer_lmi(A, C, np.hstack([np.eye(4), np.zeros((4, 1))]),
                            np.hstack([np.zeros((1, 4)), np.eye(1)]), np.eye(4))
    assert not res.ok and res.reason
    assert res.gamma == math.inf


def test_iteration_limit_is_a_result():
    A, C, G, V, Bw, Dw, E = regular_ct_case(1, 6, True)
    best = hinf_observer_lmi(A, C, Bw, Dw, E)
    res = hinf_observer_lmi(A, C, Bw, Dw, E, settings=ClarabelSettings(max_iter=1))
    assert res.first_outcome.status.name == "ITERATION_LIMIT"
    # the stopped minimisation leaves a level far above the optimum; the gain found
    # below that level still stabilises, and gamma is the true norm of that gain
    assert res.ok and res.lmi_gamma > 1.5 * best.gamma
    F, B, Cz, Dz = error_system(A, C, res.L, Bw, Dw, E)
    assert verify_gamma(F, B, Cz, Dz, res.gamma * (1 + 1e-6))
    assert not verify_gamma(F, B, Cz, Dz, res.gamma * (1 - 1e-3))
    assert res.gamma >= best.gamma * (1 - 1e-6)


def test_result_is_frozen():
    res = hinf_observer_lmi([[-1.0]], [[1.0]], [[1.0, 0.0]], [[0.0, 1.0]], [[1.0]])
    assert res.L.flags.writeable is False and res.P.flags.writeable is False
    with pytest.raises(AttributeError):
        res.gamma = 0.0  # type: ignore[misc]


@pytest.mark.parametrize("kwargs, match", [
    (dict(A=np.ones((1, 2))), "A"),
    (dict(B_w=np.ones((2, 1))), "B_w"),
    (dict(D_w=np.ones((2, 2))), "D_w"),
    (dict(E=np.ones((1, 3))), "E"),
    (dict(backoff=-1.0), "backoff"),
    (dict(backoff=0.5), "backoff"),
])
def test_bad_input_raises(kwargs, match):
    args = dict(A=[[-1.0]], C=[[1.0]], B_w=[[1.0, 0.0]], D_w=[[0.0, 1.0]], E=[[1.0]])
    backoff = kwargs.pop("backoff", 1e-4)
    args.update(kwargs)
    with pytest.raises(ModelError, match=match):
        hinf_observer_lmi(args["A"], args["C"], args["B_w"], args["D_w"], args["E"],
                          backoff=backoff)
