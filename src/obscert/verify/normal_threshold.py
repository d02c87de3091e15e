r"""Rigorous threshold test ``sigma_min([A - c I; C]) >= s`` by a shifted complex Cholesky factorisation.

For a real pair ``(A, C)`` (``n`` states, ``p`` outputs) and a complex centre ``c = x + i y``
the normal matrix of ``M(c) = [A - c I; C]`` is

.. math:: N(c) = M(c)^H M(c) = G_0 - x S + |c|^2 I + i\, y K,\qquad
          G_0 = A^T A + C^T C,\quad S = A + A^T,\quad K = A - A^T,

so ``G_0``, ``S`` and ``K`` are formed once and each centre costs ``O(n^2)``.  Since
``sigma_min(M(c))^2 = lambda_min(N(c))`` (``n <= n + p``), ``sigma_min(M(c)) >= s`` follows
from ``N(c) - s^2 I > 0``, tested by a Cholesky factorisation of the complex Hermitian
``N = X + iY`` itself (LAPACK ``zpotrf``): ``X = G_0 - x S + |c|^2 I`` is symmetric and
``Y = y K`` antisymmetric, so the computed ``N`` is exactly Hermitian with a real diagonal.

**Evaluation error.**  With ``|fl(G_0) - G_0| <= E_0`` (:func:`~obscert.verify.floating.matmul_error`,
symmetrised), ``|fl(S) - S| <= u |fl(S)|``, ``|fl(K) - K| <= u |fl(K)|`` and one rounding per
operation of ``fl(x S)``, ``fl(G_0 - x S)``, ``fl(x^2 + y^2)``, the diagonal addition and
``fl(y K)`` (Higham, "Accuracy and Stability of Numerical Algorithms", 2nd ed., SIAM 2002,
eq. 2.5), the real part of the computed ``N`` errs entrywise by at most ``E_X`` and the
imaginary part by at most ``E_Y`` (each part is formed by real operations on real data), so
``|fl(N) - N| <= E_X + E_Y`` entrywise, a symmetric nonnegative bound whose largest row
sum, a bound of ``||fl(N) - N||_2``, is at most

.. math:: \epsilon(c) = r(E_0) + 4.001\,u\,|x|\,r(S) + 2.001\,u\,r(G_0) + 3.001\,u\,|c|^2
          + 2.001\,u\,|y|\,r(K) + 16 n \eta

(``r`` the largest row sum of the absolute values, ``eta`` the underflow unit), by Weyl's
inequality a bound of ``|lambda_min(fl(N)) - lambda_min(N)|``.

**Cholesky test.**  Let LAPACK's Cholesky of ``H = fl(fl(N) - sigma I)`` (dimension ``n``,
complex) complete with the factor ``G``.  Demmel's argument (J. Demmel, LAPACK Working Note
14, 1989; Higham 2002, Thm. 10.3 and Lemma 10.4; S. M. Rump, BIT 46 (2006) 433-452) carries
over to complex data once the inner products are bounded.  Higham 2002, section 3.6, shows
that a complex inner product evaluated as a sum of complex products satisfies the real
bounds with ``gamma_k`` replaced by ``gamma_(k+2)``.  To depend on no particular evaluation
order (BLAS kernels accumulate real and imaginary parts separately, with or without fused
multiply-add) the bound used here is more conservative: the real and the imaginary part of
``sum_k l_ik conj(l_jk)`` are each a real inner product of length ``2k``, so each errs by at
most ``gamma_(2k+3) sum_k |l_ik| |l_jk|`` (``|a c| + |b d| <= |l_ik| |l_jk|``; two extra
roundings for the division by the real pivot, possibly through its reciprocal, as in
:func:`obscert.verify.definiteness.certify_positive_definite`), and the modulus by ``sqrt 2``
times that.  The diagonal ``sum_k |l_jk|^2`` is a real sum of ``2j`` squares.  As in the
real case this gives ``G G^H = H + dH`` with ``|dH_ij| <= sqrt 2 g / (1 - g) sqrt(H_ii
H_jj)``, ``g = gamma_(2n+3)``, hence

.. math:: \lambda_{\min}(fl(N)) \ge \sigma - \mathrm{loss},\qquad
          \mathrm{loss} = \sqrt 2\,\tfrac{g}{1-g}\,\mathrm{trace}(H)
          + 4n(2n+3)\eta\,(1 + \max H_{ii}) + u \max H_{ii} + \eta .

(``||dH||_2 <= || |dH| ||_2``; the last two terms are the rounding of the shift.)  The
underflow term doubles the real one of dimension ``2n``.  ``H_ii <= fl(N)_ii`` because the
shift is positive, so ``loss`` is bounded before the factorisation, and the shift ``sigma
>= s^2 + epsilon(c) + loss`` makes a completed factorisation a proof of ``lambda_min(N(c))
>= s^2``.  Assumed: IEEE binary64 arithmetic with rounding to nearest for every real
operation the library performs (complex operations are composed of them), and a Cholesky
that computes each entry of the factor from the formula above (any order of summation);
no backward-error assumption on an eigen- or singular-value solver.  Against a real
Cholesky of the ``2n x 2n`` real symmetric embedding ``[[X, -Y], [Y, X]]`` (the same
eigenvalues, each twice) this takes half the flops, writes no embedding, and its ``loss``
is ``sqrt 2`` times smaller.

**Accuracy.**  ``loss`` is about ``sqrt 2 (2n + 3) u ||M(c)||_F^2``: the test can only
succeed when ``s`` is well above ``sqrt(3 n u) ||M(c)||_F``; below that the squaring loses
the information, and :func:`threshold_resolvable` says so (the caller then uses an SVD).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg.lapack as lapack
from numpy.typing import NDArray

from ..errors import ModelError
from .definiteness import _cholesky_factor
from .floating import ETA, U, matmul_error, symmetrised, up

__all__ = ["NormalForm", "normal_form", "normal_matrix_into", "threshold_margins",
           "threshold_resolvable", "threshold_test"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]

_SAFE = 1.0 + 1e-10
"""Relative margin over the few roundings of the scalar bounds themselves."""
_SQRT2_UP = 1.4142135623730951 * (1.0 + 2.0**-50)
"""An upper bound of ``sqrt 2`` (the modulus of a complex error from its two parts)."""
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


def normal_matrix_into(form: NormalForm, x: float, y: float, q: float, shift: float,
                       out: CArray, diag: Array) -> None:
    """Write the computed ``fl(fl(N(c)) - shift I)`` into ``out`` (complex, ``(n, n)``, C
    order); ``q = fl(x^2 + y^2)``, ``diag`` the view of the real part of ``out``'s diagonal.
    The real part is ``fl(fl(G - x S) + q)`` on the diagonal, then minus the shift; the
    imaginary part ``fl(y K)`` (zero on the diagonal)."""
    X = out.real
    np.multiply(form.S, -x, out=X)          # fl(-x S) = -fl(x S)
    np.add(form.G, X, out=X)                # fl(G - x S)
    diag += q
    diag -= shift
    np.multiply(form.K, y, out=out.imag)


def threshold_margins(form: NormalForm, c: NDArray[np.complex128]) -> tuple[Array, Array]:
    r"""``(epsilon(c), loss bound)`` for the centres ``c`` (module docstring).

    The diagonal of the computed ``X`` is ``fl(fl(G_ii - x S_ii) + q)``, the same operations
    as :func:`normal_matrix_into`; its sum and maximum are inflated by ``4 m u`` and ``4 u``
    so the bound holds whatever order the sum is taken in.
    """
    n = form.G.shape[0]
    m = 2 * n
    x, y = c.real, c.imag
    q = x * x + y * y
    d = (np.diag(form.G)[None, :] + (-x)[:, None] * np.diag(form.S)[None, :]) + q[:, None]
    dmax = np.max(np.abs(d), axis=1) * (1.0 + 4.0 * U)
    trace_up = np.sum(np.abs(d), axis=1) * (1.0 + 4.0 * m * U)
    loss = (_SQRT2_UP * _cholesky_factor(m) * trace_up + 2 * m * (m + 3) * ETA * (1.0 + dmax)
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
    n = form.G.shape[0]
    # written in C order (as G, S, K are) and passed as its transpose, which is
    # Fortran-ordered without a copy: LAPACK factors H^T = conj(H), exactly the conjugate of
    # the computed matrix, with the same eigenvalues and the same rounding analysis
    H = np.zeros((n, n), dtype=complex)
    diag = H.reshape(-1)[:: n + 1].real  # a view of the real parts of H's diagonal
    xs, ys, shifts = c.real.tolist(), c.imag.tolist(), shift.tolist()
    for k in np.flatnonzero(tried).tolist():
        x, y = xs[k], ys[k]
        normal_matrix_into(form, x, y, x * x + y * y, shifts[k], H, diag)
        if not (diag > 0).all():
            continue
        L, info = lapack.zpotrf(H.T, lower=1, clean=0, overwrite_a=1)
        out[k] = info == 0 and bool(np.all(np.isfinite(L)))
    return out
