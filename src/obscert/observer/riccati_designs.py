r"""Structured candidates for the design LMIs: Riccati and Lyapunov equations instead of an SDP.

Where the design LMI has a known solution in closed form, solving the LMI is wasted work:
an SDP with an ``n x n`` matrix variable costs about ``n^6`` flops per interior-point
iteration (:func:`obscert.lmi.sdp_cost.sdp_cost_estimate`), a Riccati equation ``n^3``.  The
candidates built here are verified by exactly the checks the SDP's result goes through
(:func:`obscert.observer.design_check.check_design_data` for decay designs,
:func:`obscert.observer.design_check.check_design` for H2 and H-infinity designs), so how a
gain was found never matters for the verdict; a candidate that fails them hands over to the
SDP (:mod:`obscert.observer.lmi_design`, :mod:`obscert.observer.h2_hinf`).

* **H2.**  The H2 LMI (:mod:`obscert.lmi.h2_solve`) minimises ``trace(W X_L)``; its infimum
  is attained by the Kalman gain, whose covariance is the stabilising solution ``X`` of the
  filter Riccati equation and the least covariance of any stabilising gain in the Loewner
  order, hence optimal for every weight ``W`` (B.D.O. Anderson, J.B. Moore, "Optimal
  Filtering", 1979, ch. 5): ``L = (X C' + G N) R^-1`` (discrete: the predictor gain).
  :func:`h2_candidate` takes it from :func:`obscert.filters.riccati.kalman_filter`.
* **H-infinity.**  With ``B_w = [G, 0]``, ``D_w = [0, I]`` and ``z = E e`` a gain with
  ``||T_zd||_inf < gamma`` exists iff the filter Riccati equation

      continuous:  A Y + Y A' - Y (C'C - E'E / gamma^2) Y + G G' = 0
      discrete:    Y = A (Y^-1 + C'C - E'E / gamma^2)^-1 A' + G G'

  has a stabilising solution ``Y >= 0`` (discrete also ``gamma^2 I - E Y E' > 0``); then
  ``L = Y C'`` (discrete ``L = A Yh C' (I + C Yh C')^-1``, ``Yh = Y + Y E' (gamma^2 I -
  E Y E')^-1 E Y``) reaches ``gamma`` (M. Green, D.J.N. Limebeer, "Linear Robust Control",
  1995, ch. 8 and 11; K. Zhou, J.C. Doyle, K. Glover, "Robust and Optimal Control", 1996,
  sec. 16.8).  The continuous equation is solved from the stable invariant subspace of its
  Hamiltonian ``[[A', -(C'C - E'E/gamma^2)], [-G G', -A]]`` by an ordered real Schur form
  (A.J. Laub, IEEE TAC 24(6), 1979) on balanced data; the discrete one by SciPy's
  ``solve_discrete_are`` with the indefinite weight ``diag(I, -gamma^2 I)``.  The least
  level is bracketed from the level of the Kalman gain (the limit ``gamma -> inf``) and
  bisected on the solvability test (:func:`hinf_candidate`) to the relative width
  :data:`HINF_RTOL`; the gain is taken slightly above the least solvable level found
  (:data:`HINF_BACKOFFS`), as the LMI route backs off its optimum.
* **Decay.**  A rate ``a`` (continuous) by the filter CARE of the shifted balanced pair
  ``(A + a I, C)``, a factor ``rho`` (discrete) by the DARE of ``(A / rho, C)``, in the
  observability staircase of the pair; the closed-form Lyapunov matrix of
  :func:`obscert.certify.lyapunov_pair.lyapunov_candidate` first, then the Lyapunov matrix of
  that gain's closed loop (:func:`obscert.certify.lyapunov_pair.closed_loop_candidate`)
  (:func:`decay_candidate`).

Only single-system designs without a gain bound, pole region or rate maximisation have
such a route; everything else goes to the SDP.  Every decision here is a deterministic
floating-point test on a candidate search, never a verdict.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..system import LinearSystem

__all__ = ["RiccatiCandidate", "h2_candidate", "hinf_candidate", "hinf_filter_gain",
           "decay_candidate", "HINF_RTOL", "HINF_BACKOFFS", "HINF_MAX_HALVINGS",
           "HAMILTONIAN_SEPARATION_RTOL", "HAMILTONIAN_MAX_COND", "RICCATI_CANDIDATE_RTOL"]

LEVEL_DOUBLINGS = 10
"""Doublings of the H-infinity level above the norm tried for a solvable Riccati equation."""

GAMMA_MARGINS = (0.0, 1e-9, 1e-6)
"""Relative margins above the computed H-infinity norm tried as the level a gain is verified at."""

Array = NDArray[np.float64]

HINF_RTOL = 1e-4
"""Relative width ``gamma_hi / gamma_lo - 1`` at which the bisection of :func:`hinf_candidate`
stops."""

HINF_BACKOFFS = (1e-4, 1e-3, 1e-2, 3e-2, 1e-1, 3e-1, 1.0)
"""The gain is computed at ``(1 + b)`` times the least solvable level found, for the first
``b`` of these whose closed loop has a level confirmed by
:func:`obscert.filters.hinf.verify_gamma` (the LMI route backs off its optimum by
:data:`obscert.lmi.hinf_observer.HINF_BACKOFF` alike).  At the infimum the Riccati solution is
unbounded, and close to it the central gain is large: the stability and axis tests of
:func:`~obscert.filters.hinf.verify_gamma`, whose tolerances are relative to the norms of
the closed loop and of its Hamiltonian, then cannot confirm a level (a 6-state example:
``||L|| ~ 2e4`` at ``1e-4`` above the optimum, confirmed from ``1e-3``; the CD player
benchmark, whose slowest mode ``-0.024`` no gain moves: confirmed from ``1e-1``, where
``||L|| ~ 6e3``)."""

HINF_MAX_HALVINGS = 60
"""Upper limit of the halvings of the level that look for an unsolvable one below the
Kalman gain's level (``2^-60``: far below any level a gain can reach)."""

