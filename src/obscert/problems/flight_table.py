"""The ``[flight]`` table of problem files: a flight profile driving an INS error model.

A flight problem replaces ``[model]`` / ``[system]`` by a time-varying system
``t -> builder(**params, **profile values at t)`` (:func:`obscert.models.flight_system`),
analysed over the interval ``[t0, tf]`` by :func:`obscert.interval_observability` (the
seed's eq. 4-7) and, when ``[flight.degree]`` is given, by
:func:`obscert.degree_of_observability`.  Keys::

    [flight]
    builder = "ned15"              # or "sins16" (required)
    params = { latitude = 0.7 }    # fixed builder keywords (not those the profile sets)
    # the profile: either a named manoeuvre ...
    manoeuvre = "two_position"     # "stationary" | "two_position" | "accelerate_then_turn"
    manoeuvre_params = { dwell = 60.0, rotation = 1.5707963267948966, turn_time = 10.0 }
    # ... or samples (times strictly increasing; a triple means constant)
    # times = [0.0, 60.0, 70.0, 130.0]
    # attitude = [[0, 0, 0], [0, 0, 0], [0, 0, 1.57], [0, 0, 1.57]]   # roll, pitch, heading (rad)
    # velocity = [0.0, 0.0, 0.0]                                    # NED m/s (ned15 only)
    # specific_force = [[...], ...]   # ned15: body f^b; sins16: navigation frame
    # interpolation = "linear"        # or "previous" (each sample held)
    t0 = 0.0                       # the interval, default: the whole profile
    tf = 130.0
    [flight.degree]                # optional: inputs of degree_of_observability
    P0 = [...]                     # prior covariance of x(t0): number, variances or matrix
    R = [1.0, 1.0, 1.0]            # measurement noise spectral density (number, vector, matrix)
    Q = ...                        # optional process noise (spectral density) through
    G = [[...]]                    # G (default: the builder's noise inputs B)

The manoeuvres are :func:`obscert.models.flight.stationary`, :func:`two_position` and
:func:`accelerate_then_turn` (Goshen-Meskin and Bar-Itzhack 1992; Groves 2013, ch. 14);
``manoeuvre_params`` are their keywords, and ``accelerate_then_turn`` takes its
``latitude`` from the builder's ``params`` unless given.  Everything is validated on
loading: the profile (:class:`~obscert.models.flight.FlightProfile`), the interval inside
it, the builder at every profile sample time in the interval, and the shapes of ``P0``,
``R``, ``G`` and ``Q`` (``P0`` and ``R`` positive definite); errors name the key.
"""

from __future__ import annotations

import inspect
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen
from ..errors import ModelError, ProblemFileError
from ..models import flight as flights
from ..system import LinearSystem, as_real_matrix
from .schema import FLIGHT_DEGREE, REQUIRED, has_type, is_number, is_param_value, kind, short

__all__ = ["FlightSpec", "DegreeInputs", "parse_flight"]

Fail = Callable[[str, str], ProblemFileError]

_MANOEUVRES: Mapping[str, Callable[..., flights.FlightProfile]] = MappingProxyType({
    "stationary": flights.stationary, "two_position": flights.two_position,
    "accelerate_then_turn": flights.accelerate_then_turn})
_SAMPLE_KEYS = ("times", "attitude", "velocity", "specific_force", "interpolation")


@dataclass(frozen=True, eq=False)
class DegreeInputs:
    """``[flight.degree]``: ``P0``, ``R`` (and ``Q``, ``G``) as given (numbers or arrays)."""

    P0: Any
    R: Any
    Q: Any = None
    G: NDArray[np.float64] | None = None


@dataclass(frozen=True, eq=False)
class FlightSpec:
    """A loaded ``[flight]`` table.

    Attributes
    ----------
    builder : str
        ``"ned15"`` or ``"sins16"``.
    params : Mapping
        The fixed builder keywords.
    profile : FlightProfile
    t0, tf : float
        The analysed interval (inside the profile).
    manoeuvre : str or None
        The named manoeuvre, ``None`` for sampled values.
    manoeuvre_params : Mapping
        Its keywords as given.
    degree : DegreeInputs or None
    system_at : callable
        ``t -> LinearSystem`` (:func:`obscert.models.flight_system`, with ``breakpoints``).
    """

    builder: str
    params: Mapping[str, Any]
    profile: flights.FlightProfile
    t0: float
    tf: float
    manoeuvre: str | None
    manoeuvre_params: Mapping[str, Any]
    degree: DegreeInputs | None
    system_at: Callable[[float], LinearSystem]


