"""Degree of observability: how much each error shrinks over an interval.

For a prior covariance ``P0`` of ``x(t0)`` and measurement noise ``R`` (spectral density in
continuous time, covariance per step in discrete time) the estimate of the state after
the measurements on ``[t0, t]`` has covariance ``P(t)``; without measurements the state
would have ``P_prior(t)``.  The ratio ``sqrt(P_ii(t) / P_prior,ii(t))`` says how well state
``i`` is observed (1: nothing learned, 0: known exactly); the generalised eigenvectors of
``(P, P_prior)`` are the principal directions, their square-root eigenvalues the ratios
along them (Ham and Brown, "Observability, eigenvalues, and Kalman filtering", IEEE Trans.
AES 19(2), 1983; covariance analysis as in Groves 2013, ch. 14).

Without process noise (``Q = None``) the information form is exact:

    P_x0(t) = (P0^{-1} + int_{t0}^{t} F' C' R^{-1} C F ds)^{-1},   P(t) = F P_x0 F',
    P_prior(t) = F P0 F',

computed in square-root form, never inverting a Gramian: with ``P0 = L0 L0'`` and the
whitened stack ``M = [sqrt(w_k) R^{-1/2} C(t_k) F(t_k) L0]_k = U S V'``,
``P_x0 = L0 V (I + S^2)^{-1} V' L0'``: the direction ``F L0 v_j`` has ratio
``1 / sqrt(1 + s_j^2)``.  :attr:`DegreeOfObservability.initial_ratio` gives the ratio of
``x(t0)`` itself, ``sqrt(P_x0,ii / P0_ii)``.

With process noise ``G Q G'`` the Riccati differential equation
``dP/dt = A P + P A' + G Q G' - P C' R^{-1} C P`` (continuous) or the covariance recursion
of the Kalman filter (discrete) is propagated in square-root (QR array) form on the grid of
:func:`~obscert.structure.intervals.propagate`: a measurement update with ``R / w_k`` at
each node (the trapezoidal rule of the information integral), a time update with the
step's transition and the Van Loan discretisation of ``G Q G'`` ("Computing integrals
involving the matrix exponential", IEEE TAC 23(3), 1978) between nodes.  With ``Q = 0``
this is the information form above on the same grid.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen, json_safe
from ..entry import entry_point
from ..errors import ModelError
from ..system import as_real_matrix
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from .intervals import r_factor
from .propagation import Propagation, SystemAt, propagate

__all__ = ["DegreeOfObservability", "degree_of_observability"]

SYMMETRY_RTOL = 1e-12
"""Relative asymmetry of a given covariance accepted as rounding (its symmetric part is used)."""
PSD_RTOL = 1e-12
"""Negative eigenvalue of ``Q``, relative to ``max(1, max |Q_ij|)``, accepted as rounding."""


@dataclass(frozen=True, eq=False)
class DegreeOfObservability:
    """How well each state is observed after an interval (see :func:`degree_of_observability`).

    Attributes
    ----------
    states : tuple of str
        State names, the order of every per-state array.
    ratio : ndarray (n,)
        ``sqrt(P_ii(tf) / P_prior,ii(tf))``: 1 nothing learned, 0 known.
    initial_ratio : ndarray (n,) or None
        ``sqrt(P_x0,ii / P0_ii)`` for the initial state (``Q = None`` only).
    prior_std, posterior_std : ndarray (n,)
        ``sqrt(P_prior,ii(tf))`` and ``sqrt(P_ii(tf))``.
    directions : ndarray (n, n)
        Principal directions at ``tf`` (unit columns, original coordinates), best observed
        first.
    direction_ratios : ndarray (n,)
        Ratio along each direction (ascending).
    times : ndarray (N,)
        Grid nodes (step indices in discrete time).
    ratio_history : ndarray (N, n)
        ``ratio`` after the measurements up to each node.
    posterior_covariance : ndarray (n, n)
        ``P(tf)``.
    process_noise : bool
        Whether ``Q`` was given (Riccati / filter recursion) or not (information form).
    discrete : bool
    """

    states: tuple[str, ...]
    ratio: NDArray[np.float64]
    initial_ratio: NDArray[np.float64] | None
    prior_std: NDArray[np.float64]
    posterior_std: NDArray[np.float64]
    directions: NDArray[np.float64]
    direction_ratios: NDArray[np.float64]
    times: NDArray[np.float64]
    ratio_history: NDArray[np.float64]
    posterior_covariance: NDArray[np.float64]
    process_noise: bool
    discrete: bool

    def table(self, digits: int = 2) -> str:
        """Plain-text table: state, prior std, posterior std, ratio (``digits`` significant)."""
        rows = [("state", "prior std", "posterior std", "ratio")]
        for nm, a, b, r in zip(self.states, self.prior_std, self.posterior_std, self.ratio):
            rows.append((nm, f"{a:.{digits}g}", f"{b:.{digits}g}", f"{r:.{digits}f}"))
        width = [max(len(r[i]) for r in rows) for i in range(4)]
        return "\n".join("  ".join(c.ljust(w) if i == 0 else c.rjust(w)
                                   for i, (c, w) in enumerate(zip(r, width))) for r in rows)

    def to_dict(self) -> dict:
        """JSON-ready summary (strict JSON)."""
        return json_safe({
            "states": list(self.states), "ratio": self.ratio,
            "initial_ratio": self.initial_ratio, "prior_std": self.prior_std,
            "posterior_std": self.posterior_std, "direction_ratios": self.direction_ratios,
            "directions": self.directions, "process_noise": self.process_noise,
            "discrete": self.discrete,
        })


def symmetric_matrix(name: str, value: ArrayLike, size: int) -> NDArray:
    """A symmetric matrix from a number, a vector (its diagonal) or a matrix."""
    arr = np.asarray(value, dtype=float) if not isinstance(value, (str, bytes)) else None
    if arr is None or arr.dtype.kind not in "fiu":
        raise ModelError(f"{name} must be a number, a vector or a {size}x{size} matrix, found {value!r}")
    if arr.ndim == 0:
        arr = np.full(size, float(arr))
    if arr.ndim == 1:
        if arr.size != size:
            raise ModelError(f"{name} as a vector must have {size} entries (a diagonal), found {arr.size}")
        arr = np.diag(arr)
    M = as_real_matrix(name, arr, (size, size))
    if not np.allclose(M, M.T, rtol=SYMMETRY_RTOL, atol=0.0):
        raise ModelError(f"{name} must be symmetric")
    return 0.5 * (M + M.T)


def spd_cholesky_factor(name: str, value: ArrayLike, size: int) -> NDArray:
    """The Cholesky factor of a symmetric positive definite matrix (see :func:`symmetric_matrix`)."""
    M = symmetric_matrix(name, value, size)
    try:
        return np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise ModelError(f"{name} must be positive definite (its Cholesky factorisation failed)") from None


def _psd_factor(M: NDArray) -> NDArray:
    """A square root ``S`` with ``S S' = M`` of a symmetric positive semidefinite matrix."""
    w, V = np.linalg.eigh(0.5 * (M + M.T))
    return V * np.sqrt(np.clip(w, 0.0, None))[None, :]


