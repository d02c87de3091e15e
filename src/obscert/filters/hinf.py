"""Solver-free H-infinity norm of a state-space system: Hamiltonian test and frequency sweep.

Nothing here calls a conic solver: every number comes from an eigenvalue decomposition or a
frequency response, so the results of :mod:`obscert.lmi.hinf_observer` can be checked independently
(on the observer error system of :func:`obscert.filters.h2_norm.error_system`).  :func:`hinf_norm`
computes the norm, :func:`hinf_lower_bound_sweep` a lower bound from frequency responses
alone, :func:`verify_gamma` decides whether a level bounds the norm.

**H-infinity.**  For ``G(s) = C (sI - A)^-1 B + D`` with ``A`` stable and ``gamma >
sigma_max(D)``, ``||G||_inf < gamma`` exactly when the Hamiltonian matrix

    H = [[A + B S^-1 D' C,          B S^-1 B'      ],
         [-C' (I + D S^-1 D') C,    -(A + B S^-1 D' C)']],     S = gamma^2 I - D' D

has no eigenvalue on the imaginary axis; ``j w`` is an eigenvalue exactly when ``gamma`` is
a singular value of ``G(j w)`` (S. Boyd, V. Balakrishnan, P. Kabamba, "A bisection method
for computing the H-infinity norm of a transfer matrix and related problems", Math.
Control Signals Systems 2 (1989) 207-219).  :func:`hinf_norm` uses the quadratically
convergent level-set iteration of N.A. Bruinsma and M. Steinbuch ("A fast algorithm to
compute the H-infinity-norm of a transfer function matrix", Systems & Control Letters 14
(1990) 287-293).  Discrete-time systems are mapped to continuous time by the bilinear
transform ``z = (1 + s) / (1 - s)``, which maps the unit circle onto the imaginary axis
and preserves the norm:

    A_c = (I + A)^-1 (A - I),  B_c = sqrt(2) (I + A)^-1 B,  C_c = sqrt(2) C (I + A)^-1,
    D_c = D - C (I + A)^-1 B,  e^(j theta) <-> j tan(theta / 2).

All computations start with an exact power-of-two diagonal balancing of ``A``
(:func:`scipy.linalg.matrix_balance`), which changes no transfer function.

Thresholds: stability of ``A`` and "on the imaginary axis" are decided with the
stability margin of :class:`~obscert.tolerances.Tolerances` (``stability_rtol`` relative
to ``||A||_2`` resp. ``||H||_2``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ModelError
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from ..verify.shifted_values import STACK_BYTES
from .norm_data import balance_exactly, checked_time_step, stable_by_margin, state_space_matrices

__all__ = [
    "HinfNorm",
    "FrequencyPeak",
    "hinf_norm",
    "hinf_lower_bound_sweep",
    "verify_gamma",
    "start_frequencies",
    "START_MIN_STATES",
    "START_FREQUENCIES",
    "CROSSING_ROUND",
]

START_MIN_STATES = 200
"""From this many states on :func:`hinf_norm` starts from the frequencies of the most lightly
damped poles only (:func:`start_frequencies`); below, from those of every pole."""
START_FREQUENCIES = 64
"""At most this many start frequencies from :data:`START_MIN_STATES` states on."""
CROSSING_ROUND = 16
"""From :data:`START_MIN_STATES` states on the candidate crossings are evaluated in rounds of
this many points (:func:`_level_crossed`)."""

GRID_WIDENING = (1e-3, 1e3)
"""Factors on the smallest and largest pole magnitude that give the ends of the frequency grid."""

Array = NDArray[np.float64]

CANDIDATE_RTOL = 1e-6
"""In :func:`hinf_norm`, Hamiltonian eigenvalues with ``|Re| <= CANDIDATE_RTOL ||H||_2``
are treated as *candidate* crossing frequencies.  A loose threshold only costs frequency
evaluations: a spurious candidate never raises the lower bound, a missed one could."""


@dataclass(frozen=True, eq=False)
class HinfNorm:
    """The H-infinity norm from :func:`hinf_norm`.

    Attributes
    ----------
    value : float
        The norm, reported as the upper end of the final bracket (``inf`` when ``A`` is
        not stable).  ``float(result)`` gives it.
    lower, upper : float
        ``lower = sigma_max(G(j w_peak))`` (a value attained), ``upper`` a level at which
        the Hamiltonian has no imaginary eigenvalue; ``upper <= lower (1 + 2 rtol)``.
    frequency : float
        ``w_peak`` in rad per time unit (discrete time: ``theta / dt``, ``theta`` in
        ``[0, pi]`` rad per sample); ``inf`` when the peak is at infinite frequency
        (``D``), ``nan`` when unstable.
    iterations : int
        Hamiltonian eigenvalue problems solved.
    stable : bool
    """

    value: float
    lower: float
    upper: float
    frequency: float
    iterations: int
    stable: bool

    def __float__(self) -> float:
        return self.value


@dataclass(frozen=True, eq=False)
class FrequencyPeak:
    """Largest ``sigma_max(G)`` on a frequency grid: a lower bound of the H-infinity norm.

    ``frequency`` in rad per time unit (as :attr:`HinfNorm.frequency`); ``points`` is the
    number of frequencies evaluated.
    """

    value: float
    frequency: float
    points: int

    def __float__(self) -> float:
        return self.value


def _continuous_equivalent(a: Array, b: Array, c: Array, d: Array
                           ) -> tuple[Array, Array, Array, Array]:
    """Bilinear transform of a discrete system (``I + A`` must be nonsingular)."""
    n = a.shape[0]
    M = np.eye(n) + a
    # np.asarray(..., float64) only restates the dtype numpy's stubs leave open (no copy)
    MiB = np.asarray(np.linalg.solve(M, b), dtype=np.float64)
    CMi = np.asarray(np.linalg.solve(M.T, c.T).T, dtype=np.float64)
    Ac = np.asarray(np.linalg.solve(M, a - np.eye(n)), dtype=np.float64)
    return Ac, math.sqrt(2.0) * MiB, math.sqrt(2.0) * CMi, d - c @ MiB


def _sigma_max(a: Array, b: Array, c: Array, d: Array, w: Array) -> Array:
    """``sigma_max(C (j w I - A)^-1 B + D)`` for every frequency in ``w`` (batched)."""
    return _response_peaks(a, b, c, d, 1j * np.asarray(w, dtype=float))


def _response_peaks(a: Array, b: Array, c: Array, d: Array, points: NDArray[np.complex128]
                    ) -> Array:
    """``sigma_max(C (z I - A)^-1 B + D)`` at every point ``z``, by stacked solves and SVDs
    of at most :data:`~obscert.verify.shifted_values.STACK_BYTES` per stack (LAPACK treats
    each matrix of a stack on its own: the same values whatever the chunking)."""
    n = a.shape[0]
    z = np.asarray(points, dtype=complex).ravel()
    if n == 0 or b.shape[1] == 0 or c.shape[0] == 0:
        s = np.linalg.norm(d, 2) if d.size else 0.0
        return np.full(z.shape, float(s))
    out = np.empty(z.size)
    per_point = 16 * n * (n + b.shape[1] + c.shape[0])
    chunk = max(1, int(STACK_BYTES // max(per_point, 1)))
    eye = np.eye(n)[None]
    bc = b.astype(complex)
    for start in range(0, z.size, chunk):
        part = z[start:start + chunk]
        Mw = part[:, None, None] * eye - a[None]
        X = np.linalg.solve(Mw, np.broadcast_to(bc, (part.size,) + b.shape))
        Gw = c[None] @ X + d[None]
        out[start:start + part.size] = np.linalg.svd(Gw, compute_uv=False)[:, 0]
    return out


def start_frequencies(poles: ArrayLike) -> Array:
    """The frequencies that start :func:`hinf_norm`: ``0`` and the moduli and imaginary
    parts of the poles; from :data:`START_MIN_STATES` poles on, of the
    ``(START_FREQUENCIES - 1) // 2`` most lightly damped ones only (smallest
    ``|Re lambda| / |lambda|``, where the response peaks).

    The start only gives the first lower bound: each step finds every frequency where the
    current level is crossed, so the iteration reaches the norm from any start.  Each
    start frequency costs an ``O(n^3)`` solve and SVD, so the ``2 n`` of every pole would
    cost more than the Hamiltonian steps themselves (at 500 states 160 s of a 162 s norm).
    """
    eig = np.asarray(poles, dtype=complex).ravel()
    every = np.unique(np.concatenate([[0.0], np.abs(eig), np.abs(eig.imag)]))
    if eig.size < START_MIN_STATES or every.size <= START_FREQUENCIES:
        return every
    size = np.abs(eig)
    damping = np.abs(eig.real) / np.where(size > 0, size, 1.0)
    light = eig[np.argsort(damping, kind="stable")[: (START_FREQUENCIES - 1) // 2]]
    return np.unique(np.concatenate([[0.0], np.abs(light), np.abs(light.imag)]))


def _hamiltonian(a: Array, b: Array, c: Array, d: Array, gamma: float) -> Array:
    """Hamiltonian of ``G / gamma`` (similar to that of ``G`` at level ``gamma``)."""
    bg, cg, dg = b / math.sqrt(gamma), c / math.sqrt(gamma), d / gamma
    m = b.shape[1]
    S = np.eye(m) - dg.T @ dg
    SiDC = np.linalg.solve(S, dg.T @ cg)
    SiB = np.linalg.solve(S, bg.T)
    F = a + bg @ SiDC
    top = np.hstack([F, bg @ SiB])
    low = np.hstack([-(cg.T @ cg + cg.T @ dg @ SiDC), -F.T])
    H = np.vstack([top, low])
    return H


def _axis_frequencies(H: Array, rtol: float) -> Array:
    """Nonnegative imaginary parts of the eigenvalues of ``H`` within ``rtol ||H||`` of the axis."""
    return _axis_candidates(H, rtol)[0]


def _axis_candidates(H: Array, rtol: float) -> tuple[Array, Array]:
    """:func:`_axis_frequencies` and, for each, the smallest ``|Re mu|`` of an eigenvalue
    ``mu`` there (how near the axis the candidate is)."""
    eig = np.linalg.eigvals(H)
    scale = max(float(np.linalg.norm(H, 2)), np.finfo(float).tiny)
    near = eig[np.abs(eig.real) <= rtol * scale]
    freq, inverse = np.unique(np.abs(near.imag), return_inverse=True)
    closeness = np.full(freq.size, np.inf)
    np.minimum.at(closeness, inverse.ravel(), np.abs(near.real))
    return freq, closeness


def _level_crossed(a: Array, b: Array, c: Array, d: Array, cand: Array, closeness: Array,
                   gamma: float) -> tuple[float, float]:
    """The largest ``sigma_max`` found at the candidates and their midpoints, and where.

    Below :data:`START_MIN_STATES` states every point is evaluated.  From there on each
    evaluation is an ``O(n^3)`` solve and SVD and the candidates can number hundreds
    (lightly damped poles put eigenvalues of ``H`` within the candidate threshold of the
    axis): the points are evaluated in rounds of :data:`CROSSING_ROUND`, those whose
    candidates lie nearest the axis first, until a round finds a value above ``gamma``.
    Any value above ``gamma`` is a larger lower bound; the iteration goes on from it.
    """
    mids = np.concatenate([cand, 0.5 * (cand[:-1] + cand[1:])])
    if a.shape[0] < START_MIN_STATES or mids.size <= CROSSING_ROUND:
        vals = _sigma_max(a, b, c, d, mids)
        j = int(np.argmax(vals))
        return float(vals[j]), float(mids[j])
    near = np.concatenate([closeness, np.maximum(closeness[:-1], closeness[1:])])
    order = np.argsort(near, kind="stable")
    best, where = -math.inf, math.nan
    for start in range(0, order.size, CROSSING_ROUND):
        pts = mids[order[start:start + CROSSING_ROUND]]
        vals = _sigma_max(a, b, c, d, pts)
        j = int(np.argmax(vals))
        if vals[j] > best:
            best, where = float(vals[j]), float(pts[j])
        if best > gamma:
            break
    return best, where


def _prepare(A: ArrayLike, B: ArrayLike, C: ArrayLike, D: ArrayLike | None,
             dt: float | None, tol: Tolerances
             ) -> tuple[tuple[Array, Array, Array, Array], bool, bool]:
    """Validated, balanced, continuous-equivalent data; ``(data, discrete, stable)``."""
    discrete = checked_time_step(dt)
    a, b, c, d = state_space_matrices(A, B, C, D)
    stable, _ = stable_by_margin(a, discrete, tol)
    if not stable:
        return (a, b, c, d), discrete, False
    a, b, c, _ = balance_exactly(a, b, c)
    if discrete:
        a, b, c, d = _continuous_equivalent(a, b, c, d)
        a, b, c, _ = balance_exactly(a, b, c)
    return (a, b, c, d), discrete, True


def _to_frequency(w: float, dt: float | None) -> float:
    """A peak frequency of the continuous equivalent in the system's own time domain."""
    if dt is None:
        return w
    return 2.0 * math.atan(w) / float(dt) if math.isfinite(w) else math.pi / float(dt)