def parse_flight(table: Mapping[str, Any], fail: Fail) -> tuple[FlightSpec, LinearSystem]:
    """Validate a type-checked ``[flight]`` table; return the spec and the system at ``t0``.

    ``fail(dotted_key, message)`` makes the :class:`~obscert.errors.ProblemFileError`.
    """
    builder = table["builder"]
    function, profile_keys = flights.FLIGHT_BUILDERS[builder]
    params = dict(table.get("params", {}))
    _check_keywords(function, params, f"builder {builder!r}", "flight.params", fail,
                    reserved=set(profile_keys.values()))
    profile, mparams = _profile(table, params, function, fail)
    t0, tf = _interval(table, profile, fail)
    try:
        system_at = flights.flight_system(profile, builder, **params)
    except ModelError as exc:
        m = re.search(r"takes no profile (\w+)", str(exc))
        if m is None:
            key = "flight.params"
        else:
            key = "flight.manoeuvre" if "manoeuvre" in table else f"flight.{m.group(1)}"
        raise fail(key, str(exc)) from None
    inside = [t for t in profile.times if t0 < t < tf]
    systems = [_evaluate(system_at, t, params, table, fail) for t in (t0, *inside, tf)]
    degree = _degree(table.get("degree"), systems[0], fail)
    spec = FlightSpec(builder=builder, params=MappingProxyType(params), profile=profile, t0=t0, tf=tf,
                      manoeuvre=table.get("manoeuvre"), manoeuvre_params=MappingProxyType(mparams),
                      degree=degree, system_at=system_at)
    return spec, systems[0]


def _check_keywords(function: Callable[..., Any], given: Mapping[str, Any], what: str, where: str,
                    fail: Fail, reserved: frozenset[str] | set[str] = frozenset()) -> None:
    accepted = [k for k in inspect.signature(function).parameters if k not in reserved]
    for key, value in given.items():
        if key in reserved:
            raise fail(f"{where}.{key}", f"'{key}' is set by the flight profile; give it as profile "
                       "samples (times, attitude, velocity, specific_force) instead")
        if key not in accepted:
            raise fail(f"{where}.{key}", f"{what} has no parameter '{key}'; accepted: {accepted}")
        if not is_param_value(value):
            raise fail(f"{where}.{key}", "a parameter must be a number, a string, a boolean or a "
                       f"flat array of them, found {kind(value)} {short(value)}")


def _profile(table: Mapping[str, Any], params: Mapping[str, Any], builder: Callable[..., Any],
             fail: Fail) -> tuple[flights.FlightProfile, dict[str, Any]]:
    """The flight profile: a named manoeuvre or the sampled values."""
    named, samples = "manoeuvre" in table, [k for k in _SAMPLE_KEYS if k in table]
    if named and samples:
        raise fail(f"flight.{samples[0]}", "give either a named manoeuvre or profile samples "
                   f"(times, attitude, ...), found manoeuvre = {table['manoeuvre']!r} and '{samples[0]}'")
    if "manoeuvre_params" in table and not named:
        raise fail("flight.manoeuvre_params", "manoeuvre_params needs manoeuvre = \"...\" "
                   f"(one of {list(_MANOEUVRES)})")
    if not named and "times" not in table:
        raise fail("flight", "[flight] needs a profile: manoeuvre = \"...\" (one of "
                   f"{list(_MANOEUVRES)}) or samples times = [...] with attitude = [...]")
    if named:
        name = table["manoeuvre"]
        function = _MANOEUVRES[name]
        mparams = dict(table.get("manoeuvre_params", {}))
        _check_keywords(function, mparams, f"manoeuvre {name!r}", "flight.manoeuvre_params", fail)
        call = dict(mparams)
        signature = inspect.signature(function).parameters
        if "latitude" in signature and "latitude" not in call:
            default = inspect.signature(builder).parameters.get("latitude")
            latitude = params.get("latitude", None if default is None else default.default)
            if latitude is None or latitude is inspect.Parameter.empty:
                raise fail("flight.manoeuvre_params", f"manoeuvre {name!r} needs a latitude "
                           "(in manoeuvre_params or the builder's params)")
            call["latitude"] = latitude
        missing = [k for k, p in signature.items() if p.default is p.empty and k not in call]
        if missing:
            raise fail("flight.manoeuvre_params", f"manoeuvre {name!r} needs parameter(s) {missing}")
        try:
            with np.errstate(over="raise", invalid="raise", divide="raise"):
                return function(**call), mparams
        except (ModelError, TypeError, ValueError, ArithmeticError) as exc:
            m = re.match(r"(\w+) must", str(exc))
            key = f"flight.manoeuvre_params.{m.group(1)}" if m and m.group(1) in mparams else \
                "flight.manoeuvre_params"
            raise fail(key, f"manoeuvre {name!r}: {exc}") from None
    if "attitude" not in table:
        raise fail("flight", "profile samples need attitude = [...] (roll, pitch, heading in rad: "
                   "one triple, or one per sample time)")
    try:
        return flights.FlightProfile(
            table["times"], table["attitude"], velocity=table.get("velocity"),
            specific_force=table.get("specific_force"),
            interpolation=table.get("interpolation", "linear")), {}
    except ModelError as exc:
        m = re.match(r"profile (\w+)", str(exc))
        key = f"flight.{m.group(1)}" if m and m.group(1) in _SAMPLE_KEYS else "flight"
        raise fail(key, str(exc)) from None


