r"""Rigorous bounds of vector and spectral norms in binary64.

* :func:`vector_norm_upper`, :func:`vector_norm_lower`: the 2-norm of an array from its
  exact sum of squares (Python integers), rounded outwards once.
* :func:`norm2_upper`: an upper bound of ``||X||_2`` within about ``2**-30`` of the true
  value.  With ``G = X'X`` (the smaller Gram matrix) and ``c`` slightly above the computed
  ``lambda_max(G)``, ``||X||_2 <= sqrt(c)`` follows from ``c I - G >= 0``, proven by a
  shifted Cholesky factorisation (Rump, "Verification of positive definiteness", BIT 46
  (2006) 433-452): with ``H = fl(c I - fl(G))``,

  .. math:: \|H - (cI - G)\|_2 \le e = \gamma_m \|X\|_F^2 + 2 m n \eta + u \max_i |H_{ii}|

  (``|fl(G) - G| <= gamma_m |X|'|X|`` entrywise, Higham, "Accuracy and Stability of
  Numerical Algorithms", 2nd ed., SIAM 2002, sec. 3.5, and ``|| |X|'|X| ||_2 <=
  ||X||_F^2``), and a Cholesky of ``H - s I`` that succeeds proves ``lambda_min(H) >= s -
  loss`` (:func:`obscert.verify.definiteness.cholesky_lower_bound`); ``s - loss > e`` then proves
  ``c I - G > 0``.  This scalar error bound needs about ``n (m + n) u < 2**-31`` (``n`` up to
  about a thousand); otherwise the entrywise error of ``fl(G)`` and a diagonally scaled
  test are used, and ``sqrt(||X||_1 ||X||_inf)`` is the bound when neither proves ``c``.
* :func:`norm2_lower`: ``||X w|| / ||w||`` for the computed top right singular vector.

Every rounding is towards the safe side (:mod:`obscert.verify.floating`); only IEEE
binary64 with rounding to nearest is assumed.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .definiteness import certify_validated, cholesky_lower_bound, power_of_four_exponents, row_sum_norm_upper
from .floating import (
    ETA,
    U,
    abs_matmul_upper,
    add_up,
    down,
    fraction_up,
    gamma,
    matmul_error,
    recip_one_minus_gamma_up,
    rounding_error,
    symmetrised,
    up,
)
from .rational import common_denominator

__all__ = ["norm2_upper", "norm2_lower", "vector_norm_upper", "vector_norm_lower", "spectral_norm"]

Array = NDArray[np.float64]

_SLACK = 2.0**-29
"""Relative amount by which the proven ``c`` exceeds the computed ``lambda_max(X'X)``."""


def _exact_sum_squares(x: Array) -> tuple[int, int]:
    """``(num, den)`` with ``sum(x_i**2) = num / den`` exactly (``den`` a power of two).

    Each nonzero entry is ``m 2**k`` with the integer ``m = frac 2**53`` of
    ``numpy.frexp`` (exact), so ``sum x_i**2 = 2**(2 k0) sum m_i**2 2**(2 (k_i - k0))``
    with ``k0 = min k_i``, summed in Python integers.
    """
    v = np.ravel(np.asarray(x, dtype=float))
    if not np.isfinite(v).all():
        z, den = common_denominator(v[None, :], "x")     # names the bad entry
        return sum(w * w for w in z[0]), den * den
    frac, ex = np.frexp(v)
    nz = frac != 0
    if not nz.any():
        return 0, 1
    mant = np.ldexp(frac[nz], 53).astype(np.int64).tolist()
    k = (ex[nz].astype(np.int64) - 53).tolist()
    k0 = min(k)
    num = sum((m * m) << (2 * (e - k0)) for m, e in zip(mant, k, strict=True))
    if k0 >= 0:
        return num << (2 * k0), 1
    return num, 1 << (-2 * k0)


def _sum_squares(x: ArrayLike) -> tuple[int, int]:
    a = np.asarray(x)
    if a.dtype.kind != "c":
        return _exact_sum_squares(a)
    pr, dr = _exact_sum_squares(np.real(a))
    pi, di = _exact_sum_squares(np.imag(a))
    return pr * di + pi * dr, dr * di


def vector_norm_upper(x: ArrayLike) -> float:
    """Upper bound of the 2-norm of a real (or complex) array, via an exact sum of squares."""
    num, den = _sum_squares(x)
    return float(up(math.sqrt(fraction_up(num, den))))


def vector_norm_lower(x: ArrayLike) -> float:
    """Lower bound of the 2-norm of a real (or complex) array, via an exact sum of squares."""
    num, den = _sum_squares(x)
    if num == 0:
        return 0.0
    return max(0.0, float(down(math.sqrt(max(0.0, float(down(num / den)))))))


def _crude_upper(absa: Array) -> float:
    """``sqrt(||X||_1 ||X||_inf)`` rounded up (always valid), from ``|X|``."""
    m, n = absa.shape
    # a computed sum of k nonnegative terms is at least (1 - gamma_k) times the exact one
    # (Higham 2002, eq. 4.4; additions do not underflow)
    col = float(up(float(absa.sum(axis=0).max()) * recip_one_minus_gamma_up(m)))
    row = float(up(float(absa.sum(axis=1).max()) * recip_one_minus_gamma_up(n)))
    return float(up(math.sqrt(float(up(col * row)))))


def _gram_upper(a: Array) -> float | None:
    """``sqrt(c)`` proven by the scalar error bound of the module docstring, or None."""
    m, n = a.shape
    with np.errstate(over="ignore", invalid="ignore"):
        G = a.T @ a
    if not np.isfinite(G).all():
        return None
    # exactly symmetric (SYRK gives that already; otherwise copy the upper triangle down)
    Gs = G if np.array_equal(G, G.T) else np.triu(G) + np.triu(G, 1).T
    top = float(np.linalg.eigvalsh(Gs)[-1])
    if not (math.isfinite(top) and top > 0.0):
        return None
    c = float(up(top * (1.0 + _SLACK) + ETA))
    H = -Gs
    hd = c - Gs.diagonal()
    np.fill_diagonal(H, hd)
    flat = a.reshape(1, -1)
    fro2 = float(abs_matmul_upper(flat, flat.T)[0, 0]) if a.size else 0.0
    e = float(add_up(up(gamma(m) * fro2), 2.0 * m * n * ETA,
                     up(U * float(np.abs(hd).max()))))
    s = 0.5 * (c - top)
    if not s > e:
        return None
    loss = cholesky_lower_bound(H, s, finite=True)
    if loss is None or not float(down(s - loss)) > e:
        return None
    return float(up(math.sqrt(c)))


def norm2_upper(X: ArrayLike) -> float:
    """Rigorous upper bound of the spectral norm ``||X||_2`` (module docstring).

    The smaller of ``sqrt(||X||_1 ||X||_inf)`` (exact up to rounding for diagonal and
    one-row matrices) and ``sqrt(c)``, ``c`` about ``2**-29`` above the computed
    ``sigma_max**2``, with ``c I - X'X > 0`` proven by the scalar error bound, else by the
    entrywise one.  Never below the true norm; ``0.0`` for a zero matrix.
    """
    a = np.asarray(X, dtype=float)
    if a.size == 0 or not a.any():
        return 0.0
    if a.shape[0] < a.shape[1]:
        a = a.T                                      # ||X|| = ||X'||: the smaller Gram matrix
    absa = np.abs(a)
    crude = _crude_upper(absa)
    if not math.isfinite(crude):
        return crude
    fast = _gram_upper(a)
    return min(crude, fast if fast is not None else _entrywise_upper(a, absa))


def _entrywise_upper(a: Array, absa: Array) -> float:
    """``sqrt(c)`` proven with the entrywise error of ``fl(X'X)`` and the scaled test
    (:func:`obscert.verify.definiteness.certify_validated`), or ``inf``."""
    sigma = float(np.linalg.norm(a, 2))
    c = float(up((sigma * (1.0 + 2.0**-30)) ** 2 + ETA))
    G = a.T @ a
    E = matmul_error(absa.T, absa)
    Gs, Es = symmetrised(G, E)
    n = Gs.shape[0]
    H = -Gs
    H[np.arange(n), np.arange(n)] = c - np.diag(Gs)
    Eh = add_up(Es, np.diag(rounding_error(np.diag(H))))
    if _proven_at_smallest_shift(H, Eh) or certify_validated(H, Eh, tight=False).ok:
        return float(up(math.sqrt(c)))
    return math.inf


def _proven_at_smallest_shift(M: Array, E: Array) -> bool:
    """Whether :func:`certify_validated` ``(M, E)`` succeeds at its smallest admissible shift.

    The same diagonal scaling, error bound ``t`` and shift ``s_min`` as
    :func:`_best_lower_bound`, which tries ``s_min`` after its larger shifts: a success
    here is a success of :func:`certify_validated` (the yes/no answer only, without the
    eigenvalue estimate that chooses the larger shifts).  ``False`` decides nothing.
    """
    n = M.shape[0]
    d = np.diag(M)
    if not (np.isfinite(E).all() and (d > np.diag(E)).all() and np.isfinite(M).all()):
        return False
    k = power_of_four_exponents(d)
    shift = -(k[:, None] + k[None, :])
    S = np.ldexp(M, shift)
    G = add_up(np.ldexp(E, shift), 2.0 * ETA)
    t = row_sum_norm_upper(np.maximum(G, G.T))
    if not np.isfinite(S).all():
        return False
    dmax = float(np.max(np.abs(np.diag(S))))
    beta = 2.0 * (n + 3) * U * (n * dmax + 1.0)
    s_min = float(up(t + 2.0 * beta))
    loss = cholesky_lower_bound(S, s_min, finite=True)
    return loss is not None and float(down(s_min - loss)) > t


def spectral_norm(X: ArrayLike) -> float:
    """Computed ``||X||_2`` (not a bound): the largest singular value from LAPACK's SVD.

    The value of ``numpy.linalg.norm(X, 2)`` (the same ``compute_uv=False`` SVD; its
    singular values are in descending order, so the first is the maximum) without that
    function's generic axis handling; ``0.0`` for an empty matrix.
    """
    a = np.asarray(X)
    if a.size == 0:
        return 0.0
    if a.dtype.kind not in "fc":
        a = a.astype(float)
    return float(np.linalg.svd(a, compute_uv=False)[0])


def norm2_lower(X: ArrayLike) -> float:
    """Rigorous lower bound of ``||X||_2``: ``||X w|| / ||w||`` for the computed top right
    singular vector ``w``, with the rounding error of ``X w`` subtracted."""
    a = np.asarray(X, dtype=float)
    if a.size == 0 or not a.any():
        return 0.0
    w = np.linalg.svd(a)[2][0]
    y = a @ w
    err = matmul_error(np.abs(a), np.abs(w)[:, None])[:, 0]
    num = float(down(vector_norm_lower(y) - vector_norm_upper(err)))
    if num <= 0.0:
        return 0.0
    return float(down(num / vector_norm_upper(w)))

