r"""Certificate of an embedded discrete-time filter after rounding to its number format.

The exported filter holds ``Phi_r = fl(Phi)``, ``H_r = fl(H)``, ``K_r = fl(K)`` in the
chosen type (round to nearest), and its step runs in that type.  Three things are proven
about these numbers, on the binary64 data and without any solver.

1. **Stability of the rounded filter** (a Stein certificate).  With the error dynamics
   ``F`` of the form (:mod:`obscert.export.discrete_filter`), a symmetric ``P`` and a
   factor ``rho_t < 1``, :func:`obscert.verify.verify_lyapunov` proves
   ``rho_t^2 P - F_2' P F_2 > 0`` for ``F_2 = Phi_r - K_r C_2``, ``C_2 = H_r`` (predictor
   form) or ``C_2 = fl(H_r Phi_r)`` (filter form).  In the filter form the exact
   ``F = F_2 - K_r Delta`` with ``|Delta| = |H_r Phi_r - C_2| <= gamma_n |H_r| |Phi_r|``,
   so in the ``P``-norm ``||e||_P = (e' P e)^{1/2}``

   .. math:: \|F e\|_P \le \rho_P \|e\|_P,\qquad
             \rho_P = \rho_t + \sqrt{\lambda_{\max}(P_b)/\lambda_{\min}(P_b)}\,
                      \|D^{-1} K_r \Delta D\|_2

   (``rho_P = rho_t`` in the predictor form), with ``P_b = D P D`` in the balanced
   coordinates ``D`` of ``(Phi_r, H_r)`` where ``P`` is found (the Stein solution of
   ``F_b / rho_t``; a few ``rho_t`` between the spectral radius and 1 are tried and the
   one with the smallest error amplification below is kept).
2. **The arithmetic of one step.**  Each output of the step is a dot product of ``k``
   terms evaluated in the type with unit roundoff ``u`` (``2^-24``, ``2^-53``), so
   ``|fl(s) - s| <= gamma_k sum |terms| + k eta``, ``gamma_k = k u / (1 - k u)``, ``eta``
   the smallest subnormal (N.J. Higham, "Accuracy and Stability of Numerical Algorithms",
   2nd ed., SIAM 2002, sec. 3.1, eq. 3.5, and sec. 2.2 for underflow).  Composed through
   the step (:func:`step_error_bound`), the computed new state differs from the exact step
   of the rounded filter at the same state and measurement by ``|delta_k| <= M_x |x_hat_k|
   + M_y |y_k|`` componentwise, for whatever ``x_hat_k``, ``y_k``.
3. **The accumulated arithmetic error.**  The computed states obey ``e_{k+1} = F e_k +
   delta_k`` (``e`` the difference to the exact recursion of the rounded filter from the
   same initial state), so ``||e_k||_P <= s / (1 - rho_P)`` for every ``k`` when every
   ``||delta_k||_P <= s``, and componentwise ``|e_{k,i}| <= d_i ||e_k||_P /
   \lambda_{\min}(P_b)^{1/2}``.  Tighter, and also proven: ``|e_k| <= S_N delta_max +
   rho_P^N (that bound)`` with ``S_N >= sum_{j<N} |F^j|`` entrywise, built by doubling
   (``S_2N = S_N + |F^N| S_N``, ``F^2N`` by squaring a midpoint-radius enclosure of ``F``)
   until ``rho_P^N <= 2^-20``; the smaller of the two bounds is taken componentwise
   (:meth:`FilterCheck.accumulated_error_bound`).

The robustness radius of the rounded filter is that of its a-priori error recursion: the
gain ``L = K_r`` (predictor) or ``L = Phi_r K_r`` (filter; the computed product, its
rounding bounded) of the pair ``(Phi_r, H_r)``, proven by
:func:`obscert.observer.design_radius.gain_radius`, less the distance of ``(Phi_r, H_r)``
from the exactly discretised model (rounding and the proven discretisation error), both in
the balanced norm: every pair within it of the exact discrete model is stabilised.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..arrays import frozen
from ..errors import ModelError
from ..system import LinearSystem
from ..verify.definiteness import certify_positive_definite
from ..verify.floating import abs_matmul_upper, add_up, down, matmul_error, rounding_error, up
from ..verify.lyapunov import verify_lyapunov
from ..verify.norms import norm2_upper
from .discrete_filter import DiscreteFilter, closed_loop

__all__ = ["FilterCheck", "CertifiedFilter", "check_filter", "step_error_bound", "UNIT_ROUNDOFF", "SMALLEST"]

Array = NDArray[np.float64]

UNIT_ROUNDOFF = {"float32": 2.0**-24, "float64": 2.0**-53, "longdouble": 2.0**-64}
"""Unit roundoff of the step's arithmetic (``longdouble``: x87 extended, for references)."""
SMALLEST = {"float32": 2.0**-149, "float64": 2.0**-1074, "longdouble": 2.0**-1074}
"""Bound of the absolute error that underflow adds to one product (the smallest subnormal;
for ``longdouble`` the binary64 one, valid for references whose data are binary64)."""

