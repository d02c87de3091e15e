"""Flight profiles: attitude, specific force and velocity along time, driving the INS models.

A :class:`FlightProfile` holds sampled trajectories (times strictly increasing, values
interpolated linearly or held piecewise constant) of

* ``attitude``: ``(roll, pitch, heading)`` in radians,
* ``velocity``: ``(v_N, v_E, v_D)`` in m/s (:func:`~obscert.models.ned15.ned15` only),
* ``specific_force``: in the builder's own convention, the body-frame ``f^b`` for
  ``ned15`` (``specific_force_body``; omitted: ``(0, 0, -g)`` in the navigation frame) and
  the navigation-frame ``w^n`` for ``sins16``.

:func:`flight_system` turns a profile into ``system_at(t)`` for
:func:`obscert.interval_observability` and :func:`obscert.degree_of_observability`: the
builder evaluated with the profile's values at ``t`` and the fixed parameters; the
callable carries the profile's sample times as ``breakpoints`` (where the interpolated
values or their rates jump), so the adaptive grid never steps across one.

The classic manoeuvres (:func:`stationary`, :func:`two_position`,
:func:`accelerate_then_turn`) follow Goshen-Meskin and Bar-Itzhack, "Observability
analysis of piece-wise constant systems, Part II: application to inertial navigation
in-flight alignment", IEEE Trans. AES 28(4), 1992, and Groves 2013, ch. 14 (sect. 14.2-14.3).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen
from ..errors import ModelError, ObscertWarning
from ..system import LinearSystem
from .ned15 import dcm_body_to_ned, normal_gravity
from .ned15 import ned15 as _ned15
from .seed import sins16 as _sins16

__all__ = ["INTERPOLATIONS", "FLIGHT_BUILDERS", "FlightProfile", "flight_system",
           "stationary", "two_position", "accelerate_then_turn", "kinematic_mismatch",
           "KINEMATIC_ATOL", "KINEMATIC_RTOL"]

INTERPOLATIONS = ("linear", "previous")
"""``linear``: straight lines between samples; ``previous``: each sample held until the next."""

#: builder -> (function, profile quantity -> builder keyword)
FLIGHT_BUILDERS: Mapping[str, tuple[Callable[..., LinearSystem], dict[str, str]]] = {
    "ned15": (_ned15, {"attitude": "attitude", "velocity": "velocity",
                       "specific_force": "specific_force_body"}),
    "sins16": (_sins16, {"attitude": "angles", "specific_force": "specific_force"}),
}


def _samples(name: str, value: ArrayLike, count: int) -> NDArray[np.float64]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(f"profile {name} must be numbers, found {value!r}") from None
    if arr.ndim == 1 and arr.size == 3:
        arr = np.tile(arr, (count, 1))
    if arr.shape != (count, 3):
        raise ModelError(f"profile {name} must have shape ({count}, 3) (one row per sample time) "
                         f"or be one triple, found shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        row = int(np.argwhere(~np.isfinite(arr))[0][0])
        raise ModelError(f"profile {name} must be finite, found {arr[row].tolist()} at sample {row}")
    return arr


def _triple(v: NDArray[np.float64]) -> tuple[float, float, float]:
    return float(v[0]), float(v[1]), float(v[2])


@dataclass(frozen=True, eq=False, init=False)
class FlightProfile:
    """Sampled attitude, velocity and specific force along a flight.

    Parameters
    ----------
    times : array (N,)
        Strictly increasing sample times (s), ``N >= 2``.
    attitude : array (N, 3) or triple
        ``(roll, pitch, heading)`` (rad) at each time (a triple: constant).
    velocity : array (N, 3), triple or None
        NED velocity (m/s); ``None``: not given to the builder.
    specific_force : array (N, 3), triple or None
        In the builder's convention (see the module docstring); ``None``: the builder's
        default.
    interpolation
        One of :data:`INTERPOLATIONS`.

    Notes
    -----
    The fields hold the validated read-only arrays; the constructor (written out rather than
    generated, so that it can accept triples and nested sequences) converts and checks them.
    """

    times: NDArray[np.float64]
    attitude: NDArray[np.float64]
    velocity: NDArray[np.float64] | None
    specific_force: NDArray[np.float64] | None
    interpolation: str

    def __init__(self, times: ArrayLike, attitude: ArrayLike, velocity: ArrayLike | None = None,
                 specific_force: ArrayLike | None = None, interpolation: str = "linear") -> None:
        try:
            t = np.asarray(times, dtype=float).ravel()
        except (TypeError, ValueError):
            raise ModelError(f"profile times must be numbers, found {times!r}") from None
        if t.size < 2:
            raise ModelError(f"profile times need at least 2 samples, found {t.size}")
        if not np.all(np.isfinite(t)):
            raise ModelError(f"profile times must be finite, found {t.tolist()}")
        bad = np.flatnonzero(np.diff(t) <= 0)
        if bad.size:
            i = int(bad[0])
            raise ModelError(f"profile times must be strictly increasing, found t[{i}] = {float(t[i])!r} "
                             f">= t[{i + 1}] = {float(t[i + 1])!r}")
        if interpolation not in INTERPOLATIONS:
            raise ModelError(f"profile interpolation must be one of {list(INTERPOLATIONS)}, "
                             f"found {interpolation!r}")
        set_ = object.__setattr__
        set_(self, "times", frozen(t))
        set_(self, "attitude", frozen(_samples("attitude", attitude, t.size)))
        for name, v in (("velocity", velocity), ("specific_force", specific_force)):
            set_(self, name, None if v is None else frozen(_samples(name, v, t.size)))
        set_(self, "interpolation", interpolation)

    @property
    def t0(self) -> float:
        return float(self.times[0])

    @property
    def tf(self) -> float:
        return float(self.times[-1])

    def _value(self, arr: NDArray, t: float) -> NDArray:
        ts = self.times
        if not ts[0] <= t <= ts[-1]:
            raise ModelError(f"time {t!r} lies outside the profile [{ts[0]!r}, {ts[-1]!r}]")
        if self.interpolation == "previous":
            return arr[int(np.searchsorted(ts, t, side="right")) - 1]
        return np.array([np.interp(t, ts, arr[:, j]) for j in range(3)])

    def at(self, t: float) -> dict[str, tuple[float, float, float]]:
        """The profile's values at ``t``: ``{"attitude": ..., "velocity": ..., ...}``."""
        out = {"attitude": _triple(self._value(self.attitude, t))}
        for name in ("velocity", "specific_force"):
            arr = getattr(self, name)
            if arr is not None:
                out[name] = _triple(self._value(arr, t))
        return out


