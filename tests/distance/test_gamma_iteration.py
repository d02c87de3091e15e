"""Tests of obscert.distance.gamma_iteration: the robust certificate and its fallback.

Fixed-gain fallback pieces: the Kalman gain stabilises, the frequency probe bounds the
radius from above, the candidates satisfy the bounded-real inequality they claim.

robust_certificate: the gamma search stops at the useful radius, brackets the threshold on
its lattice, gives up at the limit, and tries the fallback on request.
"""

from __future__ import annotations

import numpy as np
import pytest

from obscert.distance.gamma_iteration import (
    _BRACKET,
    BACKOFFS,
    _locate,
    fixed_gain_candidates,
    kalman_gain,
    radius_probe,
    robust_certificate,
)
from obscert.distance.pair import scaled_pair
from obscert.filters.hinf import hinf_norm
from obscert.testing import planted_system

__all__ = []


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

    import obscert.distance.gamma_iteration as fixed_gain

    rng = np.random.default_rng(40 + seed)
    n = int(rng.integers(4, 20))
    sys = planted_system(n, [-0.5 - rng.random()], p=2, rng=rng).system
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    A, C = np.asarray(pair.A), np.asarray(pair.C)
    X = sla.solve_continuous_are(A.T, C.T, np.eye(n), np.eye(2))
    assert fixed_gain.schur_care(A, C).X is not None
    kal = kalman_gain(A, C, False)             # Laub's Schur method
    assert kal is not None
    assert np.allclose(kal[0], X @ C.T, rtol=1e-8, atol=1e-10 * np.abs(X @ C.T).max())
    # when the Schur method declines, SciPy's QZ gives the same gain
    from obscert.filters.care_schur import SchurCare, SchurRefusal

    monkeypatch.setattr(fixed_gain, "schur_care", lambda A, C: SchurCare(
        None, None, SchurRefusal.ILL_CONDITIONED, 2 * 1e10))
    qz = kalman_gain(A, C, False)
    assert qz is not None and np.allclose(qz[0], kal[0], rtol=1e-8,
                                          atol=1e-10 * np.abs(kal[0]).max())


def test_min_radius_stops_the_search_and_never_claims_less():
    sys = planted_system(8, [-0.3], p=1, rng=np.random.default_rng(11)).system
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    full = robust_certificate(sys.A, sys.C, pair=pair)
    assert full.ok
    r = full.check.delta_rel
    # asking for more than any certificate of this pair proves: no certificate, fewer solves
    for factor in (1.5, 4.0):
        high = robust_certificate(sys.A, sys.C, pair=pair, min_radius=factor * r,
                                  fallback=False)
        assert not high.ok
        assert ("fallback not tried" in high.reason) or ("below min_radius" in high.reason)
        assert high.riccati_solves <= full.riccati_solves
    # asking for less: the same certificate
    low = robust_certificate(sys.A, sys.C, pair=pair, min_radius=0.01 * r)
    assert low.ok and low.check.delta_rel == r


def test_fallback_is_tried_only_when_allowed():
    rng = np.random.default_rng(5)
    n = 24
    A = rng.standard_normal((n, n)) / np.sqrt(n) - 0.2 * np.eye(n)
    C = rng.standard_normal((1, n))
    with_fb = robust_certificate(A, C)
    without = robust_certificate(A, C, fallback=False)
    if without.ok:  # the gamma search itself succeeded: the fallback is never reached
        assert with_fb.ok and with_fb.method == without.method
    else:
        assert "fallback not tried" in without.reason
        assert with_fb.ok or "fallback (Kalman gain" in with_fb.reason


class _Threshold:
    """A stand-in for the Riccati solver: feasible exactly from ``g_star`` on; records calls."""

    def __init__(self, g_star: float) -> None:
        self.g_star, self.calls = g_star, []

    def __call__(self, gamma: float):
        self.calls.append(gamma)
        return (np.eye(1), np.eye(1)) if gamma >= self.g_star else None


@pytest.mark.parametrize("factor", [1.01, 1.5, 2.0, 3.0, 4.0, 5.0, 17.0, 30.0])
def test_gamma_search_brackets_the_threshold_on_the_doubling_lattice(factor):
    """The located gamma is within the final bracket of the feasibility threshold, every
    solve lies on the lattice 1.05 gamma0 2^(k/32) (the first bisection of [g1, 4 g1] is
    exactly 2 g1; the last bisection may halve once more when rounding leaves the ratio a hair
    above the bracket) when the threshold is at most 4 g1, and 2 g1 is not solved when 4 g1
    already fails."""
    gamma0, limit = 3.7, 3.7 * 40.0
    g1 = BACKOFFS[0] * gamma0
    solver = _Threshold(factor * g1)
    g = _locate(solver, gamma0, limit)
    assert g is not None
    hi = BACKOFFS[0] * g
    assert hi >= solver.g_star and hi / _BRACKET < solver.g_star * (1 + 1e-12)
    assert len(set(solver.calls)) == len(solver.calls)
    for gamma in solver.calls if factor <= 4.0 else ():
        k = 32.0 * np.log2(gamma / g1)
        assert abs(k - round(k)) < 1e-9
    assert (2.0 * g1 in solver.calls) == (factor <= 4.0)


def test_gamma_search_gives_up_at_the_limit():
    solver = _Threshold(1e9)
    assert _locate(solver, 1.0, 40.0) is None
    assert solver.calls == [BACKOFFS[0], 4.0 * BACKOFFS[0], 40.0]
    # a limit below 4 g1: doubling, then the limit
    solver = _Threshold(1e9)
    assert _locate(solver, 1.0, 3.0) is None
    assert solver.calls == [BACKOFFS[0], 2.0 * BACKOFFS[0], 3.0]
