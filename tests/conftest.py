"""Shared planted families of the robust tests."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from obscert.system import LinearSystem
from obscert.testing import planted_system


def planted_family(dt: float | None, seed: int, count: int) -> list[LinearSystem]:
    """Detectable planted systems: n in [4, 40], 1-3 stable unobservable modes at least
    0.05 inside the stable region, 1..n/4 outputs, diagonal ill-scaling up to 1e6."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        n = int(rng.integers(4, 41))
        m = int(rng.integers(1, 4))
        eigs = -rng.uniform(0.05, 1.0, m) if dt is None else rng.uniform(-0.95, 0.95, m)
        p = int(rng.integers(1, max(2, n // 4) + 1))
        out.append(planted_system(n, eigs, p=p, spread=10.0 ** rng.uniform(0, 6), dt=dt,
                                  rng=rng).system)
    return out


@pytest.fixture
def family() -> Callable[[float | None, int, int], list[LinearSystem]]:
    """:func:`planted_family`."""
    return planted_family