def _tria(M: NDArray) -> NDArray:
    """Lower-triangular ``S`` with ``S S' = M M'`` (QR of ``M'``)."""
    r = r_factor(M.T)
    return r.T[:, : M.shape[0]] if r.shape[0] >= M.shape[0] else np.hstack(
        [r.T, np.zeros((M.shape[0], M.shape[0] - r.shape[0]))])


def _ratios(S_post: NDArray, S_prior: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    post = np.linalg.norm(S_post, axis=1)
    prior = np.linalg.norm(S_prior, axis=1)
    return np.divide(post, prior, out=np.ones_like(post), where=prior > 0), prior, post


@entry_point(models=())
def degree_of_observability(
    system_at: SystemAt,
    t0: float,
    tf: float,
    *,
    P0: ArrayLike,
    R: ArrayLike,
    Q: ArrayLike | None = None,
    G: ArrayLike | None = None,
    tol: Tolerances | None = None,
    breakpoints: Sequence[float] | None = None,
    max_step: float | None = None,
) -> DegreeOfObservability:
    """Posterior-to-prior standard deviation ratios after the interval ``[t0, tf]``.

    Parameters
    ----------
    system_at, t0, tf
        As for :func:`~obscert.structure.intervals.interval_observability`.
    P0
        Prior covariance of ``x(t0)``: a number, a vector of variances or an ``n x n``
        positive definite matrix.
    R
        Measurement noise: spectral density (continuous time) or covariance per step
        (discrete time); number, vector or ``p x p`` positive definite matrix.
    Q, G
        Process noise ``w`` with ``dx/dt = A x + G w`` and ``E w w' = Q`` (spectral density
        in continuous time, covariance per step in discrete time).  ``G`` defaults to the
        system's ``B`` (the noise inputs of the INS models), or the identity when the
        system has no inputs.  ``Q = None``: no process noise (information form).
    tol, breakpoints, max_step
        Grid settings (see :func:`~obscert.structure.intervals.propagate`).

    Returns
    -------
    DegreeOfObservability
    """
    tol = DEFAULT_TOLERANCES if tol is None else tol
    _, prop, _ = propagate(system_at, t0, tf, tol=tol, breakpoints=breakpoints, max_step=max_step)
    sys0 = prop.system
    n, p = sys0.n, sys0.p
    d = np.asarray(prop.state_scale)
    L0 = spd_cholesky_factor("P0", P0, n) / d[:, None]  # balanced coordinates: P0_z = D^-1 P0 D^-1
    Lr = spd_cholesky_factor("R", R, p)
    if Q is None:
        if G is not None:
            raise ModelError("G is given without Q; give the process-noise covariance Q too")
        S_post_hist, S_prior_hist, extra = _information(prop, L0, Lr)
    else:
        S_post_hist, S_prior_hist, extra = _filter(prop, L0, Lr, Q, G, system_at)
    hist = np.stack([_ratios(a, b)[0] for a, b in zip(S_post_hist, S_prior_hist)])
    ratio, prior, post = _ratios(S_post_hist[-1], S_prior_hist[-1])
    # principal directions at tf: generalised eigenvectors of (P, P_prior)
    if extra is not None:
        dirs_z, dratio, init = extra
    else:
        Wt = sla.solve_triangular(S_prior_hist[-1], S_post_hist[-1], lower=True)
        u, sv, _ = np.linalg.svd(Wt)
        order = np.argsort(sv)
        dirs_z, dratio, init = S_prior_hist[-1] @ u[:, order], sv[order], None
    dirs = d[:, None] * dirs_z
    dirs = dirs / np.linalg.norm(dirs, axis=0)[None, :]
    S = d[:, None] * S_post_hist[-1]
    return DegreeOfObservability(
        states=tuple(sys0.state_names), ratio=frozen(ratio),
        initial_ratio=frozen(init) if init is not None else None,
        prior_std=frozen(d * prior), posterior_std=frozen(d * post), directions=frozen(dirs),
        direction_ratios=frozen(dratio), times=frozen(prop.times), ratio_history=frozen(hist),
        posterior_covariance=frozen(S @ S.T), process_noise=Q is not None, discrete=prop.discrete)


def _information(prop: Propagation, L0: NDArray, Lr: NDArray) -> tuple[list, list, Any]:
    """Square-root information form; returns the factor histories and the directions."""
    n = L0.shape[0]
    F = np.asarray(prop.F)
    U = np.zeros((0, n))
    post, prior = [], []
    last: tuple[NDArray, NDArray, NDArray] | None = None
    for k in range(F.shape[0]):
        FL = F[k] @ L0
        blk = np.sqrt(prop.weights[k]) * sla.solve_triangular(Lr, np.asarray(prop.C[k]) @ FL, lower=True)
        U = r_factor(np.vstack([U, blk]))
        _, s, vh = np.linalg.svd(U)
        s_full = np.zeros(n)
        s_full[: s.size] = s
        V = vh.T
        shrink = 1.0 / np.sqrt(1.0 + s_full ** 2)
        post.append(FL @ V * shrink[None, :])
        prior.append(FL)
        last = (FL @ V, shrink, L0 @ V * shrink[None, :])
    if last is None:
        raise ModelError("degree_of_observability: the propagation has no time node "
                         "(expected at least t0)")
    FLV, shrink, x0_post = last
    order = np.argsort(shrink)
    p0 = np.linalg.norm(L0, axis=1)
    init = np.linalg.norm(x0_post, axis=1) / p0
    return post, prior, (FLV[:, order], shrink[order], init)


def _filter(prop: Propagation, L0: NDArray, Lr: NDArray, Q: ArrayLike, G: ArrayLike | None,
            system_at: SystemAt) -> tuple[list, list, None]:
    """Square-root covariance recursion (measurement at every node, time update between)."""
    n = L0.shape[0]
    sys0 = prop.system
    d = np.asarray(prop.state_scale)
    if G is None:
        Gm = np.asarray(sys0.B) if sys0.m else np.eye(n)
    else:
        Gm = as_real_matrix("G", G, (n, None))
    Qm = symmetric_matrix("Q", Q, Gm.shape[1])
    if np.min(np.linalg.eigvalsh(Qm)) < -PSD_RTOL * max(1.0, float(np.max(np.abs(Qm)))):
        raise ModelError("Q must be positive semidefinite (it has a negative eigenvalue)")
    Lq = _psd_factor(Qm)
    Gz = Gm / d[:, None]
    GQG = (Gz @ Lq) @ (Gz @ Lq).T
    p = Lr.shape[0]
    S = L0.copy()
    Sp = L0.copy()
    post, prior = [], []
    steps = np.asarray(prop.step_F)
    for k in range(prop.times.size):
        # measurement update (array algorithm): [[Lr_k, C S], [0, S]] -> triangular
        Ck = np.asarray(prop.C[k])
        w = float(prop.weights[k])
        if w > 0:
            pre = np.zeros((p + n, p + n))
            pre[:p, :p] = Lr / np.sqrt(w)
            pre[:p, p:] = Ck @ S
            pre[p:, p:] = S
            S = _tria(pre)[p:, p:]
        post.append(S.copy())
        prior.append(Sp.copy())
        if k + 1 < prop.times.size:
            Phi = steps[k]
            if prop.discrete:
                Qd = GQG
            else:
                h = float(prop.times[k + 1] - prop.times[k])
                A = np.asarray(prop.step_A[k])
                H = np.block([[-A, GQG], [np.zeros((n, n)), A.T]]) * h
                E = sla.expm(H)
                Qd = E[n:, n:].T @ E[:n, n:]
            Lqd = _psd_factor(Qd)
            S = _tria(np.hstack([Phi @ S, Lqd]))
            Sp = _tria(np.hstack([Phi @ Sp, Lqd]))
    return post, prior, None
