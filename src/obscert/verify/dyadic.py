"""Integer matrices ``M * 2**S`` (entrywise) built in FLINT from one-word digits.

The exact tests (:mod:`obscert.verify.exact_definiteness`, :mod:`obscert.verify.residual`)
need integer matrices whose entries are machine-word mantissas ``m`` shifted by per-entry
powers of two, ``Z_ij = m_ij * 2**s_ij``, often wider than a word: every binary64 number
is ``m * 2**k`` with an odd integer ``|m| < 2**53`` (:func:`float_fmpz_mat`).  Handing
FLINT one Python integer per multi-word entry costs about a microsecond each (a base
conversion), a one-word entry about a tenth of that; so ``Z`` is assembled either from
Python integers for the few wide entries only (the others as one-word integers), or from
*limbs*:

    Z = sum_t  Z_t * 2**(62 t),     Z_t = sign(m) * (floor(|m| 2**s / 2**(62 t)) mod 2**62),

the base-``2**62`` expansion of each ``|Z_ij|`` with the sign of ``Z_ij`` on every digit.
Each ``Z_t`` has one-word entries (FLINT's small ``fmpz``), computed from ``|m|`` and ``s``
by integer shifts in NumPy (``uint64``), and the sum is formed in FLINT.  Whichever route
is estimated cheaper is taken; both give exactly the matrix described.
"""

from __future__ import annotations

import numpy as np
from flint import fmpz_mat
from numpy.typing import NDArray

from ..errors import ModelError

__all__ = ["shifted_fmpz_mat", "float_fmpz_mat"]

_LIMB = 62
_MASK = np.uint64((1 << _LIMB) - 1)


def _bit_lengths(mag: NDArray[np.int64]) -> NDArray[np.int64]:
    """Bit lengths of integers ``0 <= x < 2**53`` (exact: they convert to binary64 exactly)."""
    return np.frexp(mag.astype(np.float64))[1].astype(np.int64)


def _build(mant: NDArray[np.int64], shift: NDArray[np.int64]) -> fmpz_mat:
    """``fmpz_mat`` of ``mant * 2**shift`` for validated arrays (``|mant| < 2**53``,
    ``shift >= 0``), by the cheaper route of the module docstring."""
    rows, cols = mant.shape
    if int(shift.max()) <= _LIMB - 53:               # every entry fits a word: no widths
        return fmpz_mat(rows, cols, (mant << shift).ravel().tolist())
    mag = np.abs(mant)
    width = np.where(mag != 0, shift + _bit_lengths(mag), 0)
    top = int(width.max()) if width.size else 0
    if top <= _LIMB:                                 # |entry| < 2**62: one word each
        return fmpz_mat(rows, cols, (mant << shift).ravel().tolist())
    wide = (width > _LIMB).ravel()
    nwide, size = int(np.count_nonzero(wide)), mant.size
    nlimbs = (top + _LIMB - 1) // _LIMB
    # cost model (in units of a one-word entry): a wide entry ~ 6, a limb matrix ~ size + 140
    if 6 * nwide < (nlimbs - 1) * (size + 140):
        flat = np.where(width <= _LIMB, mant << np.where(width <= _LIMB, shift, 0), 0)
        vals = flat.ravel().tolist()
        idx = np.flatnonzero(wide)
        for i, m, s in zip(idx.tolist(), mant.ravel()[idx].tolist(), shift.ravel()[idx].tolist()):
            vals[i] = m << s
        return fmpz_mat(rows, cols, vals)
    umag = mag.astype(np.uint64)
    sign = np.where(mant < 0, -1, 1)
    ushift = shift.astype(np.uint64)
    out: fmpz_mat | None = None
    for t in range(nlimbs - 1, -1, -1):             # Horner: out = out * 2**62 + Z_t
        base = np.uint64(_LIMB * t)                  # the limb's bit 0 is bit 62 t of |Z|
        # floor(|m| 2**s / 2**(62 t)) mod 2**62: shift left by s - 62 t when that is >= 0,
        # right by 62 t - s otherwise (NumPy gives 0 for shifts of 64 or more)
        up_ = np.maximum(ushift, base) - base
        down_ = np.maximum(ushift, base) - ushift
        digit = ((umag << up_) >> down_) & _MASK
        limb = fmpz_mat(rows, cols, (sign * digit.astype(np.int64)).ravel().tolist())
        out = limb if out is None else out * (1 << _LIMB) + limb
    return fmpz_mat(rows, cols) if out is None else out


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
    if mant.size == 0:
        return fmpz_mat(*mant.shape)
    bits = int(np.abs(mant).max()).bit_length()
    if int(shift.min()) < 0 or bits > 53:
        raise ModelError("shifted_fmpz_mat needs |mantissa| < 2**53 and shifts >= 0")
    return _build(mant, shift)


def float_fmpz_mat(a: NDArray[np.float64], name: str = "matrix") -> tuple[fmpz_mat, int]:
    """``(Z, e)``: an ``fmpz_mat`` and the least ``e >= 0`` with ``a == Z * 2**-e`` exactly.

    Every finite binary64 ``x != 0`` (normal or subnormal) is ``x = m * 2**k`` with an odd
    integer ``|m| < 2**53``: ``numpy.frexp`` gives ``x = f * 2**q``, ``0.5 <= |f| < 1``,
    ``f * 2**53`` is an exact integer, and its trailing zero bits are shifted out
    (IEEE 754-2019, sec. 3.3).  With ``k0 = min k`` over the nonzero entries,
    ``e = max(0, -k0)`` and ``Z_ij = m_ij * 2**(k_ij + e)``; ``e`` is least because an
    entry with ``k = k0`` has an odd ``m``.  Zeros (either sign) give 0.  The matrix is
    built by :func:`shifted_fmpz_mat`'s routes, all in exact integer arithmetic.

    Raises
    ------
    ModelError
        If ``a`` is not 2-D or has a non-finite entry.
    """
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim != 2:
        raise ModelError(f"matrix {name} must be 2-D, found {arr.ndim}-D array of shape "
                         f"{arr.shape}")
    finite = np.isfinite(arr)
    if not finite.all():
        i, j = (int(v) for v in np.argwhere(~finite)[0])
        raise ModelError(f"matrix {name} must be finite, found {float(arr[i, j])!r} at index "
                         f"{(i, j)}")
    frac, ex = np.frexp(arr)
    mant = np.ldexp(frac, 53).astype(np.int64)       # exact: |mant| < 2**53
    nz = mant != 0
    if not nz.any():
        return fmpz_mat(*arr.shape), 0
    low = np.where(nz, mant & -mant, 1)              # lowest set bit (a power of two)
    tz = _bit_lengths(low) - 1
    mant = mant >> tz                                # odd mantissas (exact shifts), 0 stays 0
    k = ex.astype(np.int64) - 53 + tz                # entry = mant * 2**k
    e = max(0, -int(k[nz].min()))
    return _build(mant, np.where(nz, k + e, 0)), e
