r"""sigma_min of M(lambda) = [A - lambda I; C]: smallest triples, values along points, threshold tests.

**The smallest singular triple, by one QR and inverse subspace iteration.**

Used by the witness search (:mod:`obscert.distance.witness_bound`), which needs, at many
nearby points ``lambda``, the smallest singular value of ``M = M(lambda)`` (``m x n``,
``m >= n``) and its singular vectors for the gradient.  A full SVD with vectors costs about
seven times a QR factorisation ``M = Q R`` (LAPACK ``zgeqrf``, ``R`` only); the smallest
singular triple of ``R`` (the same singular values and right vectors as ``M``) follows from
inverse subspace iteration on ``R^H R``: with a block ``V`` of ``k`` orthonormal columns,

.. math:: W = \mathrm{orth}\big(R^{-1} R^{-H} V\big),\qquad R W = U_B \Sigma_B V_B^H,
          \qquad V \leftarrow W V_B

(two triangular solves and a ``n x k`` SVD per step: Rayleigh-Ritz, G. W. Stewart,
"Matrix Algorithms II: Eigensystems", SIAM 2001, ch. 4; Golub and Van Loan, "Matrix
Computations", 4th ed., 2013, section 8.2.4).  The error of the wanted vector shrinks by
about ``(sigma_min / sigma_(k+1))^2`` per step, so a warm start (the block of a nearby
point) converges in a few steps even when the two smallest singular values are close.

**What is returned.**  For the unit Ritz vector ``v`` the value is ``sigma = ||M v||``
evaluated on ``M`` itself and ``u = M v / sigma``.  By the Courant-Fischer theorem
``||M v|| >= sigma_min(M)`` for every unit ``v``: the value is never below the truth (up to
the rounding of one matrix-vector product and a norm), so a search that minimises it stays
an upper-bound search.  With ``M v = sigma u`` exact, the residual ``r = M^H u - sigma v``
bounds the error: some singular value lies within ``||r||`` of ``sigma``, and if the others
are at least ``delta`` away, ``sin angle(v, v_j) <= ||r|| / delta`` (the ``sin theta``
theorem of Davis and Kahan applied to ``[[0, M], [M^H, 0]]``; Stewart and Sun, "Matrix
Perturbation Theory", Academic Press 1990, ch. V).  The iteration stops once
``||r|| <= 10^-8 delta`` (``delta`` from the Ritz values; gradients then carry a relative
error of about ``10^-8``, values about ``10^-16``) or ``||r||`` is at rounding level
(``1000 u ||M||_F``).  When that does not happen within eight steps (clustered smallest
singular values), or a triangular factor is singular, the full SVD (``numpy.linalg.svd``)
decides, as before; the caller sees a smooth, accurate function either way.

Nothing here is a proof: the witness built at the best point is verified rigorously by
:func:`obscert.distance.witness_bound.witness_residual_upper`.

**The rigorous threshold test, by a shifted complex Cholesky factorisation.**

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

**Smallest singular values along a list of points, from the normal matrix.**

The witness search (:mod:`obscert.distance.witness_bound`) ranks the points of a grid on the
boundary of the unstable region by ``sigma(lambda) = sigma_min(M(lambda))``; it needs the
values only to pick starting points, not as a proof.  A values-only SVD of the ``(n + p) x
n`` complex matrix costs about ``(8/3) n^3`` complex operations per point.  The normal matrix

.. math:: N(\lambda) = M(\lambda)^H M(\lambda) = G_0 - x S + |\lambda|^2 I + i\,y K,
          \qquad \lambda = x + i y,

is formed in ``O(n^2)`` from the parts of :func:`~obscert.distance.singular.normal_form`,
and its Cholesky factorisation (LAPACK ``zpotrf``, ``n^3 / 3``) gives inverse iteration
``w <- N^{-1} w`` at ``O(n^2)`` a step (``zpotrs``; Golub and Van Loan, "Matrix
Computations", 4th ed., 2013, section 8.2.2).  Along a grid the smallest singular vectors
of neighbouring points are close, so each point starts from the previous point's vector and
settles in a few steps.

**What is returned.**  For the final unit vector ``v`` the value is ``||M(lambda) v||``,
evaluated on ``M`` itself: by Courant-Fischer it is never below ``sigma_min`` (up to the
rounding of one product and a norm), and it converges to it from above.  The error of the
computed ``N`` (about ``u ||M||^2``) only tilts ``v``; the value stays accurate unless the
two smallest singular values are both near ``sqrt(u) ||M||``.  The steps stop when the
value changes by at most ``1e-6`` relative (after at most 16 steps).  Where the
factorisation fails, the value is not finite, the steps do not settle, or the value is
small (below ``1e-6 ||M||_F``, where the ranking matters most and the normal matrix is least
accurate), ``nan`` is returned and the caller takes the SVD.

Nothing here is a proof: the witness at the best point is verified rigorously by
:func:`obscert.distance.witness_bound.witness_residual_upper`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import lapack

from ..errors import ModelError
from ..verify.definiteness import cholesky_error_factor
from ..verify.floating import ETA, U, matmul_error, symmetrised, up

__all__ = [
    "SmallestTriple", "smallest_triple", "BLOCK", "TRIPLE_MAX_STEPS", "RESIDUAL_RTOL", "NormalForm",
    "normal_form", "normal_matrix_into", "threshold_margins", "threshold_resolvable", "threshold_test",
    "smallest_values", "VALUE_RTOL", "VALUES_MAX_STEPS", "SMALL_RTOL",
]


CArray = NDArray[np.complex128]

BLOCK = 4
"""Columns of the iterated block (the wanted vector and three guards)."""
TRIPLE_MAX_STEPS = 8
"""Steps of inverse subspace iteration before the full SVD decides."""
RESIDUAL_RTOL = 1e-8
"""Stop when ``||r|| <= 1e-8`` times the gap to the next Ritz value."""
_ROUNDING = 1000.0 * 2.0**-53
"""Stop when ``||r|| <= 1000 u ||M||_F`` (the residual cannot get much smaller)."""


@dataclass(frozen=True, eq=False)
class SmallestTriple:
    """The smallest singular triple found by :func:`smallest_triple`.

    Attributes
    ----------
    sigma : float
        ``||M v||`` for the unit vector ``v`` (at least ``sigma_min(M)`` up to rounding);
        from the full SVD when ``fallback``.
    u : ndarray, shape (m,), complex
        ``M v / sigma`` (the SVD's left vector when ``fallback``).
    v : ndarray, shape (n,), complex
        Unit right singular vector.
    block : ndarray, shape (n, k), complex
        Orthonormal right vectors of the ``k`` smallest Ritz values, smallest last: the
        warm start of a nearby matrix.
    steps : int
        Steps of inverse subspace iteration taken.
    fallback : bool
        Whether the full SVD gave the triple.
    """

    sigma: float
    u: CArray
    v: CArray
    block: CArray
    steps: int
    fallback: bool


def _full(M: CArray, k: int, steps: int) -> SmallestTriple:
    U, s, Vh = np.linalg.svd(M, full_matrices=False)
    block = np.ascontiguousarray(Vh[-k:].conj().T)  # smallest last
    return SmallestTriple(float(s[-1]), U[:, -1], Vh[-1].conj(), block, steps, True)


def smallest_triple(M: CArray, start: CArray | None = None, *, block: int = BLOCK,
                    max_steps: int = TRIPLE_MAX_STEPS) -> SmallestTriple:
    """Smallest singular triple of ``M`` (module docstring).

    Parameters
    ----------
    M : ndarray, shape (m, n), complex
        ``m >= n >= 1``, finite.
    start : ndarray, shape (n, k), complex, optional
        Warm-start block (a previous result's ``block``); without it the full SVD is used
        (and gives the block for the next call).
    block : int
        Columns of the block when none is given; at most ``n - 1``, else the SVD is used.
    max_steps : int
        Steps before the full SVD decides.

    Raises
    ------
    ModelError
        If ``M`` is not a tall two-dimensional matrix or ``start`` has another number of rows.
    """
    M = np.asarray(M, dtype=complex)
    if M.ndim != 2 or M.shape[0] < M.shape[1] or M.shape[1] == 0:
        raise ModelError(f"matrix M must be m x n with m >= n >= 1, found shape {M.shape}")
    n = M.shape[1]
    k = min(block, n - 1) if start is None else start.shape[1]
    if start is None or k < 2 or n <= k:
        return _full(M, max(min(block, n), 1), 0)
    if start.ndim != 2 or start.shape[0] != n:
        raise ModelError(f"start block must have {n} rows, found shape {start.shape}")
    qr, _, _, info = lapack.zgeqrf(M)
    if info != 0:
        return _full(M, k, 0)
    R = np.asfortranarray(np.triu(qr[:n]))
    floor = _ROUNDING * float(np.linalg.norm(R))
    V = start
    for step in range(1, max_steps + 1):
        Y, info_h = lapack.ztrtrs(R, V, trans=2)  # R^-H V
        W, info = lapack.ztrtrs(R, Y)             # R^-1 R^-H V
        if info_h != 0 or info != 0 or not np.all(np.isfinite(W)):
            return _full(M, k, step)              # R exactly singular, or overflow
        W = np.linalg.qr(W)[0]
        ub, sb, vbh = np.linalg.svd(R @ W, full_matrices=False)
        V = W @ vbh.conj().T
        v, sig = V[:, -1], float(sb[-1])
        res = float(np.linalg.norm((ub[:, -1].conj() @ R).conj() - sig * v))  # R^H u - s v
        gap = float(sb[-2]) - sig
        if res <= max(RESIDUAL_RTOL * gap, floor):
            v = v / np.linalg.norm(v)
            Mv = M @ v
            sigma = float(np.linalg.norm(Mv))
            if not sigma > 0.0:
                return _full(M, k, step)
            return SmallestTriple(sigma, Mv / sigma, v, V, step, False)
    return _full(M, k, max_steps)


Array = NDArray[np.float64]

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
    loss = (_SQRT2_UP * cholesky_error_factor(m) * trace_up + 2 * m * (m + 3) * ETA * (1.0 + dmax)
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



VALUE_RTOL = 1e-6
"""Inverse iteration stops when the value changes by at most this, relative."""
VALUES_MAX_STEPS = 16
"""Steps per point before the point is left to the SVD."""
SMALL_RTOL = 1e-6
"""Values below this times ``||[A; C]||_F`` are left to the SVD."""


def smallest_values(form: NormalForm, stacked: CArray, lams: Sequence[complex]) -> Array:
    """Estimates of ``sigma_min(M(lambda_k))`` (module docstring), ``nan`` where not settled.

    Parameters
    ----------
    form : NormalForm
        :func:`~obscert.distance.singular.normal_form` of the pair ``(A, C)``.
    stacked : ndarray, shape (n + p, n), complex
        ``[A; C]``.
    lams : sequence of complex
        The points, in an order in which neighbours are close (a grid along a line or a
        circle): each starts from the previous point's vector.

    Returns
    -------
    ndarray of float, shape (len(lams),)
        Upper estimates of the smallest singular values (never below them up to rounding),
        or ``nan`` for the points to evaluate otherwise.
    """
    n = form.G.shape[0]
    out = np.full(len(lams), math.nan)
    if n == 0 or len(lams) == 0:
        return out
    small = SMALL_RTOL * float(np.linalg.norm(stacked))
    H = np.zeros((n, n), dtype=complex)
    diag = H.reshape(-1)[:: n + 1].real
    # LAPACK factors the Fortran view H^T = conj(N): its inverse iteration gives conj(v)
    w = np.full(n, 1.0 / math.sqrt(n), dtype=complex)
    for k, lam in enumerate(lams):
        lam = complex(lam)
        x, y = lam.real, lam.imag
        normal_matrix_into(form, x, y, x * x + y * y, 0.0, H, diag)
        factor, info = lapack.zpotrf(H.T, lower=1, clean=0, overwrite_a=1)
        if info != 0:
            continue
        value_k, w = _iterate(factor, stacked, lam, w)
        if value_k >= small:
            out[k] = value_k
    return out


def _iterate(factor: CArray, stacked: CArray, lam: complex, w: CArray) -> tuple[float, CArray]:
    """Inverse iteration with the factor of ``conj(N)`` from ``w``: ``(value, w)``, the value
    ``nan`` when the steps did not settle (``w`` is then the last finite iterate, still the
    better start for the next point)."""
    n = factor.shape[0]
    previous = math.inf
    for _ in range(VALUES_MAX_STEPS):
        z, info = lapack.zpotrs(factor, w, lower=1)
        norm = float(np.linalg.norm(z))
        if info != 0 or not (0.0 < norm < math.inf):
            return math.nan, w
        w = z / norm
        v = w.conj()
        Mv = stacked @ v
        Mv[:n] -= lam * v
        value = float(np.linalg.norm(Mv))
        if not math.isfinite(value):
            return math.nan, w
        if previous - value <= VALUE_RTOL * value:
            return value, w
        previous = value
    return math.nan, w
