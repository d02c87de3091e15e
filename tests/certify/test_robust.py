"""robust_certificate: the gamma search stops at the useful radius, the fallback on request."""

from __future__ import annotations

import numpy as np

from obscert.certify.balanced_pair import scaled_pair
from obscert.certify.robust import robust_certificate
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