class _FlightSystem:
    """``system_at(t)`` of a profile; results cached by the builder keywords."""

    def __init__(self, profile: FlightProfile, builder: str, params: Mapping[str, Any]):
        if builder not in FLIGHT_BUILDERS:
            raise ModelError(f"flight builder must be one of {sorted(FLIGHT_BUILDERS)}, found {builder!r}")
        self.function, self.keys = FLIGHT_BUILDERS[builder]
        for name in ("velocity", "specific_force"):
            if getattr(profile, name) is not None and name not in self.keys:
                raise ModelError(f"builder {builder!r} takes no profile {name}")
        clash = sorted(set(params) & {self.keys[k] for k in profile.at(profile.t0)})
        if clash:
            raise ModelError(f"parameter(s) {clash} are set by the flight profile; remove them")
        self.profile = profile
        self.params = dict(params)
        self.breakpoints = frozen(profile.times)
        self.cache: dict[tuple, LinearSystem] = {}

    def __call__(self, t: float) -> LinearSystem:
        values = self.profile.at(float(t))
        key = tuple(sorted(values.items()))
        s = self.cache.get(key)
        if s is None:
            s = self.function(**self.params, **{self.keys[k]: v for k, v in values.items()})
            self.cache[key] = s
        return s


KINEMATIC_ATOL, KINEMATIC_RTOL = 0.5, 0.05
"""Allowed velocity mismatch over one sample interval of a ``ned15`` profile: ``0.5 m/s +
5 %`` of the speed there (room for the Coriolis and transport terms the check leaves out
and for the ramps of sampled manoeuvres)."""


