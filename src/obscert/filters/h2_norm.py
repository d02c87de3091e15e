"""Solver-free H2 error covariance and the error system of an observer.

Nothing here calls a conic solver: every number comes from an eigenvalue decomposition or a
Lyapunov equation, so the results of :mod:`obscert.lmi.h2` can be checked independently.
The H-infinity norm (Hamiltonian test, level-set iteration, frequency sweep) lives in
:mod:`obscert.filters.hinf`.

**H2 (error covariance).**  The observer ``x_hat' = A x_hat + L (y - C x_hat)`` of
``x' = A x + G w``, ``y = C x + v`` (white noise with ``E[w w'] = Q``, ``E[v v'] = R``,
``E[w v'] = N``) has error ``e = x - x_hat`` with

    e' = F e + G w - L v,            F = A - L C                       (continuous)
    e[k+1] = F e[k] + G w[k] - L v[k]                                   (discrete, predictor)

and steady-state covariance ``X``, the solution of

    F X + X F' + M = 0      or      X = F X F' + M,
    M = [G, -L] [[Q, N], [N', R]] [G, -L]' = G Q G' - G N L' - L N' G' + L R L',

which exists exactly when ``F`` is stable.  ``trace(W X)`` is the squared H2 norm from the
normalised noise to ``W^(1/2) e`` (Anderson & Moore, "Optimal Filtering", 1979, ch. 3-5).

**Error system.**  :func:`error_system` gives the matrices ``(A - L C, B_w - L D_w, E, 0)``
of the observer error from a disturbance ``d`` to ``z = E e``, the system whose H-infinity
norm :mod:`obscert.lmi.hinf_observer` bounds.

All computations start with an exact power-of-two diagonal balancing
(:func:`scipy.linalg.matrix_balance`), and stability of ``A - L C`` is decided with the
stability margin of :class:`~obscert.tolerances.Tolerances` (:mod:`obscert.filters.norm_data`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen
from ..errors import ModelError
from ..system import as_real_matrix, as_square_matrix
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from .discretization import COVARIANCE_RTOL, as_covariance
from .norm_data import balance_exactly, checked_time_step, stable_by_margin

__all__ = ["ObserverCovariance", "h2_norm_observer", "error_system"]

SCALE_FLOOR = 1e-300
"""Floor of the scale of a relative test, so that all-zero data are compared with zero."""

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ObserverCovariance:
    """Steady-state error covariance of an observer (:func:`h2_norm_observer`).

    Attributes
    ----------
    X : ndarray (n, n) or None
        Error covariance (read-only), ``None`` when ``A - L C`` is not stable.
    value : float
        ``trace(W X)``, the squared H2 norm (``inf`` when unstable).
    stable : bool
        ``A - L C`` stable by more than the stability margin.
    spectral_bound : float
        Spectral abscissa (continuous) or radius (discrete) of ``A - L C``.
    residual : float
        Relative residual of the Lyapunov equation, ``||res||_F`` over the sum of the
        Frobenius norms of its terms (``nan`` when unstable).
    """

    X: Array | None
    value: float
    stable: bool
    spectral_bound: float
    residual: float

    @property
    def norm(self) -> float:
        """The H2 norm ``sqrt(trace(W X))``."""
        return math.sqrt(self.value)


def _noise_term(G: Array, L: Array, Q: Array, R: Array, N: Array | None) -> Array:
    M = G @ Q @ G.T + L @ R @ L.T
    if N is not None:
        GNL = G @ N @ L.T
        M = M - GNL - GNL.T
    return 0.5 * (M + M.T)


def h2_norm_observer(
    A: ArrayLike,
    C: ArrayLike,
    L: ArrayLike,
    G: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    N: ArrayLike | None = None,
    dt: float | None = None,
    weight: ArrayLike | None = None,
    *,
    tol: Tolerances | None = None,
) -> ObserverCovariance:
    """Error covariance ``X`` of the observer with gain ``L`` and ``trace(W X)``.

    Parameters
    ----------
    A, C : array_like, shapes (n, n), (p, n)
    L : array_like, shape (n, p)
        Observer gain (the predictor gain in discrete time).
    G : array_like, shape (n, g)
        Process-noise input matrix.
    Q, R : array_like, shapes (g, g), (p, p)
        Noise covariances (spectral densities in continuous time), symmetric positive
        semidefinite.
    N : array_like, shape (g, p), optional
        Cross covariance ``E[w v']``; ``[[Q, N], [N', R]]`` must be positive semidefinite.
    dt : float, optional
        ``None`` for continuous time, a positive sample time for discrete time.
    weight : array_like, shape (n, n), optional
        Symmetric positive semidefinite ``W``; default the identity.
    tol : Tolerances, optional
        Stability margin of ``A - L C``.

    Returns
    -------
    ObserverCovariance

    Notes
    -----
    The Lyapunov (Stein) equation is solved by the Bartels-Stewart method
    (:func:`scipy.linalg.solve_continuous_lyapunov`, :func:`scipy.linalg.solve_discrete_lyapunov`)
    after an exact power-of-two balancing ``F_s = T^-1 F T``: ``X = T X_s T``.
    """
    discrete = checked_time_step(dt)
    tol_ = DEFAULT_TOLERANCES if tol is None else tol
    a = as_square_matrix("A", A)
    n = a.shape[0]
    c = as_real_matrix("C", C, (None, n))
    p = c.shape[0]
    l_ = as_real_matrix("L", L, (n, p))
    g = as_real_matrix("G", G, (n, None))
    q = as_covariance("Q", Q, g.shape[1], what="process noise covariance")
    r = as_covariance("R", R, p, what="measurement noise covariance")
    nn = None
    if N is not None:
        nn = as_real_matrix("N", N, (g.shape[1], p))
        joint = np.block([[q, nn], [nn.T, r]])
        eig = np.linalg.eigvalsh(joint)
        if eig[0] < -COVARIANCE_RTOL * max(float(np.max(np.abs(eig))), SCALE_FLOOR):
            raise ModelError("the joint noise covariance [[Q, N], [N', R]] must be positive "
                             f"semidefinite; its smallest eigenvalue is {eig[0]:.6g}")
    w = np.eye(n) if weight is None else as_covariance("weight", weight, n, what="weight W")
    F = a - l_ @ c
    stable, bound = stable_by_margin(F, discrete, tol_)
    if not stable:
        return ObserverCovariance(None, math.inf, False, bound, math.nan)
    M = _noise_term(g, l_, q, r, nn)
    Fs, _, _, t = balance_exactly(F, np.zeros((n, 0)), np.zeros((0, n)))
    Ms = M / np.outer(t, t)
    if discrete:
        Xs = sla.solve_discrete_lyapunov(Fs, Ms)
    else:
        Xs = sla.solve_continuous_lyapunov(Fs, -Ms)
    Xs = 0.5 * (Xs + Xs.T)
    X = Xs * np.outer(t, t)
    if discrete:
        terms = [F @ X @ F.T, -X, M]
    else:
        terms = [F @ X, X @ F.T, M]
    scale = sum(float(np.linalg.norm(x)) for x in terms)
    res = 0.0 if scale == 0.0 else float(np.linalg.norm(sum(terms))) / scale
    return ObserverCovariance(frozen(X), float(np.sum(w * X)), True, bound, res)



def error_system(A: ArrayLike, C: ArrayLike, L: ArrayLike, B_w: ArrayLike, D_w: ArrayLike,
                 E: ArrayLike) -> tuple[Array, Array, Array, Array]:
    """The observer error system ``(A - L C, B_w - L D_w, E, 0)`` from ``d`` to ``z = E e``.

    ``x' = A x + B_w d``, ``y = C x + D_w d``, ``e = x - x_hat`` gives
    ``e' = (A - L C) e + (B_w - L D_w) d``; the same matrices hold in discrete time.
    """
    a, c, l_, bw, dw, e = error_system_data(A, C, L, B_w, D_w, E)
    return a - l_ @ c, bw - l_ @ dw, e, np.zeros((e.shape[0], bw.shape[1]))


def error_system_data(A: ArrayLike, C: ArrayLike, L: ArrayLike, B_w: ArrayLike,
                      D_w: ArrayLike, E: ArrayLike
                      ) -> tuple[Array, Array, Array, Array, Array, Array]:
    """``A, C, L, B_w, D_w, E`` of an observer error system, validated against each other.

    ``A`` is square ``n x n``, ``C`` is ``p x n``, ``L`` is ``n x p``, ``B_w`` is
    ``n x m``, ``D_w`` is ``p x m`` and ``E`` has ``n`` columns; real and finite.

    Raises
    ------
    ModelError
        Naming the first matrix whose shape or entries do not fit.
    """
    a = as_square_matrix("A", A)
    n = a.shape[0]
    c = as_real_matrix("C", C, (None, n))
    l_ = as_real_matrix("L", L, (n, c.shape[0]))
    bw = as_real_matrix("B_w", B_w, (n, None))
    dw = as_real_matrix("D_w", D_w, (c.shape[0], bw.shape[1]))
    e = as_real_matrix("E", E, (None, n))
    return a, c, l_, bw, dw, e
