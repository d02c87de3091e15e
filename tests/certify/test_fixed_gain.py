"""Fixed-gain fallback pieces: the Kalman gain stabilises, the frequency probe bounds the
radius from above, the candidates satisfy the bounded-real inequality they claim."""

from __future__ import annotations

import numpy as np
import pytest

from obscert.certify.balanced_pair import scaled_pair
from obscert.certify.fixed_gain import fixed_gain_candidates, kalman_gain, radius_probe
from obscert.filters.hinf import hinf_norm
from obscert.testing import planted_system


@pytest.mark.parametrize("seed", range(6))
def test_probe_bounds_the_radius_from_above(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 14))
    sys = planted_system(n, [-0.5 - rng.random()], p=1, rng=rng).system
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    A, C = np.asarray(pair.A), np.asarray(pair.C)
    kal = kalman_gain(A, C, False)
    assert kal is not None
    L, F = kal
    assert np.all(np.linalg.eigvals(F).real < 0)
    B = np.hstack([np.eye(n), -L])
    radius = 1.0 / hinf_norm(F, B, np.eye(n)).value
    probe = radius_probe(F, L)
    assert probe >= radius * (1 - 1e-9)  # 1/||G(iw)|| at any w bounds r(L) from above
    assert probe <= 1e3 * radius  # and the eigenvalue frequencies make it informative here


def test_candidates_claim_only_what_they_satisfy():
    sys = planted_system(6, [-1.0], p=2, rng=np.random.default_rng(3)).system
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    A, C = np.asarray(pair.A), np.asarray(pair.C)
    cands = fixed_gain_candidates(A, C, False)
    assert [c[0] for c in cands][-1] == "scaled Lyapunov"
    for _, P, L in cands:
        F = A - L @ C
        B = np.hstack([np.eye(6), -L])
        assert np.all(np.linalg.eigvalsh(P) > 0)
        # primal bounded-real inequality at a small radius, in floating point
        R = F.T @ P + P @ F + 1e-6 * np.eye(6) + 1e-6 * P @ B @ B.T @ P
        assert np.max(np.linalg.eigvalsh(0.5 * (R + R.T))) < 0


def test_no_stabilising_kalman_gain_for_an_unobservable_unstable_mode():
    A = np.diag([1.0, -1.0])
    C = np.array([[0.0, 1.0]])
    assert kalman_gain(A, C, False) is None
    assert fixed_gain_candidates(A, C, False) == []


@pytest.mark.parametrize("seed", range(4))
def test_kalman_gain_is_the_filter_riccati_gain(seed, monkeypatch):
    import scipy.linalg as sla

    import obscert.certify.fixed_gain as fixed_gain

    rng = np.random.default_rng(40 + seed)
    n = int(rng.integers(4, 20))
    sys = planted_system(n, [-0.5 - rng.random()], p=2, rng=rng).system
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    A, C = np.asarray(pair.A), np.asarray(pair.C)
    X = sla.solve_continuous_are(A.T, C.T, np.eye(n), np.eye(2))
    assert fixed_gain.filter_care_schur(A, C) is not None
    kal = kalman_gain(A, C, False)             # Laub's Schur method
    assert kal is not None
    assert np.allclose(kal[0], X @ C.T, rtol=1e-8, atol=1e-10 * np.abs(X @ C.T).max())
    # when the Schur method declines, SciPy's QZ gives the same gain
    monkeypatch.setattr(fixed_gain, "filter_care_schur", lambda A, C: None)
    qz = kalman_gain(A, C, False)
    assert qz is not None and np.allclose(qz[0], kal[0], rtol=1e-8,
                                          atol=1e-10 * np.abs(kal[0]).max())
