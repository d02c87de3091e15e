r"""The proven robustness radius of one observer gain, and the distance bracket of a design.

A gain ``L`` of ``x_hat' = A x_hat + L (y - C x_hat)`` keeps the error dynamics
``F = A - L C`` stable for every perturbation ``[dA; dC]`` of the balanced pair with
``||[dA; dC]||_2 < r(L) = 1 / ||(sI - F)^{-1} [I, -L]||_inf`` (the complex stability radius
of Hinrichsen and Pritchard, Systems & Control Letters 7 (1986) 1-10), since the perturbed
error dynamics are ``F + [I, -L] [dA; dC]``.  A radius is *proven* for the gain by the
bounded-real inequality of :func:`obscert.verify.verify_bounded_real` on the exactly scaled
pair (:mod:`obscert.distance.pair`; ``L_s = D^-1 L E``, time scaling leaves it
unchanged), continuous time

.. math:: -\big(F_s^T P + P F_s + \delta^2 I + P B B^T P\big) > 0,\quad P > 0,\quad
          B = [I, -L_s],

discrete time its Stein analogue, verified in rigorous floating point.  Only the gain is
given; the certificate matrix is a candidate tried in this order, until one proves
:data:`GOOD_ENOUGH` of the computed radius ``1 / h``, ``h = ||(sI - F_s)^{-1} B||_inf``
(level-set method, :func:`obscert.observer.gain_riccati.radius_norm`):

* a stored matrix (``Y``) of the same certificate, when re-checking (after rounding the
  gain for an export, :mod:`obscert.export.rounding`);
* the Newton-refined stabilising solutions of the bounded-real Riccati equation of the
  fixed gain at ``gamma = kappa h`` for ``kappa`` slightly above 1, continuous and discrete
  time (:mod:`obscert.observer.gain_riccati`): the proven radius is then close to
  ``1 / (kappa h)``;
* the fallbacks of :mod:`obscert.distance.gamma_iteration` (the unrefined Riccati solution and
  the scaled Lyapunov solution, continuous time; the Stein solution
  ``Y = F Y F' + B B' + I``, discrete time);
* in continuous time, the design's own Lyapunov matrix in the scaled coordinates
  (``P_s = D P D``) times the factor ``t = lambda_min(M) / (2 lambda_max(P_s B B' P_s))``,
  ``M = -(F_s' P_s + P_s F_s)``, which maximises the radius ``t lambda_min(M) - t^2
  lambda_max(...)`` this bound gives.

Every candidate is only a candidate; what counts is the verified inequality.  The proven
radius is the ``lower`` end of the design's :class:`~obscert.certify.DistanceBracket`
(:func:`design_distance`; with several vertices the smallest of the radii at each): ``r(L)
<= d`` for every gain, and the ``upper`` end is a verified witness perturbation of the pair
at a few boundary points (:mod:`obscert.observer.quick_witness`), so the bracket says how
close the design's gain comes to what any gain can do.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen
from ..distance.bounded_real import BoundedRealCheck, best_delta_estimate, verify_bounded_real
from ..distance.bracket import DistanceBracket, pair_scales
from ..distance.evidence import EvidenceKind, RobustEvidence, check_robust_evidence
from ..distance.gamma_iteration import append_fixed_gain_candidates
from ..distance.pair import ScaledPair, scaled_pair
from ..errors import ModelError
from ..system import LinearSystem, as_real_matrix
from .gain_riccati import radius_norm, riccati_candidates

__all__ = ["GainRadius", "gain_radius", "design_distance", "check_gain_evidence",
           "plain_rate_of", "scaled_gain"]

Array = NDArray[np.float64]

STORED_LABEL = "stored certificate matrix"
GOOD_ENOUGH = 0.9
"""Candidates are tried until one proves this fraction of the computed stability radius."""


@dataclass(frozen=True, eq=False)
class GainRadius:
    """The proven robustness radius of one gain (:func:`gain_radius`).

    Attributes
    ----------
    check : BoundedRealCheck or None
        The search of the best verified candidate (``None``: no candidate at all, or the
        first candidate was proven directly at its estimated level, see ``evidence``).
    evidence : RobustEvidence or None
        The stored form of that proof (``kind = "bounded-real"``), re-checkable by
        :func:`check_gain_evidence`; ``None`` when nothing was proven.
    pair : ScaledPair
    label : str
        Which candidate proved it, or why none did.
    reference : float
        The computed (not proven) relative stability radius of the gain,
        ``1 / (||(sI - F_s)^{-1} [I, -L_s]||_inf ||[A_s; C_s]||_2)``: what the proof aims at.
    """

    check: BoundedRealCheck | None
    evidence: RobustEvidence | None
    pair: ScaledPair
    label: str
    reference: float = 0.0

    @property
    def radius(self) -> float:
        """Proven relative radius (``check.delta_rel``; 0 when nothing was proven)."""
        return float(self.evidence.lower) if self.evidence is not None else 0.0


def plain_rate_of(sys: LinearSystem) -> float:
    """The rate of plain detectability: 0 (continuous time) or 1 (discrete time)."""
    return 1.0 if sys.discrete else 0.0


def scaled_gain(L: ArrayLike, pair: ScaledPair) -> Array:
    """``L_s = D^-1 L E`` for the scaled pair, proven exact (the round trip gives ``L`` back).

    Raises
    ------
    ModelError
        If ``L`` has the wrong shape or the scaling under- or overflows.
    """
    n, p = pair.n, int(pair.C.shape[0])
    l_ = as_real_matrix("L", L, (n, p))
    d, e = np.asarray(pair.state_scale), np.asarray(pair.output_scale)
    l_s = (l_ * e[None, :]) / d[:, None]
    if not np.array_equal((l_s * d[:, None]) / e[None, :], l_):
        raise ModelError("matrix L cannot be scaled exactly in binary64 (an entry under- or "
                         "overflows); its robustness radius cannot be proven")
    return l_s


def _own_lyapunov(F: Array, L_s: Array, P: Array, d: Array) -> Array | None:
    """The design's ``P`` in the scaled coordinates, scaled for the bounded-real form."""
    P_s = (P * d[None, :]) * d[:, None]
    P_s = 0.5 * (P_s + P_s.T)
    n = F.shape[0]
    B = np.hstack([np.eye(n), -L_s])
    M = -(F.T @ P_s + P_s @ F)
    m = float(np.linalg.eigvalsh(0.5 * (M + M.T))[0])
    w = float(np.linalg.norm(P_s @ B, 2)) ** 2
    if not (m > 0 and w > 0 and math.isfinite(m) and math.isfinite(w)):
        return None
    Y = (m / (2.0 * w)) * P_s
    return 0.5 * (Y + Y.T) if np.all(np.isfinite(Y)) else None