HAMILTONIAN_SEPARATION_RTOL = 1e-9
"""The selected Hamiltonian eigenvalues must lie left of ``-HAMILTONIAN_SEPARATION_RTOL
||H||_1``; closer ones count as on the imaginary axis (no stabilising solution)."""

HAMILTONIAN_MAX_COND = 1e12
"""Largest condition number of the basis block ``U1`` from which ``Y = U2 U1^-1`` is taken."""

RICCATI_CANDIDATE_RTOL = 1e-8
"""A Riccati solution is accepted by the level search when its relative residual is at
most this and its most negative eigenvalue is at least ``-RICCATI_CANDIDATE_RTOL ||Y||``."""


@dataclass(frozen=True, eq=False)
class RiccatiCandidate:
    """An unverified gain from a Riccati or Lyapunov route, and how it was found.

    Attributes
    ----------
    objective : str
        ``"h2"``, ``"hinf"`` or ``"decay"``.
    method : str
        ``"kalman"`` (filter CARE/DARE), ``"hinf-hamiltonian"`` / ``"hinf-dare"`` (the
        H-infinity filter Riccati equation), ``"structure+riccati"`` /
        ``"structure-gain+lyapunov"`` (decay, see
        :mod:`obscert.certify.lyapunov_pair`).
    L, P : ndarray or None
        Gain and (decay only) Lyapunov matrix in original coordinates; ``None`` with
        ``note`` saying why when no candidate was built.
    bound : float or None
        ``"h2"``: the cost ``trace(W X_L)`` (:func:`obscert.filters.h2_norm.h2_norm_observer`);
        ``"hinf"``: the level at which the gain was computed (the design's confirmed
        ``gamma`` comes from the closed loop); ``"decay"``: the rate.
    solves : int
        Riccati equations solved (Hamiltonian Schur forms and DAREs of the level search
        included).
    levels : tuple of (float, bool)
        ``"hinf"``: every level tried and whether the Riccati equation was solvable there.
    note : str
        What was done, or why no candidate exists.
    """

    objective: str
    method: str
    L: Array | None
    P: Array | None
    bound: float | None
    solves: int
    levels: tuple[tuple[float, bool], ...]
    note: str

    @property
    def ok(self) -> bool:
        """A gain was built (it is still unverified)."""
        return self.L is not None

    def to_dict(self) -> dict[str, Any]:
        """Summary for the design's ``verification`` record (no matrices)."""
        return {"objective": self.objective, "method": self.method, "bound": self.bound,
                "solves": self.solves, "levels": [[g, ok] for g, ok in self.levels],
                "note": self.note}


