"""Rigorous positive definiteness and spectral-norm bounds in binary64.

Positive definiteness (:func:`certify_positive_definite`) follows Rump, "Verification of
positive definiteness", BIT 46 (2006) 433-452: a floating-point Cholesky factorisation of
a shifted matrix whose shift provably exceeds the factorisation's backward error, in
power-of-two diagonally scaled coordinates (Demmel 1989).  The rounding-error enclosures
and directed steps it relies on are in :mod:`obscert.verify.floating`; the upper bound of
``||X||_2`` (:func:`obscert.verify.norms.norm2_upper`) is proven by the same test.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ModelError
from ..system import as_real_matrix
from .floating import (
    ETA,
    U,
    abs_matmul_upper,
    add_up,
    down,
    fraction_up,
    gamma,
    up,
)

__all__ = [
    "DefinitenessCheck",
    "certify_positive_definite",
]

Array = NDArray[np.float64]

_METHOD = "shifted Cholesky, power-of-2 diagonal scaling (Demmel 1989, Rump 2006)"


# --------------------------------------------------------------------------- definiteness
@dataclass(frozen=True, eq=False)
class DefinitenessCheck:
    """Outcome of :func:`certify_positive_definite`.

    Attributes
    ----------
    ok : bool
        True when positive definiteness is proven.
    lower_bound : float
        A proven lower bound on ``lambda_min`` (of every matrix in the error ball when an
        ``error`` was given) when ``ok``, else ``nan``.  It can be ``0.0`` when the bound
        underflows; ``ok`` still means ``lambda_min > 0``.
    scaled_lower_bound : float
        Proven lower bound on ``lambda_min(D^-1 M D^-1)`` for the power-of-2 diagonal
        ``D ~ diag(M)^(1/2)`` used (scale-free; compare with ``rounding_bound``), or ``nan``.
    rounding_bound : float
        Bound on the backward error of the Cholesky factorisation in the scaled
        coordinates (the amount the shift had to exceed).
    error_bound : float
        Upper bound of ``||D^-1 E D^-1||_2`` for the given entrywise ``error`` (0 without).
    method : str
    reason : str
        Empty when ``ok``; otherwise what failed, with the numbers.
    """

    ok: bool
    lower_bound: float
    scaled_lower_bound: float
    rounding_bound: float
    error_bound: float
    method: str
    reason: str

    def __bool__(self) -> bool:
        """Truth value is ``ok`` (so ``if check:`` cannot mistake a failed check for a pass)."""
        return self.ok


@functools.lru_cache(maxsize=256)
def cholesky_error_factor(n: int) -> float:
    """A float ``>= g / (1 - g)`` with ``g = gamma_(n+3)`` (see :func:`cholesky_lower_bound`)."""
    num, den = gamma(n + 3).as_integer_ratio()       # g = num / den exactly
    return fraction_up(num, den - num)


def cholesky_lower_bound(S: Array, s: float, *, finite: bool = False) -> float | None:
    """Proven lower bound on ``lambda_min(S)`` from a Cholesky of ``fl(S - s I)``, or None.

    With ``H = fl(S - s I)`` and computed factor ``G``: ``G' G = H + dH``,
    ``|dH_ij| <= g / (1 - g) sqrt(H_ii H_jj)``, ``g = gamma_(n+3)`` (Demmel's bound, Higham
    2002 Thm 10.3 and Lemma 10.4, with two extra roundings per entry to cover BLAS kernels
    that multiply by a computed reciprocal of the pivot), so ``lambda_min(H) >= -g / (1 - g)
    trace(H) - n (n + 3) ETA (1 + max H_ii)``; the diagonal shift itself errs by at most
    ``u max H_ii + ETA``.  Hence ``lambda_min(S) >= s - loss``.

    ``finite=True``: the caller has checked that ``S`` is finite, so only the shifted
    diagonal of ``H`` can be non-finite (the off-diagonal entries are those of ``S``).
    """
    n = S.shape[0]
    H = np.array(S, dtype=float, order="C")
    d = H.reshape(-1)[:: n + 1]          # a view of the diagonal of the C-ordered copy
    d -= s
    if not ((np.isfinite(d).all() if finite else np.isfinite(H).all()) and (d > 0).all()):
        return None
    try:
        G = np.linalg.cholesky(H)
    except np.linalg.LinAlgError:
        return None
    if not np.isfinite(G).all():
        return None
    factor = cholesky_error_factor(n)
    # the scalar steps of add_up and up, in Python floats
    nxt = math.nextafter
    trace_up = nxt(math.fsum(d.tolist()), math.inf)
    dmax = float(d.max())
    acc = nxt(factor * trace_up, math.inf)
    acc = nxt(acc + nxt(n * (n + 3) * ETA * nxt(1.0 + dmax, math.inf), math.inf), math.inf)
    acc = nxt(acc + nxt(U * dmax, math.inf), math.inf)
    return nxt(acc + ETA, math.inf)


def _best_lower_bound(S: Array, need: float) -> tuple[float, float] | None:
    """Largest proven ``lower`` on ``lambda_min(S)`` with ``lower > need`` found, and the loss.

    Tries shifts ever further below the floating-point estimate of ``lambda_min(S)`` (by
    16 times the rounding level, by ``2**-20`` and ``2**-10`` relative, half of it), then
    the smallest shift that could prove ``> need``; a failed attempt costs one Cholesky.
    """
    n = S.shape[0]
    if not np.isfinite(S).all():
        return None
    est = float(np.linalg.eigvalsh(S)[0])
    dmax = float(np.abs(S.diagonal()).max())
    beta = 2.0 * (n + 3) * U * (n * dmax + 1.0)
    s_min = float(up(need + 2.0 * beta))
    shifts = [est - 16.0 * beta, est - max(16.0 * beta, est * 2.0**-20),
              est - max(16.0 * beta, est / 1024.0), 0.5 * est, s_min]
    for s in sorted({x for x in shifts if x >= s_min}, reverse=True):
        loss = cholesky_lower_bound(S, s, finite=True)
        if loss is None:
            continue
        lower = float(down(s - loss))
        if lower > need:
            return lower, loss
    return None


def power_of_four_exponents(d: Array) -> NDArray[np.int64]:
    """Integers ``k_i`` with ``d_i / 4**k_i`` in ``[1/2, 2)``."""
    _, e = np.frexp(d)
    return np.asarray(e // 2, dtype=np.int64)


def row_sum_norm_upper(G: Array) -> float:
    """Upper bound of ``||G||_2`` for a nonnegative symmetric ``G`` (max row sum)."""
    if G.size == 0:
        return 0.0
    rows = abs_matmul_upper(G, np.ones((G.shape[1], 1)))
    return float(np.max(rows))


@functools.lru_cache(maxsize=256)
def _underflow_level(n: int) -> float:
    """The error level ``t`` of :func:`certify_validated` without an error matrix: the row-sum bound
    of the ``n x n`` matrix whose entries are all ``up(2 ETA)`` (the scaled zero error plus
    the underflow allowance), computed as for a given error matrix, once per ``n``."""
    G = add_up(np.zeros((n, n)), 2.0 * ETA)
    return row_sum_norm_upper(np.maximum(G, G.T))


def certify_validated(M: Array, E: Array | None, tight: bool = True) -> DefinitenessCheck:
    """:func:`certify_positive_definite` on validated data (``M`` exactly symmetric).

    ``tight=False`` skips the second, unscaled attempt that only sharpens the lower bound:
    for callers that need the yes/no answer alone.
    """
    n = M.shape[0]
    d = np.diag(M).copy()
    Ed = np.zeros(n) if E is None else np.diag(E)
    if E is not None and not np.isfinite(E).all():
        return DefinitenessCheck(False, math.nan, math.nan, math.nan, math.inf, _METHOD,
                                 "the evaluation error bound is not finite (overflow)")
    bad = np.flatnonzero(~(d > Ed))
    if bad.size:
        i = int(bad[0])
        what = "is not positive" if Ed[i] == 0 else f"does not exceed its error bound {Ed[i]:.3e}"
        return DefinitenessCheck(False, math.nan, math.nan, math.nan, math.nan, _METHOD,
                                 f"diagonal entry [{i}, {i}] = {d[i]:.6e} {what}")
    k = power_of_four_exponents(d)
    shift = -(k[:, None] + k[None, :])
    S = np.ldexp(M, shift)
    # 2 ETA covers underflow in scaling M and E; without E it is the only perturbation.
    if E is None:
        t = _underflow_level(n)
    else:
        G = add_up(np.ldexp(E, shift), 2.0 * ETA)
        t = row_sum_norm_upper(np.maximum(G, G.T))
    found = _best_lower_bound(S, t)
    if found is None:
        est = float(np.linalg.eigvalsh(S)[0]) if np.isfinite(S).all() else math.nan
        beta = 2.0 * (n + 3) * U * (n * 2.0 + 1.0)
        return DefinitenessCheck(
            False, math.nan, math.nan, beta, t, _METHOD,
            f"not certified: the smallest eigenvalue of the diagonally scaled matrix is about "
            f"{est:.3e}, which does not exceed the rounding bound {beta:.3e}"
            + (f" plus the evaluation error bound {t:.3e}" if E is not None else ""),
        )
    lower_s, loss = found
    scaled = float(down(lower_s - t))
    lower = float(down(np.ldexp(scaled, 2 * int(k.min()))))
    # A direct (unscaled) attempt can give a better absolute bound on well-scaled data.
    tM = 0.0 if E is None else row_sum_norm_upper(np.maximum(E, E.T))
    direct = _best_lower_bound(M, tM) if tight and np.isfinite(M).all() else None
    if direct is not None:
        lower = max(lower, float(down(direct[0] - tM)))
    return DefinitenessCheck(True, lower, scaled, loss, t, _METHOD, "")


def certify_positive_definite(M: ArrayLike, error: ArrayLike | None = None) -> DefinitenessCheck:
    r"""Prove in floating point that a symmetric matrix is positive definite.

    Parameters
    ----------
    M : array_like, shape (n, n)
        Exactly symmetric real matrix.
    error : array_like, shape (n, n), optional
        Entrywise bound ``E >= 0``: then every symmetric ``M + Delta`` with
        ``|Delta| <= E`` is proven positive definite (``M`` is a computed value of some
        exact matrix, ``E`` bounds its evaluation error).

    Returns
    -------
    DefinitenessCheck

    Notes
    -----
    The matrix is first scaled exactly, ``S = D^-1 M D^-1`` with ``D`` a diagonal of
    powers of two close to ``diag(M)^(1/2)`` (so ``S_ii`` lies in ``[1/2, 2)``); this
    makes the test invariant under diagonal scaling of the data.  Then for a shift
    ``s > 0`` the Cholesky factorisation of ``H = fl(S - s I)`` is attempted.  If it runs
    to completion with factor ``G``, Demmel's bound (J. Demmel, "On floating point errors
    in Cholesky", LAPACK Working Note 14, 1989; Higham 2002, Thm 10.3) gives
    ``G'G = H + dH`` with

    .. math:: |dH_{ij}| \le \frac{\gamma}{1 - \gamma}\sqrt{H_{ii} H_{jj}},\qquad
              \|dH\|_2 \le \frac{\gamma}{1-\gamma}\,\mathrm{trace}(H),
              \qquad \gamma = \gamma_{n+3},

    so ``lambda_min(S) >= s - gamma/(1-gamma) trace(H) - u max H_ii`` minus a negligible
    underflow term (``~ n**2 * 2**-1000``).  This is Rump's criterion (BIT 46, 2006),
    with ``gamma_(n+3)`` in place of ``gamma_(n+1)`` to allow for BLAS kernels that
    multiply by a computed reciprocal.  On scaled data the rounding bound is about
    ``n**2 u``: a matrix whose scaled smallest eigenvalue is below it is rejected even
    when it is positive definite.  With an ``error`` the shifted test must also exceed
    ``||D^-1 E D^-1||_2`` (bounded by its largest row sum), by Weyl's inequality.

    The shift is chosen just below a floating-point estimate of ``lambda_min(S)`` so that
    the lower bound is nearly tight; ``lower_bound = (scaled bound) * min D_ii**2``,
    improved by an unscaled attempt when that is better.  The factorisation is LAPACK's
    (``numpy.linalg.cholesky``), assumed to use standard (non-Strassen) arithmetic.

    Raises
    ------
    ModelError
        If ``M`` is not a finite square matrix, not exactly symmetric, or ``error`` has the
        wrong shape or a negative entry.
    """
    m = as_real_matrix("M", M)
    if m.shape[0] != m.shape[1]:
        raise ModelError(f"matrix M must be square, found shape {m.shape}")
    if not np.array_equal(m, m.T):
        i, j = (int(x) for x in np.argwhere(m != m.T)[0])
        raise ModelError(f"matrix M must be exactly symmetric: M[{i}, {j}] = {m[i, j]!r} "
                         f"!= M[{j}, {i}] = {m[j, i]!r}")
    e = None
    if error is not None:
        e = as_real_matrix("error", error, m.shape)
        if (e < 0).any():
            raise ModelError("matrix error must be entrywise nonnegative (an error bound)")
    return certify_validated(m, e)