def _candidates(pair: ScaledPair, L_s: Array, P: Array | None, Y: ArrayLike | None,
                h: float) -> Iterator[tuple[str, Array]]:
    """Certificate candidates, best expected first (generated lazily: the caller stops at a
    radius close to ``1 / h``)."""
    As, Cs = np.asarray(pair.A), np.asarray(pair.C)
    n = As.shape[0]
    if Y is not None:
        yield STORED_LABEL, np.asarray(Y, dtype=float)
    F = As - L_s @ Cs
    if not math.isfinite(h):
        return
    yield from riccati_candidates(F, L_s, pair.discrete, h)
    B = np.hstack([np.eye(n), -L_s])
    fixed: list[tuple[str, Array, Array]] = []
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            append_fixed_gain_candidates(F, B, B @ B.T, L_s, pair.discrete, fixed)
    except (np.linalg.LinAlgError, ValueError, ModelError):
        pass
    yield from ((label, Yc) for label, Yc, _ in fixed)
    if P is not None and not pair.discrete:
        try:
            own = _own_lyapunov(F, L_s, np.asarray(P, dtype=float), np.asarray(pair.state_scale))
        except np.linalg.LinAlgError:
            own = None
        if own is not None:
            yield "the design's own Lyapunov matrix, scaled", own


