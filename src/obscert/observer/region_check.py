"""Region certificates of observer gains: residual bounds and :func:`verify_region`.

With ``F = A - L C`` the Chilali-Gahinet inequality (IEEE TAC 41(3), 1996, Theorem 2.2,
observer form, see :mod:`obscert.lmi.regions`)

    R_j = -[L_j (x) P + M_j (x) (P F) + M_j' (x) (F' P)] > 0      for every region part j,

together with ``P > 0``, proves that every eigenvalue of ``F`` lies in the region.  Both
modes of :mod:`obscert.verify.lyapunov` are offered:

* ``"rigorous-float"``: ``R_j`` is evaluated in binary64 with an entrywise bound on its
  rounding error (model and primitives of :mod:`obscert.verify.floating`), and positive
  definiteness of every matrix in that error ball is proven by
  :func:`obscert.verify.certify_positive_definite`;
* ``"exact"``: ``R_j`` is formed in integer arithmetic from the binary64 data and decided
  by Sylvester's criterion.

The computed eigenvalues of ``F`` inside the region are a consistency check only: they are
not a proof, and a gross disagreement with a passed inequality is reported as a failure
(:data:`EIGENVALUE_CONSISTENCY_RTOL`).  Whole designs are checked in
:mod:`obscert.observer.design_check`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ModelError
from ..lmi.regions import Region, RegionPart
from ..verify import certify_positive_definite
from ..verify.exact_definiteness import is_positive_definite_exact
from ..verify.floating import (
    abs_matmul_upper,
    add_up,
    down,
    matmul_error,
    rounding_error,
    symmetrised,
    up,
)
from ..verify.inputs import Verification, certificate_data, verification_mode
from ..verify.norms import norm2_upper
from ..verify.residual import closed_loop, closed_loop_dyadic, dyadic_object_array

__all__ = [
    "RegionCheck",
    "region_residual",
    "region_residual_exact",
    "verify_region",
    "eigenvalue_depth",
    "EIGENVALUE_CONSISTENCY_RTOL",
]

Array = NDArray[np.float64]

#: A verified region design whose computed closed-loop eigenvalue lies outside the region
#: by more than this fraction of ``max(1, ||A - LC||_2)`` is reported as inconsistent.
#: ``sqrt(eps)`` allows for the eigenvalue sensitivity of non-normal matrices (a double
#: eigenvalue moves by ``O(sqrt(eps))``).
EIGENVALUE_CONSISTENCY_RTOL = 1.5e-8


@dataclass(frozen=True, eq=False)
class RegionCheck:
    """Outcome of :func:`verify_region`.

    Attributes
    ----------
    ok : bool
        ``P > 0`` and every ``R_j > 0`` proven (in ``mode``), and the computed eigenvalues
        consistent with it.
    mode : str
    p_lower_bound, residual_lower_bound : float
        Proven lower bounds on ``lambda_min(P)`` and ``min_j lambda_min(R_j)`` from the
        rigorous-float analysis; ``nan`` where it did not prove positivity.
    margin : float
        ``residual_lower_bound / ||P||_2`` (scale-free), ``nan`` when not proven.
    eigenvalue_depth : float
        Smallest :meth:`Region.depth` of the computed eigenvalues of ``A - L C``.
    reason : str
        Empty when ``ok``.
    """

    ok: bool
    mode: str
    p_lower_bound: float
    residual_lower_bound: float
    margin: float
    eigenvalue_depth: float
    reason: str

    def __bool__(self) -> bool:
        return self.ok


def _part_residual(part: RegionPart, P: Array, Q: Array, EQ: Array) -> tuple[Array, Array]:
    """``F = fl(R)``, ``E >= |F - R|`` for ``R = -(L (x) P + M (x) N + M' (x) N')``.

    ``Q = fl(P K)`` approximates ``N = P (A - L C)`` with ``|Q - N| <= EQ``.  Block
    ``(r, s)`` is ``-fl(fl(fl(l P) + fl(m_rs Q)) + fl(m_sr Q'))``: each product and sum
    adds one rounding (``u |result| + ETA``), and the error of ``Q`` enters scaled by
    ``|m_rs|`` and ``|m_sr|`` (rounded up).
    """
    n, k = P.shape[0], part.size
    F = np.zeros((k * n, k * n))
    E = np.zeros((k * n, k * n))
    for r in range(k):
        for s in range(k):
            l_, m1, m2 = float(part.L[r, s]), float(part.M[r, s]), float(part.M[s, r])
            T1, T2, T3 = l_ * P, m1 * Q, m2 * Q.T
            S1 = T1 + T2
            S = S1 + T3
            err = add_up(rounding_error(T1), up(abs(m1) * EQ), rounding_error(T2),
                         up(abs(m2) * EQ.T), rounding_error(T3), rounding_error(S1),
                         rounding_error(S))
            F[r * n:(r + 1) * n, s * n:(s + 1) * n] = -S
            E[r * n:(r + 1) * n, s * n:(s + 1) * n] = err
    return symmetrised(F, E)


def region_residual(A: ArrayLike, C: ArrayLike, P: ArrayLike, L: ArrayLike,
                    region: Region) -> list[tuple[Array, Array]]:
    """Per region part: ``(F_j, E_j)`` with ``F_j`` exactly symmetric and ``|F_j - R_j| <= E_j``.

    ``K = fl(A - L C)`` with error ``E_K`` (:func:`obscert.verify.residual.closed_loop`),
    ``Q = fl(P K)`` with ``|Q - P (A - L C)| <= gamma_n |P||K| + |P| E_K + 2 n ETA``.
    """
    a, c, p, l_ = certificate_data(A, C, P, L)
    K, EK = closed_loop(a, c, l_)
    absP = np.abs(p)
    Q = p @ K
    EQ = add_up(matmul_error(absP, np.abs(K)), abs_matmul_upper(absP, EK))
    return [_part_residual(part, p, Q, EQ) for part in region.parts]


def _align(
    x: NDArray[np.object_], ex: int, y: NDArray[np.object_], ey: int
) -> tuple[NDArray[np.object_], NDArray[np.object_], int]:
    """Bring ``x 2**-ex`` and ``y 2**-ey`` to the common exponent ``max(ex, ey)``."""
    e = max(ex, ey)
    return x * (1 << (e - ex)), y * (1 << (e - ey)), e


def region_residual_exact(A: ArrayLike, C: ArrayLike, P: ArrayLike, L: ArrayLike,
                          region: Region) -> list[NDArray[np.object_]]:
    """Per region part: an integer matrix ``Z_j`` with ``R_j = Z_j * 2**-e_j`` exactly."""
    a, c, p, l_ = certificate_data(A, C, P, L)
    n = a.shape[0]
    zk, ek = closed_loop_dyadic(a, c, l_)
    zp, ep = dyadic_object_array(p, "P")
    zn = zp.dot(zk)                              # N = P K, exponent ep + ek
    out = []
    for part in region.parts:
        zl, el = dyadic_object_array(part.L, "L_D")
        zm, em = dyadic_object_array(part.M, "M_D")
        k = part.size
        Z = np.empty((k * n, k * n), dtype=object)
        for r in range(k):
            for s in range(k):
                lp = int(zl[r, s]) * zp
                mn = int(zm[r, s]) * zn + int(zm[s, r]) * zn.T
                x, y, _ = _align(lp, el + ep, mn, em + ep + ek)
                Z[r * n:(r + 1) * n, s * n:(s + 1) * n] = -(x + y)
        out.append(Z)
    return out


def eigenvalue_depth(A: ArrayLike, C: ArrayLike, L: ArrayLike, region: Region) -> tuple[float, Array]:
    """Smallest region depth of the computed eigenvalues of ``A - L C``, and the eigenvalues."""
    F = np.asarray(A, dtype=float) - np.asarray(L, dtype=float) @ np.asarray(C, dtype=float)
    eigs = np.linalg.eigvals(F)
    return min(region.depth(complex(z)) for z in eigs), eigs


def verify_region(
    A: ArrayLike,
    C: ArrayLike,
    P: ArrayLike,
    L: ArrayLike,
    region: Region,
    *,
    mode: Verification | str = Verification.RIGOROUS_FLOAT,
) -> RegionCheck:
    """Verify that ``(P, L)`` places every eigenvalue of ``A - L C`` in ``region``.

    Parameters
    ----------
    A, C, P, L : array_like
        Original data, ``P`` symmetric (rounding-level asymmetry is symmetrised, see
        :data:`obscert.verify.SYMMETRY_RTOL`), ``L`` of shape ``(n, p)``.
    region : Region
    mode : {"rigorous-float", "exact"}
        In exact mode the float analysis still supplies the numeric bounds; the verdict
        is the exact one.

    Returns
    -------
    RegionCheck
    """
    mode = verification_mode(mode)
    if not isinstance(region, Region):
        raise ModelError(f"region must be a Region, found {type(region).__name__}")
    a, c, p, l_ = certificate_data(A, C, P, L)
    p_chk = certify_positive_definite(p)
    problems = [] if p_chk.ok else [f"P > 0 not proven: {p_chk.reason}"]
    lows = []
    for j, (F, E) in enumerate(region_residual(a, c, p, l_, region)):
        chk = certify_positive_definite(F, E)
        lows.append(chk.lower_bound if chk.ok else math.nan)
        if not chk.ok:
            problems.append(f"region part {j} ({region.parts[j].describe()}): "
                            f"residual > 0 not proven: {chk.reason}")
    float_ok = not problems
    ok = float_ok
    if mode == "exact":
        p_ok = is_positive_definite_exact(p, "P")
        r_ok = all(is_positive_definite_exact(Z, "R") for Z in region_residual_exact(a, c, p, l_, region))
        ok = p_ok and r_ok
        if ok:
            problems = []
        else:
            failed = " and ".join(x for x, good in (("P > 0", p_ok), ("R_j > 0", r_ok)) if not good)
            problems = [f"exact check: {failed} is false for the numbers given"]
            if float_ok:
                problems[0] += " (although the rigorous-float test passed: report this)"
    depth, _ = eigenvalue_depth(a, c, l_, region)
    if ok:
        scale = max(1.0, float(np.linalg.norm(a - l_ @ c, 2)))
        if not depth > -EIGENVALUE_CONSISTENCY_RTOL * scale:
            ok = False
            problems.append(f"inconsistent: the inequality holds but a computed eigenvalue lies "
                            f"outside the region (depth {depth:.3e}); report this")
    p_lb = p_chk.lower_bound if p_chk.ok else math.nan
    r_lb = min(lows) if lows and float_ok else math.nan
    margin = float(down(r_lb / norm2_upper(p))) if float_ok else math.nan
    return RegionCheck(ok, mode, p_lb, r_lb, margin, depth, "; ".join(problems))
