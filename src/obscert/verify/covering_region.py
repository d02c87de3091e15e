r"""The region of the covering bound (:mod:`obscert.verify.covering`) and its dyadic cells.

**Region.**  ``Omega`` is ``{Re lambda >= 0}`` (continuous time) or ``{|lambda| >= 1}``
(discrete time).  For ``|lambda| > R = ||A||_2 + upper`` (``upper`` a proven upper bound
of ``d``, ``||A||_2`` bounded above rigorously) ``sigma(lambda) >= sigma_min(A - lambda I)
>= |lambda| - ||A||_2 > upper >= d``, so the minimum is attained in ``|lambda| <= R``.  ``A``
and ``C`` are real, so ``M(conj(lambda)) = conj(M(lambda))`` has the same singular values
and ``Im lambda >= 0`` suffices: the half disc ``{Re >= 0, Im >= 0, |lambda| <= R}``
(continuous) or the half annulus ``{1 <= |lambda| <= R, Im >= 0}`` (discrete).  The
bounding box (side a power of two, so every centre and half-width is an exact dyadic
number) is split into squares; a cell is discarded only if it provably misses the region
(distances to the origin of its corners and nearest point, compared with a relative
safety margin that keeps doubtful cells).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["in_region", "initial_cells", "keep_cells"]

Array = NDArray[np.float64]

_MARGIN = 1e-12
"""Relative safety margin of the region test: a cell is kept when in doubt."""
_INITIAL = 8
"""Initial cells per side of the bounding box (16 across in discrete time)."""


def keep_cells(x: Array, y: Array, h: Array, discrete: bool, radius: float) -> NDArray[np.bool_]:
    """Cells ``[x-h, x+h] x [y-h, y+h]`` that may meet the region (conservative)."""
    x0, x1, y0, y1 = x - h, x + h, y - h, y + h  # exact: dyadic numbers
    out = y1 >= 0.0
    ylo = np.maximum(y0, 0.0)
    if discrete:
        dmax = np.hypot(np.maximum(np.abs(x0), np.abs(x1)), y1)
        dmin = np.hypot(np.clip(0.0, x0, x1), ylo)
        out &= dmax >= 1.0 - _MARGIN
    else:
        out &= x1 >= 0.0
        dmin = np.hypot(np.maximum(x0, 0.0), ylo)
    out &= dmin <= radius * (1.0 + _MARGIN)
    return out


def in_region(c: NDArray[np.complex128], discrete: bool) -> NDArray[np.bool_]:
    """Centres safely inside ``Omega`` (the witness re-checks exactly)."""
    if discrete:
        return np.abs(c) >= 1.0 + 1e-14
    return c.real >= 0.0


def initial_cells(side: float, discrete: bool, radius: float) -> tuple[Array, Array, Array]:
    """Centres ``x``, ``y`` and half-widths ``h`` of the initial grid of the bounding box.

    The box is ``[0, side] x [0, side]`` (continuous time) or ``[-side, side] x [0, side]``
    (discrete time), ``side`` a power of two, cut into ``8`` cells per ``side``; only the
    cells that may meet the region (:func:`keep_cells`) are returned.
    """
    h0 = side / (2 * _INITIAL)
    xs = (np.arange(-_INITIAL if discrete else 0, _INITIAL) * 2 + 1) * h0
    ys = (np.arange(_INITIAL) * 2 + 1) * h0
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    x, y = X.ravel(), Y.ravel()
    h = np.full(x.size, h0)
    keep = keep_cells(x, y, h, discrete, radius)
    return x[keep], y[keep], h[keep]
