"""The benchmark's systems: planted, the seed paper's 16-state model, exact block models, and
a 600 s flight of the 15-state NED model.

* Planted systems (:func:`obscert.testing.planted.planted_system`): ``n`` states, ``p = n // 3``
  outputs, ``n // 4`` unobservable eigenvalues drawn uniformly from ``[-2, -0.5]`` (so the
  pair is detectable but not observable), a random orthogonal basis and, optionally, a
  random diagonal ill-scaling.
* The seed paper's 16-state SINS instrument-error model (:func:`obscert.models.sins16`)
  with its printed Markov rates made negative (:data:`SINS16_PARAMS`): the first-order
  Gauss-Markov models ``d x / dt = -alpha x + xi`` are then stable; and with the printed
  data.
* Exactly structured block models (:func:`obscert.testing.planted.exact_block_system`):
  ``n`` states, ``p = n // 3`` outputs, ``n // 4`` unobservable eigenvalues
  ``-(1 + j / 8)``, dyadic entries, states permuted (no rounding), for the exact route
  against the floating-point one.
* SLICOT's CD player benchmark (:func:`obscert.models.cdplayer.cd_player`, ``n = 120``,
  ``p = 2``) for the observer designs at realistic size.
* A flight of :data:`FLIGHT_SECONDS` seconds of :func:`obscert.models.ned15` (position
  measured, latitude 0.7 rad): rest, a northward acceleration, cruise, a level turn,
  cruise (:func:`obscert.models.flight.accelerate_then_turn`, :data:`FLIGHT_MANOEUVRE`),
  with the prior and noise of ``problems/flights/accelerate-then-turn.toml``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ObscertError
from ..models import sins16
from ..models.cdplayer import cd_player
from ..models.flight import accelerate_then_turn, flight_system
from ..system import LinearSystem
from ..testing.planted import exact_block_system, integer_block_system, planted_system

__all__ = ["BenchmarkError", "Unavailable", "BenchSystem", "SINS16_PARAMS", "FLIGHT_SECONDS",
           "FLIGHT_MANOEUVRE", "FLIGHT_LATITUDE", "FLIGHT_P0", "planted_bench_system",
           "sins16_bench_system", "sins16_printed_bench_system", "exact_block_bench_system",
           "integer_bench_system", "cd_player_bench_system", "few_modes_bench_system",
           "flight_bench_system", "scale_bench_system"]

SINS16_PARAMS: dict[str, Any] = {"alpha_gyro": (-0.001, -0.04, -0.025),
                                 "alpha_accel": (-0.001, -0.04, -0.025)}
"""Keyword arguments of :func:`obscert.models.sins16` for the benchmark: the paper's rates
(section 4, first case) with a negative sign, so the Markov states are stable."""

FLIGHT_SECONDS = 600.0
"""Length of the benchmark flight (s): the sum of the phases of :data:`FLIGHT_MANOEUVRE`."""
FLIGHT_LATITUDE = 0.7
FLIGHT_MANOEUVRE: dict[str, float] = {"rest": 120.0, "accelerate": 30.0, "acceleration": 2.0,
                                      "cruise": 180.0, "turn": 60.0, "after": 210.0}
"""Phases (s) and acceleration (m/s^2) of the flight; they add up to :data:`FLIGHT_SECONDS`."""
FLIGHT_P0 = (100.0,) * 3 + (1.0,) * 3 + (1e-4,) * 3 + (1e-10,) * 3 + (1e-4,) * 3
"""Prior variances (diagonal of ``P0``) of the flight's degree of observability, ``R = 1``."""


class BenchmarkError(ObscertError, RuntimeError):
    """A benchmarked computation did not give the answer the benchmark relies on."""


class Unavailable(Exception):
    """A case cannot run in this installation (missing module, failed design)."""


@dataclass(frozen=True, eq=False)
class BenchSystem:
    """A benchmark system.

    Attributes
    ----------
    key
        Short name used in the report (``"planted-n32"``, ``"sins16"``).
    system
        The system (for a flight: the model at the start of the interval).
    description
        One line for the report.
    flight, interval
        For a flight: a factory of a fresh ``system_at`` (``t -> LinearSystem``, whose
        evaluation cache starts empty, as a user's first analysis) and ``(t0, tf)`` in s.
    parametric
        For a parametric case: ``(builder, symbolic parameters, fixed keywords)``.
    """

    key: str
    system: LinearSystem
    description: str
    flight: Callable[[], Callable[[float], LinearSystem]] | None = None
    interval: tuple[float, float] | None = None
    parametric: tuple[str, tuple[str, ...], dict[str, Any]] | None = None

    @property
    def n(self) -> int:
        """State dimension."""
        return self.system.n


