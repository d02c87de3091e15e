"""Dual (Farkas) certificates of non-detectability and the distance to non-detectability.

Both are backward-error measures: how far ``(A, C)`` is from a pair that is exactly not
detectable (see :mod:`obscert.verify.witness` for why nothing stronger can be certified
in floating point).  The numbers here are floating-point estimates; an eigenvector witness
checked by :func:`~obscert.verify.witness.verify_witness` carries rigorous bounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import svdvals
from scipy.optimize import minimize, minimize_scalar

from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from .inputs import state_space, symmetric_matrix, time_domain

__all__ = ["DualCheck", "verify_dual", "DistanceEstimate", "distance_estimate"]

Array = NDArray[np.float64]

SEARCH_XTOL = 1e-12
"""The estimate's Brent and Nelder-Mead searches stop at this relative step in ``lambda``."""
SEARCH_FTOL = 1e-15
"""... and at this change of ``sigma_min`` relative to ``1 + ||[A; C]||_2``."""
SIMPLEX_STEP = 1e-3
"""The Nelder-Mead simplex's first step, relative to ``1 + |lambda|``."""
LOW_FREQUENCY = 1e-8
"""Continuous time: the logarithmic part of the grid starts at ``1e-8`` times its top."""
TINY = 1e-300
"""The grid's top is at least this (an all-zero pair has ``||A|| + ||[A; C]|| = 0``)."""
_GRID = 129
_INTERIOR_STARTS = 3


# --------------------------------------------------------------------------- dual
@dataclass(frozen=True, eq=False)
class DualCheck:
    """Outcome of :func:`verify_dual` (floating-point estimates, see its Notes).

    Attributes
    ----------
    ok : bool
        ``W`` nonzero, ``residual_psd <= rank_rtol`` and ``backward_error <= rank_rtol``.
    rank : int
        Rank ``r`` of the truncation ``W_r`` that gave the smallest backward error.
    residual_psd : float
        ``max(0, -lambda_min(W)) / ||W||``.
    residual_output : float
        ``||C W|| / (||C|| ||W||)``.
    residual_inequality : float
        Continuous: ``max(0, -lambda_min(A W + W A' + 2 a W)) / (2 (||A|| + a) ||W||)``;
        discrete: ``max(0, -lambda_min(A W A' - rho^2 W)) / ((||A||^2 + rho^2) ||W||)``.
    backward_error : float
        Relative size ``||[dA; dC]|| / ||[A; C]||`` of a real perturbation for which
        ``W_r`` is an exact dual certificate (see Notes).
    reason : str
        Empty when ``ok``.
    """

    ok: bool
    rank: int
    residual_psd: float
    residual_output: float
    residual_inequality: float
    backward_error: float
    reason: str

    def __bool__(self) -> bool:
        """Truth value is ``ok`` (so ``if check:`` cannot mistake a failed check for a pass)."""
        return self.ok


def _div(num: float, den: float) -> float:
    return 0.0 if num == 0.0 else (math.inf if den == 0.0 else num / den)


def _dual_backward(a: Array, c: Array, U: Array, w: Array, discrete: bool, rate: float
                   ) -> tuple[float, float]:
    """``(||dA||, ||dC||)`` making ``W_r = U diag(w) U'`` an exact dual certificate."""
    AU = a @ U
    K = U.T @ AU
    coupling = float(np.linalg.norm(AU - U @ K, 2))
    d_c = float(np.linalg.norm(c @ U, 2))
    w_r = float(w[-1])
    if not discrete:
        M = K * w[None, :] + w[:, None] * K.T + 2.0 * rate * np.diag(w)
        nu = max(0.0, -float(np.linalg.eigvalsh(0.5 * (M + M.T))[0]))
        return coupling + nu / (2.0 * w_r), d_c
    M = (K * w[None, :]) @ K.T - rate**2 * np.diag(w)
    nu = max(0.0, -float(np.linalg.eigvalsh(0.5 * (M + M.T))[0]))
    if nu == 0.0:
        return coupling, d_c
    room = rate**2 * w_r - nu
    if room <= 0.0:
        return math.inf, d_c
    scale = math.sqrt(rate**2 * w_r / room)
    return coupling + (scale - 1.0) * float(np.linalg.norm(K, 2)), d_c


