"""The H-infinity Riccati solutions behind the robust certificate: the discrete-time one from
the Cayley transform of the symplectic pencil agrees with the pencil's own solution (QZ), at
every gamma, feasible or not."""

from __future__ import annotations

import numpy as np
import pytest

from obscert.certify import riccati
from obscert.certify.balanced_pair import scaled_pair
from obscert.certify.riccati import hinf_riccati
from obscert.testing.planted import planted_system


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_discrete_riccati_by_cayley_agrees_with_the_pencil(seed, monkeypatch):
    rng = np.random.default_rng(seed)
    n = 30
    sys = planted_system(n, rng.uniform(-0.9, 0.9, 3), p=3, dt=0.1, rng=rng, spread=100.0).system
    pair = scaled_pair(sys.A, sys.C, discrete=True)
    A, C = np.asarray(pair.A), np.asarray(pair.C)
    feasible = 0
    for gamma in np.geomspace(1.5, 3000.0, 12):
        by_cayley = hinf_riccati(A, C, float(gamma), discrete=True)
        with monkeypatch.context() as m:
            m.setattr(riccati, "CAYLEY_RCOND", 2.0)  # no transform passes: the pencil (QZ)
            by_pencil = hinf_riccati(A, C, float(gamma), discrete=True)
        assert (by_cayley is None) == (by_pencil is None)
        if by_cayley is not None and by_pencil is not None:
            feasible += 1
            X, L = by_cayley
            X0, L0 = by_pencil
            assert np.linalg.norm(X - X0) <= 1e-10 * np.linalg.norm(X0)
            assert np.linalg.norm(L - L0) <= 1e-10 * np.linalg.norm(L0)
            # the stabilising solution: 0 < X < gamma^2 I and a stable observer
            w = np.linalg.eigvalsh(X)
            assert 0 < w[0] and w[-1] < gamma * gamma
            assert np.max(np.abs(np.linalg.eigvals(A - L @ C))) < 1.0
    assert 0 < feasible < 12  # both sides of gamma* were tried
