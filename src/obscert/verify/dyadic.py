"""Integer matrices ``M * 2**S`` (entrywise) built in FLINT from one-word digits.

The exact definiteness test (:mod:`obscert.verify.exact_definiteness`) needs integer
matrices whose entries are machine-word mantissas ``m`` shifted by per-entry powers of
two, ``Z_ij = m_ij * 2**s_ij``, often wider than a word.  Handing FLINT one Python integer
per multi-word entry costs about a microsecond each (a base conversion); here ``Z`` is
assembled from *limbs* instead:

    Z = sum_t  Z_t * 2**(62 t),     Z_t = sign(m) * (floor(|m| 2**s / 2**(62 t)) mod 2**62),

the base-``2**62`` expansion of each ``|Z_ij|`` with the sign of ``Z_ij`` on every digit.
Each ``Z_t`` has one-word entries (FLINT's small ``fmpz``), computed from ``|m|`` and ``s``
by integer shifts in NumPy (``uint64``), and the sum is formed in FLINT, so the result is
exactly the matrix described.  When every entry fits in 62 bits a single word matrix is
built directly.
"""

from __future__ import annotations

import numpy as np
from flint import fmpz_mat
from numpy.typing import NDArray

from ..errors import ModelError

__all__ = ["shifted_fmpz_mat"]

_LIMB = 62
_MASK = np.uint64((1 << _LIMB) - 1)


def shifted_fmpz_mat(mant: NDArray[np.int64], shift: NDArray[np.int64]) -> fmpz_mat:
    """``fmpz_mat`` of ``mant * 2**shift`` entrywise (``|mant| < 2**53``, ``shift >= 0``).

    Raises
    ------
    ModelError
        If the arrays differ in shape, are not 2-D, or violate the bounds.
    """
    mant = np.asarray(mant, dtype=np.int64)
    shift = np.asarray(shift, dtype=np.int64)
    if mant.ndim != 2 or mant.shape != shift.shape:
        raise ModelError(f"mantissa and shift arrays must be 2-D of one shape, found "
                         f"{mant.shape} and {shift.shape}")
    rows, cols = mant.shape
    if mant.size == 0:
        return fmpz_mat(rows, cols)
    bits = int(np.abs(mant).max()).bit_length()
    if int(shift.min()) < 0 or bits > 53:
        raise ModelError("shifted_fmpz_mat needs |mantissa| < 2**53 and shifts >= 0")
    top = int(shift.max())
    if top + bits <= _LIMB:                          # |entry| < 2**62: one word each
        return fmpz_mat(rows, cols, (mant << shift).ravel().tolist())
    mag = np.abs(mant).astype(np.uint64)
    neg = mant < 0
    out: fmpz_mat | None = None
    for t in range((top + bits + _LIMB - 1) // _LIMB):
        k = shift - _LIMB * t                        # bit of |m| that lands on the limb's 0
        left = (mag << np.clip(k, 0, 63).astype(np.uint64)) & _MASK
        right = mag >> np.clip(-k, 0, 63).astype(np.uint64)   # 0 for -k >= 53
        digit = np.where(k >= 0, left, right).astype(np.int64)  # left is 0 for k >= 62
        if not digit.any():
            continue
        limb = fmpz_mat(rows, cols, np.where(neg, -digit, digit).ravel().tolist())
        if t:
            limb = limb * (1 << (_LIMB * t))
        out = limb if out is None else out + limb
    return fmpz_mat(rows, cols) if out is None else out