def planted_bench_system(n: int, *, seed: int, spread: float = 1.0) -> BenchSystem:
    """Planted detectable system with ``n`` states, ``n // 3`` outputs and ``n // 4``
    stable unobservable eigenvalues (generator seeded with ``seed + n``)."""
    rng = np.random.default_rng(seed + n)
    k = n // 4
    eigs = -rng.uniform(0.5, 2.0, size=k)
    p = max(1, n // 3)
    planted = planted_system(n, eigs, p=p, spread=spread, rng=rng)
    if not planted.detectable:
        raise BenchmarkError(f"planted system n = {n} is not detectable by construction")
    text = (f"planted, n = {n}, p = {p}, {k} unobservable eigenvalues in [-2, -0.5], "
            f"spread {spread:g}, seed {seed + n}")
    return BenchSystem(f"planted-n{n}", planted.system, text)


def few_modes_bench_system(n: int = 100, *, seed: int = 1, modes: int = 4) -> BenchSystem:
    """Planted detectable system with ``n`` states, ``n // 10`` outputs and ``modes`` stable
    unobservable eigenvalues in ``[-1, -0.05]``: the model on which the fast route once fell
    into the SDP (its structural ``P`` is definite only on paper)."""
    rng = np.random.default_rng(seed + n)
    p = max(1, n // 10)
    planted = planted_system(n, -rng.uniform(0.05, 1.0, size=modes), p=p, rng=rng)
    if not planted.detectable:
        raise BenchmarkError(f"planted system n = {n} is not detectable by construction")
    text = (f"planted, n = {n}, p = {p}, {modes} unobservable eigenvalues in [-1, -0.05], "
            f"seed {seed + n}")
    return BenchSystem(f"fewmodes-n{n}-p{p}", planted.system, text)


def exact_block_bench_system(n: int, *, seed: int) -> BenchSystem:
    """Exactly structured block model with ``n`` states, ``n // 3`` outputs and ``n // 4``
    stable unobservable eigenvalues ``-(1 + j / 8)`` (generator seeded with ``seed + n``)."""
    k = n // 4
    ps = exact_block_system(n, [-(1.0 + j / 8.0) for j in range(k)],
                            rng=np.random.default_rng(seed + n))
    text = (f"exact block model, n = {n}, p = {ps.system.p}, {k} unobservable eigenvalues "
            f"-(1 + j/8), dyadic entries, states permuted, seed {seed + n}")
    return BenchSystem(f"exact-block-n{n}", ps.system, text)


def integer_bench_system(n: int = 100, p: int = 2, k: int = 3, *, seed: int = 1) -> BenchSystem:
    """The integer block model of :func:`obscert.testing.planted.integer_block_system`: many
    unstable observable modes seen through few outputs, the hard case of the global bound."""
    text = (f"integer blocks, n = {n}, p = {p}, {k} exactly unobservable stable modes, "
            f"states permuted, seed {seed}")
    return BenchSystem(f"integer-n{n}-p{p}", integer_block_system(n, p, k, seed), text)


def sins16_bench_system() -> BenchSystem:
    """The seed paper's 16-state model with stable Markov states (:data:`SINS16_PARAMS`)."""
    sys = sins16(**SINS16_PARAMS)
    return BenchSystem("sins16", sys, "seed paper 16-state SINS model, Markov rates "
                       "-(0.001, 0.04, 0.025) for gyro and accelerometer, p = 6")


def sins16_printed_bench_system() -> BenchSystem:
    """The seed paper's 16-state model with its printed data (positive Markov rates)."""
    return BenchSystem("sins16-printed", sins16(), "seed paper 16-state SINS model with the "
                       "printed data (Markov rates +(0.001, 0.04, 0.025): unstable but "
                       "observable), p = 6")


def cd_player_bench_system() -> BenchSystem:
    """SLICOT's CD player benchmark (:func:`obscert.models.cdplayer.cd_player`): observer
    designs at a size users have."""
    return BenchSystem("cdplayer", cd_player(), "SLICOT CD player benchmark (Chahlaoui & Van "
                       "Dooren 2002), n = 120, m = 2, p = 2, lightly damped modes 2.4 .. 4.3e4 "
                       "rad/s")


def flight_bench_system(seconds: float = FLIGHT_SECONDS) -> BenchSystem:
    """The ned15 flight of :data:`FLIGHT_MANOEUVRE` (``seconds`` long: the phases scaled)."""
    scale = seconds / FLIGHT_SECONDS
    phases = {k: (v if k == "acceleration" else v * scale) for k, v in FLIGHT_MANOEUVRE.items()}

    def fresh() -> Callable[[float], LinearSystem]:
        profile = accelerate_then_turn(FLIGHT_LATITUDE, rest=phases["rest"],
                                       accelerate=phases["accelerate"],
                                       acceleration=phases["acceleration"],
                                       cruise=phases["cruise"], turn=phases["turn"],
                                       after=phases["after"])
        return flight_system(profile, "ned15", latitude=FLIGHT_LATITUDE)

    t0, tf = 0.0, float(sum(v for k, v in phases.items() if k != "acceleration"))
    text = (f"ned15 flight of {tf - t0:g} s, position measured, latitude {FLIGHT_LATITUDE} rad: "
            f"rest {phases['rest']:g} s, {phases['accelerate']:g} s northward at "
            f"{phases['acceleration']:g} m/s^2, cruise {phases['cruise']:g} s, a 90 degree "
            f"level turn in {phases['turn']:g} s, cruise {phases['after']:g} s")
    return BenchSystem(f"ned15-flight{tf - t0:g}", fresh()(t0), text, fresh, (t0, tf))


PARAMETRIC_CASES_DATA: dict[str, tuple[str, tuple[str, ...], dict[str, Any], str]] = {
    "parametric-single-channel": (
        "single_channel_augmented", ("alpha_gyro", "alpha_accel", "g"), {},
        "single channel with both Markov models, alpha_gyro, alpha_accel and g symbolic"),
    "parametric-sins16-rates3": (
        "sins16", ("alpha_gyro[0]", "alpha_accel[1]", "alpha_gyro[2]"), {},
        "16-state SINS model, three Markov rates symbolic, the paper's other data fixed"),
}
"""The parametric benchmark cases: key -> (builder, parameters, fixed keywords, text)."""


def parametric_bench_system(key: str) -> BenchSystem:
    """A parametric case of :data:`PARAMETRIC_CASES_DATA` (its system: the builder's default)."""
    from ..models import BUILDERS

    builder, params, fixed, text = PARAMETRIC_CASES_DATA[key]
    nominal = {"alpha_gyro": 0.001, "alpha_accel": 0.04} if builder == "single_channel_augmented" else {}
    return BenchSystem(key, BUILDERS[builder](**nominal, **fixed), text,
                       parametric=(builder, params, dict(fixed)))


def scale_bench_system(n: int, p: int, modes: int, *, dt: float | None = None,
                       spread: float = 1.0, seed: int = 1) -> BenchSystem:
    """Planted detectable system for the scale benchmark (:mod:`obscert.bench.scale`):
    ``n`` states, ``p`` outputs, ``modes`` stable unobservable eigenvalues (continuous time:
    in ``[-1, -0.05]``; discrete time, sample time ``dt``: in ``[-0.9, 0.9]``), diagonal
    ill-scaling ``spread`` (generator seeded with ``seed + n``)."""
    rng = np.random.default_rng(seed + n)
    eigs = -rng.uniform(0.05, 1.0, size=modes) if dt is None else rng.uniform(-0.9, 0.9, size=modes)
    planted = planted_system(n, eigs, p=p, spread=spread, dt=dt, rng=rng)
    if not planted.detectable:
        raise BenchmarkError(f"planted system n = {n} is not detectable by construction")
    time_text = "continuous time" if dt is None else f"discrete time (dt = {dt:g})"
    text = (f"planted, n = {n}, p = {p}, {modes} unobservable eigenvalues in "
            f"{'[-1, -0.05]' if dt is None else '[-0.9, 0.9]'}, {time_text}, spread {spread:g}, "
            f"seed {seed + n}")
    key = f"scale-n{n}-p{p}-m{modes}-{'ct' if dt is None else 'dt'}" + \
        (f"-s{spread:g}" if spread > 1 else "")
    return BenchSystem(key, planted.system, text)