def hinf_norm(
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    D: ArrayLike | None = None,
    dt: float | None = None,
    *,
    rtol: float = 1e-10,
    max_iter: int = 100,
    tol: Tolerances | None = None,
) -> HinfNorm:
    """H-infinity norm by the Bruinsma-Steinbuch level-set iteration.

    Parameters
    ----------
    A, B, C : array_like, shapes (n, n), (n, m), (p, n)
    D : array_like, shape (p, m), optional
        Feedthrough (default zero).
    dt : float, optional
        ``None`` for continuous time, else the sample time.
    rtol : float
        Relative width of the final bracket: ``upper <= (1 + 2 rtol) lower``.
    max_iter : int
        Limit of Hamiltonian eigenvalue problems (convergence is quadratic; 3-6 is usual).
    tol : Tolerances, optional
        Stability margin for ``A``.

    Returns
    -------
    HinfNorm
        ``value = inf`` when ``A`` is not stable by more than the margin.

    Notes
    -----
    Start: ``lower = max sigma_max(G(j w))`` over ``w = inf`` (``D``) and the frequencies of
    :func:`start_frequencies` (``w = 0`` and the moduli and imaginary parts of the poles,
    from 200 states on of the 31 most lightly damped ones).  Step: at ``gamma = (1 + 2
    rtol) lower`` the candidate crossing frequencies ``w_1 < ... < w_k`` (Hamiltonian
    eigenvalues near the axis, see :data:`CANDIDATE_RTOL`) are found; ``sigma_max`` at
    every midpoint ``(w_i + w_(i+1)) / 2`` (and at each ``w_i``) gives the next lower bound
    (from 200 states on in rounds, nearest the axis first, until one exceeds ``gamma``:
    :func:`_level_crossed`).  When no candidate exists, or no evaluation exceeds ``gamma``
    (all candidates spurious), the norm lies in ``[lower, gamma]``.
    """
    tol_ = DEFAULT_TOLERANCES if tol is None else tol
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float)) or not (0.0 < rtol < 0.1):
        raise ModelError(f"rtol must be a number in (0, 0.1), found {rtol!r}")
    (a, b, c, d), _, stable = _prepare(A, B, C, D, dt, tol_)
    if not stable:
        return HinfNorm(math.inf, math.inf, math.inf, math.nan, 0, False)
    sd = float(np.linalg.norm(d, 2)) if d.size else 0.0
    eig = np.linalg.eigvals(a) if a.size else np.zeros(0, dtype=complex)
    start = start_frequencies(eig)
    values = _sigma_max(a, b, c, d, start)
    k = int(np.argmax(values))
    lower, w_peak = float(values[k]), float(start[k])
    if sd > lower:
        lower, w_peak = sd, math.inf
    if lower == 0.0:
        return HinfNorm(0.0, 0.0, 0.0, 0.0, 0, True)
    iterations = 0
    upper = math.inf
    while iterations < max_iter:
        gamma = (1.0 + 2.0 * rtol) * lower
        iterations += 1
        cand, closeness = _axis_candidates(_hamiltonian(a, b, c, d, gamma), CANDIDATE_RTOL)
        if cand.size == 0:
            upper = gamma
            break
        value, where = _level_crossed(a, b, c, d, cand, closeness, gamma)
        if value <= gamma:
            upper = gamma
            break
        lower, w_peak = value, where
    return HinfNorm(upper, lower, upper, _to_frequency(w_peak, dt), iterations, True)


