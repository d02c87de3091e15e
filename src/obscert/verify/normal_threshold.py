r"""Rigorous threshold test ``sigma_min([A - c I; C]) >= s`` by a shifted Cholesky factorisation.

For a real pair ``(A, C)`` (``n`` states, ``p`` outputs) and a complex centre ``c = x + i y``
the normal matrix of ``M(c) = [A - c I; C]`` is

.. math:: N(c) = M(c)^H M(c) = G_0 - x S + |c|^2 I + i\, y K,\qquad
          G_0 = A^T A + C^T C,\quad S = A + A^T,\quad K = A - A^T,

so ``G_0``, ``S`` and ``K`` are formed once and each centre costs ``O(n^2)``.  Since
``sigma_min(M(c))^2 = lambda_min(N(c))`` (``n <= n + p``), ``sigma_min(M(c)) >= s`` follows
from ``N(c) - s^2 I > 0``, tested on the real symmetric embedding

.. math:: B(c) = \begin{bmatrix} X & -Y \\ Y & X \end{bmatrix},\qquad N = X + iY,

whose eigenvalues are those of ``N`` (each twice); ``X`` is symmetric and ``Y = y K``
antisymmetric, so the computed ``B`` is exactly symmetric.

**Evaluation error.**  With ``|fl(G_0) - G_0| <= E_0`` (:func:`~obscert.verify.floating.matmul_error`,
symmetrised), ``|fl(S) - S| <= u |fl(S)|``, ``|fl(K) - K| <= u |fl(K)|`` and one rounding per
operation of ``fl(x S)``, ``fl(G_0 - x S)``, ``fl(x^2 + y^2)``, the diagonal addition and
``fl(y K)`` (Higham, "Accuracy and Stability of Numerical Algorithms", 2nd ed., SIAM 2002,
eq. 2.5), the computed ``B`` differs from the exact one by an entrywise ``E`` whose largest
row sum, a bound of ``||E||_2``, is at most

.. math:: \epsilon(c) = r(E_0) + 4.001\,u\,|x|\,r(S) + 2.001\,u\,r(G_0) + 3.001\,u\,|c|^2
          + 2.001\,u\,|y|\,r(K) + 16 n \eta

(``r`` the largest row sum of the absolute values, ``eta`` the underflow unit), by Weyl's
inequality a bound of ``|lambda_min(fl(B)) - lambda_min(B)|``.

**Cholesky test.**  If LAPACK's Cholesky of ``H = fl(fl(B) - sigma I)`` (dimension
``m = 2n``) completes, Demmel's bound gives ``lambda_min(fl(B)) >= sigma - loss`` with
``loss = g/(1-g) trace(H) + m (m+3) eta (1 + max H_ii) + u max H_ii + eta``, ``g =
gamma_(m+3)`` (J. Demmel, LAPACK Working Note 14, 1989; Higham 2002, Thm. 10.3; S. M. Rump,
BIT 46 (2006) 433-452; the same argument as :func:`obscert.verify.definiteness.certify_positive_definite`).
``H_ii <= fl(B)_ii`` because the shift is positive, so ``loss`` is bounded before the
factorisation, and the shift ``sigma >= s^2 + epsilon(c) + loss`` makes a completed
factorisation a proof of ``lambda_min(N(c)) >= s^2``.  This is rigorous under IEEE binary64
arithmetic alone (no backward-error assumption on an eigen- or singular-value solver).

**Accuracy.**  ``loss`` is about ``2 (2n + 3) u ||M(c)||_F^2``: the test can only succeed
when ``s`` is well above ``sqrt(4 n u) ||M(c)||_F``; below that the squaring loses the
information, and :func:`threshold_resolvable` says so (the caller then uses an SVD).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg.lapack as lapack
from numpy.typing import NDArray

from ..errors import ModelError
from .definiteness import _cholesky_factor
from .floating import ETA, U, matmul_error, symmetrised, up

__all__ = ["NormalForm", "normal_form", "threshold_margins", "threshold_resolvable",
           "threshold_test"]

Array = NDArray[np.float64]

_SAFE = 1.0 + 1e-10
"""Relative margin over the few roundings of the scalar bounds themselves."""
_RESOLVABLE = 1.0 / 16.0
"""The test is tried only when ``epsilon(c) + loss <= s^2 / 16``."""


@dataclass(frozen=True, eq=False)
class NormalForm:
    """The centre-independent parts of ``N(c)`` (module docstring), computed once.

    Attributes
    ----------
    G, S, K : ndarray, shape (n, n)
        Computed ``G_0`` (exactly symmetric), ``A + A^T``, ``A - A^T``.
    e0, g, s, k : float
        Largest row sums of ``E_0``, ``|G|``, ``|S|``, ``|K|`` (upper bounds).
    """

    G: Array
    S: Array
    K: Array
    e0: float
    g: float
    s: float
    k: float


def _row_sum(X: Array) -> float:
    """Upper bound of the largest row sum of a nonnegative ``X``."""
    if X.size == 0:
        return 0.0
    return float(up(float(np.max(np.sum(X, axis=1))) * (1.0 + 2.0 * X.shape[1] * U) * _SAFE))


def normal_form(A: Array, C: Array) -> NormalForm:
    """Form ``G_0 = A^T A + C^T C``, ``A + A^T`` and ``A - A^T`` with their error bounds.

    Raises
    ------
    ModelError
        If ``A`` is not square, ``C`` has another number of columns, or an entry is not finite.
    """
    A, C = np.asarray(A, dtype=float), np.asarray(C, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or C.ndim != 2 or C.shape[1] != A.shape[0]:
        raise ModelError(f"matrix A must be square and C must have as many columns, found A "
                         f"{A.shape} and C {C.shape}")
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(C))):
        raise ModelError("matrices A and C must be finite for the normal-matrix threshold test")
    M0 = np.vstack([A, C])
    absM = np.abs(M0)
    G, E0 = symmetrised(M0.T @ M0, matmul_error(absM.T, absM))
    S = A + A.T
    K = A - A.T
    e0 = _row_sum(np.maximum(E0, E0.T))
    return NormalForm(G, S, K, e0, _row_sum(np.abs(G)), _row_sum(np.abs(S)), _row_sum(np.abs(K)))


def _embed_into(form: NormalForm, x: float, y: float, q: float, out: Array) -> None:
    """Write the computed ``B(c)`` into ``out`` (shape ``(2n, 2n)``); ``q = fl(x^2 + y^2)``.

    Only the blocks the lower-triangular factorisation reads are written: the upper
    right block ``-Y`` is left as it was (zero from :func:`threshold_test`'s buffer).
    """
    n = form.G.shape[0]
    X = out[:n, :n]
    np.multiply(form.S, -x, out=X)          # fl(-x S) = -fl(x S)
    np.add(form.G, X, out=X)                # fl(G - x S)
    idx = np.arange(n)
    X[idx, idx] += q
    out[n:, n:] = X
    np.multiply(form.K, y, out=out[n:, :n])


def threshold_margins(form: NormalForm, c: NDArray[np.complex128]) -> tuple[Array, Array]:
    r"""``(epsilon(c), loss bound)`` for the centres ``c`` (module docstring).

    The diagonal of the computed ``X`` is ``fl(fl(G_ii - x S_ii) + q)``, the same operations
    as :func:`_embed_into`; its sum and maximum are inflated by ``4 m u`` and ``4 u`` so the
    bound holds whatever order the sum is taken in.
    """
    n = form.G.shape[0]
    m = 2 * n
    x, y = c.real, c.imag
    q = x * x + y * y
    d = (np.diag(form.G)[None, :] + (-x)[:, None] * np.diag(form.S)[None, :]) + q[:, None]
    dmax = np.max(np.abs(d), axis=1) * (1.0 + 4.0 * U)
    trace_up = 2.0 * np.sum(np.abs(d), axis=1) * (1.0 + 4.0 * m * U)
    loss = (_cholesky_factor(m) * trace_up + m * (m + 3) * ETA * (1.0 + dmax)
            + U * dmax + ETA)
    ax, ay = np.abs(x), np.abs(y)
    q_up = q * (1.0 + 4.0 * U) + 4.0 * ETA
    eps = (form.e0 + 4.001 * U * ax * form.s + 2.001 * U * form.g + 3.001 * U * q_up
           + 2.001 * U * ay * form.k + 16 * n * ETA)
    return up(eps * _SAFE), up(loss * _SAFE)


def threshold_resolvable(form: NormalForm, c: NDArray[np.complex128], levels: Array
                         ) -> NDArray[np.bool_]:
    """Centres at which the test can prove ``sigma_min >= level`` at all (see Accuracy):
    ``epsilon(c) + loss <= level^2 / 16``."""
    c = np.atleast_1d(np.asarray(c, dtype=complex))
    eps, loss = threshold_margins(form, c)
    s_sq = up(np.asarray(levels, dtype=float) ** 2)
    return np.asarray((eps + loss) <= _RESOLVABLE * s_sq)


def threshold_test(form: NormalForm, c: NDArray[np.complex128], levels: Array
                   ) -> NDArray[np.bool_]:
    """Prove ``sigma_min([A - c_k I; C]) >= levels[k]`` for each centre ``c_k``.

    Parameters
    ----------
    form : NormalForm
        From :func:`normal_form` of the pair.
    c : ndarray of complex, shape (k,)
        Centres (exact binary64 values).
    levels : ndarray of float, shape (k,)
        Nonnegative levels ``s_k``.

    Returns
    -------
    ndarray of bool
        ``True`` where the bound is proven; ``False`` decides nothing (the matrix may be
        positive definite beyond what the test resolves).  Centres where the test cannot
        resolve the level (:func:`threshold_resolvable`) are not factorised.

    Raises
    ------
    ModelError
        For mismatched shapes or a negative or non-finite level.
    """
    c = np.atleast_1d(np.asarray(c, dtype=complex))
    s = np.atleast_1d(np.asarray(levels, dtype=float))
    if c.ndim != 1 or s.shape != c.shape:
        raise ModelError(f"levels must have the shape of the centres {c.shape}, found {s.shape}")
    if not np.all(np.isfinite(s) & (s >= 0)):
        raise ModelError("levels must be finite and nonnegative")
    out = np.zeros(c.size, dtype=bool)
    if c.size == 0:
        return out
    eps, loss = threshold_margins(form, c)
    s_sq = up(s * s)
    shift = up((s_sq + eps + loss) * _SAFE)
    tried = ((eps + loss) <= _RESOLVABLE * s_sq) & np.isfinite(shift)
    m = 2 * form.G.shape[0]
    idx = np.arange(m)
    H = np.zeros((m, m), order="F")  # its upper right block stays zero (never read)
    for k in np.flatnonzero(tried):
        x, y = float(c[k].real), float(c[k].imag)
        _embed_into(form, x, y, x * x + y * y, H)
        H[idx, idx] -= shift[k]
        if not np.all(H[idx, idx] > 0):
            continue
        L, info = lapack.dpotrf(H, lower=1, clean=0, overwrite_a=1)
        out[k] = info == 0 and bool(np.all(np.isfinite(L)))
    return out
