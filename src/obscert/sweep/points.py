"""The points of a sweep: a cartesian grid or seeded random samples, and their column types.

A sweep evaluates a model builder at many parameter points.  Points are numbered in a
fixed order that every executor, every resumed run and every report shares:

* a **grid** ``{name: [v1, v2, ...], ...}`` gives the cartesian product in
  :func:`itertools.product` order of the keys as given (the last key varies fastest);
  point ``i`` is the ``i``-th tuple of that product;
* **random** samples draw, from ``numpy.random.default_rng(seed)``, parameter by
  parameter in the order given, ``n`` independent uniform values on ``[lo, hi]`` (for a
  vector parameter, componentwise on ``[lo_k, hi_k]``); point ``i`` takes the ``i``-th
  draw of each parameter, so the same ``(ranges, n, seed)`` always gives the same points.

Each parameter becomes one column of the result table; :func:`column_kind` decides its
Arrow type from all its values (numbers are stored as float64, so ``0`` and ``0.5`` share
a column; booleans, strings and flat lists of either keep their kind).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import ModelError

__all__ = ["grid_points", "random_points", "column_kind", "column_value", "RESERVED_COLUMNS"]

RESERVED_COLUMNS = ("point", "n", "rank", "observable", "verdict", "decay_rate",
                    "distance_lower", "distance_upper", "unobservable_states", "reason",
                    "seconds", "error")
"""Result columns that a parameter may not be named after."""


def grid_points(grid: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """The cartesian product of ``grid`` in :func:`itertools.product` order of its keys.

    Raises
    ------
    ModelError
        If ``grid`` is empty, a value is not a non-empty list, or a name is reserved.
    """
    if not isinstance(grid, Mapping) or not grid:
        raise ModelError(f"grid must be a non-empty mapping of parameter names to lists, found {grid!r}")
    names = list(grid)
    for name in names:
        _check_name(name)
        values = grid[name]
        if isinstance(values, (str, bytes)) or not isinstance(values, Sequence) or len(values) == 0:
            raise ModelError(f"grid parameter {name!r} must be a non-empty list of values, found {values!r}")
    return [dict(zip(names, combo)) for combo in itertools.product(*(grid[k] for k in names))]


def random_points(ranges: Mapping[str, Sequence[Any]], n: int, seed: int) -> list[dict[str, Any]]:
    """``n`` uniform samples over ``ranges`` from ``numpy.random.default_rng(seed)``.

    Parameters
    ----------
    ranges : mapping
        ``name -> [lo, hi]`` (a scalar parameter) or ``name -> [[lo_1, ...], [hi_1, ...]]``
        (a vector parameter), with ``lo <= hi`` finite.
    n : int
        Number of points (> 0).
    seed : int
        Seed of :func:`numpy.random.default_rng`.

    Raises
    ------
    ModelError
        For a malformed range, ``n <= 0`` or a reserved name.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n <= 0:
        raise ModelError(f"random n must be a positive integer, found {n!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ModelError(f"random seed must be an integer, found {seed!r}")
    if not isinstance(ranges, Mapping) or not ranges:
        raise ModelError(f"random ranges must be a non-empty mapping of names to [lo, hi], found {ranges!r}")
    rng = np.random.default_rng(int(seed))
    columns: dict[str, list[Any]] = {}
    for name, bounds in ranges.items():
        _check_name(name)
        lo, hi, vector = _bounds(name, bounds)
        draws = rng.uniform(lo, hi, size=(int(n), lo.size))
        columns[name] = [row.tolist() if vector else float(row[0]) for row in draws]
    return [{k: columns[k][i] for k in columns} for i in range(int(n))]


def _bounds(name: str, bounds: Any) -> tuple[np.ndarray, np.ndarray, bool]:
    bad = ModelError(f"random range of {name!r} must be [lo, hi] or [[lo, ...], [hi, ...]] with "
                     f"finite lo <= hi, found {bounds!r}")
    if not isinstance(bounds, Sequence) or isinstance(bounds, str) or len(bounds) != 2:
        raise bad
    vector = all(isinstance(b, Sequence) and not isinstance(b, str) for b in bounds)
    try:
        lo = np.atleast_1d(np.asarray(bounds[0], dtype=float))
        hi = np.atleast_1d(np.asarray(bounds[1], dtype=float))
    except (TypeError, ValueError):
        raise bad from None
    if (lo.ndim != 1 or lo.shape != hi.shape or lo.size == 0 or not np.all(np.isfinite(lo))
            or not np.all(np.isfinite(hi)) or np.any(lo > hi)
            or any(isinstance(b, bool) for b in np.ravel(np.asarray(bounds, dtype=object)))):
        raise bad
    return lo, hi, vector


def _check_name(name: Any) -> None:
    if not isinstance(name, str) or not name:
        raise ModelError(f"a sweep parameter name must be a non-empty string, found {name!r}")
    if name in RESERVED_COLUMNS:
        raise ModelError(f"sweep parameter {name!r} clashes with a result column; reserved: "
                         f"{list(RESERVED_COLUMNS)}")


def _scalar_kind(v: Any) -> str | None:
    if isinstance(v, (bool, np.bool_)):
        return "bool"
    if isinstance(v, (int, float, np.integer, np.floating)):
        return "float"
    if isinstance(v, str):
        return "string"
    return None


def column_kind(name: str, values: Sequence[Any]) -> str:
    """The column kind of parameter ``name`` over all its ``values``.

    One of ``"float"``, ``"bool"``, ``"string"``, ``"list<float>"``, ``"list<bool>"``,
    ``"list<string>"``.

    Raises
    ------
    ModelError
        If the values mix kinds or are neither scalars nor flat lists of one kind.
    """
    kinds = set()
    for v in values:
        if isinstance(v, (list, tuple, np.ndarray)):
            inner = {_scalar_kind(x) for x in v}
            if len(inner) > 1 or None in inner:
                raise ModelError(f"sweep parameter {name!r}: a list value must hold numbers, "
                                 f"booleans or strings of one kind, found {v!r}")
            kinds.add(f"list<{inner.pop() if inner else 'float'}>")
        else:
            kind = _scalar_kind(v)
            if kind is None:
                raise ModelError(f"sweep parameter {name!r}: values must be numbers, booleans, "
                                 f"strings or flat lists of them, found {v!r}")
            kinds.add(kind)
    if len(kinds) != 1:
        raise ModelError(f"sweep parameter {name!r} mixes value kinds {sorted(kinds)}; "
                         "one column needs one kind")
    return kinds.pop()


def column_value(kind: str, value: Any) -> Any:
    """``value`` as stored in a column of ``kind`` (numbers as float)."""
    if kind == "float":
        return float(value)
    if kind == "list<float>":
        return [float(x) for x in value]
    if kind.startswith("list<"):
        return list(value)
    return value
