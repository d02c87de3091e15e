"""Kalman noise data and the existence test: no stabilising solution names its mode; bad noise is refused."""

from __future__ import annotations

import numpy as np
import pytest

from obscert.errors import ModelError
from obscert.filters.riccati import (
    kalman_filter,
)
from obscert.system import LinearSystem

# ----------------------------------------------------------------------------- no solution

@pytest.mark.parametrize("method", ["scipy", "control"])
def test_not_detectable_continuous(method, raises_riccati):
    sys = LinearSystem([[1.0, 0.0], [0.0, -1.0]], [[0.0, 1.0]])
    err = raises_riccati("not_detectable", sys, np.eye(2), [[1.0]], method=method)
    assert "(A, C) is not detectable" in str(err) and "1 (unstable)" in str(err)
    assert err.values == (1 + 0j,)


def test_not_detectable_on_the_boundary(raises_riccati):
    sys = LinearSystem([[0.0, 0.0], [0.0, -1.0]], [[0.0, 1.0]])
    err = raises_riccati("not_detectable", sys, np.eye(2), [[1.0]])
    assert "on the imaginary axis within the stability margin" in str(err)
    sys = LinearSystem([[1.0, 0.0], [0.0, 0.5]], [[0.0, 1.0]], dt=0.1)
    err = raises_riccati("not_detectable", sys, np.eye(2), [[1.0]])
    assert "on the unit circle" in str(err) and err.values == (1 + 0j,)


@pytest.mark.parametrize("method", ["scipy", "control"])
def test_noise_free_constant_bias_has_no_stabilising_solution(method, raises_riccati):
    """Random constant bias b (db/dt = 0) with no process noise on it: the solvers return
    X with a closed-loop eigenvalue at 0 without raising; the error must say so."""
    sys = LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[1.0, 0.0]])
    err = raises_riccati("unreachable_boundary_mode", sys, [[1.0]], [[1.0]],
                          G=[[1.0], [0.0]], method=method)
    assert "on the imaginary axis" in str(err)
    assert "no process noise" in str(err) and "solver outcome" in str(err)
    assert err.values == (0j,)
    sys_d = LinearSystem([[1.0, 0.1], [0.0, 1.0]], [[1.0, 0.0]], dt=0.1)
    err = raises_riccati("unreachable_boundary_mode", sys_d, [[1.0]], [[1.0]],
                          G=[[1.0], [0.0]], method=method)
    assert "unit circle" in str(err) and err.values == (1 + 0j,)


def test_undamped_oscillator_without_noise(raises_riccati):
    sys = LinearSystem([[0.0, 1.0], [-1.0, 0.0]], [[1.0, 0.0]])
    err = raises_riccati("unreachable_boundary_mode", sys, np.zeros((2, 2)), [[1.0]])
    assert sorted(err.values, key=lambda z: z.imag) == [-1j, 1j]


def test_unreachable_but_strictly_unstable_or_stable_modes_are_fine():
    """Existence needs only no unreachable mode *on* the boundary: with Q = 0 the filter
    mirrors the unstable pole (1 -> -1) and leaves the stable one (-2)."""
    sys = LinearSystem([[1.0, 0.0], [0.0, -2.0]], [[1.0, 1.0]])
    kf = kalman_filter(sys, np.zeros((2, 2)), [[1.0]])
    assert np.allclose(np.sort(kf.closed_loop_eigenvalues.real), [-2.0, -1.0], atol=1e-12)


# ----------------------------------------------------------------------------- bad input
def _model_error(match, *args, **kwargs):
    with pytest.raises(ModelError, match=match):
        kalman_filter(*args, **kwargs)


def test_bad_covariances():
    sys = LinearSystem([[-1.0, 1.0], [0.0, -2.0]], [[1.0, 0.0]])
    _model_error(r"matrix Q .* positive semidefinite; found eigenvalue -1", sys,
                 np.diag([1.0, -1.0]), [[1.0]])
    _model_error(r"matrix Q .* must be symmetric", sys, [[1.0, 0.5], [0.0, 1.0]], [[1.0]])
    _model_error(r"matrix R .* positive definite; its smallest eigenvalue is 0", sys,
                 np.eye(2), [[0.0]])
    sys2 = LinearSystem([[-1.0, 1.0], [0.0, -2.0]], np.eye(2))
    _model_error(r"matrix R .* positive definite", sys2, np.eye(2), [[1.0, 1.0], [1.0, 1.0]])
    _model_error(r"matrix R .* positive definite", sys2, np.eye(2), np.diag([1.0, -1e-3]))


def test_combined_noise_must_be_semidefinite():
    sys = LinearSystem([[-1.0, 1.0], [0.0, -2.0]], [[1.0, 0.0]])
    _model_error(r"combined noise covariance \[\[Q, N\], \[N', R\]\] must be positive "
                 r"semidefinite", sys, np.eye(2), [[1.0]], N=[[2.0], [0.0]])
    # the boundary case Q = N R^-1 N' (fully correlated noise) is allowed
    kf = kalman_filter(sys, [[1.0, 0.0], [0.0, 1.0]], [[1.0]], N=[[1.0], [0.0]])
    assert kf.ok