def hinf_lower_bound_sweep(
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    D: ArrayLike | None = None,
    dt: float | None = None,
    *,
    points: int = 2000,
    frequencies: ArrayLike | None = None,
) -> FrequencyPeak:
    """Dense frequency sweep: ``max_w sigma_max(G(j w))``, a lower bound of the norm.

    Independent of the Hamiltonian: only frequency responses are evaluated (no bilinear
    transform; discrete time evaluates ``G(e^(j theta))`` directly).

    Parameters
    ----------
    A, B, C, D, dt
        As :func:`hinf_norm`.  ``A`` need not be stable (the value is then the peak of the
        frequency response on the grid, not a norm bound).
    points : int
        Grid size when ``frequencies`` is not given: continuous time ``w = 0`` and a
        logarithmic grid from ``1e-3 min|lambda|`` to ``1e3 max|lambda|``; discrete time a
        uniform grid of ``theta`` in ``[0, pi]``.  The pole moduli and imaginary parts (or
        angles) are always added.
    frequencies : array_like, optional
        Frequencies in rad per time unit to use instead of the grid.
    """
    checked_time_step(dt)  # validates dt; None is continuous time
    a, b, c, d = state_space_matrices(A, B, C, D)
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or points < 2:
        raise ModelError(f"points must be an integer >= 2, found {points!r}")
    a, b, c, _ = balance_exactly(a, b, c)
    eig = np.linalg.eigvals(a) if a.size else np.zeros(0, dtype=complex)
    if frequencies is not None:
        w = np.asarray(frequencies, dtype=float).ravel()
        if w.size == 0 or not np.all(np.isfinite(w)):
            raise ModelError("frequencies must be a nonempty array of finite numbers")
    elif dt is not None:
        theta = np.concatenate([np.linspace(0.0, math.pi, int(points)), np.abs(np.angle(eig))])
        w = theta / float(dt)
    else:
        mags = np.abs(eig[eig != 0])
        lo = GRID_WIDENING[0] * (float(mags.min()) if mags.size else 1.0)
        hi = GRID_WIDENING[1] * (float(mags.max()) if mags.size else 1.0)
        w = np.concatenate([[0.0], np.logspace(math.log10(lo), math.log10(hi), int(points)),
                            np.abs(eig), np.abs(eig.imag)])
    w = np.unique(w)
    if dt is not None:
        vals = _sigma_max_discrete(a, b, c, d, w * float(dt))
    else:
        vals = _sigma_max(a, b, c, d, w)
    k = int(np.argmax(vals))
    return FrequencyPeak(float(vals[k]), float(w[k]), int(w.size))