def kinematic_mismatch(profile: FlightProfile, gravity: float) -> tuple[float, float, float]:
    """The largest velocity mismatch of a ``ned15`` profile with velocity and body-frame
    specific force: ``|v(t_k+1) - v(t_k) - integral of (C_b^n f^b + (0, 0, g)) dt|``.

    The integral follows the profile's interpolation (Simpson's rule on linear segments,
    the left value held for ``"previous"``).  Returns ``(mismatch in m/s, t_k, allowed
    there)`` of the interval with the largest excess over its allowance
    (:data:`KINEMATIC_ATOL`, :data:`KINEMATIC_RTOL`); ``(0, t0, allowance)`` without
    velocity or specific force.
    """
    vel, force = profile.velocity, profile.specific_force
    if vel is None or force is None:
        return 0.0, profile.t0, KINEMATIC_ATOL
    down = np.array([0.0, 0.0, float(gravity)])

    def accel(t: float) -> NDArray[np.float64]:
        at = profile.at(t)
        return dcm_body_to_ned(*at["attitude"]) @ np.asarray(at["specific_force"]) + down

    worst = (0.0, profile.t0, KINEMATIC_ATOL, -math.inf)
    ts = profile.times
    for k in range(ts.size - 1):
        a, b = float(ts[k]), float(ts[k + 1])
        if profile.interpolation == "previous":
            integral = accel(a) * (b - a)
        else:
            integral = (b - a) / 6.0 * (accel(a) + 4.0 * accel(0.5 * (a + b)) + accel(b))
        miss = float(np.linalg.norm(vel[k + 1] - vel[k] - integral))
        allowed = KINEMATIC_ATOL + KINEMATIC_RTOL * float(max(np.linalg.norm(vel[k]),
                                                              np.linalg.norm(vel[k + 1])))
        if miss - allowed > worst[3]:
            worst = (miss, a, allowed, miss - allowed)
    return worst[0], worst[1], worst[2]


def flight_system(profile: FlightProfile, builder: str = "ned15", **params: Any
                  ) -> Callable[[float], LinearSystem]:
    """``t -> builder(**params, **profile values at t)`` with ``.breakpoints``.

    Parameters
    ----------
    profile
        The flight.
    builder
        ``"ned15"`` or ``"sins16"`` (:data:`FLIGHT_BUILDERS`).
    params
        Fixed keywords of the builder (``latitude``, ``measure``, ``tau_gyro``...); those
        the profile sets are rejected.
    """
    if not isinstance(profile, FlightProfile):
        raise ModelError(f"flight_system expects a FlightProfile, found {type(profile).__name__}")
    system_at = _FlightSystem(profile, builder, params)
    if builder == "ned15" and isinstance(params.get("latitude"), (int, float)):
        gravity = params.get("gravity")
        g = float(gravity) if isinstance(gravity, (int, float)) else normal_gravity(
            float(params["latitude"]), float(params.get("height", 0.0) or 0.0))
        miss, at, allowed = kinematic_mismatch(profile, g)
        if miss > allowed:
            warnings.warn(
                f"the flight profile's velocity does not follow its specific force: over the "
                f"sample interval from t = {at:g} s the velocity changes by {miss:.3g} m/s more "
                f"(or less) than C_b^n f^b + g integrates to (allowed {allowed:.3g} m/s); check "
                "the units, the frame of specific_force (body) and its sign (-g when level)",
                ObscertWarning, stacklevel=2)
    return system_at


# --------------------------------------------------------------------------- manoeuvres
def stationary(duration: float, heading: float = 0.0) -> FlightProfile:
    """At rest, level, constant heading (rad) for ``duration`` seconds."""
    d = _duration("duration", duration)
    return FlightProfile([0.0, d], (0.0, 0.0, heading), velocity=(0.0, 0.0, 0.0))


