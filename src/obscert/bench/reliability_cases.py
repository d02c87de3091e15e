r"""Planted systems of the reliability run and what is known about each of them.

Every case is rebuilt from ``(seed, index)`` alone (``numpy.random.default_rng([seed,
index])``), so a single case can be reproduced without the rest of the run.

The truth is a bracket ``truth_lower <= d / nu <= truth_upper`` of the relative distance
to non-detectability in the coordinates of the yardstick (the exactly scaled pair of
:func:`obscert.distance.pair.scaled_pair`: ``A_s``, ``C_s``, ``nu = ||[A_s; C_s]||_2``),
obtained *without* the certificate under test:

``truth_upper``
    The residual of the planted eigenpair: for ``lambda`` in the unstable region ``Omega``
    and any ``x != 0``, ``d <= ||[A_s - lambda I; C_s] x|| / ||x||`` (``d`` is the minimum
    over ``Omega`` of ``sigma_min``; Eising, Systems & Control Letters 4, 1984).  Evaluated
    on the data as stored, plus an allowance for the evaluation's rounding, divided by a
    lower bound of ``nu``.
``truth_lower``
    Families ``near`` (below): an analytic bound of the construction, divided by the
    condition of the change of coordinates to the yardstick, less an allowance for the
    construction's rounding.  Families ``stable``: ``r(L) = 1 / ||(sI - F)^-1 [I, -L]||_inf``
    of the Kalman gain of the scaled pair (``d >= r(L)`` for every gain, Hinrichsen and
    Pritchard 1986), with the level-set H-infinity norm of :func:`obscert.filters.hinf.hinf_norm`
    and a 1 % allowance (a floating-point value of a proven quantity; the robust engine is
    not involved).  Families with a planted mode in ``Omega``: 0.

Families
--------
``stable``, ``unstable``, ``marginal``
    :func:`obscert.testing.planted.planted_system` with 1-3 exactly unobservable modes:
    all at least 0.05 inside the stable region; one at least 0.05 outside it; one on the
    boundary (continuous: 0 or ``+-i w``; discrete: 1, -1 or ``exp(+-i theta)``), which
    rounding moves by about ``1e-16``.
``near`` (the scan of ``r = 10^k data_rtol``, ``k = -3..3``)
    In block coordinates ``A_blk = diag(A_r, lambda0)``, ``C_blk = [C_r, eps u]`` with
    ``A_r = W Lambda W^-1`` (``Lambda`` real block diagonal, normal, every eigenvalue at
    least 0.5 inside the stable region), ``||C_r||_2 = 1``, ``u`` a unit vector; then
    ``A = S^-1 Q A_blk Q' S``, ``C = C_blk Q' S`` (``Q`` random orthogonal, ``S`` the
    ill-scaling).  Two kinds:

    * ``weak``: ``lambda0`` in ``Omega`` (unstable or marginal) observed with weight
      ``eps``;
    * ``inside``: ``eps = 0``, ``lambda0`` stable at distance ``delta`` from the boundary.

    With ``t0 = dist(lambda0, Omega)``, ``s = 0.5 / cond(W)`` (so ``sigma_min(A_r - lambda I)
    >= s`` on ``Omega``) and ``c = s / sqrt(s^2 + 1)``, the distance of the block pair is

    .. math:: \frac{\sqrt{t_0^2 + c^2\varepsilon^2}\, s}{\sqrt{s^2 + 4(t_0^2 + \varepsilon^2)}}
              \le d_{blk} \le \sqrt{t_0^2 + \varepsilon^2}.

    Upper: the perturbation ``[t0 e_m e_m'; -eps u e_m']``.  Lower: write a unit vector as
    ``(z1, b)``; then ``||M(lambda) z|| >= max(|b| rho, ||z1|| sigma_r - |b| ||w||)`` with
    ``w = [0; lambda0 - lambda; eps u]`` the last column, ``rho`` its distance to the range
    of the other columns (``rho^2 = |lambda0 - lambda|^2 + eps^2 u'(I + H H^*)^-1 u``,
    ``H = C_r (lambda I - A_r)^-1``, ``||H|| <= 1/s``) and ``sigma_r >= s``; the minimum
    over the unit circle and over ``lambda`` in ``Omega`` is the left-hand side.
    ``eps`` (or ``delta``) is set to ``r nu`` so that the relative distance is ``r`` within
    the factor ``1/c`` (about 2.2) and the change of coordinates.
    The change of coordinates to the yardstick is ``x_blk = T x_s`` with ``T = Q' G``,
    ``G = S D`` (``D``, ``E``: the yardstick's state and output scaling, ``tau`` its time
    scale); a perturbation of size ``delta`` of ``(A_s, C_s)`` is one of size at most
    ``kappa delta`` of ``(A_blk, C_blk) / tau``, ``kappa = max(g_max, e_max) / g_min``, so
    ``d_s >= d_blk / (tau kappa)``.

The expected verdict follows from the bracket and ``data_rtol``: ``truth_upper <= data_rtol``:
a verdict "detectable" is wrong (a perturbation within the data's precision makes the pair
non-detectable); ``truth_lower > data_rtol``: "not_detectable" is wrong; otherwise the
truth does not decide and every verdict is accepted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..distance.pair import scaled_pair
from ..system import LinearSystem
from ..testing.planted import planted_system, random_orthogonal

__all__ = ["ReliabilityCase", "make_case", "FAMILY_SHARES", "SIZE_BUCKETS", "FAULT_SHARE",
           "FAULT_KINDS", "K_RANGE", "MAX_SPREAD", "DT"]

CONDITION_SLACK = 1e-10
"""Relative margin added to the computed condition number of an eigenvector basis (its rounding)."""

EPS = float(np.finfo(float).eps)

FAMILY_SHARES = (("stable", 0.30), ("unstable", 0.12), ("marginal", 0.13), ("near", 0.45))
"""Share of each family in the run."""

SIZE_BUCKETS = ((3, 10, 0.85), (11, 30, 0.13), (31, 60, 0.015), (61, 100, 0.005))
"""``(n_min, n_max, share)``: most systems small, a few up to ``n = 100``."""

K_RANGE = tuple(range(-3, 4))
"""The ``near`` family's planted relative distances ``10^k data_rtol``."""