def verify_dual(
    A: ArrayLike,
    C: ArrayLike,
    W: ArrayLike,
    *,
    dt: float | None = None,
    decay_rate: float | None = None,
    tolerances: Tolerances = DEFAULT_TOLERANCES,
) -> DualCheck:
    """Check a dual (Farkas) certificate of non-detectability.

    ``W = W' >= 0``, ``W != 0``, ``C W = 0`` and ``A W + W A' + 2 a W >= 0`` (discrete:
    ``A W A' - rho^2 W >= 0``) prove that ``(A, C)`` has an unobservable eigenvalue with
    ``Re >= -a`` (``|.| >= rho``): ``ker W`` is ``A'``-invariant, so ``range W`` is an
    ``A``-invariant subspace in ``ker C`` on which the Lyapunov (Stein) inequality forbids
    a spectrum inside the region.  No ``(P, L)`` certificate can then exist (theorem of the
    alternatives for strict LMIs; Boyd and Vandenberghe, "Convex Optimization", Cambridge
    University Press 2004, ch. 5).  ``W = Re(v v*)`` for an
    unobservable eigenvector ``v`` is such a certificate.

    Parameters
    ----------
    A, C : array_like
    W : array_like, shape (n, n)
        Symmetric up to :data:`~obscert.verify.inputs.SYMMETRY_RTOL`.
    dt, decay_rate
        As in :func:`obscert.verify.verify_lyapunov` (``a``, default 0; ``rho``, default 1).
    tolerances : Tolerances
        ``rank_rtol`` bounds the accepted relative residuals and decides which eigenvalues
        of ``W`` count as nonzero.

    Notes
    -----
    Backward-error meaning: for the leading ``r`` eigenpairs ``W_r = U diag(w) U'`` put
    ``Pi = U U'``, ``K = U' A U`` and ``C~ = C - C Pi``; continuous time
    ``A~ = A - (I - Pi) A Pi + c Pi`` with ``c = nu / (2 w_r)``, ``nu = max(0,
    -lambda_min(K W_r + W_r K' + 2 a W_r))``; discrete time ``A~ = A - (I - Pi) A Pi + (s - 1)
    Pi A Pi`` with ``s^2 = rho^2 w_r / (rho^2 w_r - nu)``.  Then ``W_r`` is an exact dual
    certificate for ``(A~, C~)``, whose distance to ``(A, C)`` is at most
    ``sqrt(||dA||^2 + ||dC||^2)`` with ``||dC|| = ||C U||``, ``||dA|| <= ||(I - Pi) A U||
    + c`` (``+ (s - 1) ||K||``).  The numbers are floating-point estimates (accurate to
    ``O(u)`` relative to the norms involved), not rigorous enclosures;
    :func:`verify_witness` gives rigorous bounds for an eigenvector witness.
    """
    a, c = state_space(A, C)
    n = a.shape[0]
    discrete, rate = time_domain(dt, decay_rate)
    w_mat = symmetric_matrix("W", W, n)
    evals, evecs = np.linalg.eigh(w_mat)
    evals, evecs = evals[::-1], evecs[:, ::-1]
    norm_w = float(np.max(np.abs(evals)))
    if norm_w == 0.0:
        return DualCheck(False, 0, math.nan, math.nan, math.nan, math.inf, "W is zero")
    tol = tolerances.rank_rtol
    norm_a, norm_c = float(np.linalg.norm(a, 2)), float(np.linalg.norm(c, 2))
    norm_ac = float(np.linalg.norm(np.vstack([a, c]), 2))
    res_psd = max(0.0, -float(evals[-1])) / norm_w
    res_out = _div(float(np.linalg.norm(c @ w_mat, 2)), norm_c * norm_w)
    if discrete:
        N, scale = a @ w_mat @ a.T - rate**2 * w_mat, norm_a**2 + rate**2
    else:
        N, scale = a @ w_mat + w_mat @ a.T + 2.0 * rate * w_mat, 2.0 * (norm_a + rate)
    neg = max(0.0, -float(np.linalg.eigvalsh(0.5 * (N + N.T))[0]))
    res_ineq = _div(neg, scale * norm_w)
    best, best_r = math.inf, 0
    for r in range(1, int(np.sum(evals > tol * norm_w)) + 1):
        d_a, d_c = _dual_backward(a, c, evecs[:, :r], evals[:r], discrete, rate)
        be = _div(math.hypot(d_a, d_c), norm_ac)
        if be < best:
            best, best_r = be, r
    problems = []
    if res_psd > tol:
        problems.append(f"W is not positive semidefinite (relative negative part {res_psd:.2e})")
    if not best <= tol:
        problems.append(f"backward error {best:.3e} exceeds rank_rtol {tol:.1e} (relative "
                        f"residuals: C W {res_out:.2e}, inequality {res_ineq:.2e})")
    return DualCheck(not problems, best_r, res_psd, res_out, res_ineq, best, "; ".join(problems))