def _none(objective: str, method: str, note: str, solves: int = 0,
          levels: tuple[tuple[float, bool], ...] = ()) -> RiccatiCandidate:
    return RiccatiCandidate(objective, method, None, None, None, solves, levels, note)


# --------------------------------------------------------------------------- H2
def h2_candidate(sys: LinearSystem, *, G: Array, Q: Array, R: Array, N: Array | None,
                 weight: Array | None) -> RiccatiCandidate:
    """The Kalman gain as the H2 design's candidate.

    Parameters
    ----------
    sys : LinearSystem
    G, Q, R, N, weight : ndarray or None
        As :func:`obscert.observer.h2_hinf.h2_design` (``G`` already resolved).

    Returns
    -------
    RiccatiCandidate
        ``bound`` is ``trace(W X_L)`` of the Kalman gain recomputed from one Lyapunov
        equation (the number :func:`obscert.observer.design_check.check_design` compares);
        no gain when :func:`obscert.filters.riccati.kalman_filter` raises or its solution
        fails a post-solve check (the reason is the note).
    """
    from ..filters.h2_norm import h2_norm_observer
    from ..filters.kalman_data import RiccatiError
    from ..filters.riccati import kalman_filter

    try:
        kf = kalman_filter(sys, Q, R, G, N, throw=False)
    except RiccatiError as exc:
        return _none("h2", "kalman", f"no Kalman gain: {exc}", 1)
    if not kf.ok:
        return _none("h2", "kalman", f"the Kalman solution failed its checks: {kf.reason}", 1)
    L = np.asarray(kf.L, dtype=float)
    cov = h2_norm_observer(sys.A, sys.C, L, G, Q, R, N, sys.dt, weight)
    if not cov.stable:
        return _none("h2", "kalman", "the Kalman gain's covariance equation has no solution", 1)
    return RiccatiCandidate("h2", "kalman", L, None, float(cov.value), 1 + kf.newton_steps, (),
                            f"Kalman gain (residual {kf.residual:.2e}, "
                            f"{kf.newton_steps} Newton step(s))")


# --------------------------------------------------------------------------- H-infinity
def _stable(F: Array, discrete: bool) -> bool:
    eig = np.linalg.eigvals(F)
    return bool(np.all(np.isfinite(eig))) and (
        bool(np.max(np.abs(eig)) < 1.0) if discrete else bool(np.max(eig.real) < 0.0))


def _psd_enough(Y: Array) -> bool:
    if not np.all(np.isfinite(Y)):
        return False
    scale = float(np.linalg.norm(Y, 2))
    return bool(float(np.linalg.eigvalsh(Y)[0]) >= -RICCATI_CANDIDATE_RTOL * scale)


