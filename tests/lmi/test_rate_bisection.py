"""Tests of obscert.lmi.rate_bisection: the decay-rate bisection against planted supremums."""

from __future__ import annotations

import numpy as np
import pytest

from obscert.errors import ModelError
from obscert.lmi.observer_problem import ObserverProblem, decay_parts
from obscert.lmi.rate_bisection import max_rate_lmi
from obscert.testing.planted import planted_system


def test_max_rate_matches_the_unobservable_bound():
    rng = np.random.default_rng(24)
    ps = planted_system(6, [-0.7, -1.3], p=1, rng=rng)  # supremum a* = 0.7 (Kalman 1963)
    assert ps.rank == 4
    A, C = np.asarray(ps.system.A), np.asarray(ps.system.C)
    problem = ObserverProblem([(A, C)], decay_parts(False))
    search = max_rate_lmi(problem, lower=0.0, upper=0.7, tol=1e-3)
    assert search.best is not None and 0.7 - 2e-3 < search.best.t < 0.7
    eigs = np.linalg.eigvals(A - search.best.L @ C)
    assert np.max(eigs.real) < -search.best.t
    accepted = [s.t for s in search.steps if s.accepted]
    rejected = [s.t for s in search.steps if not s.accepted]
    assert not rejected or max(accepted) < min(rejected)  # monotone bisection


def test_max_rate_discrete():
    ps = planted_system(4, [0.6], dt=0.1, rng=np.random.default_rng(25))
    A, C = np.asarray(ps.system.A), np.asarray(ps.system.C)
    problem = ObserverProblem([(A, C)], decay_parts(True))
    t_sup = 1.0 - 0.6  # rho* = 0.6, the planted unobservable eigenvalue
    search = max_rate_lmi(problem, lower=0.0, upper=t_sup, tol=1e-4)
    assert search.best is not None and t_sup - 2e-4 < search.best.t < t_sup
    assert np.max(np.abs(np.linalg.eigvals(A - search.best.L @ C))) < 1.0 - search.best.t


def test_max_rate_input_checks():
    rng = np.random.default_rng(26)
    ps = planted_system(2, [], p=1, rng=rng)  # a generic (hence observable) pair
    assert ps.rank == 2
    problem = ObserverProblem([(np.asarray(ps.system.A), np.asarray(ps.system.C))], decay_parts(False))
    with pytest.raises(ModelError, match="lower < upper"):
        max_rate_lmi(problem, lower=1.0, upper=1.0, tol=1e-3)
    with pytest.raises(ModelError, match="tolerance"):
        max_rate_lmi(problem, lower=0.0, upper=1.0, tol=0.0)