# --------------------------------------------------------------------------- distance
@dataclass(frozen=True, eq=False)
class DistanceEstimate:
    """Outcome of :func:`distance_estimate`.

    Attributes
    ----------
    value : float
        The smallest ``sigma_min([A - lambda I; C])`` found over the closed unstable
        region: an *upper bound* of the distance (every evaluated ``lambda`` lies in the
        region; up to the SVD's rounding, ``~ u ||[A; C]||``), equal to it when the search
        found the global minimiser.
    relative : float
        ``value / ||[A; C]||_2``.
    minimiser : complex
        The ``lambda`` attaining ``value`` (``Im >= 0``; conjugates give the same value).
    evaluations : int
        Number of singular-value evaluations.
    exhaustive : bool
        Always False: the search is a grid plus local refinement, not a global proof.
    """

    value: float
    relative: float
    minimiser: complex
    evaluations: int
    exhaustive: bool


class _Objective:
    """``lambda -> sigma_min([A - lambda I; C])`` restricted to the closed unstable region."""

    def __init__(self, a: Array, c: Array, discrete: bool) -> None:
        self.a, self.c, self.discrete = a.astype(complex), c.astype(complex), discrete
        self.eye = np.eye(a.shape[0])
        self.best, self.arg, self.count = math.inf, 0j, 0

    def project(self, lam: complex) -> complex:
        lam = complex(lam.real, abs(lam.imag))
        if self.discrete:
            r = abs(lam)
            return lam / r if 0 < r < 1 else (1.0 + 0j if r == 0 else lam)
        return complex(max(lam.real, 0.0), lam.imag)

    def __call__(self, lam: complex) -> float:
        lam = self.project(lam)
        value = float(svdvals(np.vstack([self.a - lam * self.eye, self.c]))[-1])
        self.count += 1
        if value < self.best:
            self.best, self.arg = value, lam
        return value


def _refine_boundary(f: _Objective, grid: Array, to_lambda: Any, keep: int = 4) -> list[complex]:
    """Evaluate ``f`` on the boundary grid, refine the ``keep`` best local minima."""
    grid = np.unique(grid)
    vals = np.array([f(to_lambda(t)) for t in grid])
    idx = [i for i in range(len(grid))
           if vals[i] <= vals[max(i - 1, 0)] and vals[i] <= vals[min(i + 1, len(grid) - 1)]]
    idx = sorted(idx, key=lambda i: vals[i])[:keep]
    found = []
    for i in idx:
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
        if hi > lo:
            res = minimize_scalar(lambda t: f(to_lambda(t)), bounds=(lo, hi), method="bounded",
                                  options={"xatol": SEARCH_XTOL * max(1.0, abs(hi))})
            found.append(to_lambda(float(res.x)))
        else:
            found.append(to_lambda(float(grid[i])))
    return found


