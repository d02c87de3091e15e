"""Observability of a time-varying system over an interval (seed eq. 4-7).

For ``dx/dt = A(t) x``, ``y = C(t) x`` on ``[t0, tf]`` the transition matrix solves
``dF/dt = A(t) F``, ``F(t0, t0) = I``, and ``S(t, t0) = C(t) F(t, t0)`` maps the initial
error to the output (seed eq. 4-5).  An initial error ``x0`` is invisible iff
``S(t, t0) x0 = 0`` for every ``t`` in the interval (eq. 6); coordinate ``i`` is
unobservable iff some invisible ``x0`` has ``x0_i != 0`` (eq. 6-7).  The invisible set is the
null space of the observability Gramian ``W = int S' S dt`` (Kalman, Ho and Narendra,
"Controllability of linear dynamical systems", Contrib. Diff. Eq. 1, 1963).

Computation, without ever forming ``W`` (which would square the conditioning):

1. one power-of-two balancing ``x = D z``, ``E`` for the whole interval;
2. ``F`` by fourth-order Magnus steps on an adaptive grid that contains the profile's
   breakpoints (both in :func:`obscert.structure.propagation.propagate`, which documents
   the scaling, the steps and their error control);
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

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen, json_safe
from ..entry import entry_point
from ..errors import ModelError
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from .named import coordinate_presence
from .observability import COORDINATE_ATOL
from .propagation import Propagation, SystemAt, propagate  # Propagation, propagate re-exported

__all__ = ["IntervalObservability", "Propagation", "interval_observability", "propagate"]

SEGMENT_RTOL_FRACTION = 1e-2
"""Default step accuracy of a refinement, as a fraction of the rank tolerance (before the 1/32)."""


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


def r_factor(a: NDArray) -> NDArray[np.float64]:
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
        U = r_factor(np.vstack([U, blk]))
        ranks[k] = _rank(np.linalg.svd(U, compute_uv=False), rtol)
    return U, ranks


@entry_point(models=())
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
        srtol = (SEGMENT_RTOL_FRACTION * rtol if srtol is None else srtol) / 32.0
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
