"""Observability of piecewise-constant systems (manoeuvre segments) and Gramians.

A flight is a sequence of segments ``j = 1..s`` with constant ``(A_j, C_j)`` and
durations ``d_j``.  An initial error ``x0`` is invisible over the whole flight iff it is
invisible in every segment after propagation to that segment's start:

    x0 in N_1,   Phi_1 x0 in N_2,   Phi_2 Phi_1 x0 in N_3, ...,   Phi_j = exp(A_j d_j)

(continuous time; ``Phi_j = A_j^(k_j)`` for ``k_j`` steps in discrete time), with ``N_j``
the unobservable subspace of segment ``j``.  This is the null space of Goshen-Meskin and
Bar-Itzhack's total observability matrix ("Observability analysis of piece-wise constant
systems", IEEE Trans. AES 28(4), 1992), ``TOM = [O_1; O_2 Phi_1; O_3 Phi_2 Phi_1; ...]``,
computed here without powers of A: each ``N_j`` comes from the orthogonal staircase, and

    N_total = null [ (I - Q_1 Q_1');  (I - Q_2 Q_2') Phi_1;  (I - Q_3 Q_3') Phi_2 Phi_1; ... ]

with ``Q_j`` an orthonormal basis of ``N_j`` (the rows ``I - Q_j Q_j'`` project onto the
observable directions of segment ``j``).  The stripped observability matrix (SOM) of the
same paper drops the ``Phi`` factors and is valid only under a null-space condition; it is
not used.

The observability Gramian over a horizon ``T``, ``W(T) = int_0^T e^{A't} C'C e^{At} dt``,
is computed by one matrix exponential (Van Loan, IEEE TAC 23(3), 1978).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..arrays import frozen
from ..entry import entry_point
from ..errors import ModelError
from ..system import LinearSystem
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from .balance import balance_pair
from .observability import observability

__all__ = ["SegmentObservability", "segment_observability", "observability_gramian"]

NAME_THRESHOLD = 1e-8
"""A state is named as unobservable when its row of the orthonormal kernel basis exceeds this norm."""


@dataclass(frozen=True, eq=False)
class SegmentObservability:
    """Observability over a sequence of constant segments.

    Attributes
    ----------
    n, rank : int
        State dimension and observable dimension over the whole sequence.
    segment_ranks : tuple of int
        Observable dimension of each segment on its own.
    cumulative_ranks : tuple of int
        Observable dimension over segments ``1..j``, for each ``j``: how the manoeuvres
        add information.
    unobservable_basis : ndarray (n, n - rank)
        Orthonormal basis of the initial states invisible over the whole sequence.
    unobservable_states : tuple of str
        States touched by that subspace (seed eq. 6-7 criterion).
    singular_values : ndarray
        Of the stacked projected matrix (evidence for the rank decision).
    threshold : float
    """

    n: int
    rank: int
    segment_ranks: tuple[int, ...]
    cumulative_ranks: tuple[int, ...]
    unobservable_basis: NDArray[np.float64]
    unobservable_states: tuple[str, ...]
    singular_values: NDArray[np.float64]
    threshold: float

    @property
    def observable(self) -> bool:
        return self.rank == self.n


def _transition(sys: LinearSystem, duration: float) -> NDArray:
    if sys.discrete:
        steps = int(round(duration))
        if steps < 0 or not np.isclose(steps, duration):
            raise ModelError(f"a discrete segment duration is a whole number of steps, found {duration!r}")
        return np.linalg.matrix_power(sys.A, steps)
    return sla.expm(sys.A * duration)


def _null(M: NDArray, rtol: float) -> tuple[NDArray, NDArray, float]:
    n = M.shape[1]
    _, s, vh = np.linalg.svd(M, full_matrices=True)
    thr = rtol * (s[0] if s.size else 0.0) * max(1.0, np.sqrt(M.shape[0] / n))
    r = int(np.count_nonzero(s > thr))
    return vh[r:].T, s, thr


@entry_point(models=())
def segment_observability(
    segments: Sequence[tuple[LinearSystem, float]], tol: Tolerances | None = None
) -> SegmentObservability:
    """Observability of a piecewise-constant sequence of segments.

    Parameters
    ----------
    segments
        ``[(sys_1, d_1), (sys_2, d_2), ...]``: each segment's system and duration (time
        units of the model; number of steps in discrete time).  All systems must share
        ``n``, time domain and state names.  The last duration only matters for the
        cumulative ranks (it is not used).
    tol
        Rank tolerance (``rank_rtol`` relative to the largest singular value of the
        stacked matrix).

    Returns
    -------
    SegmentObservability
    """
    tol = DEFAULT_TOLERANCES if tol is None else tol
    if not segments:
        raise ModelError("segment_observability needs at least one (system, duration) segment")
    first = segments[0][0]
    for j, (s, dur) in enumerate(segments):
        if not isinstance(s, LinearSystem):
            raise ModelError(f"segment {j}: expected a LinearSystem, found {type(s).__name__}")
        if s.n != first.n or s.discrete != first.discrete:
            raise ModelError(f"segment {j}: n and time domain must match segment 0 (n={first.n})")
        if not (np.isfinite(dur) and dur >= 0):
            raise ModelError(f"segment {j}: duration must be finite and >= 0, found {dur!r}")
    n = first.n
    # one common diagonal scaling x = D z (first segment's balancing): the stacked matrix
    # is built and its rank decided in z, the basis mapped back
    d = np.asarray(balance_pair(np.asarray(first.A), np.asarray(first.C)).state_scale)
    blocks: list[NDArray] = []
    seg_ranks: list[int] = []
    cum_ranks: list[int] = []
    Phi_z = np.eye(n)
    for s, dur in segments:
        rep = observability(s, tol)
        seg_ranks.append(rep.rank)
        Q = np.asarray(rep.unobservable_basis) / d[:, None]
        if Q.shape[1]:
            Q, _ = np.linalg.qr(Q)
        blocks.append((np.eye(n) - Q @ Q.T) @ Phi_z)
        V, _, _ = _null(np.vstack(blocks), tol.rank_rtol)
        cum_ranks.append(n - V.shape[1])
        Phi = _transition(s, float(dur))
        Phi_z = ((Phi * d[None, :]) / d[:, None]) @ Phi_z
    V_z, sv, thr = _null(np.vstack(blocks), tol.rank_rtol)
    names = tuple(nm for nm, row in zip(first.state_names, V_z) if np.linalg.norm(row) > NAME_THRESHOLD)
    V = d[:, None] * V_z
    if V.shape[1]:
        V, _ = np.linalg.qr(V)
    return SegmentObservability(n, n - V.shape[1], tuple(seg_ranks), tuple(cum_ranks),
                                frozen(V), names, frozen(sv), float(thr))


@entry_point()
def observability_gramian(sys: LinearSystem, horizon: float) -> NDArray[np.float64]:
    """Finite-horizon observability Gramian.

    Continuous time: ``W(T) = int_0^T e^{A't} C'C e^{At} dt`` from
    ``expm([[-A', C'C], [0, A]] T) = [[., F12], [0, F22]]`` as ``W = F22' F12``
    (Van Loan 1978).  Discrete time: ``W(k) = sum_{i<k} (A')^i C'C A^i`` for ``k = horizon``
    steps, accumulated by repeated multiplication.
    """
    if not isinstance(sys, LinearSystem):
        raise ModelError(f"observability_gramian expects a LinearSystem, found {type(sys).__name__}")
    if not (np.isfinite(horizon) and horizon > 0):
        raise ModelError(f"horizon must be finite and > 0, found {horizon!r}")
    A, C = np.asarray(sys.A), np.asarray(sys.C)
    n = sys.n
    if sys.discrete:
        k = int(round(horizon))
        W = np.zeros((n, n))
        M = np.eye(n)
        for _ in range(k):
            W += M.T @ C.T @ C @ M
            M = A @ M
        return frozen(0.5 * (W + W.T))
    H = np.block([[-A.T, C.T @ C], [np.zeros((n, n)), A]])
    E = sla.expm(H * horizon)
    W = E[n:, n:].T @ E[:n, n:]
    return frozen(0.5 * (W + W.T))