_RHO_FRACTIONS = (0.5, 0.25, 0.75)
_TAIL = 2.0**-20
_MAX_DOUBLINGS = 60


def _enclosure(Phi: Array, H: Array, K: Array, form: str) -> tuple[Array, Array]:
    """Midpoint ``M`` and radius ``R >= |F - M|`` of the exact error dynamics ``F``."""
    if form == "filter":
        C2 = H @ Phi
        KC = K @ C2
        M = Phi - KC
        R = add_up(rounding_error(M), matmul_error(np.abs(K), np.abs(C2)),
                   abs_matmul_upper(np.abs(K), matmul_error(np.abs(H), np.abs(Phi))))
    else:
        M = Phi - K @ H
        R = add_up(rounding_error(M), matmul_error(np.abs(K), np.abs(H)))
    return M, R


def _power_sum(M: Array, R: Array, rho: float) -> Array | None:
    """``S_N >= sum_{j<N} |F^j|`` entrywise with ``rho^N <= 2^-20`` (module docstring, item
    3), or ``None`` when the enclosure stops being finite."""
    n = M.shape[0]
    S, U, N = np.eye(n), add_up(np.abs(M), R), 1
    for _ in range(_MAX_DOUBLINGS):
        S = add_up(S, abs_matmul_upper(U, S))
        N *= 2
        if not np.all(np.isfinite(S)):
            return None
        if rho ** N <= _TAIL:   # float power rounds: _TAIL is compared with margin below
            return S
        aM = np.abs(M)
        R = add_up(matmul_error(aM, aM), abs_matmul_upper(aM, R), abs_matmul_upper(R, aM),
                   abs_matmul_upper(R, R))
        M = M @ M
        U = add_up(np.abs(M), R)
    return None


def _gamma(k: int, u: float) -> float:
    if k * u >= 0.25:
        raise ModelError(f"dimension {k} is too large for the rounding-error bounds")
    return float(up((k * u) / (1.0 - k * u)))


def _mat(M: Array, v: Array) -> Array:
    return abs_matmul_upper(M, v[:, None])[:, 0]


def step_error_bound(Phi: Array, H: Array, K: Array, form: str, x_abs: Array, y_abs: Array,
                     arithmetic: str) -> Array:
    """Componentwise bound of ``|delta|``: the computed step minus the exact step of the
    filter ``(Phi, H, K)`` at a state with ``|x| <= x_abs`` and a measurement with
    ``|y| <= y_abs``, the step evaluated as the exported C code does in ``arithmetic``
    (module docstring, item 2).

    Filter form: ``x_p = Phi x`` (``n`` terms), ``r = y - H x_p`` (``n + 1``),
    ``x' = x_p + K r`` (``p + 1``); predictor form: ``r = y - H x`` (``n + 1``),
    ``x' = Phi x + K r`` (``n + p``).
    """
    u, eta = UNIT_ROUNDOFF[arithmetic], SMALLEST[arithmetic]
    n, p = H.shape[1], H.shape[0]
    aP, aH, aK = np.abs(Phi), np.abs(H), np.abs(K)
    a, yv = np.asarray(x_abs, float), np.asarray(y_abs, float)
    if form == "filter":
        pa = _mat(aP, a)
        e1 = add_up(up(_gamma(n, u) * pa), n * eta)
        xp = add_up(pa, e1)
        hx = _mat(aH, xp)
        e2 = add_up(up(_gamma(n + 1, u) * add_up(yv, hx)), n * eta)
        kr = _mat(aK, add_up(yv, hx, e2))
        e3 = add_up(up(_gamma(p + 1, u) * add_up(xp, kr)), p * eta)
        KH = K @ H
        IKH = np.eye(n) - KH
        abs_ikh = add_up(np.abs(IKH), rounding_error(IKH), matmul_error(aK, aH))
        return add_up(_mat(abs_ikh, e1), _mat(aK, e2), e3)
    hx = _mat(aH, a)
    er = add_up(up(_gamma(n + 1, u) * add_up(yv, hx)), n * eta)
    kr = _mat(aK, add_up(yv, hx, er))
    ex = add_up(up(_gamma(n + p, u) * add_up(_mat(aP, a), kr)), (n + p) * eta)
    return add_up(_mat(aK, er), ex)


