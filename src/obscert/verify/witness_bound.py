r"""Upper bound of the distance to non-detectability: a verified witness perturbation.

For the (scaled, see :mod:`obscert.verify.scaled_pair`) pair ``(A, C)`` let

.. math:: M(\lambda) = \begin{bmatrix} A - \lambda I \\ C \end{bmatrix},\qquad
          d = \min_{\lambda\in\Omega} \sigma_{\min}(M(\lambda)),

with ``Omega = {Re lambda >= 0}`` (continuous time) or ``{|lambda| >= 1}`` (discrete
time): the distance, in ``||[dA; dC]||_2`` over complex perturbations, to the nearest pair
that is not detectable (Eising's formula, R. Eising, "Between controllable and
uncontrollable", Systems & Control Letters 4 (1984) 263-264, for the distance to
uncontrollability; by duality, and restricting ``lambda`` to ``Omega``, for
detectability).

**Witness.**  For any ``lambda`` exactly in ``Omega`` and any nonzero ``v`` put
``r = M(lambda) v`` and ``Delta = -r v^H / ||v||^2``.  Then ``(M(lambda) + Delta) v = 0``:
the perturbed pair ``(A + dA, C + dC)``, ``[dA; dC] = Delta``, has the exactly unobservable
eigenpair ``(lambda, v)`` in ``Omega``, and ``||Delta||_2 = ||r|| / ||v||``.  The bound
``||r||`` is proven: ``r`` is evaluated in real arithmetic with the rounding-error model of
:mod:`obscert.verify.floating` and the norm of the computed vector and of its error bound
are bounded above through exact sums of squares.  ``lambda`` is checked to lie in
``Omega`` exactly (in rational arithmetic in discrete time, pushed outward by ulps when
needed).  Hence ``upper = ||r||_up / ||v||_low`` bounds ``d`` from above, and dividing by
a proven lower bound of ``||[A; C]||_2`` bounds the relative distance.

**Search.**  ``sigma(lambda) = sigma_min(M(lambda))`` is 1-Lipschitz in ``lambda`` (Weyl's
inequality), and for ``|lambda| > ||A|| + ||[A; C]||`` (plus 1 in discrete time) it
exceeds its value at ``0`` (at ``1``), so the minimiser lies in a bounded part of
``Omega``.  Starting points: the eigenvalues of ``A`` projected onto ``Omega`` (ranked by
the cheap bound ``||C w|| + dist(lambda, Omega)`` of their unit eigenvectors ``w``), and
the best points of a grid on the boundary.  From the best of them a bound-constrained
quasi-Newton search (L-BFGS-B) with the exact gradient

.. math:: \partial\sigma/\partial t = -\mathrm{Re}\,\big((\partial\lambda/\partial t)\,
          u_1^H v\big)

(``u = [u_1; u_2]``, ``v`` the singular vectors of the smallest singular value; simple
singular value assumed) moves inside ``Omega`` or along its boundary.  The search is
local: the result is a proven *upper* bound, equal to ``d`` when the global minimiser was
found.  Marginal unobservable modes (an eigenvalue within rounding of the boundary) give
an upper bound at rounding level.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from flint import fmpq
from numpy.typing import NDArray
from scipy.optimize import minimize

from .._arrays import frozen
from ..errors import ModelError
from .floating import add_up, matmul_error, rounding_error, up
from .normal_threshold import NormalForm, normal_form
from .normal_values import smallest_values
from .norms import vector_norm_lower, vector_norm_upper
from .scaled_pair import ScaledPair
from .smallest_singular import smallest_triple

__all__ = ["WitnessBound", "witness_upper_bound", "witness_from_starts", "witness_residual_upper",
           "in_region"]

Array = NDArray[np.float64]

_EIGEN_STARTS = 6
_GRID_STARTS = 3
_LOCAL_RUNS = 6
_TRIPLE_MIN_STATES = 48
"""From this many states on the search's gradient steps take the smallest triple by QR and
inverse iteration (:mod:`obscert.verify.smallest_singular`), the boundary grid is valued by
inverse iteration on the normal matrix (:mod:`obscert.verify.normal_values`), and a local
run that comes near an earlier run's end stops there (``_JOIN``); below, the full SVD is
cheaper and every run goes to convergence."""
_JOIN = 1e-3
"""From 48 states on a local run stops at an iterate within ``1e-3 R`` (``R`` the radius of
the search region) of the point an earlier run ended at: it is descending into a minimum
already found (at n = 100 the projected eigenvalues and the grid's minima often come in such
pairs, and the second run would spend most of its steps refining the same minimum)."""


@dataclass(frozen=True, eq=False)
class WitnessBound:
    """A verified witness perturbation and the upper bound of the distance it proves.

    Attributes
    ----------
    eigenvalue : complex
        ``lambda`` of the witness in the units of the balanced pair ``(A_b, C_b)``
        (``tau`` times the scaled one); exactly in the unstable region.
    vector : ndarray, shape (n,), complex
        ``v`` in the balanced coordinates (unit norm up to rounding).
    upper_abs : float
        Proven upper bound of ``||Delta||_2 = ||M(lambda) v|| / ||v||`` for the balanced
        pair: a perturbation of this size makes ``(lambda, v)`` an exactly unobservable
        eigenpair.
    upper : float
        ``upper_abs`` divided by a proven lower bound of ``||[A_b; C_b]||_2``.
    estimate : float
        Floating-point ``sigma_min(M(lambda))`` of the scaled pair relative to its norm.
    evaluations : int
        Singular-value evaluations of the search.
    method : str
    """

    eigenvalue: complex
    vector: NDArray[np.complex128]
    upper_abs: float
    upper: float
    estimate: float
    evaluations: int
    method: str


# --------------------------------------------------------------------------- region
def in_region(lam: complex, discrete: bool) -> bool:
    """Whether ``lam`` lies in ``Omega`` exactly (rational arithmetic in discrete time)."""
    if not discrete:
        return lam.real >= 0.0
    re, im = fmpq(*lam.real.as_integer_ratio()), fmpq(*lam.imag.as_integer_ratio())
    return re * re + im * im >= 1


def _into_region(lam: complex, discrete: bool) -> complex:
    """``lam`` projected onto ``Omega``, made to lie in it exactly."""
    lam = complex(lam.real, abs(lam.imag))
    if not discrete:
        return complex(max(lam.real, 0.0), lam.imag)
    r = abs(lam)
    if r == 0.0:
        lam, r = 1.0 + 0j, 1.0
    if r < 1.0:
        lam = lam / r
    factor = 1.0
    while not in_region(lam, True):
        factor = float(up(factor))
        lam = complex(lam.real * factor, lam.imag * factor)
    return lam


# --------------------------------------------------------------------------- rigorous residual
def witness_residual_upper(A: Array, C: Array, lam: complex, v: NDArray[np.complex128]
                           ) -> float:
    """Proven upper bound of ``||M(lambda) v||_2 / ||v||_2`` for real ``A``, ``C``.

    With ``v = x + i y`` and ``lambda = a + i b`` the residual is evaluated as
    ``[A x - (a x - b y); C x]`` and ``[A y - (b x + a y); C y]``.  Products ``A x`` err by
    at most ``gamma_n |A||x| + 2 n ETA`` (:func:`~obscert.verify.floating.matmul_error`),
    each scalar product, difference and sum by one rounding (``u |z| + ETA``).  The exact
    norm is at most the norm of the computed vector plus the norm of the error bound.
    """
    a, b = float(lam.real), float(lam.imag)
    x = np.ascontiguousarray(np.real(v), dtype=float)
    y = np.ascontiguousarray(np.imag(v), dtype=float)
    absA, absC = np.abs(A), np.abs(C)
    parts, errors = [], []
    for part, first, second, sign in ((x, x, y, -1.0), (y, x, y, 1.0)):
        # lambda v: real part a x - b y, imaginary part b x + a y
        if sign < 0:
            t1, t2 = a * first, b * second
            lv = t1 - t2
        else:
            t1, t2 = b * first, a * second
            lv = t1 + t2
        e_lv = add_up(rounding_error(t1), rounding_error(t2), rounding_error(lv))
        av = A @ part
        e_av = matmul_error(absA, np.abs(part)[:, None])[:, 0]
        r_top = av - lv
        e_top = add_up(e_av, e_lv, rounding_error(r_top))
        cv = C @ part
        e_cv = matmul_error(absC, np.abs(part)[:, None])[:, 0] if C.shape[0] else np.zeros(0)
        parts += [r_top, cv]
        errors += [e_top, e_cv]
    r = np.concatenate(parts)
    e = np.concatenate(errors)
    num = float(add_up(vector_norm_upper(r), vector_norm_upper(e)))
    den = vector_norm_lower(v)
    if den <= 0.0:
        raise ModelError("witness vector v must be nonzero")
    return float(up(num / den))


# --------------------------------------------------------------------------- search
class _Sigma:
    """``t -> sigma_min(M(lambda(t)))`` with gradient; remembers the best point."""

    def __init__(self, A: Array, C: Array, discrete: bool) -> None:
        self.stacked = np.vstack([A, C]).astype(complex)
        self.n = A.shape[0]
        self.idx = np.arange(self.n)
        self.discrete = discrete
        self.best, self.best_lam, self.count = math.inf, 0j, 0
        self.block: NDArray[np.complex128] | None = None
        self.known: dict[complex, float] = {}
        self.form: NormalForm | None = None

    def lam(self, t: Array) -> tuple[complex, complex, complex]:
        """``lambda(t)`` and its partial derivatives."""
        if not self.discrete:
            return complex(t[0], t[1]), 1.0 + 0j, 1j
        rho, theta = float(t[0]), float(t[1])
        e = complex(math.cos(theta), math.sin(theta))
        return (1.0 + rho) * e, e, 1j * (1.0 + rho) * e

    def matrix(self, lam: complex) -> NDArray[np.complex128]:
        M = self.stacked.copy()
        M[self.idx, self.idx] -= lam
        return M

    def value(self, lam: complex) -> float:
        """Values-only ``sigma_min`` (remembered: a start ranked twice is evaluated once)."""
        if lam in self.known:
            return self.known[lam]
        self.count += 1
        s = float(np.linalg.svd(self.matrix(lam), compute_uv=False)[-1])
        self.known[lam] = s
        if s < self.best and in_region(lam, self.discrete):
            self.best, self.best_lam = s, lam
        return s

    def values(self, lams: list[complex]) -> Array:
        """:meth:`value` at every point, by one stacked SVD (the same LAPACK routine per
        matrix, so the same numbers); the best point is the first minimum in order."""
        M = np.broadcast_to(self.stacked, (len(lams),) + self.stacked.shape).copy()
        M[:, self.idx, self.idx] -= np.asarray(lams, dtype=complex)[:, None]
        s = np.asarray(np.linalg.svd(M, compute_uv=False)[:, -1], dtype=float)
        self.count += len(lams)
        self.known.update(zip(lams, (float(v) for v in s)))
        for lam, v in zip(lams, s):
            if v < self.best and in_region(lam, self.discrete):
                self.best, self.best_lam = float(v), lam
        return s

    def grid_values(self, lams: list[complex]) -> Array:
        """:meth:`values` along a grid: from 48 states on estimated by inverse iteration on
        the normal matrix (:func:`~obscert.verify.normal_values.smallest_values`, never below
        ``sigma_min``; the SVD where it does not settle), below by the stacked SVD."""
        if self.n < _TRIPLE_MIN_STATES:
            return self.values(lams)
        if self.form is None:
            self.form = normal_form(self.stacked[: self.n].real, self.stacked[self.n:].real)
        s = smallest_values(self.form, self.stacked, lams)
        unsettled = np.isnan(s)
        if unsettled.any():
            s[unsettled] = self.values([z for z, u in zip(lams, unsettled) if u])
        for lam, v, u in zip(lams, s.tolist(), unsettled.tolist()):
            if u:
                continue  # recorded by values()
            self.count += 1
            self.known[lam] = v
            if v < self.best and in_region(lam, self.discrete):
                self.best, self.best_lam = v, lam
        return s

    def value_grad(self, t: Array) -> tuple[float, Array]:
        """Value and gradient from the smallest singular triple: from 48 states on by
        :func:`~obscert.verify.smallest_singular.smallest_triple` (warm-started from the
        previous point's block; its value is never below ``sigma_min``), below by the SVD."""
        lam, d0, d1 = self.lam(t)
        self.count += 1
        if self.n >= _TRIPLE_MIN_STATES:
            triple = smallest_triple(self.matrix(lam), self.block)
            self.block = triple.block
            sigma = triple.sigma
            w = complex(np.vdot(triple.u[: self.n], triple.v))
        else:
            U, s, Vh = np.linalg.svd(self.matrix(lam), full_matrices=False)
            sigma = float(s[-1])
            w = complex(np.vdot(U[: self.n, -1], Vh[-1].conj()))
        if sigma < self.best and in_region(lam, self.discrete):
            self.best, self.best_lam = sigma, lam
        return sigma, np.array([-(d0 * w).real, -(d1 * w).real])

    def coords(self, lam: complex) -> Array:
        if not self.discrete:
            return np.array([lam.real, abs(lam.imag)])
        return np.array([max(abs(lam) - 1.0, 0.0), abs(math.atan2(lam.imag, lam.real))])


def _eigen_starts(A: Array, C: Array, discrete: bool, keep: int) -> list[complex]:
    """Projected eigenvalues ranked by ``||C w|| + dist(lambda, Omega)`` (unit ``w``)."""
    vals, vecs = np.linalg.eig(A)
    vecs = vecs / np.maximum(np.linalg.norm(vecs, axis=0), 1e-300)[None, :]
    out = np.linalg.norm(C @ vecs, axis=0) if C.shape[0] else np.zeros(vals.size)
    proj = [_into_region(complex(z), discrete) for z in vals]
    dist = np.array([abs(z - complex(v.real, abs(v.imag))) for z, v in zip(proj, vals)])
    order = np.argsort(out + dist, kind="stable")
    seen: list[complex] = []
    for i in order:
        z = proj[int(i)]
        if all(abs(z - s) > 1e-12 * (1.0 + abs(z)) for s in seen):
            seen.append(z)
        if len(seen) >= keep:
            break
    return seen


def _grid(f: _Sigma, radius: float, freqs: Array, keep: int) -> list[complex]:
    """Boundary points of the grid that are local minima, best ``keep`` first."""
    if f.discrete:
        ts = np.unique(np.concatenate([np.linspace(0.0, math.pi, 49), freqs]))
        lams = [complex(math.cos(t), math.sin(t)) for t in ts]
        lams = [_into_region(z, True) for z in lams]
    else:
        ts = np.unique(np.concatenate([np.linspace(0.0, radius, 41),
                                       np.geomspace(1e-8 * radius, radius, 24), freqs]))
        lams = [complex(0.0, t) for t in ts]
    vals = f.grid_values(lams)
    m = len(vals)
    idx = [i for i in range(m) if vals[i] <= vals[max(i - 1, 0)] and vals[i] <= vals[min(i + 1, m - 1)]]
    idx = sorted(idx, key=lambda i: vals[i])[:keep]
    return [lams[i] for i in idx]


def witness_upper_bound(pair: ScaledPair) -> WitnessBound:
    """Proven upper bound of the distance to non-detectability of a scaled pair.

    Parameters
    ----------
    pair : ScaledPair
        From :func:`obscert.certify.balanced_pair.scaled_pair`.

    Returns
    -------
    WitnessBound
        See the module docstring for the search and the proof.
    """
    A, C, discrete = np.asarray(pair.A), np.asarray(pair.C), pair.discrete
    n = A.shape[0]
    if n == 0:
        raise ModelError("matrix A must have at least one state for a distance bound")
    f = _Sigma(A, C, discrete)
    norm_a = float(np.linalg.norm(A, 2))
    radius = float(up(norm_a + float(pair.norm_upper) + (1.0 if discrete else 0.0)))
    eig = _eigen_starts(A, C, discrete, _EIGEN_STARTS)
    f.values(eig)  # one stacked SVD, remembered by f.value for the rankings
    eig_vals = sorted(eig, key=f.value)
    freqs = np.array([abs(math.atan2(z.imag, z.real)) if discrete else abs(z.imag) for z in eig])
    grid = _grid(f, radius, freqs[freqs <= (math.pi if discrete else radius)], _GRID_STARTS)
    starts = (eig_vals[: _LOCAL_RUNS - len(grid[:2])] + grid[:2])
    starts = sorted(starts, key=f.value)[:_LOCAL_RUNS]
    bounds = [(0.0, radius), (0.0, math.pi if discrete else radius)]
    floor = 16.0 * n * 2.0**-53 * float(pair.norm_upper)  # rounding level of sigma_min
    _descend(f, starts, bounds, floor, _JOIN * radius)
    method = ("witness perturbation -r v^H/||v||^2 at the best lambda of a local search "
              "(projected eigenvalues, boundary grid, L-BFGS-B), residual bounded rigorously")
    return _verified(pair, f, method)


def _descend(f: _Sigma, starts: list[complex], bounds: list[tuple[float, float]], floor: float,
             join: float, *, value_first: bool = False) -> None:
    """Local runs (L-BFGS-B) from ``starts`` in turn, until ``f.best`` reaches ``floor``.

    From 48 states on a run stops at an iterate within ``join`` of an earlier run's end
    (``_JOIN``).  ``value_first``: evaluate each start before the floor test (the starts of
    :func:`witness_from_starts` have no value yet).
    """
    ends: list[complex] = []

    def joins(intermediate_result: Any) -> None:
        lam = f.lam(intermediate_result.x)[0]
        if any(abs(lam - e) <= join for e in ends):
            raise StopIteration

    for z in starts:
        if value_first:
            f.value(z)
        if f.best <= floor:
            break
        run = minimize(f.value_grad, f.coords(z), jac=True, method="L-BFGS-B", bounds=bounds,
                       callback=joins if ends and f.n >= _TRIPLE_MIN_STATES else None,
                       options={"maxiter": 60, "ftol": 1e-15, "gtol": 1e-13})
        ends.append(f.lam(run.x)[0])


def _verified(pair: ScaledPair, f: _Sigma, method: str) -> WitnessBound:
    """The verified witness at the best point ``f`` has seen (see the module docstring)."""
    A, C, discrete = np.asarray(pair.A), np.asarray(pair.C), pair.discrete
    lam = _into_region(f.best_lam, discrete)
    _, s, Vh = np.linalg.svd(f.matrix(lam), full_matrices=False)
    v = Vh[-1].conj()
    res = witness_residual_upper(A, C, lam, v)
    upper = float(up(res / pair.norm_lower)) if pair.norm_lower > 0 else math.inf
    tau = pair.time_scale
    v_b = v / np.linalg.norm(v)
    norm_est = float(np.linalg.norm(np.vstack([A, C]), 2))
    return WitnessBound(complex(lam.real * tau, lam.imag * tau), frozen(v_b),
                        float(up(res * tau)), upper, float(s[-1]) / norm_est if norm_est else 0.0,
                        f.count, method)


def witness_from_starts(pair: ScaledPair, starts: list[complex], *, method: str) -> WitnessBound:
    """Verified witness after local searches (L-BFGS-B, as in :func:`witness_upper_bound`)
    from the given points of the *scaled* pair's ``lambda`` plane.

    Used by the global covering (:mod:`obscert.verify.covering`), whose best evaluated
    centres are the starting points.  The points are projected onto ``Omega``; the
    witness is proven as in the module docstring, whatever the search did.

    Parameters
    ----------
    pair : ScaledPair
    starts : list of complex
        Nonempty.
    method : str
        Description stored in the result.

    Raises
    ------
    ModelError
        If ``starts`` is empty or the pair has no state.
    """
    A, C, discrete = np.asarray(pair.A), np.asarray(pair.C), pair.discrete
    if A.shape[0] == 0 or not starts:
        raise ModelError("witness_from_starts needs a pair with a state and at least one start")
    f = _Sigma(A, C, discrete)
    norm_a = float(np.linalg.norm(A, 2))
    radius = float(up(norm_a + float(pair.norm_upper) + (1.0 if discrete else 0.0)))
    bounds = [(0.0, radius), (0.0, math.pi if discrete else radius)]
    floor = 16.0 * A.shape[0] * 2.0**-53 * float(pair.norm_upper)
    _descend(f, [_into_region(complex(z), discrete) for z in starts], bounds, floor,
             _JOIN * radius, value_first=True)
    return _verified(pair, f, method)
