"""Degree of observability: closed forms for the single channel, the Q path, bad input."""

from __future__ import annotations

import numpy as np
import pytest

import obscert as oc
from obscert.models import single_channel
from obscert.structure.degree import degree_of_observability

# velocity-position channel with the position measured: R(t) = R0 + V0 t, y = R + noise
VR = oc.LinearSystem([[0.0, 0.0], [1.0, 0.0]], [[0.0, 1.0]], state_names=["V", "R"])


def test_random_constant_closed_form():
    # x' = 0, y = x + v: P = (1/p0 + T/r)^-1, ratio = 1/sqrt(1 + p0 T / r)
    s = oc.LinearSystem([[0.0]], [[1.0]])
    T, r, p0 = 50.0, 0.5, 4.0
    d = degree_of_observability(lambda t: s, 0.0, T, P0=p0, R=r)
    assert d.ratio[0] == pytest.approx(1.0 / np.sqrt(1.0 + p0 * T / r), rel=1e-10)
    assert d.direction_ratios[0] == pytest.approx(d.ratio[0], rel=1e-10)


def test_velocity_position_channel_closed_form():
    # information int_0^T (t, 1)'(t, 1) dt / r = [[T^3/3, T^2/2], [T^2/2, T]] / r; with a
    # diffuse prior the inverse gives var V0 = 12 r / T^3, var R0 = 4 r / T, and
    # var R(T) = var(R0 + V0 T) = 4 r / T as well.
    T, r, p = 100.0, 0.5, 1e8
    d = degree_of_observability(lambda t: VR, 0.0, T, P0=[p, p], R=r)
    assert d.initial_ratio[0] == pytest.approx(np.sqrt(12 * r / T**3 / p), rel=1e-6)
    assert d.initial_ratio[1] == pytest.approx(np.sqrt(4 * r / T / p), rel=1e-6)
    assert d.posterior_std[1] == pytest.approx(np.sqrt(4 * r / T), rel=1e-6)
    assert d.posterior_std[0] == pytest.approx(np.sqrt(12 * r / T**3), rel=1e-6)
    # with a finite prior: exact 2x2 inverse of the information matrix
    P0 = np.diag([2.0, 3.0])
    J = np.linalg.inv(P0) + np.array([[T**3 / 3, T**2 / 2], [T**2 / 2, T]]) / r
    Px0 = np.linalg.inv(J)
    d = degree_of_observability(lambda t: VR, 0.0, T, P0=P0, R=r)
    assert np.allclose(d.initial_ratio, np.sqrt(np.diag(Px0) / np.diag(P0)), rtol=1e-9)
    F = np.array([[1.0, 0.0], [T, 1.0]])
    assert np.allclose(d.posterior_covariance, F @ Px0 @ F.T, rtol=1e-9)


def test_single_channel_three_states_closed_form():
    # seed eq. 12, position measured only: R(t) = R0 + V0 t + g alpha0 t^2 / 2
    g = 9.81
    sys = single_channel(g)
    sys = oc.LinearSystem(sys.A, [[0.0, 0.0, 1.0]], state_names=sys.state_names)
    T, r = 20.0, 0.1
    P0 = np.diag([1e-4, 1.0, 100.0])
    # int_0^T phi phi' dt, phi = (g t^2 / 2, t, 1): entries g^a T^k / k by hand
    J = np.array([[g * g * T**5 / 20, g * T**4 / 8, g * T**3 / 6],
                  [g * T**4 / 8, T**3 / 3, T**2 / 2],
                  [g * T**3 / 6, T**2 / 2, T]]) / r
    Px0 = np.linalg.inv(np.linalg.inv(P0) + J)
    d = degree_of_observability(lambda t: sys, 0.0, T, P0=P0, R=r)
    assert np.allclose(d.initial_ratio, np.sqrt(np.diag(Px0) / np.diag(P0)), rtol=1e-8)
    assert np.all((d.ratio > 0) & (d.ratio < 1))


