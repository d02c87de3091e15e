"""Exact rational arithmetic on the numbers exactly as given, on FLINT.

Every binary64 number is a dyadic rational ``m * 2**e``; :func:`to_fractions` converts it
without rounding (``float.as_integer_ratio``), and a matrix of such numbers becomes an
*integer* matrix after multiplication by a common power of two
(:func:`common_denominator`).  The arithmetic is FLINT's (``python-flint``: ``fmpz``,
``fmpq``, ``fmpz_mat``, ``fmpq_mat``; W. Hart et al., *FLINT: Fast Library for Number
Theory*, https://flintlib.org); :mod:`obscert.verify.elimination` adds rank, echelon
form, kernel and characteristic polynomial.  No floating-point operation takes part in a
decision.

Rational matrices are plain ``list[list[fmpq]]`` (row-major, :data:`RationalMatrix`).
Inputs may be numpy arrays (integer, float or object dtype holding rationals), FLINT
matrices, or nested sequences of ``int``, ``float``, any :class:`numbers.Rational` (such
as ``fractions.Fraction``), ``fmpz``/``fmpq`` or :class:`~decimal.Decimal`.

Exact definiteness is in :mod:`obscert.verify.exact_definiteness`.

References
----------
E. H. Bareiss, "Sylvester's identity and multistep integer-preserving Gaussian
elimination", Math. Comp. 22 (1968) 565-578 (the fraction-free elimination FLINT uses).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from decimal import Decimal
from numbers import Integral, Rational
from typing import Any

import numpy as np
from flint import fmpq, fmpq_mat, fmpz, fmpz_mat
from numpy.typing import NDArray

from ..errors import ModelError
from .dyadic import float_fmpz_mat

__all__ = [
    "RationalMatrix",
    "to_fractions",
    "to_fmpq_mat",
    "to_fmpz_mat",
    "common_denominator",
    "dyadic_scaling",
    "to_float_array",
    "rational_to_float",
    "parse_rational",
    "transpose",
    "mat_add",
    "mat_sub",
    "mat_mul",
    "mat_scale",
    "identity",
    "is_zero_matrix",
    "exact_ratios",
    "lcm_scale",
]

RationalMatrix = list[list[fmpq]]

#: An exact rational ``(numerator, denominator)`` with ``denominator > 0``.
Ratio = tuple[int, int]


# --------------------------------------------------------------------------- conversion


def _ratio(x: Any, name: str, index: tuple[int, int]) -> Ratio:
    """Exact ``(numerator, denominator > 0)`` of one scalar entry, or ModelError."""
    if isinstance(x, (bool, np.bool_)):
        raise ModelError(f"matrix {name} must be numeric, found boolean {x!r} at index {index}")
    if isinstance(x, (Integral, np.integer, fmpz)):
        return int(x), 1
    if isinstance(x, (float, np.floating)):
        value = float(x)  # exact for float16/32/64
        if not math.isfinite(value):
            raise ModelError(f"matrix {name} must be finite, found {value!r} at index {index}")
        return value.as_integer_ratio()
    if isinstance(x, fmpq):
        return int(x.p), int(x.q)
    if isinstance(x, Rational):
        return int(x.numerator), int(x.denominator)
    if isinstance(x, Decimal):
        if not x.is_finite():
            raise ModelError(f"matrix {name} must be finite, found {x!r} at index {index}")
        return x.as_integer_ratio()
    raise ModelError(
        f"matrix {name} must hold real int/float/Fraction/fmpq entries, found "
        f"{type(x).__name__} {x!r} at index {index}"
    )


def _shape_rows(a: Any, name: str) -> tuple[list[list[Any]], int, int]:
    """Rows of a 2-D input as Python lists, with ``(rows, cols)``; ModelError otherwise."""
    if isinstance(a, (fmpq_mat, fmpz_mat)):
        return [list(r) for r in a.tolist()], a.nrows(), a.ncols()
    if isinstance(a, np.ndarray):
        if a.ndim != 2:
            raise ModelError(
                f"matrix {name} must be 2-D, found {a.ndim}-D array of shape {a.shape}"
            )
        if a.dtype.kind not in "iufO":
            raise ModelError(f"matrix {name} must be real numeric, found dtype {a.dtype}")
        return a.tolist(), int(a.shape[0]), int(a.shape[1])
    if isinstance(a, (str, bytes)) or not isinstance(a, Sequence):
        raise ModelError(
            f"matrix {name} must be a 2-D array or a sequence of rows, found {type(a).__name__}"
        )
    rows: list[list[Any]] = []
    for i, row in enumerate(a):
        if isinstance(row, (str, bytes)) or not isinstance(row, (Sequence, np.ndarray)):
            raise ModelError(
                f"matrix {name} must be 2-D: row {i} is {type(row).__name__}, not a sequence"
            )
        rows.append(list(row))
    ncols = len(rows[0]) if rows else 0
    for i, row in enumerate(rows):
        if len(row) != ncols:
            raise ModelError(
                f"matrix {name} must be rectangular: row 0 has {ncols} entries, "
                f"row {i} has {len(row)}"
            )
    return rows, len(rows), ncols


def exact_ratios(a: Any, name: str) -> tuple[list[list[Ratio]], int, int]:
    """Exact ``(numerator, denominator)`` pairs and the shape; see :func:`to_fractions`."""
    rows, m, n = _shape_rows(a, name)
    return [[_ratio(x, name, (i, j)) for j, x in enumerate(r)] for i, r in enumerate(rows)], m, n


def content_free(v: list[int]) -> list[int]:
    """Divide an integer vector by the gcd of its entries (its content)."""
    g = math.gcd(*v)
    return [x // g for x in v] if g > 1 else v


def to_fractions(a: Any, name: str = "matrix") -> RationalMatrix:
    """Convert a 2-D real matrix to exact rationals (``fmpq``); binary64 entries are dyadic.

    Raises
    ------
    ModelError
        For non-2-D or ragged input, non-numeric, complex, boolean, NaN or infinite entries.
    """
    ratios, _, _ = exact_ratios(a, name)
    return [[fmpq(p, q) for p, q in r] for r in ratios]


def _float_integer(a: NDArray[np.floating], name: str) -> tuple[list[list[int]], int, int, int]:
    """Integer rows ``Z`` and ``e`` with ``a == Z * 2**-e`` exactly, ``e`` least (may be < 0).

    Each entry is split as ``m * 2**k`` with odd integer ``m`` (``numpy.frexp`` and the
    scaling of its fraction by ``2**53`` are exact; the trailing zeros are shifted out in
    integers), and ``Z = m * 2**(k - min k)``: one entry has ``k = min k`` with ``m`` odd,
    so ``e = -min k`` is least.
    """
    arr = np.asarray(a, dtype=float)
    if not np.all(np.isfinite(arr)):
        i, j = (int(v) for v in np.argwhere(~np.isfinite(arr))[0])
        raise ModelError(f"matrix {name} must be finite, found {arr[i, j]!r} at index {(i, j)}")
    frac, ex = np.frexp(arr)
    nz = frac != 0
    m, n = arr.shape
    if not np.any(nz):
        return [[0] * n for _ in range(m)], 0, int(m), int(n)
    mant = np.ldexp(frac, 53).astype(np.int64)          # exact: |mant| < 2**53
    low = np.where(nz, mant & -mant, 1)                 # lowest set bit (a power of two)
    tz = np.frexp(low.astype(np.float64))[1].astype(np.int64) - 1
    mant = np.where(nz, mant >> tz, 0)                  # odd mantissas (exact shifts)
    k = ex.astype(np.int64) - 53 + tz                   # entry = mant * 2**k
    e0 = int(k[nz].min())
    shift = np.where(nz, k - e0, 0)
    if int(shift.max()) <= 9:                           # every entry fits in int64
        flat = (mant << shift).ravel().tolist()
    else:
        flat = [x << y for x, y in zip(mant.ravel().tolist(), shift.ravel().tolist())]
    return [flat[i * n:(i + 1) * n] for i in range(m)], -e0, int(m), int(n)


def _integer_rows(a: Any, name: str) -> tuple[list[list[int]], int, int, int]:
    """``(Z, den, rows, cols)`` with ``a == Z / den`` exactly and ``den > 0`` least."""
    if isinstance(a, np.ndarray) and a.dtype.kind == "f":
        if a.ndim != 2:
            raise ModelError(
                f"matrix {name} must be 2-D, found {a.ndim}-D array of shape {a.shape}"
            )
        z, e, m, n = _float_integer(a, name)
        if e >= 0:
            return z, 1 << e, m, n
        return [[x << -e for x in r] for r in z], 1, m, n
    ratios, m, n = exact_ratios(a, name)
    z, den = lcm_scale(ratios)
    return z, den, m, n


def to_fmpz_mat(a: Any, name: str = "matrix") -> tuple[fmpz_mat, int]:
    """``(Z, den)``: an ``fmpz_mat`` and the least ``den > 0`` with ``a == Z / den`` exactly."""
    if isinstance(a, fmpz_mat):
        return a, 1
    if isinstance(a, fmpq_mat):
        zq, dq = a.numer_denom()
        return zq, int(dq)
    if isinstance(a, np.ndarray) and a.dtype.kind == "f":
        if a.ndim == 2 and a.dtype == np.float64 and a.size <= _CACHED_MAX_ENTRIES:
            try:
                z64, e = _float_fmpz_cached(a.shape, a.tobytes())
            except ModelError:                   # raised again below, naming the matrix
                pass
            else:
                return fmpz_mat(z64), 1 << e     # a copy: the cached matrix stays intact
        z64, e = float_fmpz_mat(a, name)         # one go, no per-entry rationals
        return z64, 1 << e
    z, den, m, n = _integer_rows(a, name)
    return fmpz_mat(m, n, [x for r in z for x in r]), den


#: Largest binary64 matrix whose exact integer form :func:`to_fmpz_mat` keeps (by value).
_CACHED_MAX_ENTRIES = 4096


@functools.lru_cache(maxsize=16)
def _float_fmpz_cached(shape: tuple[int, ...], data: bytes) -> tuple[fmpz_mat, int]:
    """:func:`~obscert.verify.dyadic.float_fmpz_mat` of the binary64 matrix with these
    bytes, kept for the next call on equal data (the exact structure and the exact witness
    check convert the same ``A`` and ``C``).  Only finite data reach the cache: a
    non-finite entry raises before anything is stored, and :func:`to_fmpz_mat` then
    raises again through the uncached path, naming the caller's matrix."""
    return float_fmpz_mat(np.frombuffer(data, dtype=np.float64).reshape(shape), "matrix")