def _sigma_max_discrete(a: Array, b: Array, c: Array, d: Array, theta: Array) -> Array:
    """``sigma_max(C (e^(j theta) I - A)^-1 B + D)`` for every angle (batched)."""
    return _response_peaks(a, b, c, d, np.exp(1j * np.asarray(theta, dtype=float)))


def verify_gamma(
    A_cl: ArrayLike,
    B_cl: ArrayLike,
    C_cl: ArrayLike,
    D_cl: ArrayLike | None,
    gamma: float,
    dt: float | None = None,
    *,
    tol: Tolerances | None = None,
) -> bool:
    """Whether ``gamma`` is an upper bound of ``||C_cl (sI - A_cl)^-1 B_cl + D_cl||_inf``.

    True exactly when (i) ``A_cl`` is stable by more than the stability margin of ``tol``,
    (ii) ``sigma_max(D_cl) < gamma`` and (iii) no eigenvalue of the Hamiltonian of the
    module docstring (of the bilinear-transformed system in discrete time) lies within
    ``tol.stability_rtol * ||H||_2`` of the imaginary axis (Boyd, Balakrishnan & Kabamba
    1989, Theorem 1).  Conservative near the boundary: for ``gamma`` within about
    ``stability_rtol**2`` (relative) of the norm the eigenvalues of ``H`` split off the
    axis by less than the tolerance and the answer is False.  This is a floating-point
    test with a stated tolerance, not a proof.

    Parameters
    ----------
    A_cl, B_cl, C_cl, D_cl : array_like
        The system (``D_cl`` may be ``None``: zero).
    gamma : float
        Positive finite level.
    dt : float, optional
        ``None`` for continuous time, else the sample time.
    tol : Tolerances, optional
        Default :data:`~obscert.tolerances.DEFAULT_TOLERANCES`.
    """
    tol_ = DEFAULT_TOLERANCES if tol is None else tol
    if isinstance(gamma, bool) or not isinstance(gamma, (int, float, np.integer, np.floating)):
        raise ModelError(f"gamma must be a positive finite number, found {gamma!r}")
    if not (math.isfinite(float(gamma)) and float(gamma) > 0.0):
        raise ModelError(f"gamma must be a positive finite number, found {gamma!r}")
    (a, b, c, d), _, stable = _prepare(A_cl, B_cl, C_cl, D_cl, dt, tol_)
    if not stable:
        return False
    g = float(gamma)
    if d.size and not float(np.linalg.norm(d, 2)) < g:
        return False
    if a.shape[0] == 0 or b.shape[1] == 0 or c.shape[0] == 0:
        return True
    H = _hamiltonian(a, b, c, d, g)
    return _axis_frequencies(H, tol_.stability_rtol).size == 0