def test_zero_process_noise_matches_information_form_and_q_increases_ratio():
    T, r = 30.0, 0.2
    P0 = np.diag([1.0, 4.0])
    info = degree_of_observability(lambda t: VR, 0.0, T, P0=P0, R=r)
    zero = degree_of_observability(lambda t: VR, 0.0, T, P0=P0, R=r, Q=0.0, G=[[1.0], [0.0]])
    assert np.allclose(zero.ratio, info.ratio, rtol=1e-9)
    assert np.allclose(zero.posterior_covariance, info.posterior_covariance, rtol=1e-8)
    noisy = degree_of_observability(lambda t: VR, 0.0, T, P0=P0, R=r, Q=0.01, G=[[1.0], [0.0]])
    assert noisy.posterior_std[0] > info.posterior_std[0]
    assert np.all(noisy.ratio <= 1.0 + 1e-12)


def test_riccati_steady_state_of_a_scalar_random_walk():
    # x' = w (density q), y = x + v (density r): P_inf = sqrt(q r)
    s = oc.LinearSystem([[0.0]], [[1.0]])
    q, r = 0.04, 0.25
    d = degree_of_observability(lambda t: s, 0.0, 200.0, P0=10.0, R=r, Q=q, G=[[1.0]], max_step=0.5)
    assert d.posterior_covariance[0, 0] == pytest.approx(np.sqrt(q * r), rel=2e-3)


def test_discrete_recursion_matches_kalman_filter():
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    sys = oc.LinearSystem(A, [[1.0, 0.0]], dt=1.0)
    P0, R, Q, G = np.eye(2), 0.5, 0.01, np.array([[0.0], [1.0]])
    d = degree_of_observability([sys] * 6, 0, 5, P0=P0, R=R, Q=Q, G=G)
    P = P0.copy()
    C = np.array([[1.0, 0.0]])
    for k in range(6):
        K = P @ C.T / (C @ P @ C.T + R)
        P = (np.eye(2) - K @ C) @ P
        if k < 5:
            P = A @ P @ A.T + Q * G @ G.T
    assert np.allclose(d.posterior_covariance, P, rtol=1e-10)
    assert d.times.tolist() == [0, 1, 2, 3, 4, 5]


def test_unobservable_state_keeps_ratio_one():
    s = oc.LinearSystem([[0.0, 0.0], [0.0, 0.0]], [[1.0, 0.0]])
    d = degree_of_observability(lambda t: s, 0.0, 10.0, P0=[1.0, 1.0], R=1.0)
    assert d.ratio[1] == pytest.approx(1.0, abs=1e-12) and d.ratio[0] < 0.5
    assert d.direction_ratios[-1] == pytest.approx(1.0, abs=1e-12)
    assert abs(d.directions[1, -1]) == pytest.approx(1.0, abs=1e-12)
    assert d.ratio_history.shape == (d.times.size, 2) and np.all(d.ratio_history[0] <= 1.0)
    assert "ratio" in d.table()


def test_bad_noise_inputs():
    with pytest.raises(oc.ModelError, match="P0 must be positive definite"):
        degree_of_observability(lambda t: VR, 0.0, 1.0, P0=[1.0, -1.0], R=1.0)
    with pytest.raises(oc.ModelError, match="R as a vector must have 1"):
        degree_of_observability(lambda t: VR, 0.0, 1.0, P0=1.0, R=[1.0, 2.0])
    with pytest.raises(oc.ModelError, match="G is given without Q"):
        degree_of_observability(lambda t: VR, 0.0, 1.0, P0=1.0, R=1.0, G=[[1.0], [0.0]])
    with pytest.raises(oc.ModelError, match="Q must be positive semidefinite"):
        degree_of_observability(lambda t: VR, 0.0, 1.0, P0=1.0, R=1.0, Q=-1.0, G=[[1.0], [0.0]])
    with pytest.raises(oc.ModelError, match="tf > t0"):
        degree_of_observability(lambda t: VR, 1.0, 0.0, P0=1.0, R=1.0)
