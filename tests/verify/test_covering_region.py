"""Region of the covering: its initial cells cover the half disc / half annulus, and a cell
is discarded only when it provably misses the region."""

from __future__ import annotations

import numpy as np
import pytest

from obscert.verify.covering_region import in_region, initial_cells, keep_cells


@pytest.mark.parametrize("discrete", [False, True])
def test_initial_cells_cover_the_region(discrete):
    radius, side = 3.0, 4.0
    x, y, h = initial_cells(side, discrete, radius)
    rng = np.random.default_rng(1)
    r = rng.uniform(1.0 if discrete else 0.0, radius, 2000)
    t = rng.uniform(0.0, np.pi if discrete else np.pi / 2, 2000)
    pts = r * np.exp(1j * t)
    inside = ((np.abs(pts.real[:, None] - x[None, :]) <= h[None, :])
              & (np.abs(pts.imag[:, None] - y[None, :]) <= h[None, :]))
    assert np.all(inside.any(axis=1))
    assert x.size < (16 if discrete else 8) * 8  # some cells were discarded


def test_cells_missing_the_region_are_discarded():
    h = np.array([0.25])
    # continuous time: a cell in Re < 0 goes, one touching the imaginary axis stays
    assert not keep_cells(np.array([-0.5]), np.array([1.0]), h, False, 2.0)[0]
    assert keep_cells(np.array([-0.25]), np.array([1.0]), h, False, 2.0)[0]
    # beyond the radius, or below the real axis
    assert not keep_cells(np.array([3.0]), np.array([3.0]), h, False, 2.0)[0]
    assert not keep_cells(np.array([1.0]), np.array([-0.5]), h, False, 2.0)[0]
    # discrete time: a cell inside the unit disc goes, one across the circle stays
    assert not keep_cells(np.array([0.25]), np.array([0.25]), h, True, 2.0)[0]
    assert keep_cells(np.array([0.75]), np.array([0.25]), h, True, 2.0)[0]
    assert list(in_region(np.array([0.5 + 0.1j, -0.1 + 1j]), False)) == [True, False]
    assert list(in_region(np.array([0.5 + 0.1j, -0.1 + 1j]), True)) == [False, True]
