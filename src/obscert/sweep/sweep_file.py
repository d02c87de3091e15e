"""Sweep files: TOML files beside problem files that describe a :class:`~obscert.sweep.spec.SweepSpec`.

Sweep file schema (every table and key; anything else is an error)::

    [sweep]         name (str, required), builder (str, required: a key of
                    obscert.models.BUILDERS or "package.module:function", your own,
                    imported from this file's directory first), source (str),
                    description (str),
                    fixed (table: builder keywords shared by every point)
    [sweep.grid]    name = [value, ...]: the cartesian product of these lists
    [sweep.random]  n (int > 0, required), seed (int, required),
                    ranges (table, required): name = [lo, hi] or [[lo, ...], [hi, ...]]
    [sweep.run]     certify (table: keywords of obscert.certify_detectability,
                    :data:`~obscert.sweep.spec.CERTIFY_KEYS`: decay_rate, method, exact,
                    robust), chunk_size (int > 0: points per saved chunk)

Exactly one of ``[sweep.grid]`` and ``[sweep.random]``.  ``certify = { robust = false }``
selects the fast route of :func:`obscert.certify_detectability` (a verdict about the
binary64 numbers as given, each still on a verified certificate or witness; the distance
columns then hold the plain certificate's bracket); the default is the robust certificate.
The rules of :func:`~obscert.sweep.spec.make_spec` apply, and the system of the first
point is built at load time, so a bad parameter value is reported against the file.  A
file with a top-level ``[sweep]`` table is a sweep file: ``obscert check`` and ``obscert
report`` skip such files when they search a folder.

A builder ``"package.module:function"`` imports and runs that code
(:mod:`obscert.problems.imported_builder`); ``allow_imports=False`` refuses it.

Every violation raises :class:`~obscert.errors.ProblemFileError` naming the file, the
dotted key and (best effort, as for problem files) the line.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..errors import ModelError, ProblemFileError
from ..problems import is_sweep_file  # re-exported
from ..problems.imported_builder import import_builder, is_import_reference
from ..problems.schema import find_line, is_param_value, kind, read_text, read_toml, short
from .spec import SweepSpec, make_spec

__all__ = ["load_sweep", "parse_sweep", "is_sweep_file"]

_SWEEP_KEYS = {"name": str, "builder": str, "source": str, "description": str, "fixed": dict,
               "grid": dict, "random": dict, "run": dict}
_RANDOM_KEYS = {"n": int, "seed": int, "ranges": dict}
_RUN_KEYS = {"certify": dict, "chunk_size": int}


def load_sweep(path: str | Path, *, allow_imports: bool = True) -> SweepSpec:
    """Read and validate a sweep file (schema in the module docstring).

    Raises
    ------
    ProblemFileError
        Naming the file, the dotted key and (where found) the line.
    """
    p = Path(path)
    return parse_sweep(read_text(p, "sweep"), path=p, allow_imports=allow_imports)


def parse_sweep(text: str, path: str | Path | None = None, *,
                allow_imports: bool = True) -> SweepSpec:
    """Validate the TOML ``text`` of a sweep file; ``path`` is used in messages (and its
    directory is searched first for a ``"package.module:function"`` builder)."""
    where = None if path is None else str(path)

    def fail(key: str, message: str) -> ProblemFileError:
        return ProblemFileError(message, file=where, key=key, line=find_line(text, key))

    doc = read_toml(text, where, file_kind="sweep")
    extra = sorted(set(doc) - {"sweep"})
    if "sweep" not in doc or not isinstance(doc["sweep"], dict):
        raise fail("sweep", "a sweep file needs a [sweep] table")
    if extra:
        raise fail(extra[0], f"unknown table [{extra[0]}] in a sweep file; everything lives under [sweep]")
    table = doc["sweep"]
    _check_keys(fail, "sweep", table, _SWEEP_KEYS, required=("name", "builder"))
    if not table["name"].strip():
        raise fail("sweep.name", "must be a non-empty string")
    has_grid, has_random = "grid" in table, "random" in table
    if has_grid == has_random:
        raise fail("sweep", "exactly one of [sweep.grid] (a cartesian product) and [sweep.random] "
                            f"(random samples) is required, found {'both' if has_grid else 'neither'}")
    random = None
    if has_random:
        random = table["random"]
        _check_keys(fail, "sweep.random", random, _RANDOM_KEYS, required=("n", "seed", "ranges"))
    run = table.get("run", {})
    _check_keys(fail, "sweep.run", run, _RUN_KEYS, required=())
    fixed = table.get("fixed", {})
    for key, value in fixed.items():
        if not is_param_value(value):
            raise fail(f"sweep.fixed.{key}", "a builder parameter must be a number, a string, a "
                       f"boolean or a flat array of them, found {kind(value)} {short(value)}")
    grid = table.get("grid")
    if grid is not None:
        for key, values in grid.items():
            if not isinstance(values, list) or not values:
                raise fail(f"sweep.grid.{key}", f"must be a non-empty list of values, found "
                           f"{kind(values)} {short(values)}")
            for v in values:
                if not is_param_value(v):
                    raise fail(f"sweep.grid.{key}", "each value must be a number, a string, a "
                               f"boolean or a flat array of them, found {kind(v)} {short(v)}")
    builder: Any = table["builder"]
    if is_import_reference(builder):
        try:
            builder = import_builder(builder, None if path is None else Path(path).parent,
                                     allow_imports=allow_imports)
        except ModelError as exc:
            raise fail("sweep.builder", str(exc)) from None
    try:
        spec = make_spec(builder, grid, fixed=fixed, certify=run.get("certify", {}),
                         name=table["name"], chunk_size=run.get("chunk_size"), random=random,
                         path=None if path is None else Path(path),
                         description=table.get("description", ""))
    except ModelError as exc:
        raise fail(_key_of(str(exc), table), str(exc)) from None
    return spec


def _check_keys(fail: Callable[[str, str], ProblemFileError], where: str, table: dict[str, Any],
                spec: Mapping[str, type], required: Sequence[str]) -> None:
    for key, value in table.items():
        dotted = f"{where}.{key}"
        if key not in spec:
            raise fail(dotted, f"unknown key '{key}' in [{where}]; known keys: {sorted(spec)}")
        want = spec[key]
        ok = isinstance(value, want) and not (want is int and isinstance(value, bool))
        if not ok:
            words = {str: "a string", int: "an integer", dict: "a table"}[want]
            raise fail(dotted, f"must be {words}, found {kind(value)} {short(value)}")
        if want is int and value <= 0 and key != "seed":
            raise fail(dotted, f"must be a positive integer, found {value}")
    for key in required:
        if key not in table:
            raise fail(where, f"[{where}] needs the key '{key}'")


def _key_of(message: str, table: Mapping[str, Any]) -> str:
    """The dotted key a :class:`ModelError` message is about (best effort)."""
    ranges = (table.get("random") or {}).get("ranges") or {}
    parts = (("grid", table.get("grid") or {}), ("fixed", table.get("fixed") or {}),
             ("random.ranges", ranges))

    def param_key(names: Sequence[str]) -> str | None:
        for name in names:
            for sub, part in parts:
                if name in part:
                    return f"sweep.{sub}.{name}"
        return None

    if "cannot be built:" in message:
        detail = message.split("cannot be built:", 1)[1]
        key = param_key(re.findall(r"parameter[s()]* \[?'?(\w+)", detail)
                        + re.findall(r"'(\w+)'", detail))
        return key or ("sweep.grid" if "grid" in table else "sweep.random")
    if (message.startswith(("unknown model builder", "builder '", "sweep builder"))
            and "has no parameter" not in message) or "builder must be" in message:
        return "sweep.builder"
    if message.startswith("certify"):
        return "sweep.run.certify"
    if "chunk_size" in message:
        return "sweep.run.chunk_size"
    key = param_key(re.findall(r"'(\w+)'", message))
    if key is not None:
        return key
    if message.startswith("random"):
        return "sweep.random"
    return "sweep"
