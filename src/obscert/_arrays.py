"""Small array helpers shared by the result types: read-only copies, lossless JSON."""

from __future__ import annotations

import math
from typing import Any, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["frozen", "frozen_or_none", "matrix_to_json", "matrix_from_json", "json_safe"]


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
    """Inverse of :func:`matrix_to_json` (bit-exact); ``None`` stays ``None``."""
    if obj is None:
        return None
    shape = tuple(int(s) for s in obj["shape"])
    if obj.get("complex"):
        vals = [complex(float.fromhex(r), float.fromhex(i)) for r, i in obj["hex"]]
        return np.array(vals, dtype=complex).reshape(shape)
    vals = [float.fromhex(h) for h in obj["hex"]]
    return np.array(vals, dtype=float).reshape(shape)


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
