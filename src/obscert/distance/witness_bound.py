r"""The upper end of the bracket: the local witness search and the verified witness perturbation.

**The local search.**

For the scaled pair ``(A, C)`` and ``M(lambda) = [A - lambda I; C]`` the search looks for
the smallest ``sigma(lambda) = sigma_min(M(lambda))`` over ``Omega = {Re lambda >= 0}``
(continuous time) or ``{|lambda| >= 1}`` (discrete time).

**Starts and steps.**  ``sigma(lambda)`` is 1-Lipschitz in ``lambda`` (Weyl's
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
local: it may miss the global minimiser, and then bounds ``d`` less tightly.  The runs stop
once a value reaches the rounding level of ``sigma_min`` (a marginal unobservable mode).

From 48 states on the boundary grid is valued by inverse iteration on the normal matrix
(:mod:`obscert.distance.singular`), the gradient steps take the smallest triple by QR and
inverse iteration (:mod:`obscert.distance.singular`), and a local run stops where it
joins an earlier run's end.  Nothing here is a proof: the witness at the best point is
verified by :func:`obscert.distance.witness_bound.witness_residual_upper`.

**The upper bound: a verified witness perturbation.**

For the (scaled, see :mod:`obscert.distance.pair`) pair ``(A, C)`` let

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

**Search.**  The best ``lambda`` comes from a local search over ``Omega``
(:mod:`obscert.distance.witness_bound`: projected eigenvalues and a boundary grid as starts,
L-BFGS-B with the exact gradient).  The search is local: the result is a proven *upper*
bound, equal to ``d`` when the global minimiser was found.  Marginal unobservable modes (an
eigenvalue within rounding of the boundary) give an upper bound at rounding level.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from flint import fmpq
from numpy.typing import NDArray
from scipy.optimize import minimize

from ..arrays import frozen
from ..entry import announce_phase
from ..errors import ModelError
from ..verify.floating import add_up, matmul_error, rounding_error, up
from ..verify.norms import vector_norm_lower, vector_norm_upper
from ..verify.shifted_values import shifted_smallest_values
from .pair import ScaledPair
from .singular import NormalForm, normal_form, smallest_triple, smallest_values

__all__ = [
    "Sigma", "in_region", "into_region", "search_starts", "descend", "search_bounds", "WitnessBound",
    "projected_gradient_norm",
    "witness_upper_bound", "witness_from_starts", "witness_residual_upper",
]


Array = NDArray[np.float64]

TINY = 1e-300
"""Eigenvectors are normalised by ``max(||w||, 1e-300)`` (no division by zero; the ranking
they feed only chooses where searches start)."""

LBFGS_OPTIONS = {"maxiter": 60, "ftol": 1e-15, "gtol": 1e-13}
"""The local search's L-BFGS-B stops: 60 iterations or no progress at rounding level (the
witness it ends at is proven whatever it is; a better minimum only sharpens ``upper``)."""
DISTINCT_RTOL = 1e-12
"""Projected eigenvalues closer than this (relative) start one run, not two."""
GRID_CIRCLE = 49
"""Discrete time: the boundary grid's points on the upper unit half-circle."""
GRID_AXIS_LINEAR, GRID_AXIS_GEOMETRIC, GRID_AXIS_LOW = 41, 24, 1e-8
"""Continuous time: the boundary grid on the imaginary axis, 41 evenly spaced points up to
the radius and 24 geometrically spaced from ``1e-8`` times it (low frequencies); the grid
only chooses where local searches start."""

_EIGEN_STARTS = 6
_GRID_STARTS = 3
_LOCAL_RUNS = 6
_TRIPLE_MIN_STATES = 48
"""From this many states on the search's gradient steps take the smallest triple by QR and
inverse iteration (:mod:`obscert.distance.singular`), the boundary grid is valued by
inverse iteration on the normal matrix (:mod:`obscert.distance.singular`), and a local
run that comes near an earlier run's end stops there (``_JOIN``); below, the full SVD is
cheaper and every run goes to convergence."""
_JOIN = 1e-3
"""From 48 states on a local run stops at an iterate within ``1e-3 R`` (``R`` the radius of
the search region) of the point an earlier run ended at: it is descending into a minimum
already found (at n = 100 the projected eigenvalues and the grid's minima often come in such
pairs, and the second run would spend most of its steps refining the same minimum)."""


