r"""Smallest singular values of ``M(c) = [A - c I; C]`` at many points by LAPACK's SVD, in
stacks of bounded size.

The covering (:mod:`obscert.distance.covering`), the witness search
(:mod:`obscert.distance.witness_bound`) and the level sets (:mod:`obscert.distance.level_set`)
evaluate ``sigma_min(M(c_k))`` at batches of points by one stacked call of
``numpy.linalg.svd`` (values only).  A stack of ``k`` copies of the ``(n + p) x n`` complex
matrix takes ``16 k (n + p) n`` bytes: 1.1 GB for 64 points at ``n = 1000``, 4.5 GB at
``n = 2000``.  Here the points are taken in chunks whose stack stays within
:data:`STACK_BYTES`; LAPACK factors each matrix of a stack on its own, so the values are the
same bits whatever the chunking.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = ["shifted_smallest_values", "STACK_BYTES"]

STACK_BYTES = 2**27
"""Largest stack of shifted copies formed at once (128 MiB; at least one matrix)."""


def shifted_smallest_values(stacked: NDArray[np.complex128],
                            points: Sequence[complex] | NDArray[np.complex128]) -> NDArray[np.float64]:
    """``sigma_min([A - c_k I; C])`` for every point ``c_k``, from ``stacked = [A; C]``
    (complex, ``(n + p) x n``), by stacked values-only SVDs of at most :data:`STACK_BYTES`."""
    c = np.asarray(points, dtype=complex).ravel()
    m, n = stacked.shape
    out = np.empty(c.size)
    # entry (i, i) of a C-ordered m x n matrix is its flat entry i (n + 1)
    diagonal = slice(0, n * (n + 1), n + 1)
    chunk = max(1, int(STACK_BYTES // max(16 * m * n, 1)))
    for start in range(0, c.size, chunk):
        part = c[start:start + chunk]
        M = np.empty((part.size, m, n), dtype=complex)
        M[...] = stacked
        M.reshape(part.size, m * n)[:, diagonal] -= part[:, None]
        out[start:start + part.size] = np.linalg.svd(M, compute_uv=False)[:, -1]
    return out
