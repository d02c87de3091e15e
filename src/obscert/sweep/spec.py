"""What a sweep computes: :class:`SweepSpec`, from the Python API (:func:`make_spec`) or
from a TOML sweep file (:mod:`obscert.sweep.sweep_file`).

A parameter may appear in only one of ``fixed`` and the grid (or ranges), must be a
keyword of the builder, and may not be named after a result column
(:data:`~obscert.sweep.points.RESERVED_COLUMNS`).  The system of the first point is built
when the spec is made, so a bad parameter value is reported before any work starts.

The **fingerprint** (:attr:`SweepSpec.fingerprint`) is a SHA-256 of what determines the
rows: the builder, ``fixed``, the certify options and the points (the grid with its key
order, or the random ranges, ``n`` and ``seed``, or an explicit point list).  The name,
description and chunk size are not part of it.  Saved chunks are reused only by a sweep
with the same fingerprint.
"""

from __future__ import annotations

import hashlib
import inspect
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from ..certify import certify_detectability
from ..entry import as_linear_system
from ..errors import ModelError
from ..models import BUILDERS, build_model, builder_parameters
from ..problems.imported_builder import ImportedBuilder, import_builder, is_import_reference
from ..problems.schema import CERTIFY_METHODS
from ..system import LinearSystem
from .points import column_kind, grid_points, random_points

__all__ = ["SweepSpec", "make_spec", "build_system", "check_certify", "plain", "CERTIFY_KEYS"]


def _certify_keys() -> tuple[str, ...]:
    params = list(inspect.signature(certify_detectability).parameters)
    return tuple(p for p in params[1:] if p not in ("tol", "lmi_settings", "blas_threads"))


CERTIFY_KEYS = _certify_keys()
"""Keywords of :func:`obscert.certify_detectability` a sweep may set (``[sweep.run] certify``)."""


@dataclass(frozen=True, eq=False)
class SweepSpec:
    """A sweep: which builder, at which points, certified how.

    Attributes
    ----------
    name : str
    builder : str or callable
        A key of :data:`obscert.models.BUILDERS`, an
        :class:`~obscert.problems.imported_builder.ImportedBuilder` (``"module:function"``),
        or a callable returning a :class:`~obscert.LinearSystem` from keyword parameters
        (it must be picklable, i.e. defined at module level, to run in worker processes).
    points : tuple of Mapping
        The parameter values of each point, in point order.
    parameters : tuple of str
        The varied parameter names (the columns after ``point``).
    kinds : Mapping
        Column kind of each parameter (:func:`~obscert.sweep.points.column_kind`).
    fixed : Mapping
        Builder keywords shared by every point.
    certify : Mapping
        Keywords of :func:`obscert.certify_detectability`.
    grid : Mapping or None
        The grid, when the points are a cartesian product (used by reports).
    fingerprint : str
        SHA-256 of what determines the rows (see the module docstring).
    chunk_size : int or None
        Points per saved chunk (None: chosen by the run).
    path : Path or None
        The sweep file, if loaded from one.
    """

    name: str
    builder: str | Callable[..., LinearSystem]
    points: tuple[Mapping[str, Any], ...]
    parameters: tuple[str, ...]
    kinds: Mapping[str, str]
    fixed: Mapping[str, Any]
    certify: Mapping[str, Any]
    grid: Mapping[str, tuple[Any, ...]] | None
    fingerprint: str
    chunk_size: int | None = None
    path: Path | None = None
    description: str = field(default="", repr=False)

    @property
    def builder_name(self) -> str:
        """The builder's registry key, or ``module.qualname`` of a callable."""
        b = self.builder
        if isinstance(b, str):
            return b
        if isinstance(b, ImportedBuilder):
            return b.reference
        return f"{getattr(b, '__module__', '?')}.{getattr(b, '__qualname__', repr(b))}"

    def system(self, index: int) -> LinearSystem:
        """The system of point ``index``."""
        return build_system(self.builder, {**self.fixed, **self.points[index]})


def build_system(builder: str | Callable[..., LinearSystem], params: Mapping[str, Any]) -> LinearSystem:
    """Build one point's system (a registry name through :func:`obscert.models.build_model`;
    a callable's ``StateSpace`` or ``(A, C)`` result is converted as the entry points do)."""
    if isinstance(builder, str):
        return build_model(builder, params)
    system = as_linear_system(builder(**params), "the sweep builder's result")
    if not isinstance(system, LinearSystem):
        raise ModelError(f"sweep builder {_builder_text(builder)} returned {type(system).__name__}, "
                         "expected a LinearSystem, a python-control StateSpace or an (A, C) pair")
    return system


def plain(value: Any) -> Any:
    """JSON-ready copy (tuples and arrays as lists, numpy scalars as Python numbers)."""
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _fingerprint(builder: str, fixed: Mapping[str, Any], certify: Mapping[str, Any],
                 source: Any) -> str:
    doc = {"builder": builder, "fixed": plain(fixed), "certify": plain(certify),
           "points": source}
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _accepted(builder: str | Callable[..., LinearSystem]) -> list[str] | None:
    """Keywords the builder accepts (None: any, for a callable with ``**kwargs``)."""
    if isinstance(builder, str):
        return list(builder_parameters(builder).parameters)
    if isinstance(builder, ImportedBuilder):
        return builder.parameters()
    try:
        sig = inspect.signature(builder)
    except (TypeError, ValueError):
        return None
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in sig.parameters.values()):
        return None
    return list(sig.parameters)


