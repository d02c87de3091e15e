"""Small array helpers shared by the result types and the solvers: read-only copies,
lossless JSON, a two-by-two block matrix."""

from __future__ import annotations

import json
import math
from typing import Any, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ModelError

__all__ = ["frozen", "frozen_or_none", "matrix_to_json", "matrix_from_json", "json_safe",
           "parse_json_text", "two_by_two"]


def frozen(a: ArrayLike, dtype: Any = None) -> NDArray[Any]:
    """Return a read-only copy of ``a`` (C-contiguous, never a view of caller data).

    The result is a view of a private read-only copy, so ``setflags(write=True)`` on it
    raises instead of making the stored data editable.
    """
    base = np.array(a, dtype=dtype, copy=True)
    base.setflags(write=False)
    return base.view()


def frozen_or_none(a: ArrayLike | None, dtype: Any = None) -> NDArray[Any] | None:
    """:func:`frozen`, passing ``None`` through."""
    return None if a is None else frozen(a, dtype)


def two_by_two(top_left: NDArray[Any], top_right: NDArray[Any], bottom_left: NDArray[Any],
               bottom_right: NDArray[Any]) -> NDArray[Any]:
    """``numpy.block([[top_left, top_right], [bottom_left, bottom_right]])`` of 2-D arrays
    whose shapes fit: the same entries (copies), the same dtype, without ``numpy.block``'s
    generic nesting checks (which cost more than the copies for small matrices)."""
    rows, cols = top_left.shape
    out = np.empty((rows + bottom_left.shape[0], cols + top_right.shape[1]),
                   dtype=np.result_type(top_left, top_right, bottom_left, bottom_right))
    out[:rows, :cols] = top_left
    out[:rows, cols:] = top_right
    out[rows:, :cols] = bottom_left
    out[rows:, cols:] = bottom_right
    return out


def _hex(x: complex | float) -> Any:
    if isinstance(x, complex) or np.iscomplexobj(x):
        z = complex(x)
        return [float(z.real).hex(), float(z.imag).hex()]
    return float(x).hex()


def matrix_to_json(a: ArrayLike | None) -> dict[str, Any] | None:
    """Encode an array losslessly: shape plus every entry as ``float.hex``.

    Complex entries become ``[re_hex, im_hex]`` pairs.  ``None`` stays ``None``.
    """
    if a is None:
        return None
    arr = np.asarray(a)
    complex_ = bool(np.iscomplexobj(arr))
    flat = [_hex(v) for v in arr.ravel().tolist()]
    return {"shape": list(arr.shape), "complex": complex_, "hex": flat}


@overload
def matrix_from_json(obj: None) -> None: ...
@overload
def matrix_from_json(obj: dict[str, Any]) -> NDArray[Any]: ...
def matrix_from_json(obj: dict[str, Any] | None) -> NDArray[Any] | None:
    """Inverse of :func:`matrix_to_json` (bit-exact); ``None`` stays ``None``.

    Raises
    ------
    ModelError
        When ``obj`` is not a stored matrix: a table with ``"shape"`` (a list of
        non-negative integers) and ``"hex"`` (one ``float.hex`` string per entry, or a pair of
        them for a complex matrix), the number of entries matching the shape.  The message
        says what was found; the caller names the field.
    """
    if obj is None:
        return None
    if not isinstance(obj, dict):
        raise ModelError(f"expected a stored matrix (a table with 'shape' and 'hex'), found "
                         f"{_kind(obj)}")
    shape, entries = obj.get("shape"), obj.get("hex")
    if not (isinstance(shape, list) and all(type(s) is int and s >= 0 for s in shape)):
        raise ModelError(f"a stored matrix's 'shape' must be a list of non-negative integers, "
                         f"found {_kind(shape)}")
    if not isinstance(entries, list) or len(entries) != math.prod(shape):
        raise ModelError(f"a stored matrix's 'hex' must be a list of {math.prod(shape)} entries "
                         f"(shape {shape}), found {_kind(entries)}")
    complex_ = obj.get("complex", False)
    if not isinstance(complex_, bool):
        raise ModelError(f"a stored matrix's 'complex' must be true or false, found {_kind(complex_)}")
    try:
        if complex_:
            vals: list[Any] = [complex(float.fromhex(r), float.fromhex(i)) for r, i in entries]
            return np.array(vals, dtype=complex).reshape(shape)
        vals = [float.fromhex(h) for h in entries]
    except (TypeError, ValueError):
        raise ModelError("a stored matrix's 'hex' entries must be float.hex strings"
                         + (" in [re, im] pairs" if complex_ else "")) from None
    return np.array(vals, dtype=float).reshape(shape)


def _kind(x: Any) -> str:
    """What a JSON value is, for an error message (never the whole value)."""
    if isinstance(x, dict):
        return f"a table with keys {sorted(map(str, x))[:6]}"
    if isinstance(x, list):
        return f"a list of {len(x)} item(s)"
    text = repr(x)
    return text if len(text) <= 40 else text[:37] + "..."


def json_safe(obj: Any) -> Any:
    """``obj`` as strict JSON data: non-finite floats become "inf", "-inf" or "nan".

    Dictionaries (keys made strings), lists, tuples and arrays are converted recursively,
    numpy scalars become Python numbers and complex numbers ``[real, imag]`` pairs, so
    ``json.dumps(..., allow_nan=False)`` accepts the result.
    """
    if isinstance(obj, float) and not math.isfinite(obj):
        return "nan" if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, (complex, np.complexfloating)):
        return [json_safe(float(obj.real)), json_safe(float(obj.imag))]
    if hasattr(obj, "item") and callable(obj.item):  # numpy scalars
        return json_safe(obj.item())
    return obj


def parse_json_text(text: str | bytes) -> Any:
    """``json.loads(text)`` for obscert's documents, refusing what no document holds.

    Raises
    ------
    ModelError
        ``"not JSON: ..."`` with the parser's position, or ``"nested too deeply"`` for
        arrays or objects nested beyond what the parser's recursion allows (no obscert
        document nests more than a few levels).
    """
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ModelError(f"not JSON: not UTF-8 text ({exc})") from None
    if not isinstance(text, str):
        raise ModelError(f"expected JSON text, found {type(text).__name__}")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ModelError(f"not JSON: {exc}") from None
    except RecursionError:
        raise ModelError("arrays or objects nested too deeply") from None
