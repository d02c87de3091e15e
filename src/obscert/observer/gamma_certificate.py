r"""A proven H-infinity level of an observer's error system: bounded-real certificate.

The error system of a gain ``L`` is ``e' = F e + B d``, ``z = E e`` with ``F = A - L C``,
``B = B_w - L D_w`` (:func:`obscert.filters.h2_norm.error_system`; discrete time
``e[k+1] = ...`` alike).  A level ``gamma`` bounds its norm, ``||E (sI - F)^{-1} B||_inf <
gamma`` with ``F`` stable, when some ``P > 0`` satisfies the bounded-real inequality
(Zhou, Doyle and Glover, "Robust and Optimal Control", 1996, the bounded-real lemma and its
discrete-time form; Boyd, El Ghaoui, Feron and Balakrishnan, SIAM 1994, sec. 2.7.3)

.. math::
    \text{continuous:}\quad R = -\big(F'P + P F + E'E + \gamma^{-2} P B B' P\big) > 0,

    \text{discrete:}\quad R = -\begin{bmatrix} F'P F - P + E'E & F'P B \\
                                           B'P F & B'P B - \gamma^2 I\end{bmatrix} > 0.

Either also proves ``F'P + P F < 0`` (resp. ``F'P F - P < 0``), so ``P`` is a stability
certificate of ``F`` as well.  :func:`verify_gamma_certificate` evaluates ``R`` from the
original data in binary64 with an entrywise bound of its rounding error (the model of
:mod:`obscert.verify.floating`) and proves every matrix in that error ball positive definite
(:func:`obscert.verify.certify_positive_definite`): a proof for the numbers given, without
any solver.

:func:`gamma_certificate` finds the level.  The norm ``h`` is computed by the level-set
method (:func:`obscert.filters.hinf.hinf_norm`) and a certificate is sought at
``gamma = h (1 + s)`` for the steps :data:`LEVEL_STEPS`, smallest first: the stabilising
solution of the Riccati equation of the inequality with ``E'E`` raised by ``mu I``
(after ``gamma P_LMI`` when the LMI's matrix ``P_LMI`` of a level below ``gamma`` is given)
(``mu = s ||E_b||^2 / 4``, which leaves that slack in ``R``), on a power-of-two balancing of
the error system, refined by Newton's method and mapped back exactly.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from ..distance.hinf_riccati import stable_basis
from ..filters.h2_norm import error_system_data
from ..filters.hinf import hinf_norm
from ..system import as_real_matrix
from ..verify import certify_positive_definite
from ..verify.floating import abs_matmul_upper, add_up, down, matmul_error, rounding_error, symmetrised, up
from ..verify.residual import closed_loop

__all__ = ["GammaCertificate", "LEVEL_STEPS", "gamma_residual", "verify_gamma_certificate",
           "gamma_certificate"]

Array = NDArray[np.float64]

LEVEL_STEPS = (2.0**-20, 2.0**-14, 2.0**-10, 2.0**-7, 2.0**-4, 2.0**-2, 1.0)
"""Relative steps ``s`` above the computed norm at which a certificate is sought."""
NEWTON_STEPS = 4


@dataclass(frozen=True, eq=False)
class GammaCertificate:
    """A proven level of the error system's H-infinity norm (:func:`gamma_certificate`).

    Attributes
    ----------
    gamma : float or None
        The proven level (``None``: none proven).
    P : ndarray or None
        Its certificate matrix (original coordinates).
    norm : float
        The computed norm ``h`` (level-set method; ``inf`` when ``F`` is not stable).
    reason : str
        Empty when a level was proven, else why not.
    """

    gamma: float | None
    P: Array | None
    norm: float
    reason: str


def _data(A: ArrayLike, C: ArrayLike, L: ArrayLike, B_w: ArrayLike, D_w: ArrayLike,
          E: ArrayLike) -> tuple[Array, Array, Array, Array, Array]:
    """``K = fl(A - L C)``, ``E_K``, ``B = fl(B_w - L D_w)``, ``E_B`` and ``E`` (validated)."""
    a, c, l_, bw, dw, e = error_system_data(A, C, L, B_w, D_w, E)
    K, EK = closed_loop(a, c, l_)
    B, EB = closed_loop(bw, dw, l_)  # B_w - L D_w, bounded the same way as A - L C
    return K, EK, B, EB, e


def _product(X: Array, EX: Array, Y: Array, EY: Array) -> tuple[Array, Array]:
    """``fl(X Y)`` and a bound of its distance to ``X~ Y~`` for ``|X~ - X| <= EX``,
    ``|Y~ - Y| <= EY``: ``gamma_k |X||Y| + |X| EY + EX (|Y| + EY)``."""
    Z = X @ Y
    aX, aY = np.abs(X), np.abs(Y)
    parts = [matmul_error(aX, aY)]
    if np.any(EY):
        parts.append(abs_matmul_upper(aX, EY))
    if np.any(EX):
        parts.append(abs_matmul_upper(EX, add_up(aY, EY)))
    return Z, add_up(*parts)


def _sum(X: Array, EX: Array, Y: Array, EY: Array, sign: float = 1.0) -> tuple[Array, Array]:
    Z = X + sign * Y
    return Z, add_up(EX, EY, rounding_error(Z))


def gamma_residual(A: ArrayLike, C: ArrayLike, L: ArrayLike, B_w: ArrayLike, D_w: ArrayLike,
                   E: ArrayLike, P: ArrayLike, gamma: float, *, discrete: bool
                   ) -> tuple[Array, Array]:
    """``fl(R)`` (exactly symmetric) and ``E_R >= |fl(R) - R|`` for the matrix ``R`` of the
    module docstring at level ``gamma``, from the original data.

    ``gamma^-2`` is rounded up (continuous) and ``gamma^2`` down (discrete), which only
    makes ``R`` smaller, so a pass proves the level ``gamma`` itself.
    """
    K, EK, B, EB, e = _data(A, C, L, B_w, D_w, E)
    p_ = as_real_matrix("P", P, (K.shape[0], K.shape[0]))
    zero = np.zeros_like(p_)
    EtE, EE = _product(e.T, np.zeros_like(e.T), e, np.zeros_like(e))
    PK, EPK = _product(p_, zero, K, EK)
    PB, EPB = _product(p_, zero, B, EB)
    n = K.shape[0]
    if not discrete:
        T, ET = _sum(PK, EPK, PK.T, EPK.T)
        G, EG = _product(PB, EPB, PB.T, EPB.T)
        g = float(up(1.0 / float(down(gamma * gamma))))
        gG = g * G
        EgG = add_up(up(g * EG), rounding_error(gG))
        Z, EZ = _sum(T, ET, EtE, EE)
        Z, EZ = _sum(Z, EZ, gG, EgG)
        return symmetrised(-Z, EZ)
    M11, E11 = _product(K.T, EK.T, PK, EPK)
    M12, E12 = _product(K.T, EK.T, PB, EPB)
    M22, E22 = _product(B.T, EB.T, PB, EPB)
    Z11, EZ11 = _sum(M11, E11, p_, zero, -1.0)
    Z11, EZ11 = _sum(Z11, EZ11, EtE, EE)
    c2 = float(down(gamma * gamma))
    Z22 = M22.copy()
    idx = np.arange(M22.shape[0])
    Z22[idx, idx] = M22[idx, idx] - c2
    EZ22 = E22.copy()
    EZ22[idx, idx] = add_up(E22[idx, idx], rounding_error(Z22[idx, idx]))
    Rm = -np.block([[Z11, M12], [M12.T, Z22]])
    ER = np.block([[EZ11, E12], [E12.T, EZ22]])
    del n
    return symmetrised(Rm, ER)


def verify_gamma_certificate(A: ArrayLike, C: ArrayLike, L: ArrayLike, B_w: ArrayLike,
                             D_w: ArrayLike, E: ArrayLike, P: ArrayLike, gamma: float, *,
                             discrete: bool) -> tuple[bool, str]:
    """Prove ``||T_zd||_inf < gamma`` (and ``F`` stable) from ``P``: ``(ok, reason)``."""
    if not (isinstance(gamma, (int, float)) and math.isfinite(gamma) and gamma > 0):
        return False, f"gamma must be a positive finite number, found {gamma!r}"
    p_ = np.asarray(P, dtype=float)
    if p_.ndim != 2 or not np.array_equal(p_, p_.T):
        return False, "the certificate matrix P is not exactly symmetric"
    pchk = certify_positive_definite(p_)
    if not pchk.ok:
        return False, f"P > 0 not proven: {pchk.reason}"
    R, ER = gamma_residual(A, C, L, B_w, D_w, E, p_, float(gamma), discrete=discrete)
    rchk = certify_positive_definite(R, ER)
    if not rchk.ok:
        return False, f"the bounded-real inequality at gamma = {gamma:.6g} is not proven: {rchk.reason}"
    return True, ""


def _sym(X: Array) -> Array:
    return 0.5 * (X + X.T)


def _continuous_candidate(F: Array, B: Array, Q: Array, gamma: float) -> Array | None:
    n = F.shape[0]
    BB = (B @ B.T) / (gamma * gamma)
    basis = stable_basis(np.block([[F, BB], [-Q, -F.T]]), n)
    if basis is None:
        return None
    U1, U2 = basis
    P = _sym(np.asarray(np.linalg.solve(U1.T, U2.T).T, dtype=np.float64))

    def res(P: Array) -> Array:
        return _sym(F.T @ P + P @ F + P @ BB @ P + Q)

    r = res(P)
    for _ in range(NEWTON_STEPS):
        P2 = _sym(P + sla.solve_continuous_lyapunov((F + BB @ P).T, -r))
        r2 = res(P2)
        if not (np.all(np.isfinite(P2)) and np.max(np.abs(r2)) < np.max(np.abs(r))):
            break
        P, r = P2, r2
    return P


def _discrete_candidate(F: Array, B: Array, Q: Array, gamma: float) -> Array | None:
    m = B.shape[1]
    g2 = gamma * gamma
    P = _sym(sla.solve_discrete_are(F, B, Q, -g2 * np.eye(m)))

    def res(P: Array) -> tuple[Array, Array]:
        S = g2 * np.eye(m) - B.T @ P @ B
        K = np.linalg.solve(S, B.T @ P @ F)
        return _sym(F.T @ P @ F + (F.T @ P @ B) @ K + Q - P), F + B @ K

    r, Acl = res(P)
    for _ in range(NEWTON_STEPS):
        P2 = _sym(P + sla.solve_discrete_lyapunov(Acl.T, r))
        r2, Acl2 = res(P2)
        if not (np.all(np.isfinite(P2)) and np.max(np.abs(r2)) < np.max(np.abs(r))):
            break
        P, r, Acl = P2, r2, Acl2
    return P


def gamma_certificate(A: ArrayLike, C: ArrayLike, L: ArrayLike, B_w: ArrayLike,
                      D_w: ArrayLike, E: ArrayLike, *, discrete: bool,
                      lmi: tuple[Array, float] | None = None) -> GammaCertificate:
    """The smallest level of :data:`LEVEL_STEPS` above the computed norm that a verified
    bounded-real certificate proves (module docstring).

    Parameters
    ----------
    A, C, L, B_w, D_w, E : array_like
        The data, the gain and the error system's disturbance and performance matrices.
    discrete : bool
    lmi : (ndarray, float), optional
        ``(P, level)`` of the bounded-real LMI in its divided form (``P`` feasible at
        ``level``, :mod:`obscert.lmi.hinf_observer`): at every ``gamma >= level``, ``gamma P`` is a
        candidate too, tried before the Riccati solution (where the gain is large the
        Hamiltonian of the Riccati equation is too ill-conditioned to give one).
    """
    K, _, B, _, e = _data(A, C, L, B_w, D_w, E)
    n = K.shape[0]
    h = float(hinf_norm(K, B, e, dt=1.0 if discrete else None).value)
    if not math.isfinite(h):
        return GammaCertificate(None, None, h, "the error dynamics A - L C are not stable")
    if h == 0.0:
        return GammaCertificate(None, None, h, "the error system's norm is 0: no level to prove")
    _, (d, _) = sla.matrix_balance(np.abs(K) + np.eye(n), permute=False, separate=True)
    d = np.asarray(d, dtype=float)
    Fb, Bb, Eb = (K * d[None, :]) / d[:, None], B / d[:, None], e * d[None, :]
    EtE = Eb.T @ Eb
    e2 = float(np.linalg.norm(Eb, 2)) ** 2
    last = "no Riccati solution was found at any level"
    for s in LEVEL_STEPS:
        gamma = float(up(h * (1.0 + s)))
        if lmi is not None and gamma >= lmi[1]:
            P = _sym(gamma * np.asarray(lmi[0], dtype=float))
            ok, why = verify_gamma_certificate(A, C, L, B_w, D_w, E, P, gamma, discrete=discrete)
            if ok:
                return GammaCertificate(gamma, P, h, "")
            last = why
        Q = EtE + (0.25 * s * e2) * np.eye(n)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                Pb = (_discrete_candidate if discrete else _continuous_candidate)(Fb, Bb, Q, gamma)
        except (np.linalg.LinAlgError, ValueError):
            Pb = None
        if Pb is None or not np.all(np.isfinite(Pb)):
            continue
        P = _sym((Pb / d[:, None]) / d[None, :])
        ok, why = verify_gamma_certificate(A, C, L, B_w, D_w, E, P, gamma, discrete=discrete)
        if ok:
            return GammaCertificate(gamma, P, h, "")
        last = why
    return GammaCertificate(None, None, h, f"no level up to {2.0 * h:.6g} was proven ({last})")
