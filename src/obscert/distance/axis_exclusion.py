r"""Axis exclusion: proof that the level-set Hamiltonian has no eigenvalue on the imaginary axis.

The level-set test of :mod:`obscert.distance.level_set` asks, for a line ``Re lambda = x``
and a level ``s > 0``, whether ``s`` is a singular value of
``M(x + i y) = [A - (x + i y) I; C]`` for some real ``y``.  With ``A_x = A - x I`` and a
singular triple ``M v = s u``, ``M^H u = s v``, ``u = [u_1; u_2]``, put ``w = s u_1``:
``A_x v - w = i y v`` and ``(A_x^T + i y) w = s^2 v - C^T C v``, that is

.. math:: i y \begin{bmatrix} v \\ w \end{bmatrix} = H(x, q)
          \begin{bmatrix} v \\ w \end{bmatrix},\qquad
          H(x, q) = \begin{bmatrix} A_x & -I \\ q I - C^T C & -A_x^T \end{bmatrix},
          \quad q = s^2,

and conversely an eigenvector ``[v; w]`` for an imaginary eigenvalue ``i y`` gives the
singular triple (``v != 0``, else ``w = 0`` too).  ``H`` is real and Hamiltonian (its
off-diagonal blocks are symmetric).  So ``s`` is a singular value of ``M(x + i y)`` for a
real ``y`` iff ``H(x, s^2)`` has the eigenvalue ``i y`` (the construction of R. Byers,
SIAM J. Sci. Stat. Comput. 9 (1988) 875-881, for the distance to instability, and of
M. Gu, SIAM J. Matrix Anal. Appl. 21 (2000) 989-1003, for the distance to
uncontrollability; the form without ``1/s`` is chosen so that a small level does not
blow up the matrix).

**Proof of exclusion.**  :func:`exclude_imaginary_axis` computes an eigendecomposition
``H V ~ V Lambda`` (LAPACK, unverified) and then proves, in rigorous floating point
(:mod:`obscert.verify.floating`), a bound of the residual of the *exact* matrix
``H_e`` of the data (the computed ``H`` differs by the rounding of ``A_ii - x``, of
``C^T C`` and of ``q I - C^T C``, all bounded entrywise):

.. math:: \|H_e V - V \Lambda\|_F \le \rho,\qquad
          \|V^{-1}\|_2 \le \frac{\|X\|_F}{1 - \|I - X V\|_F}

for the computed inverse ``X`` of ``V`` (``V`` is invertible when ``||I - X V|| < 1``).
Then ``V^{-1} H_e V = Lambda + F`` with ``||F||_2 <= ||V^{-1}||_2 rho = r``, and by the
Bauer-Fike theorem (F. L. Bauer and C. T. Fike, Numer. Math. 2 (1960) 137-141; Golub and
Van Loan, "Matrix Computations", 4th ed., 2013, Thm. 7.2.2) every eigenvalue of ``H_e``
lies in a disc of radius ``r`` about a computed eigenvalue ``mu_j``.  When every
``|Re mu_j| > r`` no disc meets the imaginary axis: ``H_e`` has no imaginary eigenvalue,
and ``s`` is a singular value of no ``M(x + i y)``.  The proof fails (it never errs) when
``V`` is too ill-conditioned, in particular when ``s`` is within rounding of
``min_y sigma_min(M(x + i y))``, where two eigenvalues meet on the axis; the caller then
lowers the level.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import ModelError
from ..verify.floating import ETA, U, add_up, entry_squares_upper, gamma, matmul_error, rounding_error, up

__all__ = [
    "BOUND_SLACK", "AXIS_NEAR_RTOL", "AxisExclusion", "GramEnclosure", "HamiltonianTemplate",
    "gram_enclosure", "hamiltonian", "hamiltonian_template", "exclude_imaginary_axis",
    "frobenius_upper", "frobenius_from_squares",
]


Array = NDArray[np.float64]

BOUND_SLACK = 1e-12
"""A rounded-up bound is enlarged by this relative amount more: room for the rounding of the
few operations that combine it (far above the unit roundoff, far below any decision)."""

AXIS_NEAR_RTOL = 1e-6
"""Where the axis is not excluded, the eigenvalues within ``1e-6`` (relative to the
spectrum's size) of it are reported as the level's crossings (floating-point positions
only: the level set is then not proven on that line)."""
CArray = NDArray[np.complex128]


@dataclass(frozen=True, eq=False)
class GramEnclosure:
    """``C^T C`` of exact data: the computed ``G`` and ``E >= |G - C^T C|`` entrywise."""

    G: Array
    E: Array


@dataclass(frozen=True, eq=False)
class AxisExclusion:
    """Outcome of :func:`exclude_imaginary_axis`.

    Attributes
    ----------
    ok : bool
        Proven: ``H(x, q)`` of the exact data has no eigenvalue on the imaginary axis.
    radius : float
        The proven Bauer-Fike radius ``r`` (``inf`` when ``V`` could not be bounded).
    near_axis : ndarray of float
        Imaginary parts of the computed eigenvalues whose disc meets the axis (or, when
        ``radius`` is infinite, of every computed eigenvalue within ``1e-6 ||H||`` of it):
        where the level is crossed, or may be.
    """

    ok: bool
    radius: float
    near_axis: Array


def frobenius_upper(*parts: Array) -> float:
    """Upper bound of the Frobenius norm of the real arrays ``parts`` taken together.

    The sum of ``k`` squares is a dot product: ``x^T x <= (fl(x^T x) + 2 k ETA) / (1 -
    gamma_k)`` (Higham 2002, eq. 3.5; :func:`~obscert.verify.floating.abs_matmul_upper`).
    """
    return frobenius_from_squares(*(entry_squares_upper(np.asarray(part, dtype=float))
                                    for part in parts))


def frobenius_from_squares(*squares: float) -> float:
    """:func:`frobenius_upper` from the parts' bounds ``entry_squares_upper(part)``.

    The parts' bounds are summed rounding up, in order, skipping empty parts (bound 0;
    a nonempty part has a positive bound), and the square root is rounded up: the same
    operations as :func:`frobenius_upper`, so a part's bound can serve several norms.  A
    part with a NaN entry (a product overflowed to ``inf - inf``) bounds nothing: the result
    is then ``inf``, never a finite number that a proof could use.
    """
    total = 0.0
    for sq in squares:
        if sq != 0.0:
            total = math.nextafter(total + sq, math.inf)
    if math.isnan(total):
        return math.inf
    return math.nextafter(math.sqrt(total), math.inf) if total > 0 else 0.0


def gram_enclosure(C: Array) -> GramEnclosure:
    """``fl(C^T C)`` and its rounding bound ``gamma_p |C|^T |C| + 2 p ETA``.

    ``G`` is used as computed (not symmetrised): the exclusion needs only
    ``||H_e - H||_F``, not a Hamiltonian ``H``."""
    C = np.asarray(C, dtype=float)
    absC = np.abs(C)
    G = C.T @ C
    E = matmul_error(absC.T, absC) if C.shape[0] else np.zeros_like(G)
    return GramEnclosure(G, E)


@dataclass(frozen=True, eq=False)
class HamiltonianTemplate:
    """The parts of ``fl(H(x, q))`` and of its error bound that do not depend on ``(x, q)``.

    ``H0`` is ``[[A, -I], [-G, -A^T]]`` whose diagonals of the three ``A``/``G`` blocks are
    overwritten by :meth:`at`; ``E0`` is the Gram enclosure's ``E`` whose diagonal is
    overwritten likewise.  One template serves every line of one pair: the same entries,
    the same operations as a matrix assembled from scratch.
    """

    H0: Array
    E0: Array
    diag_a: Array
    diag_g: Array
    diag_e: Array
    pos_a: NDArray[np.intp]
    pos_at: NDArray[np.intp]
    pos_g: NDArray[np.intp]
    pos_e: NDArray[np.intp]

    def at(self, x: float, q: float) -> tuple[Array, float]:
        """``fl(H(x, q))`` and an upper bound of ``||H_e - fl(H)||_F`` (:func:`hamiltonian`)."""
        d = self.diag_a - x
        g = q - self.diag_g
        H = self.H0.copy()
        flat = H.reshape(-1)
        flat[self.pos_a] = d
        flat[self.pos_at] = -d
        flat[self.pos_g] = g
        e_diag = rounding_error(d)
        e_low = self.E0.copy()
        e_low.reshape(-1)[self.pos_e] = add_up(self.diag_e, rounding_error(g))
        q_diag = entry_squares_upper(e_diag)
        bound = frobenius_from_squares(q_diag, q_diag, entry_squares_upper(e_low))
        return H, _up(bound * (1.0 + BOUND_SLACK))


def hamiltonian_template(A: Array, gram: GramEnclosure) -> HamiltonianTemplate:
    """The :class:`HamiltonianTemplate` of ``A`` and the Gram enclosure of ``C``."""
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    idx = np.arange(n)
    H0 = np.zeros((2 * n, 2 * n))      # [[A, -I], [-G, -A^T]], without np.block's checks
    H0[:n, :n] = A
    H0[idx, n + idx] = -1.0
    H0[n:, :n] = -gram.G
    H0[n:, n:] = -A.T
    m = 2 * n
    return HamiltonianTemplate(H0, np.array(gram.E, dtype=float, copy=True),
                               A[idx, idx].copy(), gram.G[idx, idx].copy(),
                               gram.E[idx, idx].copy(), idx * m + idx,
                               (n + idx) * m + n + idx, (n + idx) * m + idx, idx * n + idx)


def hamiltonian(A: Array, gram: GramEnclosure, x: float, q: float) -> tuple[Array, float]:
    """``fl(H(x, q))`` (module docstring) and an upper bound of ``||H_e - fl(H)||_F``.

    Rounded are the diagonal ``A_ii - x`` (twice: in ``A_x`` and in ``-A_x^T``), the
    Gram matrix and the diagonal ``q - G_ii``.  For many ``(x, q)`` of one pair,
    :func:`hamiltonian_template` builds the fixed parts once.
    """
    return hamiltonian_template(A, gram).at(x, q)


def exclude_imaginary_axis(H: Array, h_error: float) -> AxisExclusion:
    """Try to prove that the exact matrix ``H_e`` (``||H_e - H||_F <= h_error``) has no
    eigenvalue on the imaginary axis (module docstring).

    The rounding errors are bounded normwise: a computed product of real matrices errs by
    at most ``gamma_k |X||Y| + 2 k ETA`` entrywise (Higham 2002, eq. 3.13), whose Frobenius
    norm is at most ``gamma_k ||X||_F ||Y||_F + 2 k ETA sqrt(#entries)``; an elementwise
    operation with computed result ``z`` errs by at most ``u |z| + ETA``.  Complex products
    are four real ones.

    Parameters
    ----------
    H : ndarray, shape (m, m), real
        Finite.
    h_error : float
        Upper bound of ``||H_e - H||_F``.

    Raises
    ------
    ModelError
        If ``H`` is not a finite square matrix or ``h_error`` is negative or not finite.
    """
    H = np.asarray(H, dtype=float)
    if H.ndim != 2 or H.shape[0] != H.shape[1] or H.shape[0] == 0 or not np.isfinite(H).all():
        raise ModelError(f"matrix H must be finite, square and nonempty, found shape {H.shape}")
    if not (math.isfinite(h_error) and h_error >= 0):
        raise ModelError(f"h_error must be a finite nonnegative bound, found {h_error!r}")
    m = H.shape[0]
    try:
        mu, V = np.linalg.eig(H)
        X = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        return _failed(H, None)
    if not (np.isfinite(V).all() and np.isfinite(X).all()):
        return _failed(H, mu)
    Vr, Vi = np.ascontiguousarray(V.real), np.ascontiguousarray(V.imag)
    Xr, Xi = np.ascontiguousarray(X.real), np.ascontiguousarray(X.imag)
    g = gamma(m)
    # every ETA term: at most (4 m + 8) ETA per entry of an m x m pair (real, imaginary)
    under = float(up((4 * m + 8) * ETA * 2 * m))
    # each array's sum of squares is bounded once and serves every norm it enters
    # (frobenius_from_squares: the same operations as frobenius_upper of the arrays)
    sq = entry_squares_upper
    q_vr, q_vi, q_xr, q_xi = sq(Vr), sq(Vi), sq(Xr), sq(Xi)
    f_v = frobenius_from_squares(q_vr, q_vi)
    # residual H V - V Lambda
    HVr, HVi = H @ Vr, H @ Vi
    wr, wi = mu.real[None, :], mu.imag[None, :]
    t1, t2, t3, t4 = Vr * wr, Vi * wi, Vr * wi, Vi * wr
    VLr, VLi = t1 - t2, t3 + t4
    Rr, Ri = HVr - VLr, HVi - VLi
    f_r = frobenius_from_squares(sq(Rr), sq(Ri))
    e_prod = _up(g * _up(frobenius_from_squares(sq(H)) * f_v))
    e_elem = _up(U * _add_up(frobenius_from_squares(sq(t1), sq(t3)),
                             frobenius_from_squares(sq(t2), sq(t4)),
                             frobenius_from_squares(sq(VLr), sq(VLi)), f_r))
    rho = _add_up(f_r, e_prod, e_elem, under, _up(h_error * f_v))
    # ||V^-1||_2 <= ||X||_F / (1 - ||I - X V||_F)
    Tr = Xr @ Vr - Xi @ Vi
    Ti = Xr @ Vi + Xi @ Vr
    Nr = np.eye(m) - Tr
    q_ti, q_nr = sq(Ti), sq(Nr)
    f_x = frobenius_from_squares(q_xr, q_xi)
    e_t = _up(g * _up(_add_up(frobenius_from_squares(q_xr), frobenius_from_squares(q_xi))
                      * _add_up(frobenius_from_squares(q_vr), frobenius_from_squares(q_vi))))
    theta = _add_up(frobenius_from_squares(q_nr, q_ti), e_t,
                    _up(U * _add_up(frobenius_from_squares(sq(Tr), q_ti),
                                    frobenius_from_squares(q_nr))),
                    under)
    if not theta < 0.5:
        return _failed(H, mu)
    one_minus = math.nextafter(1.0 - theta, -math.inf)
    inv_norm = _up(f_x / one_minus)
    radius = _up(_up(inv_norm * rho) * (1.0 + BOUND_SLACK) + ETA)
    near = np.abs(mu.real) <= radius
    return AxisExclusion(bool(not np.any(near)), radius, np.asarray(mu.imag[near], dtype=float))


def _up(x: float) -> float:
    """The next float towards +inf of a Python float (:func:`~obscert.verify.floating.up`)."""
    return math.nextafter(x, math.inf)


def _add_up(*terms: float) -> float:
    """:func:`~obscert.verify.floating.add_up` of Python floats: the same additions, each
    rounded up."""
    acc = terms[0]
    for t in terms[1:]:
        acc = math.nextafter(acc + t, math.inf)
    return acc


def _failed(H: Array, computed: CArray | None) -> AxisExclusion:
    """No proof: the imaginary parts of the computed eigenvalues near the axis."""
    try:
        mu = np.asarray(np.linalg.eigvals(H) if computed is None else computed, dtype=complex)
    except np.linalg.LinAlgError:
        return AxisExclusion(False, math.inf, np.zeros(0))
    scale = float(np.max(np.abs(mu))) if mu.size else 0.0
    near = np.abs(mu.real) <= AXIS_NEAR_RTOL * max(scale, 1.0)
    return AxisExclusion(False, math.inf, np.asarray(mu.imag[near], dtype=float))