def distance_estimate(A: ArrayLike, C: ArrayLike, dt: float | None = None) -> DistanceEstimate:
    """Floating-point estimate (an upper bound, not proven; the proven bracket is
    :func:`obscert.distance_to_non_detectability`) of
    ``min over the closed unstable region of sigma_min([A - lambda I; C])``.

    This is the distance (in the 2-norm of ``[dA; dC]``, complex perturbations) from
    ``(A, C)`` to the nearest pair that is not detectable (Eising-type formula; R. Eising,
    "Between controllable and uncontrollable", Systems & Control Letters 4 (1984) 263-264,
    proves the unrestricted version for the distance to uncontrollability; by duality and
    restricting ``lambda`` to the region ``Re(lambda) >= 0`` in continuous time,
    ``|lambda| >= 1`` in discrete time, it measures the distance to non-detectability).
    Real perturbations can only be farther.

    The function of ``lambda`` is minimised on the boundary (imaginary axis up to
    ``||A|| + ||[A; C]||``, beyond which it exceeds its value at 0; unit circle) by a
    grid (129 uniform points, 32 logarithmic ones near 0 in continuous time, and the
    eigenvalue frequencies), its four best local minima refined by bounded Brent
    (golden-section) searches; then inside the region by Nelder-Mead from the three best
    of those points and the unstable eigenvalues of ``A``.  The result is an **upper
    bound estimate**: the search is not exhaustive, and a lower bound would need a global
    method (e.g. the bisection of Gu et al. for the distance to uncontrollability).  Cost:
    a few hundred complex SVDs of the ``(n + p) x n`` matrix.

    Parameters
    ----------
    A, C : array_like
    dt : float, optional
        ``None`` for continuous time, a sample time for discrete time.
    """
    a, c = state_space(A, C)
    discrete, _ = time_domain(dt, None)
    f = _Objective(a, c, discrete)
    eig = np.linalg.eigvals(a)
    norm_ac = float(np.linalg.norm(np.vstack([a, c]), 2))
    if discrete:
        angles = np.concatenate([np.linspace(0.0, math.pi, _GRID), np.abs(np.angle(eig))])
        starts = _refine_boundary(f, angles, lambda t: complex(math.cos(t), math.sin(t)))
        starts += [complex(z) for z in eig if abs(z) >= 1.0]
    else:
        top = float(np.linalg.norm(a, 2)) + norm_ac
        freqs = np.concatenate([np.linspace(0.0, top, _GRID), np.abs(eig.imag),
                                np.geomspace(LOW_FREQUENCY * max(top, TINY), max(top, TINY), 32)])
        starts = _refine_boundary(f, freqs[freqs <= top], lambda t: complex(0.0, t))
        starts += [complex(z) for z in eig if z.real >= 0.0]
    starts = sorted(starts, key=f)[:_INTERIOR_STARTS]
    for z in starts:
        z = f.project(z)
        h = SIMPLEX_STEP * (1.0 + abs(z))
        x0 = np.array([z.real, z.imag])
        simplex = np.array([x0, x0 + [h, 0.0], x0 + [0.0, h]])
        minimize(lambda x: f(complex(x[0], x[1])), x0, method="Nelder-Mead",
                 options={"initial_simplex": simplex, "xatol": SEARCH_XTOL * (1.0 + abs(z)),
                          "fatol": SEARCH_FTOL * (1.0 + norm_ac), "maxiter": 150})
    rel = f.best / norm_ac if norm_ac > 0 else 0.0
    return DistanceEstimate(f.best, rel, f.arg, f.count, False)