def make_spec(builder: str | Callable[..., LinearSystem],
              grid: Mapping[str, Sequence[Any]] | Sequence[Mapping[str, Any]] | None, *,
              fixed: Mapping[str, Any] | None = None, certify: Mapping[str, Any] | None = None,
              name: str = "sweep", chunk_size: int | None = None,
              random: Mapping[str, Any] | None = None, path: Path | None = None,
              description: str = "") -> SweepSpec:
    """Validate the arguments of :func:`obscert.sweep` and make a :class:`SweepSpec`.

    ``grid`` is a mapping of lists (cartesian product) or a sequence of point mappings
    (explicit points, e.g. from :func:`~obscert.sweep.points.random_points`); ``random``
    (``{"n", "seed", "ranges"}``) replaces ``grid`` when given (``grid`` must then be None).

    Raises
    ------
    ModelError
        Naming the bad argument and what was expected.
    """
    if is_import_reference(builder):
        builder = import_builder(str(builder), None)
    if isinstance(builder, str):
        if builder not in BUILDERS:
            raise ModelError(f"unknown model builder {builder!r}; known builders: {sorted(BUILDERS)} "
                             "or \"package.module:function\" (your own)")
    elif not callable(builder):
        raise ModelError(f"builder must be a builder name or a callable, found {builder!r}")
    fixed = dict(fixed or {})
    certify = dict(certify or {})
    if random is not None:
        points = random_points(random["ranges"], random["n"], random["seed"])
        source: Any = {"random": plain({"n": random["n"], "seed": random["seed"],
                                          "ranges": list(random["ranges"].items())})}
        grid_view = None
    elif isinstance(grid, Mapping):
        points = grid_points(grid)
        source = {"grid": [[k, plain(v)] for k, v in grid.items()]}
        grid_view = MappingProxyType({k: tuple(v) for k, v in grid.items()})
    elif isinstance(grid, Sequence) and not isinstance(grid, str) and grid \
            and all(isinstance(p, Mapping) for p in grid):
        points = [dict(p) for p in grid]
        keys = set(points[0])
        if any(set(p) != keys for p in points):
            raise ModelError("explicit sweep points must all set the same parameters")
        source = {"list": plain(points)}
        grid_view = None
    else:
        raise ModelError("grid must be a mapping of parameter names to lists or a non-empty "
                         f"list of point mappings, found {grid!r}")
    parameters = tuple(points[0])
    clash = sorted(set(parameters) & set(fixed))
    if clash:
        raise ModelError(f"parameter(s) {clash} are both fixed and varied")
    accepted = _accepted(builder)
    if accepted is not None:
        unknown = [k for k in (*fixed, *parameters) if k not in accepted]
        if unknown:
            raise ModelError(f"builder {_builder_text(builder)} has no parameter(s) {unknown}; "
                             f"accepted: {accepted}")
    unknown = sorted(set(certify) - set(CERTIFY_KEYS))
    if unknown:
        raise ModelError(f"certify option(s) {unknown} are not keywords of certify_detectability; "
                         f"accepted: {list(CERTIFY_KEYS)}")
    if chunk_size is not None and (isinstance(chunk_size, bool) or not isinstance(chunk_size, int)
                                   or chunk_size <= 0):
        raise ModelError(f"chunk_size must be a positive integer, found {chunk_size!r}")
    kinds = MappingProxyType({k: column_kind(k, [p[k] for p in points]) for k in parameters})
    try:
        first = build_system(builder, {**fixed, **points[0]})
    except (ModelError, TypeError, ValueError, ArithmeticError) as exc:
        raise ModelError(f"point 0 {dict(points[0])!r} cannot be built: {exc}") from None
    check_certify(certify, first)
    bname = builder if isinstance(builder, str) else builder.reference \
        if isinstance(builder, ImportedBuilder) else \
        f"{getattr(builder, '__module__', '?')}.{getattr(builder, '__qualname__', repr(builder))}"
    return SweepSpec(
        name=name, builder=builder,
        points=tuple(MappingProxyType(p) for p in points), parameters=parameters, kinds=kinds,
        fixed=MappingProxyType(fixed), certify=MappingProxyType(certify), grid=grid_view,
        fingerprint=_fingerprint(bname, fixed, certify, source), chunk_size=chunk_size,
        path=path, description=description)


def check_certify(certify: Mapping[str, Any], system: LinearSystem) -> None:
    """Check the certify options' values (``method``, ``exact``, ``decay_rate`` against the
    time domain of ``system``) by the rules :func:`obscert.certify_detectability` applies.

    Raises
    ------
    ModelError
        Naming the option.
    """
    from ..certify.pipeline import requested_rate

    method = certify.get("method", "auto")
    if method not in CERTIFY_METHODS:
        raise ModelError(f"certify method must be one of {list(CERTIFY_METHODS)}, found {method!r}")
    for key in ("exact", "robust"):
        if key in certify and not isinstance(certify[key], bool):
            raise ModelError(f"certify {key} must be a boolean, found {certify[key]!r}")
    if "decay_rate" in certify:
        try:
            requested_rate(certify["decay_rate"], system.discrete)
        except ModelError as exc:
            raise ModelError(f"certify {exc}") from None


def _builder_text(builder: Any) -> str:
    if isinstance(builder, ImportedBuilder):
        return repr(builder.reference)
    return repr(builder) if isinstance(builder, str) else getattr(builder, "__qualname__", repr(builder))
