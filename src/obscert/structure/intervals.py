"""Observability of a time-varying system over an interval (seed eq. 4-7).

For ``dx/dt = A(t) x``, ``y = C(t) x`` on ``[t0, tf]`` the transition matrix solves
``dF/dt = A(t) F``, ``F(t0, t0) = I``, and ``S(t, t0) = C(t) F(t, t0)`` maps the initial
error to the output (seed eq. 4-5).  An initial error ``x0`` is invisible iff
``S(t, t0) x0 = 0`` for every ``t`` in the interval (eq. 6); coordinate ``i`` is
unobservable iff some invisible ``x0`` has ``x0_i != 0`` (eq. 6-7).  The invisible set is the
null space of the observability Gramian ``W = int S' S dt`` (Kalman, Ho and Narendra,
"Controllability of linear dynamical systems", Contrib. Diff. Eq. 1, 1963).

Computation, without ever forming ``W`` (which would square the conditioning):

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
3. the square-root Gramian: the stack of ``sqrt(w_k) E^{-1} C(t_k) D F_z(t_k)`` with
   quadrature weights ``w_k`` (trapezoidal on the grid, composite Simpson on the grid with
   its midpoints), reduced by QR node after node (``W ~ U'U``).  For the rank decision the
   stack is equilibrated: each node's block divided by its norm (positive weights change
   no null space; growing or decaying modes then cannot hide the other nodes) and each
   column by the power of two nearest its norm (a diagonal change of coordinates that
   undoes how the interval length separates a chain of integrators); the singular values
   of that stack decide the rank (``sigma > rank_rtol sigma_max``) and how it grows along
   the interval;
4. refinement: the same computation on the grid with every step halved (whose
   transitions the error control produced anyway) must give the same rank; otherwise the
   grid is halved and the tolerance tightened, at most ``max_refinements`` times, and the
   result says whether the two grids agreed.

Discrete time: ``x[k+1] = A_k x[k]``, ``y[k] = C_k x[k]`` for ``k = t0..tf``; the stack of
``C_k F(k, t0)`` with unit weights is exact and needs no grid.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from .._arrays import frozen, json_safe
from ..errors import ModelError
from ..system import LinearSystem
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from .balance import balance_pair
from .named import coordinate_presence
from .observability import COORDINATE_ATOL

__all__ = ["IntervalObservability", "Propagation", "interval_observability", "propagate"]

SystemAt = Callable[[float], LinearSystem] | Sequence[LinearSystem]

#: Uniform steps of the first sampling (balancing pattern, initial step bound).
INITIAL_STEPS = 64
_SQRT3 = float(np.sqrt(3.0))


# --------------------------------------------------------------------------- propagation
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
            last = b - t <= h * (1.0 + 1e-12)
            step = b - t if last else h
            full = half[1] if half is not None and half[0] == step else _magnus4(sample, d, t, step)
            first_half = _magnus4(sample, d, t, 0.5 * step)
            second_half = _magnus4(sample, d, t + 0.5 * step, 0.5 * step)
            both = second_half[0] @ first_half[0]
            err = float(np.linalg.norm(full[0] - both, 1) / max(1.0, float(np.linalg.norm(both, 1))))
            if err > step_rtol and step > 1e-9 * (tf - t0):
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
    rtol = 1e-2 * tol.rank_rtol if step_rtol is None else float(step_rtol)
    if not 0 < rtol < 1:
        raise ModelError(f"step_rtol must be in (0, 1), found {step_rtol!r}")
    return _continuous(system_at, a, b, knots, float(max_step), rtol)


# --------------------------------------------------------------------------- rank
@dataclass(frozen=True, eq=False)
class IntervalObservability:
    """Observability of a time-varying system over ``[t0, tf]`` (seed eq. 4-7).

    Attributes
    ----------
    n, rank : int
        State dimension and rank of the square-root Gramian (refined grid).
    t0, tf : float
    discrete : bool
    singular_values : ndarray (n,)
        Of the square-root Gramian, relative to the largest (the rank evidence).
    threshold : float
        ``rank_rtol``: relative values above it count.
    gap : float
        ``sigma_rank / sigma_(rank+1)`` (``inf`` when nothing was dropped).
    weak : bool
        ``gap < gap_warn``: the rank depends on the tolerance.
    unobservable_basis : ndarray (n, n - rank)
        Orthonormal basis of the invisible initial errors (original coordinates).
    unobservable_states : tuple of str
        States touched by that subspace (eq. 6-7), by :data:`COORDINATE_ATOL` on the
        balanced basis, as :func:`obscert.observability` decides.
    state_presence : ndarray (n,)
        Row norms of the balanced orthonormal basis behind ``unobservable_states``.
    rank_times, rank_growth : ndarray
        Rank of the Gramian over ``[t0, t]`` at every node ``t`` of the refined grid.
    grid : ndarray
        The coarse adaptive grid (its steps halved give the refined grid).
    coarse_rank : int
        The rank on ``grid``; equal to ``rank`` when ``refinement_consistent``.
    refinement_consistent : bool
        Halving every step did not change the rank.
    refinements : int
        How many times the grid was halved and the step tolerance tightened.
    step_error : float
        Largest accepted local error estimate of the transition matrix (relative).
    growth : float
        ``max_k ||D^{-1} F(t_k, t0) D||_2``: beyond ``rank_rtol / (n eps)`` the rounding of
        ``F`` alone can make an invisible direction look visible (``reason`` says so).
    state_names : tuple of str
    reason : str
        Empty when the rank is well decided; otherwise why it deserves doubt.
    """

    n: int
    rank: int
    t0: float
    tf: float
    discrete: bool
    singular_values: NDArray[np.float64]
    threshold: float
    gap: float
    weak: bool
    unobservable_basis: NDArray[np.float64]
    unobservable_states: tuple[str, ...]
    state_presence: NDArray[np.float64]
    rank_times: NDArray[np.float64]
    rank_growth: NDArray[np.int64]
    grid: NDArray[np.float64]
    coarse_rank: int
    refinement_consistent: bool
    refinements: int
    step_error: float
    growth: float
    state_names: tuple[str, ...]
    reason: str

    @property
    def observable(self) -> bool:
        return self.rank == self.n

    def to_dict(self) -> dict:
        """JSON-ready summary (strict JSON)."""
        return json_safe({
            "n": self.n, "rank": self.rank, "observable": self.observable,
            "t0": self.t0, "tf": self.tf, "discrete": self.discrete,
            "singular_values": self.singular_values, "threshold": self.threshold,
            "gap": self.gap, "weak": self.weak,
            "unobservable_states": list(self.unobservable_states),
            "rank_growth": {"times": self.rank_times, "ranks": self.rank_growth},
            "grid_nodes": int(self.grid.size), "coarse_rank": self.coarse_rank,
            "refinement_consistent": self.refinement_consistent,
            "refinements": self.refinements, "step_error": self.step_error, "growth": self.growth,
            "reason": self.reason,
        })


def _row_blocks(p: Propagation) -> NDArray:
    """``sqrt(w_k) E^{-1} C_k F_k`` in balanced coordinates, shape (N, p, n)."""
    e = np.asarray(p.output_scale)
    return np.sqrt(np.asarray(p.weights))[:, None, None] * np.einsum(
        "kpn,knm->kpm", np.asarray(p.C) / e[None, :, None], np.asarray(p.F))


def _equilibrate(blocks: NDArray) -> tuple[NDArray, NDArray]:
    """Two-sided scaling of the stack for the rank decision: ``(scaled blocks, column scale)``.

    Each node's block is divided by its Frobenius norm (a positive weight per node changes
    no null space; it keeps growing or decaying modes from hiding the other nodes), then
    every column by the power of two nearest its norm (a diagonal change of coordinates
    ``z = c w``; the interval length sets how strongly a chain of integrators separates
    the columns, and this undoes it).  Zero blocks and zero columns are left alone.
    """
    norms = np.sqrt(np.einsum("kpn,kpn->k", blocks, blocks))
    scaled = blocks / np.where(norms > 0, norms, 1.0)[:, None, None]
    col = np.sqrt(np.einsum("kpn,kpn->n", scaled, scaled))
    c = np.ones(col.size)
    c[col > 0] = np.exp2(np.round(np.log2(col[col > 0])))
    return scaled / c[None, None, :], c


def _rank(s: NDArray, rtol: float) -> int:
    return int(np.count_nonzero(s > rtol * s[0])) if s.size and s[0] > 0 else 0


def _r_factor(a: NDArray) -> NDArray[np.float64]:
    """The triangular factor ``R`` of ``a = Q R`` (``numpy.linalg.qr(a, mode="r")``)."""
    # numpy's stubs declare a QRResult for every mode; mode "r" returns the R array alone
    r: NDArray[np.float64] = np.linalg.qr(a, mode="r")  # type: ignore[assignment]
    return r


def _growth(blocks: NDArray, rtol: float) -> tuple[NDArray, NDArray]:
    """Running R factor of the stacked blocks: final singular values, rank after each node."""
    n = blocks.shape[2]
    U = np.zeros((0, n))
    ranks = np.zeros(blocks.shape[0], dtype=np.int64)
    for k, blk in enumerate(blocks):
        U = _r_factor(np.vstack([U, blk]))
        ranks[k] = _rank(np.linalg.svd(U, compute_uv=False), rtol)
    return U, ranks


def interval_observability(
    system_at: SystemAt,
    t0: float,
    tf: float,
    *,
    tol: Tolerances | None = None,
    breakpoints: Sequence[float] | None = None,
    max_step: float | None = None,
    step_rtol: float | None = None,
    max_refinements: int = 3,
) -> IntervalObservability:
    """Observability of a time-varying system on ``[t0, tf]`` (seed eq. 4-7).

    Parameters
    ----------
    system_at
        Continuous time: a callable ``t -> LinearSystem`` (all with the same ``n``, state
        names and outputs).  Discrete time: a sequence of discrete :class:`LinearSystem`,
        item ``k`` giving ``A_k`` and ``C_k``.
    t0, tf
        The interval (``tf > t0``); step indices into the sequence in discrete time.
    tol
        ``rank_rtol`` decides the rank (relative to the largest singular value of the
        square-root Gramian) and, scaled by ``1e-2``, the local error of the transition
        matrix; ``gap_warn`` flags a weak decision.
    breakpoints
        Times where ``A`` or ``C`` may jump; always grid nodes.  Default: the attribute
        ``breakpoints`` of ``system_at`` when it has one (flight profiles do).
    max_step
        Largest step (default ``(tf - t0) / 64``).
    step_rtol
        Local error tolerance of the transition matrix (default ``1e-2 * rank_rtol``).
    max_refinements
        How often the grid may be halved when halving changes the rank.

    Returns
    -------
    IntervalObservability

    Notes
    -----
    The stack ``[sqrt(w_k) S(t_k, t0)]`` is a square root of the trapezoidal Gramian; its
    null space is the invisible subspace once the grid resolves ``S`` (a piecewise
    analytic function vanishes on an interval iff it vanishes on a fine enough grid), which
    the refinement check tests.  A constant system over any interval gives the Kalman rank
    of :func:`obscert.observability`; a piecewise-constant one the rank of
    :func:`obscert.segment_observability`.
    """
    tol = DEFAULT_TOLERANCES if tol is None else tol
    if isinstance(max_refinements, bool) or not isinstance(max_refinements, (int, np.integer)) \
            or max_refinements < 0:
        raise ModelError(f"max_refinements must be an integer >= 0, found {max_refinements!r}")
    rtol = tol.rank_rtol
    refinements = 0
    step = max_step
    srtol = step_rtol
    while True:
        coarse, fine, err = propagate(system_at, t0, tf, tol=tol, breakpoints=breakpoints,
                                      max_step=step, step_rtol=srtol)
        fine_blocks, col = _equilibrate(_row_blocks(fine))
        U, ranks = _growth(fine_blocks, rtol)
        if fine is coarse:
            coarse_rank = int(ranks[-1])
        else:
            cb, _ = _equilibrate(_row_blocks(coarse))
            coarse_rank = _rank(np.linalg.svd(cb.reshape(-1, cb.shape[2]), compute_uv=False), rtol)
        if coarse_rank == ranks[-1] or refinements >= max_refinements:
            break
        refinements += 1
        grid_step = float(np.max(np.diff(coarse.times)))
        step = 0.5 * grid_step
        srtol = (1e-2 * rtol if srtol is None else srtol) / 32.0
    _, s, vh = np.linalg.svd(U)
    n = U.shape[1]
    r = _rank(s, rtol)
    rel = s / s[0] if s.size and s[0] > 0 else s
    gap = float("inf") if r == n else (0.0 if r == 0 else
                                      (float("inf") if s[r] == 0 else float(s[r - 1] / s[r])))
    Vz = vh[r:].T / col[:, None]  # back from the equilibrated columns
    if Vz.shape[1]:
        Vz, _ = np.linalg.qr(Vz)
    presence = coordinate_presence(Vz)
    names = fine.system.state_names
    unobs = tuple(nm for nm, pr in zip(names, presence) if pr > COORDINATE_ATOL)
    V = np.asarray(fine.state_scale)[:, None] * Vz
    if V.shape[1]:
        V, _ = np.linalg.qr(V)
    consistent = coarse_rank == r
    growth = float(max(np.linalg.norm(Fk, 2) for Fk in np.asarray(fine.F)))
    weak = bool(r < n and gap < tol.gap_warn)
    reasons = []
    if not consistent:
        reasons.append(f"halving every step changed the rank ({coarse_rank} -> {r}) after "
                       f"{refinements} refinement(s); give breakpoints or a smaller max_step")
    if growth * n * np.finfo(float).eps > rtol:
        reasons.append(f"the transition matrix grows by {growth:.3g} over the interval: its "
                       f"rounding exceeds rank_rtol = {rtol:.3g}, so a shorter interval "
                       "decides the rank more reliably")
    if weak:
        reasons.append(f"the rank {r} rests on a weak singular-value gap ({gap:.3g} < "
                       f"{tol.gap_warn:.3g}); it depends on the tolerance")
    return IntervalObservability(
        n=n, rank=r, t0=float(fine.times[0]), tf=float(fine.times[-1]), discrete=fine.discrete,
        singular_values=frozen(rel), threshold=float(rtol), gap=gap, weak=weak,
        unobservable_basis=frozen(V), unobservable_states=unobs, state_presence=frozen(presence),
        rank_times=frozen(fine.times), rank_growth=frozen(ranks), grid=frozen(coarse.times),
        coarse_rank=int(coarse_rank), refinement_consistent=bool(consistent),
        refinements=refinements, step_error=float(err), growth=growth, state_names=tuple(names),
        reason="; ".join(reasons),
    )
