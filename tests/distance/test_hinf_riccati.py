"""Tests of obscert.distance.hinf_riccati: the Riccati equations behind the candidates.

No H-infinity Riccati solution below the distance bound, one above the located gamma; the
discrete solve by the Cayley transform agrees with the pencil; bad input raises.
"""

from __future__ import annotations

import numpy as np
import pytest

from obscert.distance import hinf_riccati as riccati
from obscert.distance.gamma_iteration import robust_certificate
from obscert.distance.hinf_riccati import hinf_riccati
from obscert.distance.pair import scaled_pair
from obscert.errors import ModelError
from obscert.testing import planted_system

__all__ = []


def test_gamma_below_the_distance_bound_has_no_riccati_solution():
    """r(L) <= d for every gain, so gamma < 1/d cannot be feasible."""
    rng = np.random.default_rng(11)
    sys = planted_system(10, [-0.3, -0.6], p=2, spread=1e4, rng=rng).system
    cert = robust_certificate(sys.A, sys.C)
    A, C = np.asarray(cert.pair.A), np.asarray(cert.pair.C)
    d = np.min([np.linalg.svd(np.vstack([A - 1j * w * np.eye(A.shape[0]), C]),
                              compute_uv=False)[-1] for w in np.linspace(0, 3, 301)])
    assert hinf_riccati(A, C, 0.9 / d, discrete=False) is None
    assert hinf_riccati(A, C, 2.0 * cert.gamma, discrete=False) is not None


def test_a_bad_gamma_is_named():
    with pytest.raises(ModelError, match="gamma"):
        hinf_riccati(np.eye(2), np.ones((1, 2)), 0.0, discrete=False)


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