def _frobenius_upper(M: Array) -> float:
    sq = up(np.asarray(M, float) ** 2).ravel()
    total = abs_matmul_upper(sq[None, :], np.ones((sq.size, 1)))[0, 0] if sq.size else 0.0
    return float(up(math.sqrt(float(total))))


@dataclass(frozen=True, eq=False)
class FilterCheck:
    """The certificate of a rounded filter (module docstring).

    Attributes
    ----------
    dtype, form : str
    Phi, H, K : ndarray
        The rounded matrices held exactly in binary64 (read-only).
    max_rel_change : float
        Largest relative change of a nonzero entry of ``Phi``, ``H``, ``K`` by rounding.
    ok : bool
        The Stein certificate of item 1 verified and ``rho_P < 1``.
    reason : str
        Why not (empty when ``ok``).
    contraction : float
        ``rho_P`` (``nan`` unless ``ok``).
    spectral_radius : float
        Computed spectral radius of ``F`` (an estimate, not a bound).
    P, state_scale : ndarray
        The certificate matrix (original coordinates) and the diagonal of ``D``.
    power_sum : ndarray or None
        ``S_N`` of item 3 (``None`` when not built).
    p_lower, p_upper : float
        Proven bounds of the eigenvalues of ``P_b = D P D``.
    radius, radius_reason : float, str
        The proven relative robustness radius about the exact discrete model (0 when none),
        and why none was proven.
    data_rtol : float
        The data precision the radius must exceed.
    """

    dtype: str
    form: str
    Phi: Array
    H: Array
    K: Array
    max_rel_change: float
    ok: bool
    reason: str
    contraction: float
    spectral_radius: float
    P: Array | None
    state_scale: Array
    p_lower: float
    p_upper: float
    power_sum: Array | None
    radius: float
    radius_reason: str
    data_rtol: float

    @property
    def radius_ok(self) -> bool:
        """The proven radius exceeds ``data_rtol``."""
        return bool(self.radius > self.data_rtol)

    @property
    def amplification(self) -> float:
        """``sqrt(p_upper / p_lower) / (1 - rho_P)``: the accumulated error over every number
        of steps is at most this many times the per-step error, in the balanced 2-norm."""
        if not self.ok:
            return math.inf
        return float(up(up(math.sqrt(float(up(self.p_upper / self.p_lower))))
                        / float(down(1.0 - self.contraction))))

    def step_error_bound(self, x_abs: Array, y_abs: Array) -> Array:
        """:func:`step_error_bound` of the rounded filter in its own type."""
        return step_error_bound(self.Phi, self.H, self.K, self.form, x_abs, y_abs, self.dtype)

    def accumulated_error_bound(self, x_abs: Array, y_abs: Array,
                                arithmetic: str | None = None) -> Array:
        """Componentwise bound, for every step ``k``, of the difference between the states the
        step computes in ``arithmetic`` (default: the filter's type) and the exact recursion
        of the rounded filter from the same initial state, for any run whose states and
        measurements stay within ``x_abs`` and ``y_abs`` (module docstring, item 3).

        Raises
        ------
        ModelError
            When the filter's certificate did not verify.
        """
        if not self.ok:
            raise ModelError(f"the rounded filter is not certified: {self.reason}")
        delta = step_error_bound(self.Phi, self.H, self.K, self.form, x_abs, y_abs,
                                 arithmetic or self.dtype)
        d = np.asarray(self.state_scale)
        z = _frobenius_upper(up(delta / d))   # power-of-two d: exact, up() for safety
        s = float(up(math.sqrt(self.p_upper) * z))
        e_p = float(up(s / float(down(1.0 - self.contraction))))
        lyap = up(d * float(up(e_p / float(down(math.sqrt(self.p_lower))))))
        if self.power_sum is None:
            return lyap
        tail = up(lyap * (2.0 * _TAIL))  # rho^N <= 2^-20 up to the rounding of the power
        return np.minimum(lyap, add_up(abs_matmul_upper(self.power_sum, delta[:, None])[:, 0],
                                       tail))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no matrices; ``nan`` as ``None``)."""
        num = lambda x: float(x) if math.isfinite(x) else None  # noqa: E731
        return {"dtype": self.dtype, "form": self.form, "ok": self.ok, "reason": self.reason,
                "contraction": num(self.contraction), "spectral_radius": num(self.spectral_radius),
                "p_lower": num(self.p_lower), "p_upper": num(self.p_upper),
                "amplification": num(self.amplification), "radius": self.radius,
                "radius_ok": self.radius_ok, "radius_reason": self.radius_reason,
                "data_rtol": self.data_rtol, "max_rel_change": self.max_rel_change}


def _round(M: Array, dtype: str) -> Array:
    with np.errstate(over="ignore"):
        R = np.asarray(M, float).astype(dtype).astype(float)
    if not np.all(np.isfinite(R)):
        raise ModelError(f"an entry overflows {dtype} (largest |entry| {np.max(np.abs(M)):.3e})")
    return R


def _rel_change(pairs: list[tuple[Array, Array]]) -> float:
    worst = 0.0
    for a, b in pairs:
        nz = a != 0
        if np.any(nz):
            worst = max(worst, float(np.max(np.abs(b[nz] - a[nz]) / np.abs(a[nz]))))
    return worst


def _stein(Phi: Array, H: Array, K: Array, form: str, dt: float, d: Array
           ) -> tuple[bool, str, float, Array | None, float, float, float]:
    """Item 1: ``(ok, reason, rho_P, P, p_lower, p_upper, spectral radius)``."""
    n = Phi.shape[0]
    F = closed_loop(Phi, H, K, form)
    Fb = (F * d[None, :]) / d[:, None]
    sr = float(np.max(np.abs(np.linalg.eigvals(Fb)))) if n else 0.0
    if not sr < 1.0:
        return False, f"the filter's error dynamics are not stable (spectral radius {sr:.6g})", \
            math.nan, None, math.nan, math.nan, sr
    C2 = H @ Phi if form == "filter" else H
    eta_b = 0.0
    if form == "filter":
        EC = matmul_error(np.abs(H), np.abs(Phi))
        KD = abs_matmul_upper(np.abs(K), EC)
        eta_b = norm2_upper(up((KD * d[None, :]) / d[:, None]))
    best: tuple[float, float, Array, float, float] | None = None
    why = "no Stein certificate was found"
    for frac in _RHO_FRACTIONS:
        rho_t = sr + (1.0 - sr) * frac
        if not rho_t < 1.0:
            continue
        try:
            Pb = sla.solve_discrete_lyapunov((Fb / rho_t).T, np.eye(n))
        except (ValueError, np.linalg.LinAlgError) as exc:
            why = f"the Stein equation could not be solved ({exc})"
            continue
        Pb = 0.5 * (Pb + Pb.T)
        P = (Pb / d[:, None]) / d[None, :]
        Pb = (P * d[:, None]) * d[None, :]
        if not np.all(np.isfinite(P)):
            continue
        chk = verify_lyapunov(Phi, C2, P, K, decay_rate=rho_t, dt=dt)
        if not chk.ok:
            why = f"Stein inequality at rho = {rho_t:.6g}: {chk.reason}"
            continue
        low = certify_positive_definite(Pb)
        top = norm2_upper(Pb)
        if not (low.ok and low.lower_bound > 0):
            continue
        rho_p = float(up(rho_t + float(up(math.sqrt(float(up(top / low.lower_bound))) * eta_b))))
        if not rho_p < 1.0:
            why = f"the rounding of H Phi leaves the contraction factor {rho_p:.6g} >= 1"
            continue
        amp = math.sqrt(top / low.lower_bound) / (1.0 - rho_p)
        if best is None or amp < best[0]:
            best = (amp, rho_p, P, low.lower_bound, top)
    if best is None:
        return False, why, math.nan, None, math.nan, math.nan, sr
    _, rho_p, P, low_b, top = best
    return True, "", rho_p, P, low_b, top, sr


def _radius(Phi: Array, H: Array, K: Array, form: str, dt: float, disp_Phi: Array,
            disp_H: Array) -> tuple[float, str]:
    """The proven relative radius about the exact discrete model (module docstring)."""
    from ..observer.design_radius import gain_radius

    if form == "filter":
        L = Phi @ K
        L_err = matmul_error(np.abs(Phi), np.abs(K))
    else:
        L, L_err = K, np.zeros_like(K)
    try:
        got = gain_radius(LinearSystem(Phi, H, dt=dt), L)
    except ModelError as exc:
        return 0.0, str(exc)
    if got.evidence is None:
        return 0.0, got.label
    pair = got.pair
    d, e = np.asarray(pair.state_scale), np.asarray(pair.output_scale)
    r_abs = float(down(got.evidence.lower * pair.norm_upper))
    eps = norm2_upper(up((L_err * e[None, :]) / d[:, None]))
    h = norm2_upper(pair.C)
    r1 = float(down(float(down(r_abs - float(up(eps * h)))) / float(up(1.0 + eps))))
    disp = _frobenius_upper(np.vstack([up((disp_Phi * d[None, :]) / d[:, None]),
                                       up((disp_H * d[None, :]) / e[:, None])]))
    r2 = float(down(r1 - disp))
    if not r2 > 0:
        return 0.0, ("the distance of the rounded model from the exact discrete model "
                     f"({disp:.3g}) is not below the proven radius ({r1:.3g})")
    return float(down(r2 / float(up(pair.norm_upper + disp)))), ""


def check_filter(filt: DiscreteFilter, dtype: str, data_rtol: float,
                 radius: bool = True) -> FilterCheck:
    """Round ``filt`` to ``dtype`` and prove items 1-3 of the module docstring and the radius
    (``radius=False`` skips the radius: 0 with the reason "not computed").

    Raises
    ------
    ModelError
        When an entry overflows ``dtype``.
    """
    from ..structure.balance import balance_pair

    Phi0, H0, K0 = np.asarray(filt.system.A), np.asarray(filt.system.C), np.asarray(filt.K)
    Phi, H, K = _round(Phi0, dtype), _round(H0, dtype), _round(K0, dtype)
    rel = _rel_change([(Phi0, Phi), (H0, H), (K0, K)])
    d = np.asarray(balance_pair(Phi, H).state_scale, float)
    ok, why, rho, P, low, top, sr = _stein(Phi, H, K, filt.form, filt.dt, d)
    rad, rad_why = 0.0, "not computed"
    if radius:
        disp_Phi = add_up(np.abs(Phi - Phi0), filt.Phi_error)
        rad, rad_why = _radius(Phi, H, K, filt.form, filt.dt, disp_Phi, np.abs(H - H0))
    S = None
    if ok:
        S = _power_sum(*_enclosure(Phi, H, K, filt.form), rho)
    return FilterCheck(dtype, filt.form, frozen(Phi), frozen(H), frozen(K), rel, ok, why, rho,
                       sr, None if P is None else frozen(P), frozen(d), low, top,
                       None if S is None else frozen(S), rad, rad_why, float(data_rtol))


@dataclass(frozen=True, eq=False)
class CertifiedFilter:
    """A discrete-time filter and its certificate after rounding.

    Attributes
    ----------
    filter : DiscreteFilter
        The binary64 filter before rounding.
    check : FilterCheck
        The certificate of the rounded filter (its matrices are the exported numbers).
    forced : bool
        Exported although the radius is not above ``data_rtol``.
    """

    filter: DiscreteFilter
    check: FilterCheck
    forced: bool = False