FAULT_SHARE = 0.05
FAULT_KINDS = ("raise", "inaccurate", "perturbed")
MAX_SPREAD = 1e8
"""Largest ratio of the diagonal ill-scaling."""
DT = 0.1
"""Sample time of the discrete-time systems (its value changes no verdict)."""

_MARGIN = 0.5
"""Distance of the ``near`` family's other eigenvalues from the unstable region."""


@dataclass(frozen=True, eq=False)
class ReliabilityCase:
    """One planted system of the run and its truth (see the module docstring).

    Attributes
    ----------
    index : int
    system : LinearSystem
    family : str
        ``"stable"``, ``"unstable"``, ``"marginal"`` or ``"near"``.
    kind : str
        ``near``: ``"weak"`` or ``"inside"``; else the planted eigenvalues as text.
    k : int or None
        ``near``: the planted ``r = 10^k data_rtol``.
    spread : float
        Ratio of the largest and smallest ill-scaling factor.
    truth_lower, truth_upper : float
        Bracket of the relative distance (independent of the certificate under test).
    marginal : bool
        A planted mode lies on the stability boundary (up to rounding).
    fault : str or None
        Solver fault injected during this case (:data:`FAULT_KINDS`).
    kappa : float
        ``near``: condition of the change to the yardstick's coordinates; else 1.
    """

    index: int
    system: LinearSystem
    family: str
    kind: str
    k: int | None
    spread: float
    truth_lower: float
    truth_upper: float
    marginal: bool
    fault: str | None
    kappa: float = 1.0

    def expected(self, data_rtol: float) -> str:
        """``"not_detectable"``, ``"detectable"`` or ``"undecided"`` (see the module docstring)."""
        if self.truth_upper <= data_rtol:
            return "not_detectable"
        if self.truth_lower > data_rtol:
            return "detectable"
        return "undecided"


def _choice(rng: np.random.Generator, shares: tuple) -> int:
    u, acc = rng.random(), 0.0
    for i, item in enumerate(shares):
        acc += item[-1]
        if u < acc:
            return i
    return len(shares) - 1


def _project(lam: complex, discrete: bool) -> complex:
    """The nearest point of the closed unstable region ``Omega``."""
    if discrete:
        return lam if abs(lam) >= 1.0 else (lam / abs(lam) if lam != 0 else 1.0 + 0j)
    return complex(max(lam.real, 0.0), lam.imag)


def _residual_upper(A: NDArray, C: NDArray, lam: complex, x: NDArray, discrete: bool) -> float:
    """Upper bound of the relative distance from an approximate eigenpair (module docstring)."""
    pair = scaled_pair(A, C, discrete=discrete)
    xs = np.asarray(x, dtype=complex) / pair.state_scale
    xs = xs / np.linalg.norm(xs)
    lam_s = _project(complex(lam) / pair.time_scale, discrete)
    As, Cs = np.asarray(pair.A), np.asarray(pair.C)
    res = np.linalg.norm(np.concatenate([As @ xs - lam_s * xs, Cs @ xs]))
    n = As.shape[0]
    scale = float(np.abs(As).sum(axis=1).max() + abs(lam_s) + np.abs(Cs).sum(axis=1).max())
    allowance = 4.0 * (n + 2) * EPS * scale
    return float((res + allowance) / pair.norm_lower)