# --------------------------------------------------------------------------- region
def in_region(lam: complex, discrete: bool) -> bool:
    """Whether ``lam`` lies in ``Omega`` exactly (rational arithmetic in discrete time)."""
    if not discrete:
        return lam.real >= 0.0
    re, im = fmpq(*lam.real.as_integer_ratio()), fmpq(*lam.imag.as_integer_ratio())
    return re * re + im * im >= 1


def into_region(lam: complex, discrete: bool) -> complex:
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


# --------------------------------------------------------------------------- search
class Sigma:
    """``t -> sigma_min(M(lambda(t)))`` with gradient; remembers the best point.

    ``t`` are the search coordinates: ``(Re lambda, Im lambda)`` in continuous time,
    ``(|lambda| - 1, arg lambda)`` in discrete time."""

    def __init__(self, A: Array, C: Array, discrete: bool) -> None:
        self.A, self.C = A, C
        self.stacked = np.vstack([A, C]).astype(complex)
        self.n = A.shape[0]
        # entry (i, i) of the C-ordered (n + p) x n matrix is its flat entry i (n + 1)
        self.diagonal = slice(0, self.n * (self.n + 1), self.n + 1)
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
        M.reshape(-1)[self.diagonal] -= lam
        return M

    def value(self, lam: complex) -> float:
        """Values-only ``sigma_min`` (remembered: a start ranked twice is evaluated once);
        from 48 states on as :meth:`grid_values` estimates it (never below ``sigma_min``)."""
        if lam in self.known:
            return self.known[lam]
        if self.n >= _TRIPLE_MIN_STATES:
            return float(self.grid_values([lam])[0])
        self.count += 1
        s = float(np.linalg.svd(self.matrix(lam), compute_uv=False)[-1])
        self.known[lam] = s
        if s < self.best and in_region(lam, self.discrete):
            self.best, self.best_lam = s, lam
        return s

    def values(self, lams: list[complex]) -> Array:
        """:meth:`value` at every point, by one stacked SVD (the same LAPACK routine per
        matrix, so the same numbers); the best point is the first minimum in order."""
        s = shifted_smallest_values(self.stacked, lams)
        self.count += len(lams)
        self.known.update(zip(lams, (float(v) for v in s)))
        for lam, v in zip(lams, s):
            if v < self.best and in_region(lam, self.discrete):
                self.best, self.best_lam = float(v), lam
        return s

    def grid_values(self, lams: list[complex]) -> Array:
        """:meth:`values` along a grid: from 48 states on estimated by inverse iteration on
        the normal matrix (:func:`~obscert.distance.singular.smallest_values`, never below
        ``sigma_min``; the SVD where it does not settle), below by the stacked SVD."""
        if self.n < _TRIPLE_MIN_STATES:
            return self.values(lams)
        if self.form is None:
            self.form = normal_form(self.A, self.C)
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
        :func:`~obscert.distance.singular.smallest_triple` (warm-started from the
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
    vecs = vecs / np.maximum(np.linalg.norm(vecs, axis=0), TINY)[None, :]
    out = np.linalg.norm(C @ vecs, axis=0) if C.shape[0] else np.zeros(vals.size)
    proj = [into_region(complex(z), discrete) for z in vals]
    dist = np.array([abs(z - complex(v.real, abs(v.imag))) for z, v in zip(proj, vals)])
    order = np.argsort(out + dist, kind="stable")
    seen: list[complex] = []
    for i in order:
        z = proj[int(i)]
        if all(abs(z - s) > DISTINCT_RTOL * (1.0 + abs(z)) for s in seen):
            seen.append(z)
        if len(seen) >= keep:
            break
    return seen


def _grid(f: Sigma, radius: float, freqs: Array, keep: int) -> list[complex]:
    """Boundary points of the grid that are local minima, best ``keep`` first."""
    if f.discrete:
        ts = np.unique(np.concatenate([np.linspace(0.0, math.pi, GRID_CIRCLE), freqs]))
        lams = [complex(math.cos(t), math.sin(t)) for t in ts]
        lams = [into_region(z, True) for z in lams]
    else:
        ts = np.unique(np.concatenate([np.linspace(0.0, radius, GRID_AXIS_LINEAR),
                                       np.geomspace(GRID_AXIS_LOW * radius, radius, GRID_AXIS_GEOMETRIC),
                                       freqs]))
        lams = [complex(0.0, t) for t in ts]
    vals = f.grid_values(lams)
    m = len(vals)
    idx = [i for i in range(m) if vals[i] <= vals[max(i - 1, 0)] and vals[i] <= vals[min(i + 1, m - 1)]]
    idx = sorted(idx, key=lambda i: vals[i])[:keep]
    return [lams[i] for i in idx]


def descend(f: Sigma, starts: list[complex], bounds: list[tuple[float, float]], floor: float,
            radius: float, *, value_first: bool = False, known: Sequence[complex] = ()) -> None:
    """Local runs (L-BFGS-B) from ``starts`` in turn, until ``f.best`` reaches ``floor``.

    From 48 states on a run stops at an iterate within ``_JOIN radius`` of an earlier run's
    end, or of a ``known`` point (the end of an earlier search: a minimum already found).
    Below, where an evaluation is a function of its point alone, a start already run is not
    run again, and a start where the projected gradient already meets the tolerance ends
    there without SciPy's setup (L-BFGS-B's first test, made here).
    ``value_first``: evaluate each start before the floor test (starts handed in from
    outside have no value yet).
    """
    join = _JOIN * radius
    ends: list[complex] = [complex(z) for z in known]
    first = len(ends)

    def joins(intermediate_result: Any) -> None:
        lam = f.lam(intermediate_result.x)[0]
        if any(abs(lam - e) <= join for e in ends):
            raise StopIteration

    lo = np.array([b[0] for b in bounds], dtype=float)
    hi = np.array([b[1] for b in bounds], dtype=float)
    pure = f.n < _TRIPLE_MIN_STATES  # an evaluation depends on its point alone (an SVD)
    tried: set[tuple[float, ...]] = set()
    for z in starts:
        if value_first:
            f.value(z)
        if f.best <= floor:
            break
        t0 = f.coords(z)
        fun: Any = f.value_grad
        if pure:
            # what L-BFGS-B does first, without its setup: the start clipped into the box,
            # its value and gradient, the projected-gradient test; a start already run
            # would repeat that run
            t0 = np.clip(t0, lo, hi)
            key = tuple(float(v) for v in t0)
            if key in tried:
                continue
            tried.add(key)
            value, grad = f.value_grad(t0)
            if projected_gradient_norm(t0, grad, lo, hi) <= LBFGS_OPTIONS["gtol"]:
                ends.append(f.lam(t0)[0])
                continue
            fun = _first_call_known(f.value_grad, t0, value, grad)
        run = minimize(fun, t0, jac=True, method="L-BFGS-B", bounds=bounds,
                       callback=joins if ends and not pure else None,
                       options=dict(LBFGS_OPTIONS))
        ends.append(f.lam(run.x)[0])
        announce_phase(f"witness search: local run {len(ends) - first} of at most {len(starts)} "
                       f"done, {f.count} evaluations")


def projected_gradient_norm(t: Array, grad: Array, lo: Array, hi: Array) -> float:
    """``max_i |P(g)_i|`` of L-BFGS-B's first stop (the norm of the projected gradient:
    ``g_i`` clipped to ``[t_i - h_i, t_i - l_i]``, so 0 where the bound holds the step)."""
    pg = np.where(grad < 0, np.maximum(t - hi, grad), np.minimum(t - lo, grad))
    return float(np.max(np.abs(pg)))


def _first_call_known(fun: Any, t0: Array, value: float, grad: Array) -> Any:
    """``fun`` with its value and gradient at ``t0`` already known (not evaluated again)."""

    def known_at_start(t: Array) -> tuple[float, Array]:
        if np.array_equal(t, t0):
            return value, grad.copy()
        return fun(t)

    return known_at_start


def search_bounds(A: Array, norm_upper: float, discrete: bool
                  ) -> tuple[float, list[tuple[float, float]], float]:
    """``(R, bounds, floor)``: the radius ``R = ||A||_2 + ||[A; C]||_2`` (plus 1 in discrete
    time) beyond which no minimiser lies, the coordinate bounds of the runs, and the
    rounding level of ``sigma_min`` at which the search stops (``16 n u ||[A; C]||``)."""
    norm_a = float(np.linalg.norm(A, 2))
    radius = float(up(norm_a + float(norm_upper) + (1.0 if discrete else 0.0)))
    bounds = [(0.0, radius), (0.0, math.pi if discrete else radius)]
    return radius, bounds, 16.0 * A.shape[0] * 2.0**-53 * float(norm_upper)


def search_starts(f: Sigma, radius: float) -> list[complex]:
    """The starting points of the runs: the best projected eigenvalues and the best two
    local minima of the boundary grid, at most ``_LOCAL_RUNS``, best value first."""
    eig = _eigen_starts(f.A, f.C, f.discrete, _EIGEN_STARTS)
    f.grid_values(eig)  # remembered by f.value for the rankings
    eig_vals = sorted(eig, key=f.value)
    freqs = np.array([abs(math.atan2(z.imag, z.real)) if f.discrete else abs(z.imag)
                      for z in eig])
    grid = _grid(f, radius, freqs[freqs <= (math.pi if f.discrete else radius)], _GRID_STARTS)
    starts = eig_vals[: _LOCAL_RUNS - len(grid[:2])] + grid[:2]
    return sorted(starts, key=f.value)[:_LOCAL_RUNS]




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


def witness_upper_bound(pair: ScaledPair) -> WitnessBound:
    """Proven upper bound of the distance to non-detectability of a scaled pair.

    Parameters
    ----------
    pair : ScaledPair
        From :func:`obscert.distance.pair.scaled_pair`.

    Returns
    -------
    WitnessBound
        See the module docstring for the search and the proof.
    """
    A, C, discrete = np.asarray(pair.A), np.asarray(pair.C), pair.discrete
    n = A.shape[0]
    if n == 0:
        raise ModelError("matrix A must have at least one state for a distance bound")
    f = Sigma(A, C, discrete)
    radius, bounds, floor = search_bounds(A, pair.norm_upper, discrete)
    descend(f, search_starts(f, radius), bounds, floor, radius)
    method = ("witness perturbation -r v^H/||v||^2 at the best lambda of a local search "
              "(projected eigenvalues, boundary grid, L-BFGS-B), residual bounded rigorously")
    return _verified(pair, f, method)


def _verified(pair: ScaledPair, f: Sigma, method: str) -> WitnessBound:
    """The verified witness at the best point ``f`` has seen (see the module docstring)."""
    A, C, discrete = np.asarray(pair.A), np.asarray(pair.C), pair.discrete
    lam = into_region(f.best_lam, discrete)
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


def witness_from_starts(pair: ScaledPair, starts: list[complex], *, method: str,
                        known: Sequence[complex] = ()) -> WitnessBound:
    """Verified witness after local searches (L-BFGS-B, as in :func:`witness_upper_bound`)
    from the given points of the *scaled* pair's ``lambda`` plane.

    Used by the global covering (:mod:`obscert.distance.covering`), whose best evaluated
    centres are the starting points.  The points are projected onto ``Omega``; the
    witness is proven as in the module docstring, whatever the search did.

    Parameters
    ----------
    pair : ScaledPair
    starts : list of complex
        Nonempty.
    method : str
        Description stored in the result.
    known : sequence of complex
        Minima already found (the scaled pair's ``lambda``, e.g. an earlier witness's): from
        48 states on a run that comes within ``1e-3 R`` of one stops there (it would only
        find that minimum again).

    Raises
    ------
    ModelError
        If ``starts`` is empty or the pair has no state.
    """
    A, C, discrete = np.asarray(pair.A), np.asarray(pair.C), pair.discrete
    if A.shape[0] == 0 or not starts:
        raise ModelError("witness_from_starts needs a pair with a state and at least one start")
    f = Sigma(A, C, discrete)
    radius, bounds, floor = search_bounds(A, pair.norm_upper, discrete)
    descend(f, [into_region(complex(z), discrete) for z in starts], bounds, floor, radius,
            value_first=True, known=known)
    return _verified(pair, f, method)