def gain_radius(sys: LinearSystem, L: ArrayLike, *, P: ArrayLike | None = None,
                Y: ArrayLike | None = None, pair: ScaledPair | None = None) -> GainRadius:
    """Prove a robustness radius for the observer gain ``L`` of ``sys`` (module docstring).

    Parameters
    ----------
    sys : LinearSystem
    L : array_like, shape (n, p)
        The gain in the original coordinates.
    P : array_like, optional
        The design's Lyapunov matrix (original coordinates), one more candidate in
        continuous time.
    Y : array_like, optional
        A certificate matrix of the scaled pair tried first (exactly symmetric).
    pair : ScaledPair, optional
        The scaled pair of ``sys`` (:func:`obscert.distance.pair.scaled_pair`), if
        already computed.

    Returns
    -------
    GainRadius
        ``radius`` is the proven lower bound of the relative distance (to the norm of the
        balanced pair) within which every pair is stabilised by ``L``; ``reference`` the
        computed (not proven) stability radius ``1 / (h ||[A_s; C_s]||)``.  Candidates are
        tried in order until one proves at least :data:`GOOD_ENOUGH` of ``reference``.

    Raises
    ------
    ModelError
        For an ``L`` of the wrong shape or one that cannot be scaled exactly.
    """
    if pair is None:
        pair = scaled_pair(sys.A, sys.C, discrete=sys.discrete)
    L_s = scaled_gain(L, pair)
    F = np.asarray(pair.A) - L_s @ np.asarray(pair.C)
    ev = np.linalg.eigvals(F)
    stable = bool(np.all(np.abs(ev) < 1.0) if pair.discrete else np.all(ev.real < 0.0))
    h = radius_norm(F, L_s, pair.discrete) if stable else math.inf
    nu = float(np.linalg.norm(np.vstack([pair.A, pair.C]), 2))
    reference = 1.0 / (h * nu) if math.isfinite(h) and h > 0 and nu > 0 else 0.0
    best: tuple[str, Array, BoundedRealCheck] | None = None
    last = "no candidate: the closed loop A - L C is not stable"
    for label, Yc in _candidates(pair, L_s, None if P is None else np.asarray(P, float), Y, h):
        if label != STORED_LABEL:
            direct = _direct_evidence(sys, pair, Yc, L_s)
            if direct is not None and direct.lower >= GOOD_ENOUGH * reference:
                return GainRadius(None, direct, pair, label, reference)
        try:
            chk = verify_bounded_real(sys.A, sys.C, Yc, L_s, state_scale=pair.state_scale,
                                      output_scale=pair.output_scale,
                                      time_scale=pair.time_scale, dt=sys.dt)
        except ModelError as exc:  # a candidate that is not exactly symmetric or not finite
            last = f"{label}: {exc}"
            continue
        if chk.ok and (best is None or chk.delta_scaled > best[2].delta_scaled):
            best = (label, Yc, chk)
        elif not chk.ok:
            last = f"{label}: {chk.reason}"
        # a stored matrix is re-checked and kept if best, but never ends the search: it is
        # about another gain (before rounding) and may prove less than this gain's own
        if (best is not None and label != STORED_LABEL
                and best[2].delta_rel >= GOOD_ENOUGH * reference):
            break
    if best is None:
        return GainRadius(None, None, pair, last, reference)
    label, Yc, chk = best
    evidence = _storable(sys, pair, Yc, L_s, chk)
    if evidence is None:
        return GainRadius(chk, None, pair, f"{label}: the proven radius does not re-verify as "
                                           "stored", reference)
    return GainRadius(chk, evidence, pair, label, reference)


def _direct_evidence(sys: LinearSystem, pair: ScaledPair, Y: Array, L_s: Array
                     ) -> RobustEvidence | None:
    """Evidence at the level just inside the floating-point estimate of the best radius of
    ``(Y, L_s)``, proven by one re-check as stored
    (:func:`obscert.distance.evidence.check_robust_evidence`); ``None`` when it fails (the
    caller then searches the level with :func:`obscert.verify.verify_bounded_real`)."""
    if not (np.array_equal(Y, Y.T) and np.all(np.isfinite(Y))):
        return None
    est = best_delta_estimate(np.asarray(pair.A), np.asarray(pair.C), Y, L_s, pair.discrete)
    delta = est * math.sqrt(1.0 - 2.0**-16)
    if not (delta > 0 and math.isfinite(delta)):
        return None
    ev = RobustEvidence(EvidenceKind.BOUNDED_REAL, frozen(np.array(Y)), frozen(np.array(L_s)),
                        pair.state_scale, pair.output_scale, pair.time_scale, float(delta), 0.0)
    try:
        ok, _, lower = check_robust_evidence(ev, sys, plain_rate_of(sys))
    except ModelError:
        return None
    if not (ok and lower > 0):
        return None
    return RobustEvidence(ev.kind, ev.Y, ev.L, ev.state_scale, ev.output_scale, ev.time_scale,
                          ev.delta, lower)


