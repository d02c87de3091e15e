"""The option and expectation tables of a problem file: ``[certify]``, ``[synthesize]``, ``[expect]``.

Each parser takes the type-checked document (:mod:`obscert.problems.loading` checks every
key's type first and documents the schema) and ``fail(dotted_key, message)``, which makes
the :class:`~obscert.errors.ProblemFileError` at the key's line.  The value rules that other
packages own are applied by calling them: the decay-rate rules of
:func:`obscert.certify_detectability` and of the observer designs, and the region rules of
:mod:`obscert.lmi.regions`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any

from ..arrays import frozen
from ..errors import ModelError
from ..system import LinearSystem, as_real_matrix
from .flight_table import Fail, FlightSpec
from .problem import CertifyOptions, Expectation, SynthesizeOptions
from .schema import FLIGHT_ONLY, REGION_KINDS, TIME_INVARIANT_ONLY, is_number, kind, short

__all__ = ["parse_certify", "parse_synthesize", "parse_expect"]

#: ``build(builder, params, where)``: the system of a builder (errors against ``where``).
Build = Callable[[str, dict[str, Any], str], LinearSystem]


def parse_synthesize(doc: Mapping[str, Any], system: LinearSystem, builder: str | None,
                     base: dict[str, Any], fail: Fail, build: Build) -> SynthesizeOptions:
    """``[synthesize]`` (type-checked): matrices as read-only arrays, the region parts built
    once, the vertex systems built by ``build(builder, params, where)``, ``decay_rate`` by the
    rule of the observer designs and ``max_gain_norm`` positive and finite."""
    from ..verify.inputs import time_domain  # the rule the observer designs apply

    table = dict(doc.get("synthesize", {}))
    out: dict[str, Any] = {}
    for key in ("Q", "R", "G", "N", "weight", "E"):
        if key in table:
            try:
                out[key] = frozen(as_real_matrix(key, table.pop(key)))
            except ModelError as exc:
                raise fail(f"synthesize.{key}", str(exc)) from None
    region = table.pop("region", None)
    if region is not None:
        out["region"] = MappingProxyType({k: _region_part(k, v, fail) for k, v in region.items()})
        _check_region(out["region"], fail)
    vertices = table.pop("vertices", [])
    if vertices and builder is None:
        raise fail("synthesize.vertices", "vertices need a [model] builder (their tables "
                        "are builder parameters); an explicit [system] has none")
    out["vertex_params"] = tuple(MappingProxyType(dict(v)) for v in vertices)
    out["vertices"] = tuple(build(builder, {**base, **v}, f"synthesize.vertices[{i}]")
                            for i, v in enumerate(vertices)) if builder else ()
    for key in ("decay_rate", "max_gain_norm"):
        if key in table:
            table[key] = float(table[key])
    if "decay_rate" in table:
        try:
            time_domain(system.dt, table["decay_rate"])
        except ModelError as exc:
            raise fail("synthesize.decay_rate", str(exc)) from None
    bound = table.get("max_gain_norm")
    if bound is not None and not (math.isfinite(bound) and bound > 0.0):
        raise fail("synthesize.max_gain_norm", f"must be a positive finite number, found {bound!r}")
    return SynthesizeOptions(**table, **out)


def _region_part(region: str, value: Any, fail: Fail) -> float | tuple[float, float]:
    """One ``[synthesize.region]`` entry: a number, or a pair for the two-number kinds."""
    key = f"synthesize.region.{region}"
    if region not in REGION_KINDS:
        raise fail(key, f"unknown region '{region}'; known: {list(REGION_KINDS)}")
    pair = REGION_KINDS[region] == 2
    ok = (is_number(value) if not pair else
          isinstance(value, list) and len(value) == 2 and all(is_number(v) for v in value))
    if not ok:
        expected = "a list of 2 numbers" if pair else "a number"
        raise fail(key, f"must be {expected}, found {short(value)}")
    return (float(value[0]), float(value[1])) if pair else float(value)


def _check_region(parts: Mapping[str, float | tuple[float, float]], fail: Fail) -> None:
    """Build each region part with :mod:`obscert.lmi.regions`, which owns their rules."""
    from ..lmi import regions

    for region, value in parts.items():
        try:
            getattr(regions, region)(*(value if isinstance(value, tuple) else (value,)))
        except ModelError as exc:
            raise fail(f"synthesize.region.{region}", str(exc)) from None


def parse_certify(doc: Mapping[str, Any], system: LinearSystem, fail: Fail) -> CertifyOptions:
    """``[certify]`` (type-checked), with ``decay_rate`` checked by the rule of
    :func:`obscert.certify_detectability` for the system's time domain."""
    from ..certify.pipeline import requested_rate  # the rule certify_detectability applies

    table = dict(doc.get("certify", {}))
    if "decay_rate" in table:
        table["decay_rate"] = float(table["decay_rate"])
        try:
            requested_rate(table["decay_rate"], system.discrete)
        except ModelError as exc:
            raise fail("certify.decay_rate", str(exc)) from None
    return CertifyOptions(**table)


