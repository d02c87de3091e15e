"""The transition matrix of a time-varying system, sampled on an adaptive grid (seed eq. 4-5).

For ``dx/dt = A(t) x``, ``y = C(t) x`` on ``[t0, tf]`` the transition matrix solves
``dF/dt = A(t) F``, ``F(t0, t0) = I``, and ``S(t, t0) = C(t) F(t, t0)`` maps the initial
error to the output.  :func:`propagate` samples ``S`` for
:func:`obscert.structure.intervals.interval_observability` and
:func:`obscert.structure.degree.degree_of_observability`:

1. one diagonal power-of-two scaling ``x = D z`` and output scaling ``E`` for the whole
   interval, from :func:`~obscert.structure.balance.balance_pair` applied to the entrywise
   largest ``|A(t)|``, ``|C(t)|`` over a first uniform sampling;
2. ``F`` by fourth-order Magnus steps (Iserles and Norsett, "On the solution of linear
   differential equations in Lie groups", Phil. Trans. R. Soc. A 357, 1999):
   with Gauss points ``t + (1/2 -+ sqrt(3)/6) h``,
   ``Omega = h/2 (A_1 + A_2) + sqrt(3)/12 h^2 [A_2, A_1]``, ``F(t + h) = expm(Omega) F(t)``;
   each step is compared with two half steps and accepted when
   ``||F_h - F_{h/2} F_{h/2}||_1 <= step_rtol max(1, ||F_{h/2} F_{h/2}||_1)``, with
   ``step_rtol = 1e-2 * rank_rtol`` by default (the rank decision must not see the
   integration error); the grid is adaptive and always contains the breakpoints of the
   profile, so no step straddles a jump of a piecewise-constant model;
3. quadrature weights ``w_k``: trapezoidal on the accepted grid, composite Simpson on the
   grid with its midpoints (every step halved, whose transitions the error control
   produced anyway).

Discrete time: ``x[k+1] = A_k x[k]``, ``y[k] = C_k x[k]`` for ``k = t0..tf``; the samples of
``C_k F(k, t0)`` with unit weights are exact and need no grid.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..arrays import frozen
from ..errors import ModelError
from ..system import LinearSystem
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from .balance import balance_pair

__all__ = ["Propagation", "SystemAt", "propagate", "INITIAL_STEPS"]

LAST_STEP_SLACK = 1e-12
"""Relative slack by which a step may overshoot the knot and still be the last of its piece."""
MIN_STEP_FRACTION = 1e-9
"""Steps are not halved below this fraction of the interval (the error test then accepts)."""
STEP_RTOL_FRACTION = 1e-2
"""Default step accuracy, as a fraction of the rank tolerance."""

SystemAt = Callable[[float], LinearSystem] | Sequence[LinearSystem]

#: Uniform steps of the first sampling (balancing pattern, initial step bound).
INITIAL_STEPS = 64
_SQRT3 = float(np.sqrt(3.0))


@dataclass(frozen=True, eq=False)
class Propagation:
    """Samples of ``S(t_k, t0)`` in balanced coordinates on one grid.

    Attributes
    ----------
    times : ndarray (N,)
        Nodes (continuous time) or step indices (discrete time).
    weights : ndarray (N,)
        Quadrature weights: trapezoidal on the coarse grid, composite Simpson on the refined
        one (ones in discrete time).
    F : ndarray (N, n, n)
        ``D^{-1} F(t_k, t0) D``: transition matrices in balanced coordinates.
    C : ndarray (N, p, n)
        ``C(t_k) D`` (balanced states, original output units).
    step_A : ndarray (N - 1, n, n)
        ``D^{-1} A D`` at the midpoint of each step (continuous time) or ``A_k`` (discrete).
    step_F : ndarray (N - 1, n, n)
        Transition of each step, balanced coordinates.
    state_scale, output_scale : ndarray
        ``D`` and ``E`` of the balancing.
    system : LinearSystem
        The system at ``t0`` (names, dimensions).
    discrete : bool
    """

    times: NDArray[np.float64]
    weights: NDArray[np.float64]
    F: NDArray[np.float64]
    C: NDArray[np.float64]
    step_A: NDArray[np.float64]
    step_F: NDArray[np.float64]
    state_scale: NDArray[np.float64]
    output_scale: NDArray[np.float64]
    system: LinearSystem
    discrete: bool


class _Sampler:
    """Calls ``system_at`` once per time and checks every answer against the first."""

    def __init__(self, system_at: Callable[[float], LinearSystem], ref: LinearSystem | None = None):
        self.system_at = system_at
        self.cache: dict[float, LinearSystem] = {}
        self.ref = ref

    def __call__(self, t: float) -> LinearSystem:
        t = float(t)
        got = self.cache.get(t)
        if got is not None:
            return got
        s = self.system_at(t)
        if not isinstance(s, LinearSystem):
            raise ModelError(f"system_at({t!r}) must return a LinearSystem, found {type(s).__name__}")
        if self.ref is None:
            self.ref = s
        _check_like(s, self.ref, f"system_at({t!r})", "system_at(t0)")
        if s.discrete:
            raise ModelError(f"system_at({t!r}) is a discrete-time system; a callable system_at "
                             "describes continuous time (pass a sequence of systems for discrete time)")
        self.cache[t] = s
        return s


def _check_like(s: LinearSystem, ref: LinearSystem, what: str, ref_what: str) -> None:
    if s.n != ref.n:
        raise ModelError(f"{what} has n = {s.n} states, expected n = {ref.n} as {ref_what}")
    if s.state_names != ref.state_names:
        raise ModelError(f"{what} has state names {list(s.state_names)}, expected "
                         f"{list(ref.state_names)} as {ref_what}")
    if s.p != ref.p or s.output_names != ref.output_names:
        raise ModelError(f"{what} has outputs {list(s.output_names)}, expected "
                         f"{list(ref.output_names)} as {ref_what}")


def _interval(t0: Any, tf: Any) -> tuple[float, float]:
    for name, v in (("t0", t0), ("tf", tf)):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) \
                or not np.isfinite(v):
            raise ModelError(f"interval end {name} must be a finite real number, found {v!r}")
    if not float(tf) > float(t0):
        raise ModelError(f"the interval needs tf > t0, found t0 = {t0!r}, tf = {tf!r}")
    return float(t0), float(tf)


def _breakpoints(system_at: Any, breakpoints: Any, t0: float, tf: float) -> NDArray:
    if breakpoints is None:
        breakpoints = getattr(system_at, "breakpoints", None)
    if breakpoints is None:
        return np.array([t0, tf])
    b = np.asarray(breakpoints, dtype=float).ravel()
    if not np.all(np.isfinite(b)):
        raise ModelError(f"breakpoints must be finite times, found {b.tolist()}")
    b = b[(b > t0) & (b < tf)]
    return np.unique(np.concatenate([[t0, tf], b]))


def _magnus4(sample: _Sampler, d: NDArray, t: float, h: float) -> tuple[NDArray, NDArray]:
    """One fourth-order Magnus step in balanced coordinates: (transition, midpoint A)."""
    a1 = _balanced_A(sample(t + (0.5 - _SQRT3 / 6.0) * h), d)
    a2 = _balanced_A(sample(t + (0.5 + _SQRT3 / 6.0) * h), d)
    omega = 0.5 * h * (a1 + a2) + (_SQRT3 / 12.0) * h * h * (a2 @ a1 - a1 @ a2)
    return sla.expm(omega), 0.5 * (a1 + a2)


def _balanced_A(s: LinearSystem, d: NDArray) -> NDArray:
    return (np.asarray(s.A) * d[None, :]) / d[:, None]


def _trapezoid(times: NDArray) -> NDArray:
    w = np.zeros(times.size)
    h = np.diff(times)
    w[:-1] += 0.5 * h
    w[1:] += 0.5 * h
    return w


def _simpson(times: NDArray) -> NDArray:
    """Composite Simpson weights on nodes ``t_0, m_1, t_1, m_2, ...`` (midpoints interleaved)."""
    w = np.zeros(times.size)
    h = times[2::2] - times[:-2:2]
    w[:-2:2] += h / 6.0
    w[1::2] += 4.0 * h / 6.0
    w[2::2] += h / 6.0
    return w


def _continuous(system_at: Callable[[float], LinearSystem], t0: float, tf: float,
                knots: NDArray, max_step: float, step_rtol: float,
                ) -> tuple[Propagation, Propagation, float]:
    """Adaptive Magnus integration: (coarse grid, every step halved, largest error estimate)."""
    sample = _Sampler(system_at)
    first = sample(t0)
    # balancing pattern: entrywise largest |A|, |C| over a uniform first sampling
    probe = np.unique(np.concatenate([np.linspace(t0, tf, INITIAL_STEPS + 1), knots]))
    big_A = np.zeros((first.n, first.n))
    big_C = np.zeros((first.p, first.n))
    for t in probe:
        s = sample(t)
        big_A = np.maximum(big_A, np.abs(s.A))
        big_C = np.maximum(big_C, np.abs(s.C))
    bal = balance_pair(big_A, big_C)
    d = np.asarray(bal.state_scale)
    n = first.n
    eye = np.eye(n)

    coarse_t, fine_t = [t0], [t0]
    coarse_F, fine_F = [eye], [eye]
    coarse_A, fine_A, coarse_step, fine_step = [], [], [], []
    worst = 0.0
    h = max_step
    for a, b in zip(knots[:-1], knots[1:]):
        t = float(a)
        half: tuple[float, tuple[NDArray, NDArray]] | None = None
        while t < b:
            h = min(h, max_step)
            last = b - t <= h * (1.0 + LAST_STEP_SLACK)
            step = b - t if last else h
            full = half[1] if half is not None and half[0] == step else _magnus4(sample, d, t, step)
            first_half = _magnus4(sample, d, t, 0.5 * step)
            second_half = _magnus4(sample, d, t + 0.5 * step, 0.5 * step)
            both = second_half[0] @ first_half[0]
            err = float(np.linalg.norm(full[0] - both, 1) / max(1.0, float(np.linalg.norm(both, 1))))
            if err > step_rtol and step > MIN_STEP_FRACTION * (tf - t0):
                h = 0.5 * step
                half = (h, first_half)  # the first half is the next attempt's full step
                continue
            half = None
            worst = max(worst, err)
            mid, end = t + 0.5 * step, (float(b) if last else t + step)
            coarse_t.append(end)
            coarse_F.append(full[0] @ coarse_F[-1])
            coarse_A.append(full[1])
            coarse_step.append(full[0])
            fine_t.extend([mid, end])
            fine_F.append(first_half[0] @ fine_F[-1])
            fine_F.append(second_half[0] @ fine_F[-1])
            fine_A.extend([first_half[1], second_half[1]])
            fine_step.extend([first_half[0], second_half[0]])
            t = end
            if err < step_rtol / 32.0:
                h = 2.0 * step
            elif not last:
                h = step
    out = []
    for ts, Fs, As, Ps, rule in ((coarse_t, coarse_F, coarse_A, coarse_step, _trapezoid),
                                 (fine_t, fine_F, fine_A, fine_step, _simpson)):
        times = np.asarray(ts)
        C = np.stack([np.asarray(sample(t).C) * d[None, :] for t in times])
        out.append(Propagation(frozen(times), frozen(rule(times)), frozen(np.stack(Fs)),
                               frozen(C), frozen(np.stack(As)), frozen(np.stack(Ps)),
                               frozen(d), frozen(bal.output_scale), first, False))
    return out[0], out[1], worst


def _discrete(systems: Sequence[LinearSystem], t0: Any, tf: Any) -> Propagation:
    if isinstance(systems, LinearSystem) or not isinstance(systems, Sequence):
        raise ModelError("for discrete time, system_at must be a sequence of LinearSystem (one "
                         f"per step), found {type(systems).__name__}")
    for name, v in (("t0", t0), ("tf", tf)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise ModelError(f"for discrete time, {name} must be a step index (int), found {v!r}")
    k0, kf = int(t0), int(tf)
    if not 0 <= k0 < kf < len(systems):
        raise ModelError(f"for discrete time the interval needs 0 <= t0 < tf <= {len(systems) - 1} "
                         f"(the last index of the sequence), found t0 = {k0}, tf = {kf}")
    seq = list(systems[k0:kf + 1])
    for j, s in enumerate(seq):
        if not isinstance(s, LinearSystem):
            raise ModelError(f"system {k0 + j} must be a LinearSystem, found {type(s).__name__}")
        if not s.discrete:
            raise ModelError(f"system {k0 + j} is continuous-time; a sequence describes discrete time")
        _check_like(s, seq[0], f"system {k0 + j}", f"system {k0}")
    big_A = np.max(np.stack([np.abs(s.A) for s in seq]), axis=0)
    big_C = np.max(np.stack([np.abs(s.C) for s in seq]), axis=0)
    bal = balance_pair(big_A, big_C)
    d = np.asarray(bal.state_scale)
    Fs = [np.eye(seq[0].n)]
    As = [_balanced_A(s, d) for s in seq[:-1]]
    for Ak in As:
        Fs.append(Ak @ Fs[-1])
    C = np.stack([np.asarray(s.C) * d[None, :] for s in seq])
    times = np.arange(k0, kf + 1, dtype=float)
    step = np.stack(As) if As else np.zeros((0, seq[0].n, seq[0].n))
    return Propagation(frozen(times), frozen(np.ones(times.size)), frozen(np.stack(Fs)), frozen(C),
                       frozen(step), frozen(step), frozen(d), frozen(bal.output_scale), seq[0], True)


def propagate(system_at: SystemAt, t0: Any, tf: Any, *, tol: Tolerances | None = None,
              breakpoints: Sequence[float] | None = None, max_step: float | None = None,
              step_rtol: float | None = None) -> tuple[Propagation, Propagation, float]:
    """Sample ``S(t, t0)`` on an adaptive grid: ``(coarse, refined, largest step error)``.

    Continuous time (``system_at`` callable): see the module docstring; ``refined`` has
    every step of ``coarse`` halved.  Discrete time (a sequence): both are the exact step
    sequence ``t0..tf`` and the error is 0.  Used by :func:`interval_observability` and
    :func:`obscert.structure.degree.degree_of_observability`.
    """
    tol = DEFAULT_TOLERANCES if tol is None else tol
    if not callable(system_at):
        p = _discrete(system_at, t0, tf)
        return p, p, 0.0
    a, b = _interval(t0, tf)
    knots = _breakpoints(system_at, breakpoints, a, b)
    if max_step is None:
        max_step = (b - a) / INITIAL_STEPS
    if not (isinstance(max_step, (int, float, np.floating)) and 0 < max_step < np.inf):
        raise ModelError(f"max_step must be a positive finite time, found {max_step!r}")
    rtol = STEP_RTOL_FRACTION * tol.rank_rtol if step_rtol is None else float(step_rtol)
    if not 0 < rtol < 1:
        raise ModelError(f"step_rtol must be in (0, 1), found {step_rtol!r}")
    return _continuous(system_at, a, b, knots, float(max_step), rtol)
