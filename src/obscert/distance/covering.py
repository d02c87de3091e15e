r"""The covering: a global lower bound of the distance by Lipschitz branch and bound over dyadic cells.

**The region and its dyadic cells.**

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

**The bound, by Lipschitz branch and bound.**

For the scaled pair ``(A, C)`` (:mod:`obscert.distance.pair`) the distance is

.. math:: d = \min_{\lambda\in\Omega}\sigma(\lambda),\qquad
          \sigma(\lambda) = \sigma_{\min}(M(\lambda)),\quad
          M(\lambda) = \begin{bmatrix} A - \lambda I \\ C \end{bmatrix}

(:mod:`obscert.distance.witness_bound`).  This module proves ``d >= lower`` for the whole region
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

**Region.**  The half disc (continuous time) or half annulus (discrete time) of
radius ``R = ||A||_2 + upper`` in ``Im lambda >= 0``, tiled by dyadic squares
(:mod:`obscert.distance.covering`).

**Search.**  Best first: a heap keyed by the cell's lower bound; the cells with the
smallest bounds are split into four in batches, the new centres evaluated together by
NumPy's stacked SVD (``numpy.linalg.svd`` on shape ``(k, n + p, n)``).  The proven lower
bound is the smallest key in the heap (the cells cover the region), capped at the region's
``upper_s``.  It stops when that reaches ``target_ratio`` times the best upper estimate, or
when its budget of evaluated centres is spent, or when cells reach the resolution of
binary64; the result says which.  No clock is read for a decision: the bound is a
function of the pair and the arguments alone, so a stored covering is re-run to the same
bits.  Every centre evaluated by the SVD that lies in ``Omega`` is an upper-bound
candidate: the best ones are returned so that a verified witness can be built there
(:func:`obscert.distance.witness_bound.witness_from_starts`).

**Threshold test.**  Most evaluated cells are leaves: a cell of half-width ``h`` is
settled at the threshold ``t`` once ``sigma(c) >= t + sqrt(2) h``, a yes/no question that
does not need the value.  For ``n >= 32`` states (below, the stacked SVD is as cheap) each
new cell is first given the rigorous test ``sigma(c) >= (1 + 2^-20) t + sqrt(2) h`` of
:mod:`obscert.distance.singular` (a shifted complex Cholesky factorisation of the
normal matrix ``M(c)^H M(c)``, about a tenth of a values-only SVD at ``n = 100``, and
rigorous under IEEE arithmetic alone); a cell that passes keeps that bound.  The SVD is
used where the value is needed: where the test cannot resolve the level (``t`` near
``sqrt(n u) ||M||``, where squaring loses the information), where the parent's value is
already below ``t`` (the child cannot pass), and on a failed cell fine enough (``sqrt(2) h``
at most the upper estimate) that its value is a competitive candidate; a coarser failed
cell keeps its parent's bound and is split.  The threshold is known from the start
(``target_ratio`` times the witness's upper bound), so the initial grid is tested too.  The
method string says how many cells of the final cover each argument proved.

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

from ..entry import announce_phase
from ..errors import ModelError
from ..verify.floating import U, add_up, up
from ..verify.norms import norm2_upper
from ..verify.shifted_values import shifted_smallest_values
from .pair import ScaledPair, check_bound_pair, check_search_budget
from .singular import normal_form, threshold_resolvable, threshold_test

__all__ = [
    "in_region", "initial_cells", "keep_cells", "SVD_ERROR_FACTOR", "CoveringBound",
    "covering_lower_bound", "svd_error_bound", "COVERING_FULL_STATES", "centres_within_budget",
]


Array = NDArray[np.float64]

BOUND_SLACK = 1e-12
"""A rounded-up bound is enlarged by this relative amount more: room for the rounding of the
few operations that combine it (far above the unit roundoff, far below any decision)."""

REGION_MARGIN = 1e-14
"""Discrete time: centres with ``|c| >= 1 + 1e-14`` count as inside ``Omega`` (the witness
built from one is re-checked exactly there)."""
BATCH_SMALL, BATCH_LARGE, BATCH_SPLIT_STATES = 256, 64, 50
"""Cells evaluated per batch: 256 up to 50 states, 64 beyond (memory of the stacked
factorisations); the budget counts cells, not batches."""

_MARGIN = 1e-12
"""Relative safety margin of the region test: a cell is kept when in doubt."""
_INITIAL = 8
"""Initial cells per side of the bounding box (16 across in discrete time)."""


def keep_cells(x: Array, y: Array, h: Array, discrete: bool, radius: float) -> NDArray[np.bool_]:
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


def in_region(c: NDArray[np.complex128], discrete: bool) -> NDArray[np.bool_]:
    """Centres safely inside ``Omega`` (the witness re-checks exactly)."""
    if discrete:
        return np.abs(c) >= 1.0 + REGION_MARGIN
    return c.real >= 0.0


def initial_cells(side: float, discrete: bool, radius: float) -> tuple[Array, Array, Array]:
    """Centres ``x``, ``y`` and half-widths ``h`` of the initial grid of the bounding box.

    The box is ``[0, side] x [0, side]`` (continuous time) or ``[-side, side] x [0, side]``
    (discrete time), ``side`` a power of two, cut into ``8`` cells per ``side``; only the
    cells that may meet the region (:func:`keep_cells`) are returned.
    """
    h0 = side / (2 * _INITIAL)
    xs = (np.arange(-_INITIAL if discrete else 0, _INITIAL) * 2 + 1) * h0
    ys = (np.arange(_INITIAL) * 2 + 1) * h0
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    x, y = X.ravel(), Y.ravel()
    h = np.full(x.size, h0)
    keep = keep_cells(x, y, h, discrete, radius)
    return x[keep], y[keep], h[keep]



SVD_ERROR_FACTOR = 8.0
"""``8`` in the backward-error constant ``8 (n + p) n u`` of the computed SVD (module
docstring)."""

_SQRT2_UP = float(up(math.sqrt(2.0)))
_RESOLUTION = 2.0**-40
"""Cells are not split below this fraction of the bounding box (binary64 resolution)."""
_REPORT_EVERY = 500
"""The covering announces its progress every 500 centres (or each tenth of a smaller budget)."""
_KEEP_CANDIDATES = 4
_LEVEL = 1.0 + 2.0**-20
"""A cell is tested at ``1 + 2**-20`` times the threshold (so its key provably reaches it)."""
_CHOLESKY, _SVD = 1, 0
_CHOLESKY_MIN_STATES = 32
"""The threshold test is used from this many states on (automatic choice)."""
_FINEST = 8
"""At the end the centres of the 8 finest cells split without an SVD are evaluated by it
(upper-bound candidates near the minimiser)."""
_SVD_SPAN = 1.0
"""A cell that fails the threshold test is evaluated by the SVD only when ``sqrt(2) h <= 1.0``
times the upper estimate: only then can its value be a competitive upper-bound candidate
(it is below the threshold plus ``sqrt(2) h``); a coarser one keeps its parent's key and
is split."""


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
        ``"target"``, ``"evaluations"`` or ``"resolution"``: what ended the search (never
        the clock: the same input gives the same cover on every machine).
    evaluations : int
        Singular-value evaluations (cell centres).
    cells : int
        Cells still active at the end (the final cover).
    seconds : float
        Wall time, for reporting only (no decision reads it).
    candidates : tuple of complex
        The best evaluated centres in ``Omega`` (scaled pair's ``lambda``), best first:
        starting points of a witness.
    best_value : float
        Smallest computed ``sigma_min`` at such a centre, relative (``inf`` if none).
    method : str
    threshold_tests : int
        Centres given the Cholesky threshold test.
    threshold_proven : int
        Centres whose cell that test settled (no SVD needed there).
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
    threshold_tests: int
    threshold_proven: int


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
    return up(up(svd + form) * (1.0 + BOUND_SLACK))



COVERING_FULL_STATES = 256
"""A budget of covering centres buys that many centres of a pair with up to 256 states;
a larger pair's centres count ``(n / 256)^3`` each (:func:`centres_within_budget`)."""