def _hamiltonian_solution(A: Array, S: Array, W: Array) -> Array | None:
    """Stabilising ``Y`` of ``A Y + Y A' - Y S Y + W = 0`` (``S``, ``W`` symmetric), or None.

    Ordered real Schur form of ``H = [[A', -S], [-W, -A]]`` with the left half plane first;
    ``Y = U2 U1^-1`` from the first ``n`` Schur vectors (Laub 1979).  None when the split is
    not ``n / n``, an eigenvalue lies within :data:`HAMILTONIAN_SEPARATION_RTOL` ``||H||_1``
    of the imaginary axis, ``U1`` is ill-conditioned (:data:`HAMILTONIAN_MAX_COND`) or ``Y``
    is not finite.
    """
    n = A.shape[0]
    H = np.block([[A.T, -S], [-W, -A]])
    if not np.all(np.isfinite(H)):
        return None
    try:
        T, Z, sdim = sla.schur(H, output="real", sort="lhp")
    except (np.linalg.LinAlgError, ValueError):
        return None
    if sdim != n:
        return None
    scale = float(np.abs(H).sum(axis=0).max())
    if not float(np.linalg.eigvals(T[:n, :n]).real.max()) < -HAMILTONIAN_SEPARATION_RTOL * scale:
        return None
    U1, U2 = Z[:n, :n], Z[n:, :n]
    sv = np.linalg.svd(U1, compute_uv=False)
    if not sv[-1] > sv[0] / HAMILTONIAN_MAX_COND:
        return None
    Y = np.linalg.solve(U1.T, U2.T).T
    Y = 0.5 * (Y + Y.T)
    return Y if np.all(np.isfinite(Y)) else None


@dataclass(frozen=True, eq=False)
class _HinfData:
    """H-infinity filter data; continuous time in the balanced state coordinates ``x = d z``."""

    A: Array
    C: Array
    G: Array
    E: Array
    d: Array
    discrete: bool


def _hinf_data(sys: LinearSystem, G: Array, E: Array) -> _HinfData:
    from ..structure.balance import balance_pair

    d = np.asarray(balance_pair(sys.A, sys.C).state_scale, dtype=float)
    if sys.discrete:  # SciPy's DARE balances its own pencil
        d = np.ones(sys.n)
    A = (np.asarray(sys.A) * d[None, :]) / d[:, None]
    return _HinfData(A, np.asarray(sys.C) * d[None, :], np.asarray(G, float) / d[:, None],
                     np.asarray(E, float) * d[None, :], d, sys.discrete)


def _hinf_gain(data: _HinfData, gamma: float) -> Array | None:
    """The gain of the H-infinity filter Riccati equation at ``gamma`` (original
    coordinates), or None when the equation has no acceptable stabilising solution."""
    A, C, G, E = data.A, data.C, data.G, data.E
    W = G @ G.T
    EE = E.T @ E / gamma**2
    if data.discrete:
        p, q = C.shape[0], E.shape[0]
        H = np.vstack([C, E])
        Re = np.diag(np.concatenate([np.ones(p), np.full(q, -gamma**2)]))
        try:
            Y = sla.solve_discrete_are(A.T, H.T, W, Re)
        except (np.linalg.LinAlgError, ValueError):
            return None
        Y = 0.5 * (Y + Y.T)
        if not _psd_enough(Y):
            return None
        M = gamma**2 * np.eye(q) - E @ Y @ E.T
        try:
            np.linalg.cholesky(0.5 * (M + M.T))
            Yh = Y + Y @ E.T @ np.linalg.solve(M, E @ Y)
            Yh = 0.5 * (Yh + Yh.T)
            L = np.linalg.solve(np.eye(p) + C @ Yh @ C.T, C @ Yh @ A.T).T
        except np.linalg.LinAlgError:
            return None
        K = A @ Y @ H.T
        Ric = A @ Y @ A.T - Y - K @ np.linalg.solve(Re + H @ Y @ H.T, K.T) + W
    else:
        Y = _hamiltonian_solution(A, C.T @ C - EE, W)
        if Y is None or not _psd_enough(Y):
            return None
        L = Y @ C.T
        Ric = A @ Y + Y @ A.T - Y @ (C.T @ C - EE) @ Y + W
    size = float(np.linalg.norm(A, 2) * np.linalg.norm(Y, 2) + np.linalg.norm(W, 2)
                 + np.linalg.norm(Y @ C.T, 2) ** 2 + np.linalg.norm(Y @ E.T, 2) ** 2 / gamma**2)
    if not (np.all(np.isfinite(L)) and float(np.linalg.norm(Ric, 2)) <= RICCATI_CANDIDATE_RTOL * size):
        return None
    if not _stable(A - L @ C, data.discrete):
        return None
    return np.asarray(L * data.d[:, None], dtype=float)