def to_fmpq_mat(a: Any, name: str = "matrix") -> fmpq_mat:
    """The exact rational matrix of ``a`` as an ``fmpq_mat``."""
    if isinstance(a, fmpq_mat):
        return a
    z, den = to_fmpz_mat(a, name)
    q = fmpq_mat(z)
    return q if den == 1 else q * fmpq(1, den)


def lcm_scale(ratios: list[list[Ratio]]) -> tuple[list[list[int]], int]:
    """``(Z, d)`` with ``Z / d`` the matrix of ratios and ``d`` the lcm of the denominators."""
    den = 1
    for r in ratios:
        for _, q in r:
            if den % q:
                den = den * q // math.gcd(den, q)
    return [[p * (den // q) for p, q in r] for r in ratios], den


def common_denominator(a: Any, name: str = "matrix") -> tuple[list[list[int]], int]:
    """Integer matrix ``Z`` and the least ``d > 0`` with ``a == Z / d`` exactly.

    For binary64 data ``d`` is a power of two (see :func:`dyadic_scaling`).
    """
    z, den, _, _ = _integer_rows(a, name)
    return z, den


def dyadic_scaling(a: Any, name: str = "matrix") -> tuple[list[list[int]], int]:
    """Integer matrix ``Z`` and the least ``e >= 0`` with ``a == Z * 2**-e`` exactly.

    Raises
    ------
    ModelError
        If an entry is not a dyadic rational (e.g. the fraction 1/3).
    """
    z, den = common_denominator(a, name)
    if den & (den - 1):
        raise ModelError(f"matrix {name} has a non-dyadic entry (common denominator {den})")
    return z, den.bit_length() - 1


def rational_to_float(x: Any) -> float:
    """Nearest binary64 number to an exact rational (``int / int`` is correctly rounded).

    Magnitudes beyond the binary64 range give ``+/-inf``.
    """
    if isinstance(x, float):
        return x
    p, q = _ratio(x, "value", (0, 0))
    try:
        return p / q
    except OverflowError:
        return math.inf if p > 0 else -math.inf


def parse_rational(text: Any) -> fmpq:
    """An exact rational from ``"p/q"`` or ``"p"`` text (or from a number, exactly).

    Raises
    ------
    ModelError
        If the text is not an integer or an integer ratio with a nonzero denominator.
    """
    if not isinstance(text, str):
        p, q = _ratio(text, "value", (0, 0))
        return fmpq(p, q)
    num, sep, den = text.strip().partition("/")
    try:
        p, q = int(num), int(den) if sep else 1
    except ValueError:
        raise ModelError(f"rational value must be 'p/q' or 'p' with integers, found {text!r}") \
            from None
    if q == 0:
        raise ModelError(f"rational value {text!r} has a zero denominator")
    return fmpq(p, q)


def to_float_array(m: Any, ncols: int | None = None) -> NDArray[np.float64]:
    """Nearest binary64 array of a rational matrix (each entry correctly rounded)."""
    if isinstance(m, (fmpq_mat, fmpz_mat)):
        ncols, m = m.ncols(), m.tolist()
    rows = [[rational_to_float(x) for x in r] for r in m]
    cols = ncols if ncols is not None else (len(rows[0]) if rows else 0)
    return np.array(rows, dtype=float).reshape(len(rows), cols)


# --------------------------------------------------------------------------- arithmetic


def _as_lists(q: fmpq_mat) -> RationalMatrix:
    return [list(r) for r in q.tolist()]


def _shape(a: Any, ncols: int | None, name: str) -> fmpq_mat:
    """``fmpq_mat`` of a list matrix; ``ncols`` gives the column count of one without rows."""
    if isinstance(a, fmpq_mat):
        return a
    if isinstance(a, (list, tuple)) and not a:
        return fmpq_mat(0, ncols or 0)
    return to_fmpq_mat(a, name)


def transpose(m: Any, ncols: int | None = None) -> RationalMatrix:
    """Transpose; ``ncols`` gives the column count of a matrix with no rows."""
    q = _shape(m, ncols, "matrix")
    return [[] for _ in range(q.ncols())] if q.nrows() == 0 else _as_lists(q.transpose())


def _check_same(a: fmpq_mat, b: fmpq_mat, what: str) -> None:
    if (a.nrows(), a.ncols()) != (b.nrows(), b.ncols()):
        raise ModelError(f"{what}: shapes differ ({a.nrows()} x {a.ncols()} and "
                         f"{b.nrows()} x {b.ncols()})")


def mat_add(a: Any, b: Any) -> RationalMatrix:
    """Entrywise ``a + b``."""
    qa, qb = _shape(a, None, "a"), _shape(b, None, "b")
    _check_same(qa, qb, "mat_add")
    return _as_lists(qa + qb)


def mat_sub(a: Any, b: Any) -> RationalMatrix:
    """Entrywise ``a - b``."""
    qa, qb = _shape(a, None, "a"), _shape(b, None, "b")
    _check_same(qa, qb, "mat_sub")
    return _as_lists(qa - qb)


def mat_scale(c: Any, a: Any) -> RationalMatrix:
    """``c * a``."""
    return _as_lists(_shape(a, None, "a") * parse_rational(c))


def mat_mul(a: Any, b: Any, ncols: int | None = None) -> RationalMatrix:
    """Exact product ``a @ b``; ``ncols`` is the column count of ``b`` when ``b`` has no rows."""
    qa = _shape(a, None, "a")
    if isinstance(b, (list, tuple)) and not b:
        qb = fmpq_mat(0, ncols or 0)
    else:
        qb = _shape(b, ncols, "b")
    if qa.ncols() != qb.nrows():
        raise ModelError(f"mat_mul: inner dimensions differ (a has {qa.ncols()} columns, "
                         f"b has {qb.nrows()} rows)")
    out = qa * qb
    return [[fmpq(0)] * qb.ncols() for _ in range(qa.nrows())] if qa.ncols() == 0 else _as_lists(out)


def identity(n: int) -> RationalMatrix:
    """The ``n x n`` identity with ``fmpq`` entries."""
    return [[fmpq(int(i == j)) for j in range(n)] for i in range(n)]


def is_zero_matrix(a: Any) -> bool:
    """Whether every entry is exactly zero."""
    if isinstance(a, (fmpq_mat, fmpz_mat)):
        return all(x == 0 for x in a.entries())
    return all(x == 0 for r in a for x in r)
