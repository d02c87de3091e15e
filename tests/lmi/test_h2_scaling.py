"""Tests of obscert.lmi.h2_scaling: the scaled coordinates of the H2 observer LMI."""

from __future__ import annotations

import math

import numpy as np
import pytest

from obscert.lmi.h2_scaling import observer_scaling
from obscert.testing.planted import planted_system


def test_scaling_maps_are_exact_powers_of_two():
    rng = np.random.default_rng(4)
    ps = planted_system(6, [-0.3], rng=rng, spread=1e6)
    sc = observer_scaling(ps.system.A, ps.system.C, False)
    T = sc.time_scale
    assert math.log2(T) == round(math.log2(T))
    assert np.linalg.norm(sc.A, 2) == pytest.approx(1.0, rel=0.5 + 1e-9)
    Ls = rng.standard_normal((6, ps.system.p))
    L = sc.gain_to_original(Ls)
    # A - L C is similar to (A_s - L_s C_s) / T under x = D z
    D = np.diag(sc.balancing.state_scale)
    lhs = np.linalg.solve(D, (ps.system.A - L @ ps.system.C) @ D)
    assert np.allclose(lhs, (sc.A - Ls @ sc.C) / T, rtol=1e-12, atol=1e-12 * np.abs(lhs).max())