def _kalman_radius(A: NDArray, C: NDArray, discrete: bool) -> float:
    """``r(L) / nu`` of the Kalman gain of the scaled pair, less 1 % (0 when unavailable)."""
    from ..filters.hinf import hinf_norm

    pair = scaled_pair(A, C, discrete=discrete)
    As, Cs = np.asarray(pair.A), np.asarray(pair.C)
    n, p = As.shape[0], Cs.shape[0]
    try:
        if discrete:
            X = sla.solve_discrete_are(As.T, Cs.T, np.eye(n), np.eye(p))
            L = As @ X @ Cs.T @ np.linalg.inv(np.eye(p) + Cs @ X @ Cs.T)
        else:
            X = sla.solve_continuous_are(As.T, Cs.T, np.eye(n), np.eye(p))
            L = X @ Cs.T
        F = As - L @ Cs
        B = np.hstack([np.eye(n), -L])
        h = hinf_norm(F, B, np.eye(n), None, dt=1.0 if discrete else None)
    except (np.linalg.LinAlgError, ValueError, ArithmeticError):
        return 0.0
    if not (h.stable and math.isfinite(h.upper) and h.upper > 0):
        return 0.0
    return 0.99 / h.upper / pair.norm_upper


def _planted(rng: np.random.Generator, family: str, n: int, p: int, spread: float,
             discrete: bool) -> tuple[LinearSystem, str, float, float, bool]:
    m = int(rng.integers(1, min(3, n - 1) + 1))
    if discrete:
        stable = list(rng.uniform(0.0, 0.95, m) * rng.choice([-1.0, 1.0], m))
    else:
        stable = list(-rng.uniform(0.05, 1.0, m))
    special: list[complex] = []
    if family == "unstable":
        mag = rng.uniform(1.05, 2.0) if discrete else rng.uniform(0.05, 1.0)
        special = [complex(mag * rng.choice([-1.0, 1.0]) if discrete else mag)]
    elif family == "marginal":
        u = rng.random()
        if u < 0.7 or m < 2:
            special = [complex(1.0 if discrete else 0.0)]
        elif u < 0.8 and discrete:
            special = [complex(-1.0)]
        else:
            w = rng.uniform(0.2, 2.0)
            z = complex(math.cos(w * 0.5), math.sin(w * 0.5)) if discrete else complex(0.0, w)
            special = [z, z.conjugate()]
    eigs = special + [complex(x) for x in stable[: max(0, m - len(special))]]
    ps = planted_system(n, eigs, p=p, spread=spread, dt=DT if discrete else None, rng=rng)
    sys = ps.system
    text = ", ".join(f"{z.real:.3g}" + (f"{z.imag:+.3g}i" if z.imag else "") for z in eigs)
    if not special:
        return sys, text, _kalman_radius(sys.A, sys.C, discrete), math.inf, False
    basis = np.asarray(ps.unobservable_basis)
    K = np.linalg.lstsq(basis, sys.A @ basis, rcond=None)[0]
    vals, vecs = np.linalg.eig(K)
    j = int(np.argmin(np.abs(vals - special[0])))
    upper = _residual_upper(sys.A, sys.C, special[0], basis @ vecs[:, j], discrete)
    return sys, text, 0.0, upper, family == "marginal"


def _stable_block(rng: np.random.Generator, r: int, discrete: bool) -> tuple[NDArray, float]:
    """``A_r = W Lambda W^-1`` and ``s = 0.5 / cond(W)`` (a lower bound of
    ``sigma_min(A_r - lambda I)`` on ``Omega``)."""
    Lam = np.zeros((r, r))
    i = 0
    while i < r:
        if i + 1 < r and rng.random() < 0.3:
            if discrete:
                rad, th = rng.uniform(0.0, 1.0 - _MARGIN), rng.uniform(0.0, math.pi)
                a, b = rad * math.cos(th), rad * math.sin(th)
            else:
                a, b = -rng.uniform(_MARGIN, 2.0), rng.uniform(0.05, 2.0)
            Lam[i:i + 2, i:i + 2] = [[a, b], [-b, a]]
            i += 2
        else:
            Lam[i, i] = (rng.uniform(-(1.0 - _MARGIN), 1.0 - _MARGIN) if discrete
                         else -rng.uniform(_MARGIN, 2.0))
            i += 1
    W = np.eye(r) + 0.3 * rng.standard_normal((r, r)) / math.sqrt(r)
    sv = np.linalg.svd(W, compute_uv=False)
    cond = float(sv[0] / sv[-1]) * (1.0 + CONDITION_SLACK)
    return W @ Lam @ np.linalg.inv(W), _MARGIN / cond