def centres_within_budget(budget: int, n: int) -> int:
    r"""The centres a covering of an ``n``-state pair may evaluate within ``budget``.

    Each centre costs a complex Cholesky factorisation (or an SVD) of an ``n x n`` matrix,
    ``O(n^3)`` flops, so a budget counted in centres of a pair with up to
    :data:`COVERING_FULL_STATES` states is converted to

    .. math:: \max\Bigl(1,\ \Bigl\lfloor \text{budget}\,
              \min\Bigl(1, \bigl(\tfrac{256}{n}\bigr)^3\Bigr)\Bigr\rfloor\Bigr)

    centres: the work, not the count, is bounded (at 1,000 states the default budget gives
    3,355 centres, which took 109 s on one core of the benchmark machine).  The conversion
    reads the sizes only, never the clock: the same pair gets the same budget on every
    machine.

    Parameters
    ----------
    budget : int
        Centres of a pair with up to 256 states (positive).
    n : int
        States of the pair (positive).

    Returns
    -------
    int
        At least 1.

    Raises
    ------
    ModelError
        For a budget or ``n`` that is not a positive integer.
    """
    for name, value in (("budget", budget), ("n", n)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise ModelError(f"{name} must be a positive integer, found {value!r}")
    if n <= COVERING_FULL_STATES:
        return int(budget)
    return max(1, (int(budget) * COVERING_FULL_STATES**3) // int(n) ** 3)


def covering_lower_bound(pair: ScaledPair, upper_abs: float, *, target_ratio: float = 0.9,
                         max_evaluations: int = 100_000, cholesky: bool | None = None) -> CoveringBound:
    """Proven global lower bound of the distance to non-detectability by covering.

    Parameters
    ----------
    pair : ScaledPair
        From :func:`obscert.distance.pair.scaled_pair`.
    upper_abs : float
        A proven upper bound of the distance of the *balanced* pair (a witness's
        ``upper_abs``); it bounds the search region and sets the target.
    target_ratio : float
        Stop when the proven lower bound reaches this fraction of the best upper estimate;
        in ``(0, 1)``.
    max_evaluations : int
        Budget of evaluated cell centres (positive): each is a stacked SVD or a Cholesky
        threshold test (or both).  The only budget: the search never reads the clock, so
        its result is a function of its arguments alone.
    cholesky : bool or None
        Settle cells by the Cholesky threshold test (:mod:`obscert.distance.singular`)
        before any SVD; ``False`` evaluates every centre by the SVD alone; ``None`` (default)
        uses the test from 32 states on.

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
    check_bound_pair(pair, upper_abs, "a covering bound")
    check_search_budget(target_ratio, max_evaluations)
    A, C, discrete = np.asarray(pair.A), np.asarray(pair.C), pair.discrete
    n, p = A.shape[0], C.shape[0]
    start = time.perf_counter()
    tau = pair.time_scale
    upper_s = float(up(upper_abs / tau))
    norm_up = float(pair.norm_upper)
    radius = float(up(up(norm2_upper(A) + upper_s) * (1.0 + BOUND_SLACK)))
    frob_up = float(up(math.sqrt(float(add_up(float(np.sum(A * A) + np.sum(C * C)), 0.0)))
                       * (1.0 + BOUND_SLACK)))
    diag_max = float(np.max(np.abs(np.diag(A))))
    side = 2.0 ** math.ceil(math.log2(max(radius, 2.0**-1000)))
    stacked = np.vstack([A, C]).astype(complex)
    batch = BATCH_SMALL if n <= BATCH_SPLIT_STATES else BATCH_LARGE

    def evaluate(c: NDArray[np.complex128]) -> Array:
        return shifted_smallest_values(stacked, c)

    def bounds(sig: Array, c: NDArray[np.complex128], h: Array) -> Array:
        err = svd_error_bound(n, p, frob_up, diag_max, c)
        return np.nextafter(np.nextafter(sig - err, -np.inf) - up(h * _SQRT2_UP), -np.inf)

    x, y, h = initial_cells(side, discrete, radius)
    parent = np.full(x.size, -np.inf)
    use_test = n >= _CHOLESKY_MIN_STATES if cholesky is None else bool(cholesky)
    form = normal_form(A, C) if use_test else None
    evaluations = tests = proven = svds = 0
    report_every = max(1, min(max_evaluations // 10, _REPORT_EVERY))  # progress lines only
    best_value = math.inf
    cands: list[tuple[float, complex]] = []
    # (key, seq, x, y, h, computed sigma_min at the centre or nan, what proved the key)
    heap: list[tuple[float, int, float, float, float, float, int]] = []
    seq = 0
    finest: list[tuple[float, complex]] = []  # the finest cells in ``skipped``

    def note(sig: Array, c: NDArray[np.complex128]) -> None:
        """Upper-bound candidates among SVD-evaluated centres."""
        nonlocal best_value, cands
        inside = in_region(c, discrete)
        if np.any(inside):
            si, ci = sig[inside], c[inside]
            order = np.argsort(si)[:_KEEP_CANDIDATES]
            cands = sorted(cands + [(float(si[k]), complex(ci[k])) for k in order],
                           key=lambda t: t[0])[:_KEEP_CANDIDATES]
            best_value = min(best_value, cands[0][0])

    def push(x: Array, y: Array, h: Array, parent: Array, psig: Array, ptag: Array,
             est: float) -> None:
        nonlocal evaluations, tests, proven, svds, seq, finest
        c = x + 1j * y
        evaluations += c.size
        keys, tags, sig = parent.copy(), ptag.copy(), np.full(c.size, math.nan)
        todo = np.ones(c.size, dtype=bool)
        skipped = np.zeros(c.size, dtype=bool)  # failed the test, split without an SVD
        threshold = target_ratio * est
        if form is not None and threshold > 0:
            levels = up(up(threshold * _LEVEL) + up(h * _SQRT2_UP))
            # a child can pass only if its parent's value reaches the threshold (Weyl);
            # below the test's resolution the SVD decides
            trial = ~(psig < threshold) & threshold_resolvable(form, c, levels)
            ok = np.zeros(c.size, dtype=bool)
            if np.any(trial):
                ok[trial] = threshold_test(form, c[trial], levels[trial])
                tests += int(np.count_nonzero(trial))
            own = np.nextafter(levels - up(h * _SQRT2_UP), -np.inf)
            better = ok & (own > keys)
            keys[better], tags[better] = own[better], _CHOLESKY
            proven += int(np.count_nonzero(ok))
            todo = ~trial | (~ok & (up(h * _SQRT2_UP) <= _SVD_SPAN * est))
            skipped = ~ok & ~todo
        if np.any(todo):
            ct = c[todo]
            st = evaluate(ct)
            svds += ct.size
            sig[todo] = st
            own = bounds(st, ct, h[todo])
            kt, tt = keys[todo], tags[todo]
            better = own > kt
            kt[better], tt[better] = own[better], _SVD
            keys[todo], tags[todo] = kt, tt
            note(st, ct)
        if np.any(skipped):
            finest = sorted(finest + [(float(hk), complex(ck)) for hk, ck
                                      in zip(h[skipped], c[skipped])],
                            key=lambda t: t[0])[:_FINEST]
        for k in range(c.size):
            heapq.heappush(heap, (float(keys[k]), seq, float(x[k]), float(y[k]), float(h[k]),
                                  float(sig[k]), int(tags[k])))
            seq += 1

    push(x, y, h, parent, np.full(x.size, math.nan), np.full(x.size, _SVD),
         upper_s if form is not None else 0.0)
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
        popped: list[tuple[float, int, float, float, float, float, int]] = []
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
        psig = np.tile(np.array([cell[5] for cell in popped]), 4)
        ptag = np.tile(np.array([cell[6] for cell in popped]), 4)
        keep = keep_cells(x, y, h, discrete, radius)
        if np.any(keep):
            done = evaluations
            push(x[keep], y[keep], h[keep], parent[keep], psig[keep], ptag[keep], est)
            if evaluations // report_every > done // report_every:
                announce_phase(f"covering: {min(evaluations, max_evaluations)} of "
                               f"{max_evaluations} centres evaluated ({svds} SVDs, {tests} "
                               f"threshold tests)")
    if finest:  # the finest failed cells lie where sigma is smallest: candidates
        cf = np.array([ck for _, ck in finest])
        note(evaluate(cf), cf)
        svds += cf.size
    # outside the covered disc sigma_min(M(lambda)) >= |lambda| - ||A||_2 > upper_s, so the
    # global bound is at most upper_s whatever upper_abs was passed (a no-op when upper_abs
    # bounds the distance, as then a covered cell holds the minimiser)
    lower_s = max(0.0, min(heap[0][0], upper_s)) if heap else 0.0
    lower = float(np.nextafter(lower_s / norm_up, -np.inf)) if norm_up > 0 and lower_s > 0 else 0.0
    lower_abs = float(np.nextafter(lower_s * tau, -np.inf)) if lower_s > 0 else 0.0
    est = min(upper_s, best_value)
    by_test = sum(1 for cell in heap if cell[6] == _CHOLESKY)
    method = (f"Lipschitz covering of the {'half annulus' if discrete else 'half disc'} "
              f"|lambda| <= {radius:.3g} (scaled pair) by {len(heap)} squares, "
              f"sigma_min(M(lambda)) >= sigma_min(M(c)) - |lambda - c|, after {svds} "
              f"stacked-SVD evaluations and {tests} Cholesky threshold tests: "
              f"{by_test} squares proven by the threshold test lambda_min(M(c)^H M(c) - s^2 I) "
              f"> 0 (shifted complex Cholesky with its rounding bound), "
              f"{len(heap) - by_test} by the SVD with the backward-error bound "
              f"{SVD_ERROR_FACTOR:g}(n+p)n u ||M(c)||_F; stopped by {stopped}")
    return CoveringBound(lower, lower_abs, target_ratio * est / norm_up if norm_up else 0.0,
                         stopped, evaluations, len(heap), time.perf_counter() - start,
                         tuple(c for _, c in cands),
                         best_value / norm_up if norm_up and math.isfinite(best_value)
                         else math.inf, method, tests, proven)