def _interval(table: Mapping[str, Any], profile: flights.FlightProfile, fail: Fail) -> tuple[float, float]:
    t0 = float(table.get("t0", profile.t0))
    tf = float(table.get("tf", profile.tf))
    for key, value in (("t0", t0), ("tf", tf)):
        if not math.isfinite(value):
            raise fail(f"flight.{key}", f"must be a finite time, found {value!r}")
        if not profile.t0 <= value <= profile.tf:
            raise fail(f"flight.{key}", f"must lie in the profile [{profile.t0!r}, {profile.tf!r}], "
                       f"found {value!r}")
    if not tf > t0:
        raise fail("flight.tf", f"the interval needs tf > t0, found t0 = {t0!r}, tf = {tf!r}")
    return t0, tf


def _evaluate(system_at: Callable[[float], LinearSystem], t: float, params: Mapping[str, Any],
              table: Mapping[str, Any], fail: Fail) -> LinearSystem:
    """The builder at one profile time; a bad value names the parameter or the profile."""
    try:
        with np.errstate(over="raise", invalid="raise", divide="raise"):
            return system_at(t)
    except (ModelError, TypeError, ValueError) as exc:
        m = re.search(r"parameter (\w+)", str(exc))
        if m and m.group(1) in params:
            key = f"flight.params.{m.group(1)}"
        else:
            key = "flight.manoeuvre_params" if "manoeuvre" in table else "flight"
        raise fail(key, f"the model at t = {t!r}: {exc}") from None
    except ArithmeticError as exc:
        raise fail("flight", f"the model at t = {t!r} cannot be evaluated in binary64 "
                   f"arithmetic ({exc})") from None


def _degree(table: Mapping[str, Any] | None, system: LinearSystem, fail: Fail) -> DegreeInputs | None:
    """``[flight.degree]``: keys, types and shapes (``P0``, ``R`` positive definite)."""
    from ..structure.degree import (  # the rules degree_of_observability applies
        spd_cholesky_factor,
        symmetric_matrix,
    )

    if table is None:
        return None
    for key, value in table.items():
        if key not in FLIGHT_DEGREE:
            raise fail(f"flight.degree.{key}", f"unknown key '{key}' in [flight.degree]; known keys: "
                       f"{sorted(FLIGHT_DEGREE)}")
        if not has_type(value, FLIGHT_DEGREE[key]):
            raise fail(f"flight.degree.{key}", f"must be {FLIGHT_DEGREE[key]}, found {kind(value)} "
                       f"{short(value)}")
    for key in REQUIRED["flight.degree"]:
        if key not in table:
            raise fail("flight.degree", f"[flight.degree] needs the key '{key}'")
    n = system.n
    G = None
    try:
        for key, size in (("P0", n), ("R", system.p)):
            spd_cholesky_factor(key, table[key], size)
        if "G" in table:
            if "Q" not in table:
                raise fail("flight.degree.G", "G is given without Q; give the process-noise "
                           "covariance Q too")
            G = frozen(as_real_matrix("G", table["G"], (n, None)))
        if "Q" in table:
            symmetric_matrix("Q", table["Q"], G.shape[1] if G is not None else (system.m or n))
    except ModelError as exc:
        m = re.match(r"(?:matrix )?(P0|R|Q|G)\b", str(exc))
        raise fail(f"flight.degree.{m.group(1)}" if m else "flight.degree", str(exc)) from None
    return DegreeInputs(P0=_frozen_value(table["P0"]), R=_frozen_value(table["R"]),
                        Q=_frozen_value(table.get("Q")), G=G)


def _frozen_value(value: Any) -> Any:
    return value if value is None or is_number(value) else frozen(np.asarray(value, dtype=float))