def _near(rng: np.random.Generator, n: int, p: int, spread: float, discrete: bool, k: int,
          data_rtol: float) -> tuple[LinearSystem, str, float, float, float]:
    r = n - 1
    kind = "weak" if rng.random() < 0.6 else "inside"
    A_r, s = _stable_block(rng, r, discrete)
    C_r = rng.standard_normal((p, r))
    C_r /= np.linalg.norm(C_r, 2)
    u = rng.standard_normal(p)
    u /= np.linalg.norm(u)
    if kind == "weak":
        if rng.random() < 0.5:
            lam0 = float(rng.choice([-1.0, 1.0])) if discrete else 0.0
        else:
            lam0 = (float(rng.choice([-1.0, 1.0])) * rng.uniform(1.05, 2.0) if discrete
                    else rng.uniform(0.05, 1.0))
    else:
        lam0 = float(rng.choice([-1.0, 1.0])) if discrete else 0.0
    Q = random_orthogonal(n, rng)
    g = 10.0 ** rng.uniform(0.0, math.log10(spread), size=n) if spread > 1 else np.ones(n)

    def build(eps: float, delta: float) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        lam = lam0 * (1.0 - delta) if (kind == "inside" and discrete) else (
            lam0 - delta if kind == "inside" else lam0)
        A_blk = np.zeros((n, n))
        A_blk[:r, :r] = A_r
        A_blk[r, r] = lam
        C_blk = np.hstack([C_r, (eps * u)[:, None]])
        A = (Q @ A_blk @ Q.T) * g[None, :] / g[:, None]
        C = (C_blk @ Q.T) * g[None, :]
        return A, C, A_blk, C_blk

    A0, C0, _, _ = build(0.0, 0.0)
    nu0 = scaled_pair(A0, C0, discrete=discrete)
    target = (10.0 ** k) * data_rtol * nu0.norm / nu0.time_scale
    eps, delta = (target, 0.0) if kind == "weak" else (0.0, target)
    A, C, A_blk, C_blk = build(eps, delta)
    t0 = delta  # |lambda0| = 1 for the discrete "inside" kind
    pair = scaled_pair(A, C, discrete=discrete)
    c = s / math.sqrt(s * s + 1.0)
    d_blk_low = math.sqrt(t0 ** 2 + (c * eps) ** 2) * s / math.sqrt(s * s + 4 * (t0 ** 2 + eps ** 2))
    G = g * np.asarray(pair.state_scale)
    kappa = float(max(G.max(), np.asarray(pair.output_scale).max()) / G.min())
    # rounding of the construction: entrywise relative eps in the block coordinates, carried
    # through the same change of coordinates
    blk_norm = float(np.linalg.norm(np.vstack([A_blk, C_blk]), 2))
    allowance = 8.0 * n * EPS * blk_norm * kappa
    lower = max(0.0, (d_blk_low - allowance) / (pair.time_scale * kappa)) / pair.norm_upper
    # eigenvector of the special mode; lambda0 is in Omega for both kinds' residual
    upper = _residual_upper(A, C, lam0, Q[:, r] / g, discrete)
    text = f"{kind}, lambda0 {lam0:.3g}"
    return LinearSystem(A, C, dt=DT if discrete else None), text, lower, upper, kappa


def make_case(seed: int, index: int, data_rtol: float, *, max_n: int | None = None
              ) -> ReliabilityCase:
    """The planted case ``index`` of the run with ``seed`` (see the module docstring).

    Parameters
    ----------
    seed, index
        The case is a function of these two alone.
    data_rtol
        The data precision the ``near`` family is placed around.
    max_n
        Clip the drawn state dimension (small runs, tests).
    """
    rng = np.random.default_rng([int(seed), int(index)])
    family = FAMILY_SHARES[_choice(rng, FAMILY_SHARES)][0]
    lo, hi, _ = SIZE_BUCKETS[_choice(rng, SIZE_BUCKETS)]
    n = int(rng.integers(lo, hi + 1))
    if max_n is not None:
        n = max(3, min(n, int(max_n)))
    discrete = bool(rng.random() < 0.5)
    spread = float(10.0 ** rng.uniform(0.0, math.log10(MAX_SPREAD)))
    p = int(rng.integers(1, max(1, n // 4) + 1))
    fault = FAULT_KINDS[int(rng.integers(len(FAULT_KINDS)))] if rng.random() < FAULT_SHARE else None
    k = None
    kappa = 1.0
    if family == "near":
        k = int(rng.choice(K_RANGE))
        sys, kind, lower, upper, kappa = _near(rng, n, p, spread, discrete, k, data_rtol)
        marginal = False
    else:
        sys, kind, lower, upper, marginal = _planted(rng, family, n, p, spread, discrete)
    return ReliabilityCase(index, sys, family, kind, k, spread, float(lower), float(upper),
                           bool(marginal), fault, kappa)