def two_position(dwell: float, rotation: float = math.pi / 2, turn_time: float = 10.0
                 ) -> FlightProfile:
    """Two-position alignment: at rest ``dwell`` s, a continuous heading rotation by
    ``rotation`` (rad) at a constant rate over ``turn_time`` s, at rest ``dwell`` s.

    The rotation is about the vertical; at rest the specific force stays ``(0, 0, -g)``
    in the navigation frame (the builder's default).
    """
    a, b = _duration("dwell", dwell), _duration("turn_time", turn_time)
    times = [0.0, a, a + b, 2 * a + b]
    heading = [0.0, 0.0, rotation, rotation]
    return FlightProfile(times, np.column_stack([np.zeros(4), np.zeros(4), heading]),
                         velocity=(0.0, 0.0, 0.0))


def accelerate_then_turn(
    latitude: float,
    *,
    rest: float = 60.0,
    accelerate: float = 20.0,
    acceleration: float = 2.0,
    cruise: float = 60.0,
    turn: float = 30.0,
    turn_angle: float = math.pi / 2,
    after: float = 60.0,
    samples_per_turn: int = 31,
) -> FlightProfile:
    """At rest, a northward acceleration, cruise, a level turn, cruise (ned15 convention).

    Level flight (roll = pitch = 0): during the acceleration ``f^n = (a, 0, -g)`` (reached
    and left by ramps of ``min(1 s, accelerate / 4)``, the velocity following); in the
    turn at rate ``psi' = turn_angle / turn`` with speed ``V`` the centripetal acceleration
    ``V psi'`` points to the turn centre, ``f^n = V psi' (-sin psi, cos psi, 0) + (0, 0, -g)``;
    ``f^b = C_b^n' f^n`` and ``v = V (cos psi, sin psi, 0)``, sampled ``samples_per_turn``
    times through the turn (the centripetal term ramps in and out over the first and last
    sample interval) and interpolated linearly.  ``g`` is :func:`normal_gravity` at
    ``latitude`` (rad).
    """
    g = normal_gravity(latitude)
    durations = [_duration(n, v) for n, v in (("rest", rest), ("accelerate", accelerate),
                                               ("cruise", cruise), ("turn", turn), ("after", after))]
    rest, accelerate, cruise, turn, after = durations
    rate = turn_angle / turn
    times: list[float] = []
    att: list[tuple[float, float, float]] = []
    vel: list[tuple[float, float, float]] = []
    force: list[tuple[float, float, float]] = []

    def add(t: float, psi: float, v: tuple, fn: tuple) -> None:
        times.append(t)
        att.append((0.0, 0.0, psi))
        vel.append(v)
        force.append(tuple(dcm_body_to_ned(0.0, 0.0, psi).T @ np.asarray(fn)))

    level = (0.0, 0.0, -g)
    push = (acceleration, 0.0, -g)
    ramp = min(1.0, accelerate / 4)
    speed = acceleration * (accelerate - ramp)  # what the ramped specific force integrates to
    add(0.0, 0.0, (0.0, 0.0, 0.0), level)
    add(rest, 0.0, (0.0, 0.0, 0.0), level)
    add(rest + ramp, 0.0, (0.5 * acceleration * ramp, 0.0, 0.0), push)
    t1 = rest + accelerate
    add(t1 - ramp, 0.0, (speed - 0.5 * acceleration * ramp, 0.0, 0.0), push)
    add(t1, 0.0, (speed, 0.0, 0.0), level)
    t2 = t1 + cruise
    for k in range(samples_per_turn):
        s = k / (samples_per_turn - 1)
        psi = turn_angle * s
        fn = (-speed * rate * math.sin(psi), speed * rate * math.cos(psi), -g)
        if k in (0, samples_per_turn - 1):
            fn = level
        add(t2 + s * turn, psi, (speed * math.cos(psi), speed * math.sin(psi), 0.0), fn)
    add(t2 + turn + after, turn_angle,
        (speed * math.cos(turn_angle), speed * math.sin(turn_angle), 0.0), level)
    return FlightProfile(times, att, velocity=vel, specific_force=force)


def _duration(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not (0 < float(value) < math.inf):
        raise ModelError(f"{name} must be a positive finite duration (s), found {value!r}")
    return float(value)