def parse_expect(doc: Mapping[str, Any], system: LinearSystem, fail: Fail,
                 flight: FlightSpec | None = None) -> Expectation:
    """``[expect]`` (type-checked): the keys of the problem's kind only (time-invariant or
    ``[flight]``), ranks in ``0..n``, state names of the system, bounds in range."""
    table = dict(doc.get("expect", {}))
    wrong = TIME_INVARIANT_ONLY if flight is not None else FLIGHT_ONLY
    for key in wrong:
        if key in table:
            raise fail(f"expect.{key}", (
                f"a [flight] problem has no '{key}' (it is about a time-invariant system); "
                "over the interval use interval_rank, observable, unobservable_states, "
                "ratio_max, ratio_min") if flight is not None else (
                f"'{key}' needs a [flight] table (it is about the flight's interval)"))
    rank = table.get("interval_rank")
    if rank is not None and not 0 <= rank <= system.n:
        raise fail("expect.interval_rank", f"must be between 0 and n = {system.n} (the "
                        f"number of states), found {rank}")
    for key in ("ratio_max", "ratio_min"):
        if key in table:
            table[key] = _ratio_bounds(key, table[key], system, flight, fail)
    if "unobservable_states" in table:
        names = table["unobservable_states"]
        unknown = sorted(set(names) - set(system.state_names))
        if unknown:
            raise fail("expect.unobservable_states",
                            f"{unknown} are not state names of the system; states: "
                            f"{list(system.state_names)}")
        table["unobservable_states"] = frozenset(names)
    rank = table.get("rank")
    if rank is not None and not 0 <= rank <= system.n:
        raise fail("expect.rank", f"must be between 0 and n = {system.n} (the number of "
                        f"states), found {rank}")
    if "min_decay_rate" in table:
        table["min_decay_rate"] = float(table["min_decay_rate"])
        if math.isnan(table["min_decay_rate"]):
            raise fail("expect.min_decay_rate", "must be a number, found nan (a comparison "
                            "with nan never holds)")
    for key in ("distance_lower_min", "distance_upper_max"):
        if key in table:
            value = table[key] = float(table[key])
            if not (math.isfinite(value) and value >= 0.0):
                raise fail(f"expect.{key}", f"must be a finite number >= 0 (a relative "
                                f"distance), found {value!r}")
    return Expectation(**table)


def _ratio_bounds(key: str, bounds: Mapping[str, Any], system: LinearSystem,
                  flight: FlightSpec | None, fail: Fail) -> Mapping[str, float]:
    """``ratio_max`` / ``ratio_min``: state name -> a number in [0, 1]."""
    if flight is None or flight.degree is None:
        raise fail(f"expect.{key}", f"'{key}' needs [flight.degree] (P0 and R) to compute "
                        "the posterior-to-prior ratios")
    if not bounds:
        raise fail(f"expect.{key}", "must name at least one state, e.g. "
                        f"{key} = {{ {system.state_names[0]} = 0.5 }}")
    out: dict[str, float] = {}
    for name, value in bounds.items():
        if name not in system.state_names:
            raise fail(f"expect.{key}.{name}", f"'{name}' is not a state name of the "
                            f"system; states: {list(system.state_names)}")
        if not is_number(value) or not 0.0 <= float(value) <= 1.0:
            raise fail(f"expect.{key}.{name}", "a ratio of posterior to prior standard "
                            f"deviation lies in [0, 1], found {kind(value)} {short(value)}")
        out[name] = float(value)
    return MappingProxyType(out)
