"""robust_certificate: the gamma search stops at the useful radius, the fallback on request."""

from __future__ import annotations

import numpy as np
import pytest

from obscert.certify.balanced_pair import scaled_pair
from obscert.certify.robust import _BRACKET, BACKOFFS, _locate, robust_certificate
from obscert.testing import planted_system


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
