"""Checks of builder parameters: real numbers, vectors, triples, choices and selections.

Every builder of :mod:`obscert.models` validates its keyword arguments with these, so that a
bad parameter raises :class:`~obscert.errors.ModelError` naming the parameter, the value
found and what was expected, whichever builder received it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ModelError

__all__ = ["real_value", "positive_value", "vector_value", "triple_value", "choice_value",
           "selection_value"]


def real_value(name: str, value: Any, *, allow_inf: bool = False) -> float:
    """A real number (bool rejected); finite unless ``allow_inf`` (NaN always rejected)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ModelError(f"parameter {name} must be a real number, found {value!r}")
    out = float(value)
    if math.isnan(out) or (math.isinf(out) and not allow_inf):
        raise ModelError(f"parameter {name} must be a finite real number, found {value!r}")
    return out


def positive_value(name: str, value: Any) -> float:
    """A finite real number > 0."""
    out = real_value(name, value)
    if out <= 0.0:
        raise ModelError(f"parameter {name} must be positive, found {value!r}")
    return out


def vector_value(name: str, value: Any, size: int, *, allow_inf: bool = False) -> NDArray[np.float64]:
    """A scalar (repeated ``size`` times) or a sequence of exactly ``size`` real numbers."""
    fast = None
    if (type(value) is list or type(value) is tuple) and len(value) == size \
            and all(type(v) is float or type(v) is int for v in value):
        # the common cases (plain Python numbers, as parsed from TOML, or a float array
        # built by another block): no per-item checks; a non-finite entry falls through
        # to them, which name it
        fast = np.array(value, dtype=float)
    elif type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (size,):
        fast = value.copy()
    if fast is not None and np.isfinite(fast).all():
        return fast
    if isinstance(value, (str, bytes)) or value is None:
        raise ModelError(f"parameter {name} must be a number or a sequence of {size} numbers, "
                         f"found {value!r}")
    if np.ndim(value) == 0:
        return np.full(size, real_value(name, value, allow_inf=allow_inf))
    items = list(np.asarray(value, dtype=object).ravel()) if np.ndim(value) == 1 else None
    if items is None or len(items) != size:
        raise ModelError(
            f"parameter {name} must be a number or a sequence of {size} numbers, "
            f"found shape {np.shape(value)}"
        )
    return np.array([real_value(f"{name}[{i}]", v, allow_inf=allow_inf) for i, v in enumerate(items)])


def triple_value(name: str, value: Any) -> NDArray[np.float64]:
    """A sequence of exactly three finite real numbers (no scalar broadcasting)."""
    if np.ndim(value) != 1:
        raise ModelError(f"parameter {name} must be a sequence of 3 numbers, found {value!r}")
    return vector_value(name, value, 3)


def choice_value(name: str, value: Any, allowed: Sequence[str]) -> str:
    """One of the strings in ``allowed``."""
    if not isinstance(value, str) or value not in allowed:
        raise ModelError(f"parameter {name} must be one of {list(allowed)}, found {value!r}")
    return value


def selection_value(name: str, value: Any, allowed: Sequence[str], *, allow_empty: bool) -> tuple[str, ...]:
    """A duplicate-free selection from ``allowed`` (order kept); a bare string is one item."""
    items = (value,) if isinstance(value, str) else value
    if not isinstance(items, Sequence) or isinstance(items, bytes):
        raise ModelError(f"parameter {name} must be a sequence drawn from {list(allowed)}, found {value!r}")
    out: list[str] = []
    for item in items:
        if not isinstance(item, str) or item not in allowed:
            raise ModelError(f"parameter {name} may only contain {list(allowed)}, found {item!r}")
        if item in out:
            raise ModelError(f"parameter {name} lists {item!r} more than once")
        out.append(item)
    if not out and not allow_empty:
        raise ModelError(f"parameter {name} must select at least one of {list(allowed)}")
    return tuple(out)