def hinf_filter_gain(sys: LinearSystem, G: Array, E: Array, gamma: float) -> Array | None:
    """The H-infinity filter gain at the level ``gamma`` (module docstring), or None.

    None when the filter Riccati equation has no stabilising solution ``Y >= 0`` (discrete:
    with ``gamma^2 I - E Y E' > 0``) that passes the floating-point tests (residual and
    definiteness at :data:`RICCATI_CANDIDATE_RTOL`, the Hamiltonian's split clear of the
    axis) or its gain does not make ``A - L C`` stable.  A floating-point test, not a proof:
    the level of a gain is confirmed only by :func:`obscert.filters.hinf.verify_gamma`.
    """
    return _hinf_gain(_hinf_data(sys, G, E), float(gamma))


def hinf_candidate(sys: LinearSystem, *, G: Array, E: Array) -> RiccatiCandidate:
    """Near-optimal H-infinity gain by bisection of the level on Riccati solvability.

    1. The Kalman gain of ``W = G G'``, ``R = I`` (the limit ``gamma -> inf``) and its
       closed-loop norm ``gamma_K`` (:func:`obscert.filters.hinf.hinf_norm`): every level
       above ``gamma_K`` is solvable (doubled, at most ten times, until the test agrees).
    2. Halving from there until a level is not solvable (at most
       :data:`HINF_MAX_HALVINGS`), then bisection of ``log gamma`` to the relative width
       :data:`HINF_RTOL`.
    3. For each backoff ``b`` of :data:`HINF_BACKOFFS` in turn, the gain at ``(1 + b)``
       times the least solvable level and the first level that
       :func:`obscert.filters.hinf.verify_gamma` confirms for its closed loop among its
       computed norm, that norm raised by ``1e-9`` and ``1e-6`` (relative), and the level of
       the gain: ``bound``; the first backoff with a confirmed level ends the search.

    Parameters
    ----------
    sys : LinearSystem
    G : ndarray, shape (n, g)
        Process disturbance input (``B_w = [G, 0]``, ``D_w = [0, I]``).
    E : ndarray, shape (q, n)
        Performance output ``z = E e``.

    Returns
    -------
    RiccatiCandidate
        ``levels`` lists every level tried; no gain, with the reason, when the Kalman
        gain does not exist or no level is solvable; ``bound`` None when no level of the
        gain's closed loop is confirmed.
    """
    from ..filters.h2_norm import error_system
    from ..filters.hinf import hinf_norm, verify_gamma
    from ..filters.kalman_data import RiccatiError
    from ..filters.riccati import kalman_filter

    method = "hinf-dare" if sys.discrete else "hinf-hamiltonian"
    G = np.asarray(G, dtype=float)
    E = np.asarray(E, dtype=float)
    Bw = np.hstack([G, np.zeros((sys.n, sys.p))])
    Dw = np.hstack([np.zeros((sys.p, G.shape[1])), np.eye(sys.p)])
    try:
        kf = kalman_filter(sys, np.eye(G.shape[1]), np.eye(sys.p), G, throw=False)
    except RiccatiError as exc:
        return _none("hinf", method, f"no Kalman gain to start the level search from: {exc}", 1)
    norm_k = hinf_norm(*error_system(sys.A, sys.C, np.asarray(kf.L), Bw, Dw, E), sys.dt)
    if not (kf.ok and math.isfinite(norm_k.upper) and norm_k.upper > 0.0):
        return _none("hinf", method, "the Kalman gain gives no finite starting level"
                     + (f" ({kf.reason})" if kf.reason else ""), 1)
    data = _hinf_data(sys, G, E)
    levels: list[tuple[float, bool]] = []
    gains: dict[float, Array] = {}

    def solvable(gamma: float) -> bool:
        L = _hinf_gain(data, gamma)
        levels.append((gamma, L is not None))
        if L is not None:
            gains[gamma] = L
        return L is not None

    hi = norm_k.upper * (1.0 + HINF_RTOL)
    for _ in range(LEVEL_DOUBLINGS):
        if solvable(hi):
            break
        hi *= 2.0
    else:
        return _none("hinf", method, "the filter Riccati equation is not solvable even above "
                     "the Kalman gain's level", 1 + len(levels), tuple(levels))
    lo = hi
    for _ in range(HINF_MAX_HALVINGS):
        lo = 0.5 * hi
        if not solvable(lo):
            break
        hi = lo
    while hi / lo - 1.0 > HINF_RTOL:
        mid = math.sqrt(hi * lo)
        if solvable(mid):
            hi = mid
        else:
            lo = mid
    L, level, gamma = None, hi, None
    for backoff in HINF_BACKOFFS:
        trial = hi * (1.0 + backoff)
        if not solvable(trial):
            continue
        L, level = gains[trial], trial
        a, b, c, d = error_system(sys.A, sys.C, L, Bw, Dw, E)
        norm = hinf_norm(a, b, c, d, sys.dt)
        tries = [] if not math.isfinite(norm.upper) else [norm.upper * (1.0 + k) for k in
                                                         GAMMA_MARGINS]
        gamma = next((x for x in tries + [trial] if verify_gamma(a, b, c, d, x, sys.dt)), None)
        if gamma is not None:
            break
    if L is None:
        L, level = gains[hi], hi
    note = (f"least solvable level in [{lo:.6g}, {hi:.6g}] (Kalman gain's level "
            f"{norm_k.upper:.6g}); gain at {level:.6g}" + (
                "" if gamma is not None else
                "; no level of its closed loop is confirmed by verify_gamma"))
    return RiccatiCandidate("hinf", method, L, None, gamma, 1 + len(levels), tuple(levels), note)


