r"""Global lower bound of the distance to non-detectability by Lipschitz branch and bound.

For the scaled pair ``(A, C)`` (:mod:`obscert.verify.scaled_pair`) the distance is

.. math:: d = \min_{\lambda\in\Omega}\sigma(\lambda),\qquad
          \sigma(\lambda) = \sigma_{\min}(M(\lambda)),\quad
          M(\lambda) = \begin{bmatrix} A - \lambda I \\ C \end{bmatrix}

(:mod:`obscert.verify.witness_bound`).  This module proves ``d >= lower`` for the whole region
by covering it with squares, a global argument that needs no observer gain.

**Lipschitz bound.**  ``M(lambda) - M(c) = -(lambda - c) [I; 0]`` has 2-norm
``|lambda - c|``, so by Weyl's inequality for singular values

.. math:: \sigma(\lambda) \ge \sigma(c) - |\lambda - c|

(Horn and Johnson, "Topics in Matrix Analysis", Cambridge 1991, Thm. 3.3.16).  For a square
cell of centre ``c`` and half-width ``h`` every ``lambda`` in it has ``|lambda - c| <=
sqrt(2) h``, so ``sigma >= sigma(c) - sqrt(2) h`` on the whole cell, whether or not ``c``
lies in ``Omega``.  A child cell inherits its parent's bound when that is larger.

**Rounding.**  ``sigma(c)`` is computed by LAPACK's SVD of the floating-point matrix
``fl(M(c))``.  Forming the diagonal ``A_ii - c`` rounds each entry once:
``||fl(M(c)) - M(c)||_2 <= ||.||_F <= u sqrt(n) (max_i |A_ii| + |c|)``.  The SVD is
backward stable: the computed singular values are the exact ones of ``fl(M) + E`` with
``||E||_2 <= p(m, n) u ||fl(M)||_2``, where LAPACK leaves ``p`` as "a modestly growing
function of the dimensions" (E. Anderson et al., LAPACK Users' Guide, 3rd ed., SIAM 1999,
section 4.9; J. Demmel, "Applied Numerical Linear Algebra", SIAM 1997, section 5.4.1; the
Householder bidiagonalisation alone gives ``O(m n u)``, Higham 2002, ch. 19).  Taken here
(generously, ``m = n + p`` rows, complex arithmetic):

.. math:: |\hat\sigma(c) - \sigma(c)| \le \epsilon(c) =
          8 (n+p) n u \|M(c)\|_F + u \sqrt n (\max_i|A_{ii}| + |c|),\qquad
          \|M(c)\|_F \le \|[A; C]\|_F + \sqrt n |c|,

which exceeds the bidiagonalisation bound by a wide margin (Weyl again: ``|sigma_i(X + E)
- sigma_i(X)| <= ||E||_2``).  The bound is thus as rigorous as the backward-error analysis
of the library's SVD; every other step rounds towards the safe side (``nextafter``).

**Region.**  ``Omega`` is ``{Re lambda >= 0}`` (continuous time) or ``{|lambda| >= 1}``
(discrete time).  For ``|lambda| > R = ||A||_2 + upper`` (``upper`` a proven upper bound
of ``d``, ``||A||_2`` bounded above rigorously) ``sigma(lambda) >= sigma_min(A - lambda I)
>= |lambda| - ||A||_2 > upper >= d``, so the minimum is attained in ``|lambda| <= R``.  ``A``
and ``C`` are real, so ``M(conj(lambda)) = conj(M(lambda))`` has the same singular values
and ``Im lambda >= 0`` suffices: the half disc ``{Re >= 0, Im >= 0, |lambda| <= R}``
(continuous) or the half annulus ``{1 <= |lambda| <= R, Im >= 0}`` (discrete).  The
bounding box (side a power of two, so every centre and half-width is an exact dyadic
number) is split into squares; a cell is discarded only if it provably misses the region
(distances to the origin of its corners and nearest point, compared with a relative
safety margin that keeps doubtful cells).

**Search.**  Best first: a heap keyed by the cell's lower bound; the cells with the
smallest bounds are split into four in batches, the new centres evaluated together by
NumPy's stacked SVD (``numpy.linalg.svd`` on shape ``(k, n + p, n)``).  The proven lower
bound is the smallest key in the heap (the cells cover the region).  It stops when that
reaches ``target_ratio`` times the best upper estimate, or when a budget of evaluations
or seconds is spent, or when cells reach the resolution of binary64; the result says
which.  Every evaluated centre that lies in ``Omega`` is an upper-bound candidate: the
best ones are returned so that a verified witness can be built there
(:func:`obscert.verify.witness_bound.witness_from_starts`).

Related global methods: the level-set test on the boundary through a Hamiltonian
eigenproblem (R. Byers, SIAM J. Sci. Stat. Comput. 9 (1988) 875-881) and, for the distance
to uncontrollability, M. Gu, SIAM J. Matrix Anal. Appl. 21 (2000) 989-1003 and E. Mengi,
Numer. Math. 104 (2006) 339-361.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import ModelError
from .floating import U, add_up, up
from .norms import norm2_upper
from .scaled_pair import ScaledPair

__all__ = ["SVD_ERROR_FACTOR", "CoveringBound", "covering_lower_bound", "svd_error_bound"]

Array = NDArray[np.float64]

SVD_ERROR_FACTOR = 8.0
"""``8`` in the backward-error constant ``8 (n + p) n u`` of the computed SVD (module
docstring)."""

_SQRT2_UP = float(up(math.sqrt(2.0)))
_MARGIN = 1e-12
"""Relative safety margin of the region test: a cell is kept when in doubt."""
_RESOLUTION = 2.0**-40
"""Cells are not split below this fraction of the bounding box (binary64 resolution)."""
_INITIAL = 8
"""Initial cells per side of the bounding box (16 across in discrete time)."""
_KEEP_CANDIDATES = 4


@dataclass(frozen=True, eq=False)
class CoveringBound:
    """Outcome of :func:`covering_lower_bound`.

    Attributes
    ----------
    lower : float
        Proven lower bound of ``d / ||[A; C]||_2`` (relative; 0 when none above 0 was
        reached).
    lower_abs : float
        Proven lower bound of ``d`` for the balanced pair (``tau`` times the scaled one).
    target : float
        ``target_ratio`` times the upper estimate at the end (relative): the level the
        search aimed for.
    stopped : str
        ``"target"``, ``"evaluations"``, ``"seconds"`` or ``"resolution"``.
    evaluations : int
        Singular-value evaluations (cell centres).
    cells : int
        Cells still active at the end (the final cover).
    seconds : float
        Wall time.
    candidates : tuple of complex
        The best evaluated centres in ``Omega`` (scaled pair's ``lambda``), best first:
        starting points of a witness.
    best_value : float
        Smallest computed ``sigma_min`` at such a centre, relative (``inf`` if none).
    method : str
    """

    lower: float
    lower_abs: float
    target: float
    stopped: str
    evaluations: int
    cells: int
    seconds: float
    candidates: tuple[complex, ...]
    best_value: float
    method: str


def svd_error_bound(n: int, p: int, frob_up: float, diag_max: float,
                    centres: NDArray[np.complex128]) -> Array:
    r"""Upper bound ``epsilon(c)`` of ``|sigma_computed - sigma_min(M(c))|`` (module docstring).

    Parameters
    ----------
    n, p : int
        State and output dimensions.
    frob_up : float
        Upper bound of ``||[A; C]||_F``.
    diag_max : float
        ``max_i |A_ii|``.
    centres : ndarray of complex
    """
    mod = np.abs(centres) * (1.0 + 4.0 * U)  # |c| rounded up (hypot is within 1 ulp)
    frob = frob_up + math.sqrt(n) * 1.0000001 * mod
    svd = SVD_ERROR_FACTOR * (n + p) * n * U * frob
    form = U * math.sqrt(n) * 1.0000001 * (diag_max + mod)
    return up(up(svd + form) * (1.0 + 1e-12))


def _keep(x: Array, y: Array, h: Array, discrete: bool, radius: float) -> NDArray[np.bool_]:
    """Cells ``[x-h, x+h] x [y-h, y+h]`` that may meet the region (conservative)."""
    x0, x1, y0, y1 = x - h, x + h, y - h, y + h  # exact: dyadic numbers
    out = y1 >= 0.0
    ylo = np.maximum(y0, 0.0)
    if discrete:
        dmax = np.hypot(np.maximum(np.abs(x0), np.abs(x1)), y1)
        dmin = np.hypot(np.clip(0.0, x0, x1), ylo)
        out &= dmax >= 1.0 - _MARGIN
    else:
        out &= x1 >= 0.0
        dmin = np.hypot(np.maximum(x0, 0.0), ylo)
    out &= dmin <= radius * (1.0 + _MARGIN)
    return out


def _in_region_float(c: NDArray[np.complex128], discrete: bool) -> NDArray[np.bool_]:
    """Centres safely inside ``Omega`` (the witness re-checks exactly)."""
    if discrete:
        return np.abs(c) >= 1.0 + 1e-14
    return c.real >= 0.0


def covering_lower_bound(pair: ScaledPair, upper_abs: float, *, target_ratio: float = 0.9,
                         max_evaluations: int = 100_000, max_seconds: float = 10.0
                         ) -> CoveringBound:
    """Proven global lower bound of the distance to non-detectability by covering.

    Parameters
    ----------
    pair : ScaledPair
        From :func:`obscert.certify.balanced_pair.scaled_pair`.
    upper_abs : float
        A proven upper bound of the distance of the *balanced* pair (a witness's
        ``upper_abs``); it bounds the search region and sets the target.
    target_ratio : float
        Stop when the proven lower bound reaches this fraction of the best upper estimate;
        in ``(0, 1)``.
    max_evaluations : int
        Budget of singular-value evaluations (positive).
    max_seconds : float
        Budget of wall time (positive).

    Returns
    -------
    CoveringBound
        See the module docstring; ``stopped`` says what ended the search.

    Raises
    ------
    ModelError
        For a pair without state, a non-positive or non-finite ``upper_abs``, or a
        parameter out of range.
    """
    if not isinstance(pair, ScaledPair):
        raise ModelError(f"pair must be a ScaledPair, found {type(pair).__name__}")
    A, C, discrete = np.asarray(pair.A), np.asarray(pair.C), pair.discrete
    n, p = A.shape[0], C.shape[0]
    if n == 0:
        raise ModelError("matrix A must have at least one state for a covering bound")
    if isinstance(target_ratio, bool) or not isinstance(target_ratio, (int, float)) \
            or not 0.0 < target_ratio < 1.0:
        raise ModelError(f"target_ratio must be a number in (0, 1), found {target_ratio!r}")
    if isinstance(max_evaluations, bool) or not isinstance(max_evaluations, (int, np.integer)) \
            or max_evaluations < 1:
        raise ModelError(f"max_evaluations must be a positive integer, found {max_evaluations!r}")
    if isinstance(max_seconds, bool) or not isinstance(max_seconds, (int, float)) \
            or not max_seconds > 0:
        raise ModelError(f"max_seconds must be a positive number, found {max_seconds!r}")
    if not (isinstance(upper_abs, (int, float)) and math.isfinite(upper_abs) and upper_abs >= 0):
        raise ModelError(f"upper_abs must be a finite nonnegative upper bound, found {upper_abs!r}")
    start = time.perf_counter()
    tau = pair.time_scale
    upper_s = float(up(upper_abs / tau))
    norm_up = float(pair.norm_upper)
    radius = float(up(up(norm2_upper(A) + upper_s) * (1.0 + 1e-12)))
    frob_up = float(up(math.sqrt(float(add_up(float(np.sum(A * A) + np.sum(C * C)), 0.0)))
                       * (1.0 + 1e-12)))
    diag_max = float(np.max(np.abs(np.diag(A))))
    side = 2.0 ** math.ceil(math.log2(max(radius, 2.0**-1000)))
    stacked = np.vstack([A, C]).astype(complex)
    idx = np.arange(n)
    batch = 256 if n <= 50 else 64

    def evaluate(c: NDArray[np.complex128]) -> Array:
        M = np.broadcast_to(stacked, (c.size,) + stacked.shape).copy()
        M[:, idx, idx] -= c[:, None]
        s = np.linalg.svd(M, compute_uv=False)[:, -1]
        return np.asarray(s, dtype=float)

    def bounds(sig: Array, c: NDArray[np.complex128], h: Array) -> Array:
        err = svd_error_bound(n, p, frob_up, diag_max, c)
        return np.nextafter(np.nextafter(sig - err, -np.inf) - up(h * _SQRT2_UP), -np.inf)

    # initial grid of the bounding box
    h0 = side / (2 * _INITIAL)
    xs = (np.arange(-_INITIAL if discrete else 0, _INITIAL) * 2 + 1) * h0
    ys = (np.arange(_INITIAL) * 2 + 1) * h0
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    x, y = X.ravel(), Y.ravel()
    h = np.full(x.size, h0)
    keep = _keep(x, y, h, discrete, radius)
    x, y, h = x[keep], y[keep], h[keep]
    parent = np.full(x.size, -np.inf)
    evaluations = 0
    best_value = math.inf
    cands: list[tuple[float, complex]] = []
    heap: list[tuple[float, int, float, float, float]] = []
    seq = 0

    def push(x: Array, y: Array, h: Array, parent: Array) -> None:
        nonlocal evaluations, best_value, seq, cands
        c = x + 1j * y
        sig = evaluate(c)
        evaluations += c.size
        keys = np.maximum(bounds(sig, c, h), parent)
        inside = _in_region_float(c, discrete)
        if np.any(inside):
            si, ci = sig[inside], c[inside]
            order = np.argsort(si)[:_KEEP_CANDIDATES]
            cands = sorted(cands + [(float(si[k]), complex(ci[k])) for k in order],
                           key=lambda t: t[0])[:_KEEP_CANDIDATES]
            best_value = min(best_value, cands[0][0])
        for k in range(c.size):
            heapq.heappush(heap, (float(keys[k]), seq, float(x[k]), float(y[k]), float(h[k])))
            seq += 1

    push(x, y, h, parent)
    stopped = ""
    while True:
        est = min(upper_s, best_value)
        threshold = target_ratio * est
        if heap[0][0] >= threshold:
            stopped = "target"
            break
        if evaluations >= max_evaluations:
            stopped = "evaluations"
            break
        if time.perf_counter() - start >= max_seconds:
            stopped = "seconds"
            break
        popped: list[tuple[float, int, float, float, float]] = []
        while heap and heap[0][0] < threshold and len(popped) * 4 < batch:
            popped.append(heapq.heappop(heap))
        if any(cell[4] <= _RESOLUTION * side for cell in popped):
            for cell in popped:
                heapq.heappush(heap, cell)
            stopped = "resolution"
            break
        key0 = np.array([cell[0] for cell in popped])
        cx = np.array([cell[2] for cell in popped])
        cy = np.array([cell[3] for cell in popped])
        ch = np.array([cell[4] for cell in popped]) * 0.5
        x = np.concatenate([cx - ch, cx + ch, cx - ch, cx + ch])
        y = np.concatenate([cy - ch, cy - ch, cy + ch, cy + ch])
        h = np.tile(ch, 4)
        parent = np.tile(key0, 4)
        keep = _keep(x, y, h, discrete, radius)
        if np.any(keep):
            push(x[keep], y[keep], h[keep], parent[keep])
    lower_s = max(0.0, heap[0][0]) if heap else 0.0
    lower = float(np.nextafter(lower_s / norm_up, -np.inf)) if norm_up > 0 and lower_s > 0 else 0.0
    lower_abs = float(np.nextafter(lower_s * tau, -np.inf)) if lower_s > 0 else 0.0
    est = min(upper_s, best_value)
    method = (f"Lipschitz covering of the {'half annulus' if discrete else 'half disc'} "
              f"|lambda| <= {radius:.3g} (scaled pair) by {len(heap)} squares after {evaluations} "
              f"stacked-SVD evaluations, sigma_min(M(lambda)) >= sigma_min(M(c)) - |lambda - c| "
              f"with the SVD backward-error bound {SVD_ERROR_FACTOR:g}(n+p)n u ||M(c)||_F; "
              f"stopped by {stopped}")
    return CoveringBound(lower, lower_abs, target_ratio * est / norm_up if norm_up else 0.0,
                         stopped, evaluations, len(heap), time.perf_counter() - start,
                         tuple(c for _, c in cands),
                         best_value / norm_up if norm_up and math.isfinite(best_value)
                         else math.inf, method)
