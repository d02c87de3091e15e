r"""The robust certificate: the gain of largest proven bounded-real radius, by Riccati gamma-iteration.

**Goal.**  The gain ``L`` that maximises the complex stability radius
``r(L) = 1 / ||(sI - F)^{-1} B||_inf`` of ``F = A - L C`` under the perturbation
``F + B [dA; dC]``, ``B = [I, -L]`` (Hinrichsen and Pritchard, Systems & Control Letters
7 (1986) 1-10).  Since ``[I, -L] M(lambda) = F - lambda I`` with
``M(lambda) = [A - lambda I; C]``, ``||(lambda I - F)^{-1} B|| >= 1/sigma_min(M(lambda))``
and ``r(L) <= d``, the distance to non-detectability (:mod:`obscert.distance.witness_bound`).

The Riccati equation at each ``gamma`` is that of :mod:`obscert.distance.hinf_riccati`.

**Back-off.**  Near the optimal ``gamma*`` the solution ``X`` (and ``L``) can grow without
bound; the candidates are a few multiples ``gamma = kappa gamma*`` (``kappa`` from 1.05
to 2), each verified rigorously, and the one with the largest *proven* radius is kept.
The search starts from ``gamma0 = 1/d_hint`` (``r(L) <= d <= d_hint`` makes it a lower
bound of ``gamma*``), with ``d_hint`` a witness upper bound or ``sigma_min(M(0))``
(``M(1)`` in discrete time).

**Fallback: a fixed stabilising gain.**  For a detectable pair *every* stabilising gain
has ``r(L) > 0``.  When the gamma-iteration yields no verified candidate (typically a
single output and many states: every stabilising gain is large, ``gamma*`` is far above
``1/d`` and the Riccati solution there is too ill-conditioned for binary64), the Kalman
gain of the scaled pair (``Q = I``, ``R = I``; :func:`scipy.linalg.solve_continuous_are`
resp. ``solve_discrete_are``) is certified for its own radius.  Continuous time: with
``F = A - L C``, ``B = [I, -L]`` and ``h = ||(sI - F)^{-1} B||_inf`` (level-set method of
Boyd-Balakrishnan and Bruinsma-Steinbuch, :func:`obscert.filters.hinf.hinf_norm`), the
stabilising solution of the bounded-real Riccati equation
``F'P + P F + P B B' P + q I = 0`` at ``q = 1/(kappa h)^2`` (``kappa`` slightly above 1;
stable invariant subspace ``[U1; U2]`` of ``[[F, B B'], [-q I, -F']]``, ``P = U2 U1^-1``)
satisfies the primal inequality for every ``delta^2 < q``; as a cheaper second candidate
the Lyapunov solution ``F'P0 + P0 F = -I`` scaled by ``1/(2 ||P0 B||^2)`` satisfies it for
``delta < 1/(2 ||P0 B||)``.  Discrete time: ``Y = F Y F' + B B' + I`` (Stein), for which the
``(1,1)`` block of the Stein inequality is ``I``.  Each candidate is verified rigorously;
the largest proven radius is kept.

:func:`radius_probe` bounds ``r(L)`` from above cheaply: ``r(L) <= 1 / sigma_max((i w I -
F)^{-1} B)`` at every real ``w``; it is evaluated at ``w = 0`` and at the imaginary parts of
the eigenvalues of ``F`` nearest the axis.  It only decides whether the fallback is worth
its cost (the H-infinity norm); it proves nothing.

Every solver outcome is a candidate only: the certificate is what
:func:`~obscert.distance.bounded_real.verify_bounded_real` proves.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen, frozen_or_none
from ..entry import announce_phase
from ..errors import ModelError
from ..filters.care_schur import schur_care
from ..filters.hinf import hinf_norm
from ..system import as_real_matrix, as_square_matrix
from .bounded_real import BoundedRealCheck, verify_bounded_real
from .hinf_riccati import brl_riccati, consistent_riccati_estimate
from .pair import ScaledPair, scaled_pair

__all__ = [
    "bounded_real_candidate", "FALLBACK_KAPPAS", "PROBE_FREQUENCIES", "kalman_gain",
    "radius_probe", "fixed_gain_candidates", "append_fixed_gain_candidates",
    "RobustCertificate", "robust_certificate",
]


Array = NDArray[np.float64]

FALLBACK_KAPPAS = (1.05, 1.5)
"""Multiples of ``||(sI - F)^{-1} B||_inf`` at which the fixed-gain bounded-real Riccati
equation is solved."""
PROBE_FREQUENCIES = 8
"""Eigenvalues of ``F`` nearest the imaginary axis whose frequencies :func:`radius_probe`
evaluates (besides ``w = 0``)."""


def kalman_gain(A: Array, C: Array, discrete: bool) -> tuple[Array, Array] | None:
    """``(L, F)``: the Kalman gain of the scaled pair (``Q = I``, ``R = I``) and ``A - L C``,
    or ``None`` when no stabilising gain was found."""
    n, p = A.shape[0], C.shape[0]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if discrete:
                X = sla.solve_discrete_are(A.T, C.T, np.eye(n), np.eye(p))
                L = np.linalg.solve(np.eye(p) + C @ X @ C.T, C @ X @ A.T).T
            else:
                # Laub's Schur method first (about half a QZ's cost at n = 100); SciPy's
                # QZ only where it may give a candidate that can be verified
                found = schur_care(A, C)
                if found.X is not None:
                    X = found.X
                elif found.other_solver_useful:
                    X = sla.solve_continuous_are(A.T, C.T, np.eye(n), np.eye(p))
                else:
                    return None
                L = X @ C.T
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not np.all(np.isfinite(L)):
        return None
    F = A - L @ C
    ev = np.linalg.eigvals(F)
    if not (np.all(np.abs(ev) < 1.0) if discrete else np.all(ev.real < 0.0)):
        return None
    return np.asarray(L, dtype=np.float64), np.asarray(F, dtype=np.float64)


def radius_probe(F: Array, L: Array) -> float:
    """Upper estimate of the continuous-time radius ``r(L)`` of a stable ``F`` (module
    docstring): ``min 1/sigma_max((i w I - F)^{-1} [I, -L])`` over the probed ``w``."""
    n = F.shape[0]
    ev = np.linalg.eigvals(F)
    near = ev[np.argsort(np.abs(ev.real), kind="stable")[:PROBE_FREQUENCIES]]
    w = np.unique(np.concatenate([[0.0], np.abs(near.imag)]))
    B = np.hstack([np.eye(n), -L]).astype(complex)
    Mw = 1j * w[:, None, None] * np.eye(n)[None] - F[None]
    try:
        X = np.linalg.solve(Mw, np.broadcast_to(B, (w.size,) + B.shape))
    except np.linalg.LinAlgError:
        return 0.0  # a pole on the axis: radius 0
    s = float(np.max(np.linalg.svd(X, compute_uv=False)[:, 0]))
    return 1.0 / s if s > 0 and math.isfinite(s) else 0.0


def fixed_gain_candidates(A: Array, C: Array, discrete: bool, *,
                          kalman: tuple[Array, Array] | None = None
                          ) -> list[tuple[str, Array, Array]]:
    """Fallback candidates ``(label, Y, L)`` for the Kalman gain of the scaled pair (module
    docstring); an empty list when no stabilising Kalman gain was found.

    Parameters
    ----------
    A : ndarray, shape (n, n)
    C : ndarray, shape (p, n)
        The scaled pair.
    discrete : bool
    kalman : tuple, optional
        ``(L, F)`` of :func:`kalman_gain` if already computed.
    """
    out: list[tuple[str, Array, Array]] = []
    kal = kalman if kalman is not None else kalman_gain(A, C, discrete)
    if kal is None:
        return out
    L, F = kal
    B = np.hstack([np.eye(A.shape[0]), -L])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            append_fixed_gain_candidates(F, B, B @ B.T, L, discrete, out)
    except (np.linalg.LinAlgError, ValueError, ModelError):
        pass
    return out


def append_fixed_gain_candidates(F: Array, B: Array, BB: Array, L: Array, discrete: bool,
                                 out: list[tuple[str, Array, Array]]) -> None:
    """Append the fixed-gain candidates of the module docstring for ``(F, B = [I, -L])`` to
    ``out`` (``BB = B B'``)."""
    n = F.shape[0]
    if discrete:
        Y = sla.solve_discrete_lyapunov(F, BB + np.eye(n))
        out.append(("Stein", 0.5 * (Y + Y.T), L))
        return
    h = float(hinf_norm(F, B, np.eye(n)).value)
    if math.isfinite(h) and h > 0:
        for kappa in FALLBACK_KAPPAS:
            P = brl_riccati(F, BB, 1.0 / (kappa * h) ** 2)
            if P is not None:
                out.append((f"bounded-real Riccati at gamma = {kappa:g} ||.||_inf", P, L))
    P0 = sla.solve_continuous_lyapunov(F.T, -np.eye(n))
    P0 = 0.5 * (P0 + P0.T)
    w = float(np.linalg.norm(P0 @ B, 2))
    if w > 0 and math.isfinite(w):
        out.append(("scaled Lyapunov", P0 / (2.0 * w * w), L))


BACKOFFS = (1.05, 1.15, 1.4, 2.0)
"""Multiples of the located ``gamma*`` tried as candidates."""

_BRACKET = 2.0 ** (1.0 / 16.0)
"""Geometric bisection stops when the bracket of ``gamma*`` is this narrow."""
_GAMMA_LIMIT = 1e15
"""Largest ``gamma ||[A_s; C_s]||`` tried: a radius below ``1e-15`` relative is at
rounding level and cannot be proven."""


@dataclass(frozen=True, eq=False)
class RobustCertificate:
    """A robust detectability certificate (or why none was found).

    Attributes
    ----------
    ok : bool
        ``check.ok``: the bounded-real inequality was proven.
    Y, L : ndarray or None
        Certificate matrix (the primal ``P`` in continuous time, the dual ``Y`` in discrete
        time, see :mod:`obscert.distance.bounded_real`) and gain of the *scaled* pair
        (``None`` when no candidate).
    L_original : ndarray or None
        The gain for the original coordinates, ``D L E^-1``.
    gamma : float
        The Riccati parameter of the chosen candidate (``nan`` without one, and for the
        fixed-gain fallback).
    check : BoundedRealCheck or None
        The rigorous verification of the chosen candidate.
    pair : ScaledPair
    riccati_solves : int
    verifications : int
    method : str
    reason : str
        Empty when ``ok``.
    """

    ok: bool
    Y: Array | None
    L: Array | None
    L_original: Array | None
    gamma: float
    check: BoundedRealCheck | None
    pair: ScaledPair
    riccati_solves: int
    verifications: int
    method: str
    reason: str

    def __bool__(self) -> bool:
        """Truth value is ``ok``."""
        return self.ok



# --------------------------------------------------------------------------- gamma search
def _sigma_min_at(A: Array, C: Array, lam: float) -> float:
    M = np.vstack([A - lam * np.eye(A.shape[0]), C])
    return float(np.linalg.svd(M, compute_uv=False)[-1])


class _Solver:
    """Counts and caches Riccati solves at given ``gamma`` (within one gamma search), with
    the radius estimate of each consistent solution."""

    def __init__(self, A: Array, C: Array, discrete: bool) -> None:
        self.A, self.C, self.discrete = A, C, discrete
        self.solves = 0
        self.cache: dict[float, tuple[tuple[Array, Array], float] | None] = {}

    def solution(self, gamma: float) -> tuple[tuple[Array, Array], float] | None:
        """The consistent solution at ``gamma`` and its ``best_delta_estimate``, or ``None``."""
        if gamma not in self.cache:
            self.solves += 1
            announce_phase(f"robust certificate: Riccati solve {self.solves} (gamma {gamma:.3g})")
            self.cache[gamma] = consistent_riccati_estimate(self.A, self.C, gamma, self.discrete)
        return self.cache[gamma]

    def __call__(self, gamma: float) -> tuple[Array, Array] | None:
        found = self.solution(gamma)
        return None if found is None else found[0]


def _locate(solve: _Solver, gamma0: float, limit: float) -> float | None:
    """An estimate ``g`` of ``gamma*`` with ``1.05 g`` feasible (``None``: none up to ``limit``).

    ``gamma0 <= gamma*`` is assumed.  From ``g1 = 1.05 gamma0`` growing steps bracket
    ``gamma*`` (``4 g1``, then factors of 16 up to the limit, which is tried itself; ``2 g1``
    and ``4 g1`` when ``4 g1`` is beyond the limit), then geometric bisections narrow the
    bracket to a factor ``2**(1/16)``.  The first bisection of ``[g1, 4 g1]`` is exactly
    ``2 g1`` (``sqrt(fl(x^2)) = x`` in binary64), so the solves are those of doubling twice,
    except that ``2 g1`` is not solved when ``4 g1`` already fails.
    """
    first = BACKOFFS[0] * gamma0
    if solve(first) is not None:
        return gamma0  # gamma* in [gamma0, 1.05 gamma0]
    lo, hi = first, (4.0 if 4.0 * first <= limit else 2.0) * first
    while solve(hi) is None:
        if hi >= limit:
            return None
        # accelerate: few solves to the limit
        lo, hi = hi, min(hi * (2.0 if hi < 4.0 * first else 16.0), limit)
    while hi / lo > _BRACKET:
        mid = math.sqrt(lo * hi)
        if solve(mid) is not None:
            hi = mid
        else:
            lo = mid
    return hi / BACKOFFS[0]


@dataclass(frozen=True, eq=False)
class _Proven:
    """The candidate of largest proven radius among those verified, and what the last check
    said (its ``reason`` when none verified)."""

    best: tuple[Any, Array, Array, BoundedRealCheck] | None
    last: BoundedRealCheck | None
    runs: int


def _largest_proven(a: Array, c: Array, pair: ScaledPair, dt: float | None,
                    cands: Sequence[tuple[Any, Array, Array, float]]) -> _Proven:
    """Verify the candidates ``(key, Y, L, estimate)`` in order and keep the one with the
    largest proven radius.  A candidate is skipped when its estimate is not positive or not
    above the radius already proven (``inf``: always verified)."""
    best: tuple[Any, Array, Array, BoundedRealCheck] | None = None
    last: BoundedRealCheck | None = None
    runs = 0
    for key, Y, L, est in cands:
        if est <= 0.0 or (best is not None and est <= best[3].delta_scaled):
            continue
        runs += 1
        chk = verify_bounded_real(a, c, Y, L, state_scale=pair.state_scale,
                                  output_scale=pair.output_scale, time_scale=pair.time_scale,
                                  dt=dt)
        last = chk
        if chk.ok and (best is None or chk.delta_scaled > best[3].delta_scaled):
            best = (key, Y, L, chk)
    return _Proven(best, last, runs)


def _fallback(a: Array, c: Array, pair: ScaledPair, dt: float | None, solves: int,
              method: str, why: str, useless_below: float = 0.0) -> RobustCertificate:
    """Certificate of the Kalman gain's own radius (module docstring), or the failure.

    ``useless_below`` (absolute, scaled pair): skip the candidates when a frequency probe
    bounds the Kalman gain's radius above by it (:func:`radius_probe`).
    """
    As, Cs = np.asarray(pair.A), np.asarray(pair.C)
    discrete = dt is not None
    kal = kalman_gain(As, Cs, discrete)
    skipped = ""
    cands: list[tuple[str, Array, Array]] = []
    if kal is not None:
        L, F = kal
        probe = radius_probe(F, L) if useless_below > 0 and not discrete else math.inf
        if probe <= useless_below:
            skipped = (f"skipped: a frequency probe bounds the Kalman gain's radius by "
                       f"{probe / float(pair.norm_lower):.1e} relative, too small to decide")
        else:
            cands = fixed_gain_candidates(As, Cs, discrete, kalman=kal)
    proven = _largest_proven(a, c, pair, dt, [(label, Y, L, math.inf) for label, Y, L in cands])
    last, runs = proven.last, proven.runs
    if proven.best is None:
        detail = skipped or (last.reason if last is not None else "no stabilising Kalman gain")
        return RobustCertificate(False, None, None, None, math.nan, last, pair, solves, runs,
                                 method, f"{why}; fallback (Kalman gain, fixed-gain "
                                 f"certificate) not proven either: {detail}")
    label, Y, L, chk = proven.best
    L_orig = (pair.state_scale[:, None] * L) / pair.output_scale[None, :]
    fmethod = (f"fallback: Kalman gain (Q = I, R = I) of the scaled pair certified for its own "
               f"stability radius ({label} candidate), after the gamma-iteration failed ({why})")
    return RobustCertificate(True, frozen(Y), frozen(L), frozen_or_none(L_orig), math.nan, chk,
                             pair, solves, runs, fmethod, "")


def robust_certificate(A: ArrayLike, C: ArrayLike, *, dt: float | None = None,
                       pair: ScaledPair | None = None,
                       distance_hint: float | None = None,
                       min_radius: float = 0.0, fallback: bool = True) -> RobustCertificate:
    """Find and rigorously verify a robust detectability certificate.

    Parameters
    ----------
    A : array_like, shape (n, n)
    C : array_like, shape (p, n)
        Original data.
    dt : float, optional
        ``None`` for continuous time, a positive sample time for discrete time.
    pair : ScaledPair, optional
        The scaled pair of ``(A, C)`` if already computed (:func:`scaled_pair`).
    distance_hint : float, optional
        An upper bound of the distance to non-detectability of the *scaled* pair (a
        witness); it starts the gamma search at its reciprocal.
    min_radius : float
        A relative radius at or below which a certificate is of no use (the data's
        precision ``data_rtol``; 0: every radius counts).  The gamma search stops at
        ``gamma = 1 / (min_radius ||[A_s; C_s]||)`` (a gain with ``r(L) > min_radius`` needs
        ``gamma* < 1/r(L)``), and the fallback is skipped when a frequency probe bounds the
        Kalman gain's radius by ``min_radius``.
    fallback : bool
        Try the fixed-gain fallback when the gamma-iteration gives no verified candidate.

    Returns
    -------
    RobustCertificate
        ``ok`` with the proven radius in ``check``, or the reason no certificate was
        proven (``"no stabilising Riccati solution ..."`` when the pair is numerically not
        detectable).
    """
    a = as_square_matrix("A", A)
    c = as_real_matrix("C", C, (None, a.shape[0]))
    discrete = dt is not None
    if pair is None:
        pair = scaled_pair(a, c, discrete=discrete)
    elif pair.discrete != discrete or pair.A.shape != a.shape or pair.C.shape != c.shape:
        raise ModelError("pair does not match the data: scaled pair of another system or "
                         "time domain")
    As, Cs = np.asarray(pair.A), np.asarray(pair.C)
    nu = float(pair.norm_upper)
    solve = _Solver(As, Cs, discrete)
    method = (("dual (Stein) bounded-real certificate from the H-infinity DARE (indefinite "
               "weight)") if discrete else
              "primal bounded-real certificate from the H-infinity Riccati (Hamiltonian Schur)")
    method = (method
              + " gamma-iteration on the balanced"
              + ("" if discrete else ", time-scaled") + " pair")
    hint = distance_hint if distance_hint is not None and distance_hint > 0 else None
    if hint is None:
        hint = _sigma_min_at(As, Cs, 1.0 if discrete else 0.0)
    if not (hint > 0 and math.isfinite(hint)) or nu == 0.0:
        return RobustCertificate(False, None, None, None, math.nan, None, pair, 0, 0, method,
                                 "the pair has an exactly unobservable mode on the boundary "
                                 "(sigma_min = 0): no certificate exists")
    useful = min(_GAMMA_LIMIT, 1.0 / min_radius) if min_radius > 0 else _GAMMA_LIMIT
    limit = useful / nu
    # on the grid 2^(k/16): data that differ at rounding level start the same search
    gamma0 = 2.0 ** (math.floor(16.0 * math.log2(1.0 / hint)) / 16.0)
    if gamma0 > limit:
        return RobustCertificate(False, None, None, None, math.nan, None, pair, 0, 0, method,
                                 f"the distance bound {hint / nu:.3e} (relative) is at rounding "
                                 "level or below min_radius: no useful certificate can be proven")
    best_gamma = _locate(solve, gamma0, limit)
    if best_gamma is None and not fallback:
        return RobustCertificate(False, None, None, None, math.nan, None, pair, solve.solves, 0,
                                 method, "no stabilising Riccati solution X > 0 with a "
                                 f"consistent candidate for any gamma up to {limit * nu:.1e} / "
                                 "||[A_s; C_s]|| (fallback not tried)")
    if best_gamma is None:
        return _fallback(a, c, pair, dt, solve.solves, method,
                         "no stabilising Riccati solution X > 0 with a consistent candidate for "
                         f"any gamma up to {limit * nu:.1e} / ||[A_s; C_s]||",
                         min_radius * nu)
    cands = []
    for kappa in BACKOFFS:
        found = solve.solution(kappa * best_gamma)
        if found is None:
            continue
        (X, L), estimate = found  # best_delta_estimate(As, Cs, X, L, discrete)
        cands.append((estimate, kappa * best_gamma, X, L))
    cands.sort(key=lambda t: -t[0])
    proven = _largest_proven(a, c, pair, dt, [(gamma, X, L, est) for est, gamma, X, L in cands])
    chosen, last, runs = proven.best, proven.last, proven.runs
    if chosen is None:
        why = last.reason if last is not None else "no candidate with a positive radius estimate"
        if not fallback:
            return RobustCertificate(False, None, None, None, math.nan, last, pair, solve.solves,
                                     runs, method, f"no candidate verified: {why} (fallback not "
                                     "tried)")
        return _fallback(a, c, pair, dt, solve.solves, method, f"no candidate verified: {why}",
                         min_radius * nu)
    gamma, X, L, chk = chosen
    L_orig = (pair.state_scale[:, None] * L) / pair.output_scale[None, :]
    return RobustCertificate(True, frozen(X), frozen(L), frozen_or_none(L_orig), gamma, chk,
                             pair, solve.solves, runs, method, "")


def bounded_real_candidate(cert: RobustCertificate, rate: float, discrete: bool
                           ) -> tuple[Array | None, Array | None]:
    """``(P, L)`` for the original coordinates from a bounded-real certificate: ``P = D^-1
    P_s D^-1`` with ``P_s`` the primal certificate (continuous) or ``Y^-1`` (discrete:
    ``F Y F' < Y`` iff ``F' Y^-1 F < Y^-1``); ``L`` times ``rho`` in discrete time."""
    if not cert.ok or cert.Y is None or cert.L_original is None:
        return None, None
    d = np.asarray(cert.pair.state_scale)
    Y = np.asarray(cert.Y)
    try:
        Ps = np.linalg.inv(Y) if discrete else Y.copy()
    except np.linalg.LinAlgError:
        return None, None
    Ps = 0.5 * (Ps + Ps.T)
    P = (Ps / d[None, :]) / d[:, None]
    P = 0.5 * (P + P.T)
    L = np.asarray(cert.L_original) * (rate if discrete else 1.0)
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(L))):
        return None, None
    return P, L