# --------------------------------------------------------------------------- decay
def decay_candidate(sys: LinearSystem, report: Any, rate: float) -> tuple[RiccatiCandidate, Any]:
    """A verified decay design from the shifted Riccati route, or the last failure.

    The closed-form candidate of :func:`obscert.certify.lyapunov_pair.lyapunov_candidate`
    (CARE of ``(A11 + a I, C1)``, DARE of ``(A11 / rho, C1)`` in the balanced
    observability staircase, when the unobservable part leaves room for the rate), then
    the same gain with the Lyapunov matrix of its closed loop
    (:func:`obscert.certify.lyapunov_pair.closed_loop_candidate`); each is checked by
    :func:`obscert.observer.design_check.check_design_data`.

    Parameters
    ----------
    sys : LinearSystem
    report : ObservabilityReport
        Structure of ``sys`` (:func:`obscert.structure.observability`).
    rate : float
        ``a >= 0`` (continuous) or ``0 < rho <= 1`` (discrete).

    Returns
    -------
    (RiccatiCandidate, DesignCheck or None)
        The first candidate whose check is ok, else the last one tried and its check
        (``None`` when no candidate could be built).
    """
    from ..certify.lyapunov_pair import closed_loop_candidate, decay_headroom, lyapunov_candidate
    from .design_check import check_design_data

    room = decay_headroom(report)
    if not (room < rate if sys.discrete else room > rate):
        return _none("decay", "structure+riccati", f"the unobservable part leaves no room for "
                     f"the rate {rate:g} (its bound {room:.6g})"), None
    last: tuple[RiccatiCandidate, Any] = (_none("decay", "structure+riccati", "not built"), None)
    cand = lyapunov_candidate(report, rate)
    L = cand.L
    for attempt in range(2):
        if attempt == 1:
            if L is None:
                break
            cand = closed_loop_candidate(report, rate, L)
        if cand.P is None or cand.L is None:
            last = (_none("decay", cand.note, cand.note, 1), None)
            continue
        chk = check_design_data((sys,), "decay", cand.P, cand.L, rate=rate)
        found = RiccatiCandidate("decay", cand.note, np.asarray(cand.L), np.asarray(cand.P),
                                 rate, 1, (), cand.note if chk.ok else
                                 f"{cand.note}: failed verification: {chk.reason}")
        last = (found, chk)
        if chk.ok:
            break
    return last
