"""Stacked smallest singular values of [A - c I; C] in bounded chunks: the same bits as one
stack, and the values of the SVD of each matrix."""

from __future__ import annotations

import numpy as np

from obscert.verify import shifted_values
from obscert.verify.shifted_values import shifted_smallest_values


def test_chunks_give_the_same_bits_as_one_stack(monkeypatch):
    rng = np.random.default_rng(3)
    n, p = 30, 4
    stacked = np.vstack([rng.standard_normal((n, n)), rng.standard_normal((p, n))]).astype(complex)
    points = rng.standard_normal(11) + 1j * rng.standard_normal(11)
    whole = shifted_smallest_values(stacked, points)
    # one stack of every point, as the callers formed it before
    M = np.broadcast_to(stacked, (points.size,) + stacked.shape).copy()
    M[:, np.arange(n), np.arange(n)] -= points[:, None]
    assert np.array_equal(whole, np.linalg.svd(M, compute_uv=False)[:, -1])
    for limit in (1, 16 * (n + p) * n * 3, 16 * (n + p) * n * 4 - 1):  # 1, 3 and 3 per chunk
        monkeypatch.setattr(shifted_values, "STACK_BYTES", limit)
        assert np.array_equal(shifted_smallest_values(stacked, points), whole)
    for k, c in enumerate(points):
        single = np.linalg.svd(np.vstack([stacked[:n] - c * np.eye(n), stacked[n:]]),
                               compute_uv=False)[-1]
        assert abs(whole[k] - single) <= 1e-12 * np.linalg.norm(stacked, 2)
    assert shifted_smallest_values(stacked, []).shape == (0,)