def _storable(sys: LinearSystem, pair: ScaledPair, Y: Array, L_s: Array,
              chk: BoundedRealCheck) -> RobustEvidence | None:
    """Evidence whose explicit re-check (at its stored ``delta``) passes: the proven radius,
    or levels just inside the estimate (the proven radius may extend past the checked
    level by a margin that an explicit check at it can lose to rounding)."""
    levels = [float(chk.delta_scaled)] + [chk.estimate * math.sqrt(1.0 - s)
                                          for s in (2.0**-16, 2.0**-10, 2.0**-6, 2.0**-2)]
    for delta in levels:
        if not (delta > 0 and math.isfinite(delta)) or delta > chk.delta_scaled:
            continue
        ev = RobustEvidence(EvidenceKind.BOUNDED_REAL, frozen(np.array(Y)), frozen(np.array(L_s)),
                            pair.state_scale, pair.output_scale, pair.time_scale, float(delta),
                            0.0)
        ok, _, lower = check_robust_evidence(ev, sys, plain_rate_of(sys))
        if ok and lower > 0:
            return RobustEvidence(ev.kind, ev.Y, ev.L, ev.state_scale, ev.output_scale,
                                  ev.time_scale, ev.delta, lower)
    return None


def check_gain_evidence(ev: RobustEvidence, sys: LinearSystem, L: ArrayLike
                        ) -> tuple[bool, str, float]:
    """Re-prove stored gain evidence: ``(ok, reason, radius)``.

    The evidence must be about this gain (``ev.L == D^-1 L E`` exactly) and re-verify at
    its stored radius (:func:`obscert.distance.evidence.check_robust_evidence` at the plain
    rate).
    """
    if ev.kind != "bounded-real" or ev.L is None:
        return False, f"gain evidence must be a bounded-real certificate, found {ev.kind!r}", 0.0
    d, e = np.asarray(ev.state_scale), np.asarray(ev.output_scale)
    l_ = as_real_matrix("L", L, (sys.n, sys.p))
    if ev.L.shape != l_.shape or not np.array_equal((np.asarray(ev.L) * d[:, None]) / e[None, :],
                                                    l_):
        return False, "the robustness evidence is about another gain than the design's L", 0.0
    return check_robust_evidence(ev, sys, plain_rate_of(sys))


def design_distance(sys: LinearSystem, L: ArrayLike, P: ArrayLike | None = None,
                    vertices: tuple[LinearSystem, ...] = ()
                    ) -> tuple[DistanceBracket, tuple[RobustEvidence | None, ...]]:
    """The distance bracket of a design: ``lower`` the radius proven for ITS gain
    (:func:`gain_radius`; with ``vertices``, the smallest over the nominal system and every
    vertex, each measured on its own balanced pair), ``upper`` a verified witness
    perturbation of the nominal pair at a few boundary points
    (:func:`obscert.observer.quick_witness.quick_upper`).

    Returns
    -------
    (DistanceBracket, tuple of RobustEvidence or None)
        The bracket (relative to ``||[A_b; C_b]||_2``) and the evidence of the radius at
        the nominal system, then at each further vertex (``None`` where none was proven).

    Raises
    ------
    RuntimeError
        If the proven radius exceeded the proven witness bound (impossible unless a proof
        is flawed).
    """
    from .quick_witness import quick_upper

    pair = scaled_pair(sys.A, sys.C, discrete=sys.discrete)
    upper, lam, upper_method = quick_upper(sys, pair)
    got = gain_radius(sys, L, P=P, pair=pair)
    radii = [got.radius]
    evidence: list[RobustEvidence | None] = [got.evidence]
    for v in vertices:
        at = gain_radius(v, L)
        radii.append(at.radius)
        evidence.append(at.evidence)
    lower = min(radii)
    if got.evidence is not None:
        method = (f"design gain: bounded-real inequality verified in rigorous floating point "
                  f"for the design's L ({got.label})")
        if vertices:
            method += f"; the smallest of the radii at {len(radii)} vertices"
    else:
        method = f"no radius proven for the design's gain: {got.label}"
    if got.radius > upper:
        raise RuntimeError(f"internal error: proven radius {got.radius!r} of the design's gain "
                           f"exceeds the proven witness bound {upper!r}")
    bracket = DistanceBracket(float(lower), float(upper), pair.norm, frozen(pair.state_scale),
                              lam, method, upper_method, float(lower),
                              **pair_scales(pair))
    return bracket, tuple(evidence)
