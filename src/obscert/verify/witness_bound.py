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

**Search.**  The best ``lambda`` comes from a local search over ``Omega``
(:mod:`obscert.verify.witness_search`: projected eigenvalues and a boundary grid as starts,
L-BFGS-B with the exact gradient).  The search is local: the result is a proven *upper*
bound, equal to ``d`` when the global minimiser was found.  Marginal unobservable modes (an
eigenvalue within rounding of the boundary) give an upper bound at rounding level.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._arrays import frozen
from ..errors import ModelError
from .floating import add_up, matmul_error, rounding_error, up
from .norms import vector_norm_lower, vector_norm_upper
from .scaled_pair import ScaledPair
from .witness_search import Sigma, descend, into_region, search_bounds, search_starts

__all__ = ["WitnessBound", "witness_upper_bound", "witness_from_starts", "witness_residual_upper"]

Array = NDArray[np.float64]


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
