"""``certify_detectability``: a verdict that stands only on verified evidence.

**Robust verdicts (default, ``robust=True``).**  The verdict is a statement about every
pair within the data's precision ``Tolerances.data_rtol`` of the balanced data (DESIGN.md,
verdict rules), decided by the proven bracket ``lower <= d <= upper`` of the relative
distance to non-detectability (:mod:`obscert.certify.robust_route`):

* "detectable" when a verified robust certificate (bounded-real inequality, or the global
  covering bound) proves ``lower > data_rtol`` (the evidence is ``cert.robust``).
  ``cert.P``/``cert.L`` are a Lyapunov certificate verified by
  :func:`obscert.verify.verify_lyapunov` (so ``decay_rate`` and ``margins`` keep their
  meaning): the structural candidate below, else the robust ``(P, L)`` mapped to the
  original coordinates (the structural one comes first because it is continuous in the
  data; the gamma-iteration's choice of candidate is not);
* "not_detectable" when a verified witness perturbation proves ``upper <= data_rtol``
  (marginal modes, ``lambda = 0`` or ``1`` up to rounding, are not detectable within the
  data's precision), or when the exact procedure proves it for the numbers given (an exact
  rational witness);
* "inconclusive" only when ``lower <= data_rtol < upper``; the reason gives the bracket and
  the ``data_rtol`` that would decide it.

At a requested rate ``a > 0`` (continuous) or ``rho < 1`` (discrete) the bracket is that of
the shifted pair ``(A + a I, C)`` resp. ``(A / rho, C)``: its distance to non-detectability
is the distance of ``(A, C)`` to the nearest pair for which no gain achieves the rate.  The
exact procedure's facts (``cert.exact``, ``notes``) are shown beside the robust verdict.
No LMI runs unless ``method="lmi"`` (then it supplies the Lyapunov ``(P, L)`` only).

**Fast verdicts about the binary64 numbers (``robust=False``).**
Decision procedure (DESIGN.md, verdict rules, before data precision):

1. Structure (:func:`obscert.structure.observability`): rank, unobservable spectrum, and a
   tolerance-based structural verdict.  This only chooses what to try.
2. Not detectable at the requested rate (an unobservable mode with ``Re lambda >= -a`` in
   continuous time, ``|lambda| >= rho`` in discrete time): build the witness from that
   mode and verify it (:func:`obscert.verify.verify_witness`; accepted when its backward
   error is below ``Tolerances.rank_rtol``, the same relative size the rank decision
   treats as zero).  Where the data have exact structure, the exact procedure
   (:mod:`obscert.structure.exact`) gives a rational witness, which is a proof.
3. Otherwise: candidate (P, L) by the fastest route (:mod:`obscert.certify.candidates`: Riccati
   on the observable part, then one Lyapunov equation), verified on the original data
   (:func:`obscert.verify.verify_lyapunov`); if that fails, the LMI on balanced,
   time-scaled data (:mod:`obscert.lmi.detectability`), verified the same way.
4. Anything unverified is "inconclusive", with every attempt and its outcome in the reason.

A rank decided within ``Tolerances.gap_warn`` of its threshold (``rank_evidence.fragile``)
is named in ``notes`` (and in the reason of an inconclusive verdict) with the rank of the
neighbouring decision; it never changes a verified verdict, which rests on its own evidence.
When the neighbouring decision puts a mode on or beyond the boundary, step 1 treats the
structure as near the boundary (the exact procedure runs for small ``n``).

The certified decay rate is then pushed up to what the verified (P, L) actually proves
(one more verification; the requested rate is kept if that fails).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._arrays import frozen
from .balanced_pair import scaled_pair, shifted_matrix
from .bracket import DistanceBracket
from .candidates import decay_headroom, lyapunov_candidate
from .certificate import DetectabilityCertificate, SolverRecord, Verdict, Witness
from .evidence import Perturbation, check_perturbation
from .robust_route import RobustOutcome, robust_outcome
from ..errors import ModelError
from ..structure.balance import nearest_power_of_two
from ..structure.observability import ObservabilityReport, observability
from ..structure.pbh import stability_of
from ..system import LinearSystem
from ..tolerances import DEFAULT_TOLERANCES, Tolerances, fmt_lower, fmt_upper
from ..verify.definiteness import norm2_upper
from ..verify.floating import down, up
from .. import verify as _verify

__all__ = ["certify_detectability", "EXACT_AUTO_MAX_N"]

#: Largest n for which the exact procedure runs automatically (near the boundary).
EXACT_AUTO_MAX_N = 40

_METHODS = ("auto", "lyapunov", "lmi")


def _requested_rate(decay_rate: float | None, discrete: bool) -> float:
    if decay_rate is None:
        return 1.0 if discrete else 0.0
    if isinstance(decay_rate, bool) or not isinstance(decay_rate, (int, float, np.floating)):
        raise ModelError(f"decay_rate must be a number or None, found {decay_rate!r}")
    r = float(decay_rate)
    if discrete:
        if not (0.0 < r <= 1.0):
            raise ModelError(f"decay_rate of a discrete-time system is a factor rho in (0, 1], found {r!r}")
    elif not (math.isfinite(r) and r >= 0.0):
        raise ModelError(f"decay_rate of a continuous-time system must be finite and >= 0, found {r!r}")
    return r


def _witness_margin(rate: float, discrete: bool) -> float:
    """Margin of :func:`obscert.verify.verify_witness` for "no gain achieves ``rate``".

    Continuous: ``Re lambda >= -a``; discrete: ``|lambda| >= rho = 1 - (1 - rho)``.
    """
    return 1.0 - rate if discrete else rate


def _shift_eig(lam: complex, rate: float, discrete: bool) -> complex:
    return lam / rate if discrete else lam + rate


# --------------------------------------------------------------------------- witnesses
def _float_witness(sys: LinearSystem, rep: ObservabilityReport, rate: float,
                   tol: Tolerances) -> tuple[Witness | None, str]:
    margin = rep.stability_margin
    bad = [m for m in rep.modes if not m.observable
           and stability_of(_shift_eig(m.value, rate, sys.discrete), margin, sys.discrete) is False]
    if not bad:
        return None, "no unobservable mode is clearly on the unstable side"
    worst = max(bad, key=lambda m: (abs(m.value) if sys.discrete else m.value.real))
    # the requested rate enters as the margin of the unstable side, on the unshifted data
    chk = _verify.verify_witness(sys.A, sys.C, worst.value, worst.vector, dt=sys.dt,
                                 margin=_witness_margin(rate, sys.discrete), tolerances=tol)
    if not chk.ok:
        return None, f"floating-point witness failed verification: {chk.reason}"
    v = np.asarray(worst.vector, dtype=complex)
    W = np.real(np.outer(v, v.conj()))
    return Witness(worst.value, frozen(v), chk.residual_eig, chk.residual_output,
                   chk.real_backward_error, False, frozen(W)), ""


def _exact_witness(sys: LinearSystem, ex: Any) -> Witness | None:
    if ex is None or ex.witness is None:
        return None
    lam, v = ex.witness
    if not _verify.verify_witness_exact(sys.A, sys.C, lam, v, dt=sys.dt):
        return None
    vf = np.array([float(x) for x in v], dtype=float)
    vf = vf / np.linalg.norm(vf)
    W = np.outer(vf, vf)
    return Witness(complex(float(lam)), frozen(vf.astype(complex)), 0.0, 0.0, 0.0, True,
                   frozen(W), (str(lam), tuple(str(x) for x in v)))


# --------------------------------------------------------------------------- (P, L)
@dataclass(frozen=True)
class _Verified:
    P: NDArray
    L: NDArray
    check: Any
    route: str


def _lmi_candidate(rep: ObservabilityReport, rate: float, settings: Any) -> tuple[NDArray | None, NDArray | None, str, str]:
    """Solve the detectability LMI on balanced, time-scaled data; map back."""
    from ..lmi.detectability import detectability_lmi

    bal = rep.balancing
    As, Cs = np.asarray(bal.A), np.asarray(bal.C)
    if rep.discrete:
        t = 1.0
        # lmi/ states discrete rates as a = 1 - rho
        sol = detectability_lmi(As, Cs, decay_rate=1.0 - rate, discrete=True, settings=settings)
    else:
        t = nearest_power_of_two(float(np.linalg.norm(As, 2)))
        sol = detectability_lmi(As / t, Cs, decay_rate=rate / t, discrete=False, settings=settings)
    raw = sol.outcome.raw_status
    if sol.P is None or sol.L is None:
        return None, None, raw, f"LMI gave no solution ({sol.outcome.status.name}: {sol.outcome.message})"
    Ls = np.asarray(sol.L) * t
    return bal.gram_to_original(np.asarray(sol.P)), bal.gain_to_original(Ls), raw, sol.outcome.status.name


def _rate_estimate(sys: LinearSystem, P: NDArray, L: NDArray, rate: float) -> float | None:
    """A rate within 10 % of the best one ``(P, L)`` can prove, if better than ``rate``.

    Continuous: the best ``a`` with ``F'P + PF + 2aP < 0`` (``F = A - LC``) is
    ``-lambda_max(P^-1/2 (F'P + PF) P^-1/2) / 2``; discrete: the best ``rho`` with
    ``F'PF < rho^2 P`` is ``lambda_max(P^-1/2 F'PF P^-1/2)^(1/2)``.  Floating-point
    estimates only: whatever rate is returned is then verified.
    """
    F = sys.A - L @ sys.C
    try:
        Li = np.linalg.inv(np.linalg.cholesky(P))
    except np.linalg.LinAlgError:
        return None
    if sys.discrete:
        M = Li @ F.T @ P @ F @ Li.T
        est = math.sqrt(max(float(np.max(np.linalg.eigvalsh(0.5 * (M + M.T)))), 0.0))
        better = est + 0.1 * (rate - est)
        return better if better < rate else None
    M = Li @ (F.T @ P + P @ F) @ Li.T
    est = -0.5 * float(np.max(np.linalg.eigvalsh(0.5 * (M + M.T))))
    better = rate + 0.9 * (est - rate)
    return better if better > rate else None


def _verify_best(sys: LinearSystem, P: NDArray | None, L: NDArray | None, rate: float,
                 mode: str) -> tuple[Any, str, float]:
    """Verify ``(P, L)`` at the best rate it seems to prove, else at the requested one.

    A certificate at a faster rate is one at every slower rate (the residual grows by
    ``2 (a - a') P > 0``), so one verification usually settles both; only when the pushed
    rate fails is the requested rate verified on its own.
    """
    if P is None or L is None:
        return None, "no candidate", rate
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(L))):
        return None, "candidate has non-finite entries", rate
    def check(at: float) -> Any:
        return _verify.verify_lyapunov(sys.A, sys.C, P, L, decay_rate=at, dt=sys.dt, mode=mode)

    better = _rate_estimate(sys, P, L, rate)
    if better is not None:
        chk = check(better)
        if chk.ok:
            return chk, "", better
    chk = check(rate)
    return chk, ("" if chk.ok else chk.reason), rate


def _spd_condition(P: NDArray) -> float:
    """2-norm condition number of a symmetric positive definite ``P`` (from its spectrum)."""
    w = np.linalg.eigvalsh(P)
    return float(w[-1] / w[0]) if w[0] > 0 else math.inf


def _margins(sys: LinearSystem, found: _Verified, rate: float) -> dict[str, float]:
    chk = found.check
    out = {
        "p_lower_bound": float(chk.p_lower_bound),
        "residual_lower_bound": float(chk.residual_lower_bound),
        "evaluation_bound": float(chk.evaluation_bound),
        "margin": float(chk.margin),
        "cond_P": _spd_condition(found.P),
        "gain_norm": float(np.linalg.norm(found.L, 2)),
    }
    try:
        out["robustness_radius"] = float(_verify.robustness_radius(
            sys.A, sys.C, found.P, found.L, decay_rate=rate, dt=sys.dt, check=chk))
    except (ValueError, np.linalg.LinAlgError):
        pass
    return out


# --------------------------------------------------------------------------- robust helpers
def _witness_from_perturbation(sys: LinearSystem, rate: float, p: Perturbation) -> Witness:
    """The :class:`Witness` of a verified perturbation: its mode in the units and coordinates
    of ``A`` (``lambda_b - a`` resp. ``rho lambda_b``; ``v = D v_s``), the residuals of the
    unperturbed data, ``backward_error`` the proven relative size."""
    lam_b = complex(p.eigenvalue.real * p.time_scale, p.eigenvalue.imag * p.time_scale)
    lam = lam_b * rate if sys.discrete else lam_b - rate
    v = np.asarray(p.state_scale)[:, None][:, 0] * np.asarray(p.vector)
    v = v / np.linalg.norm(v)
    na = float(np.linalg.norm(sys.A, 2)) or 1.0
    nc = float(np.linalg.norm(sys.C, 2)) or 1.0
    res_eig = float(np.linalg.norm(sys.A @ v - lam * v)) / na
    res_out = float(np.linalg.norm(sys.C @ v)) / nc if sys.C.size else 0.0
    W = np.real(np.outer(v, v.conj()))
    return Witness(lam, frozen(v), res_eig, res_out, p.size, False, frozen(W), None, p)


def _point_perturbation(sys: LinearSystem, rate: float, lam_s: complex | None = None,
                        v_s: NDArray | None = None) -> tuple[Perturbation | None, Any]:
    """A verified perturbation at one point (cheap: one SVD), for ``robust=False``: at the
    given mode of the scaled pair, else at ``lambda = 0`` (``1`` in discrete time)."""
    shifted = shifted_matrix(sys.A, rate, sys.discrete)
    pair = scaled_pair(shifted, sys.C, discrete=sys.discrete)
    if lam_s is None or v_s is None:
        lam_s = 1.0 + 0j if sys.discrete else 0j
        M = np.vstack([np.asarray(pair.A) - lam_s * np.eye(sys.n), np.asarray(pair.C)])
        v_s = np.linalg.svd(M)[2][-1].conj()
    p = Perturbation(complex(lam_s), frozen(np.asarray(v_s, dtype=complex)), pair.state_scale,
                     pair.output_scale, pair.time_scale, math.inf)
    ok, _, size = check_perturbation(p, sys, rate)
    if not ok:
        return None, pair
    return Perturbation(p.eigenvalue, p.vector, p.state_scale, p.output_scale, p.time_scale,
                        size), pair


def _plain_distance(sys: LinearSystem, rate: float, margins: dict[str, float],
                    witness: Witness | None, rep: ObservabilityReport | None = None
                    ) -> DistanceBracket:
    """The bracket of a ``robust=False`` certificate (cheap bounds only).

    ``lower``: the plain certificate's own proven radius ``r`` (``margins["robustness_radius"]``,
    original coordinates) in balanced units: ``||[D dA_b D^-1; E dC_b D^-1]|| <=
    max(d, e) / min(d) ||[dA_b; dC_b]||``, so ``r_b = r min(d) / max(d, e)``, divided by a
    proven upper bound of ``||[A_b; C_b]||``.  ``upper``: a witness perturbation at the
    refuting mode, or at ``lambda = 0`` (``1``), verified; for a detectable verdict (``rep``
    given) it is not computed (``inf``), which keeps the fast route fast: the balancing of
    the structure step gives the scales of ``lower``.
    """
    if rep is not None and rep.balancing is not None:
        bal = rep.balancing
        d, e = np.asarray(bal.state_scale), np.asarray(bal.output_scale)
        shifted = shifted_matrix(np.asarray(bal.A), rate, sys.discrete)
        nu_up = float(norm2_upper(np.vstack([shifted, np.asarray(bal.C)])))
        r = margins.get("robustness_radius", 0.0)
        lower, how = 0.0, "robust=False: no lower bound proven"
        if r > 0 and nu_up > 0:
            big = max(float(np.max(d)), float(np.max(e)) if e.size else 0.0)
            lower = float(down(down(down(r * float(np.min(d))) / big) / nu_up))
            how = ("robust=False: the plain certificate's proven robustness radius (original "
                   "coordinates) mapped to the balanced ones")
        return DistanceBracket(lower, math.inf, float(np.linalg.norm(
            np.vstack([np.asarray(bal.A), np.asarray(bal.C)]), 2)), frozen(d), 0j, how,
            "robust=False: not computed (a detectable verdict needs no witness)")
    lam_s = v_s = None
    pair = None
    if witness is not None and not witness.exact:
        pair = scaled_pair(shifted_matrix(sys.A, rate, sys.discrete), sys.C, discrete=sys.discrete)
        lam = complex(witness.eigenvalue)
        lam_b = lam / rate if sys.discrete else lam + rate
        lam_s = complex(lam_b.real / pair.time_scale, lam_b.imag / pair.time_scale)
        v_s = np.asarray(witness.vector) / np.asarray(pair.state_scale)
    pert, pair = _point_perturbation(sys, rate, lam_s, v_s)
    if pert is None and lam_s is not None:
        pert, pair = _point_perturbation(sys, rate)
    upper = pert.size if pert is not None else math.inf
    d, e = np.asarray(pair.state_scale), np.asarray(pair.output_scale)
    nu_up = float(up(pair.time_scale * pair.norm_upper))
    lower, how = 0.0, "robust=False: no lower bound (not detectable or not certified)"
    r = margins.get("robustness_radius", 0.0)
    if r > 0 and nu_up > 0:
        big = max(float(np.max(d)), float(np.max(e)) if e.size else 0.0)
        lower = float(down(down(down(r * float(np.min(d))) / big) / nu_up))
        how = ("robust=False: the plain certificate's proven robustness radius (original "
               "coordinates) mapped to the balanced ones")
    lower = min(lower, upper)
    lam = pert.eigenvalue * pert.time_scale if pert is not None else 0j
    return DistanceBracket(lower, upper, pair.norm, frozen(pair.state_scale), complex(lam), how,
                           "robust=False: witness perturbation at one point, residual bounded "
                           "rigorously" if pert is not None else "not computed")


def _straddle_reason(b: DistanceBracket, data_rtol: float) -> str:
    lo = (f"detectable for data_rtol < {fmt_lower(b.lower)}" if b.lower > 0 else
          "no lower bound above 0 was proven")
    return (f"the relative distance to non-detectability (balanced coordinates) is in "
            f"[{fmt_lower(b.lower) if b.lower > 0 else '0'}, {fmt_upper(b.upper)}], which "
            f"straddles data_rtol = {data_rtol:g}: {lo}; not detectable for data_rtol >= "
            f"{fmt_upper(b.upper)}")


def _robust_verdict(sys: LinearSystem, rep: ObservabilityReport, rate: float, tol: Tolerances,
                    method: str, mode: str, ex: Any, plain_rate: bool, attempts: list[str],
                    notes: list[str], result: Any, lmi_settings: Any, clearly_bad: bool = False
                    ) -> DetectabilityCertificate:
    """The robust decision of the module docstring (``robust=True``)."""
    data_rtol = tol.data_rtol
    out: RobustOutcome = robust_outcome(sys, rate, data_rtol)
    attempts.extend(out.attempts)
    b = out.bracket
    common = dict(distance=b, data_rtol=data_rtol)
    if ex is not None and plain_rate and ex.verdict == "not_detectable":
        wit = _exact_witness(sys, ex)
        attempts.append("exact-witness: " + ("verified" if wit else
                                             "none found (irrational boundary eigenvalue)"))
        if wit is not None:
            return result(Verdict.NOT_DETECTABLE, witness=wit, verification="exact",
                          route="exact-witness", **common)
    if b.upper <= data_rtol:
        wit = _witness_from_perturbation(sys, rate, out.perturbation)
        if clearly_bad:
            # the structure's mode is shown (as on the fast route: its residuals do not move
            # with rounding-level changes of the data); the perturbation proves the bound
            mode_wit, _ = _float_witness(sys, rep, rate, tol)
            if mode_wit is not None:
                wit = Witness(mode_wit.eigenvalue, mode_wit.vector, mode_wit.residual_eig,
                              mode_wit.residual_output, out.perturbation.size, False,
                              mode_wit.dual, None, out.perturbation)
        return result(Verdict.NOT_DETECTABLE, witness=wit, verification="rigorous-float",
                      route="witness-perturbation", **common)
    if not b.lower > data_rtol:
        return result(Verdict.INCONCLUSIVE, _straddle_reason(b, data_rtol), **common)
    assert out.evidence is not None
    # ---- detectable: a verified Lyapunov (P, L) for the decay rate and the margins
    found: _Verified | None = None
    certified_rate = rate
    raw_status = ""
    tries: list[tuple[str, Any]] = []
    if method == "lmi":
        tries.append(("lmi", None))
    else:
        # the structural candidate first: its (P, L), rate and margins are continuous in the
        # data, whereas the gamma-iteration's choice of candidate can flip between data that
        # differ at rounding level (shown output must not); the robust (P, L) is in .robust
        tries.append(("structure+riccati", None))
        tries.append(("robust", None))
    for route, _ in tries:
        if route == "robust":
            P, L, why0 = out.P, out.L, "no bounded-real (P, L) (covering bound)"
        elif route == "lmi":
            P, L, raw_status, status = _lmi_candidate(rep, rate, lmi_settings)
            why0 = status
        else:
            room = decay_headroom(rep)
            has_room = room < rate if sys.discrete else room > rate
            cand = lyapunov_candidate(rep, rate) if has_room else None
            P, L = (cand.P, cand.L) if cand is not None else (None, None)
            why0 = cand.note if cand is not None else "no headroom above the requested rate"
        if P is None or L is None:
            attempts.append(f"lyapunov-{route}: {why0}")
            continue
        chk, why, got = _verify_best(sys, P, L, rate, mode)
        ok = chk is not None and chk.ok
        attempts.append(f"lyapunov-{route}: " + ("verified" if ok else why))
        if ok:
            found, certified_rate = _Verified(P, L, chk, route), got
            break
    if found is None:
        notes.append("no Lyapunov (P, L) verified for the decay rate; the verdict rests on the "
                     "robust evidence alone")
        return result(Verdict.DETECTABLE, decay_rate=rate, verification="rigorous-float",
                      route=f"robust-{out.evidence.kind}", robust=out.evidence,
                      raw_status=raw_status, **common)
    return result(Verdict.DETECTABLE, P=frozen(found.P), L=frozen(found.L),
                  decay_rate=certified_rate, margins=_margins(sys, found, certified_rate),
                  verification="rigorous-float",
                  route=f"robust-{out.evidence.kind}, P and L by {found.route}",
                  robust=out.evidence, raw_status=raw_status, **common)


# --------------------------------------------------------------------------- main entry
def certify_detectability(
    sys: LinearSystem,
    decay_rate: float | None = None,
    method: str = "auto",
    exact: bool = False,
    *,
    robust: bool = True,
    tol: Tolerances | None = None,
    lmi_settings: Any = None,
) -> DetectabilityCertificate:
    """Certify detectability of ``(A, C)`` (at a decay rate), or refute it with a witness.

    Parameters
    ----------
    sys : LinearSystem
    decay_rate : float, optional
        Continuous time: the rate ``a >= 0`` asked for (default 0: plain detectability,
        strict); discrete time: the factor ``0 < rho <= 1`` (default 1).
    method : {"auto", "lyapunov", "lmi"}
        ``robust=False``: "lyapunov": the structural candidate only; "lmi": the LMI only;
        "auto": the candidate, then the LMI if verification fails.  ``robust=True``: the
        bracket decides; "lmi" makes the LMI supply the Lyapunov ``(P, L)``, otherwise the
        robust ``(P, L)`` (then the structural candidate) do.
    exact : bool
        Verify in exact rational arithmetic on the binary64 data (a proof about the given
        numbers) and run the exact structure procedure beside the floating-point one.  The
        robust evidence (bounded-real, covering, witness perturbation) is verified in
        rigorous floating point.
    robust : bool
        ``True`` (default): the verdict is about every pair within ``tol.data_rtol`` (module
        docstring).  ``False``: the fast route, a verdict about the binary64 numbers
        (``distance.lower`` is then the plain certificate's tiny own radius).
    tol : Tolerances, optional
        Rank, stability and data-precision thresholds.
    lmi_settings : obscert.lmi.solver.ClarabelSettings, optional

    Returns
    -------
    DetectabilityCertificate
        ``verdict`` "detectable" with a verified (P, L), "not_detectable" with a verified
        witness, or "inconclusive" with the reason; ``distance`` the proven bracket.

    Examples
    --------
    >>> import obscert as oc, numpy as np
    >>> sys = oc.LinearSystem([[0.0, 1.0], [0.0, -1.0]], [[1.0, 0.0]])
    >>> oc.certify_detectability(sys).verdict
    <Verdict.DETECTABLE: 'detectable'>
    """
    t0 = time.perf_counter()
    if not isinstance(sys, LinearSystem):
        raise TypeError(f"certify_detectability expects a LinearSystem, found {type(sys).__name__}")
    if method not in _METHODS:
        raise ModelError(f"method must be one of {_METHODS}, found {method!r}")
    if not isinstance(robust, bool):
        raise ModelError(f"robust must be True or False, found {robust!r}")
    if tol is not None and not isinstance(tol, Tolerances):
        raise ModelError(f"tol must be a Tolerances, found {type(tol).__name__}")
    tol = DEFAULT_TOLERANCES if tol is None else tol
    rate = _requested_rate(decay_rate, sys.discrete)
    mode = "exact" if exact else "rigorous-float"
    rep = observability(sys, tol)
    attempts: list[str] = []
    notes: list[str] = []

    def result(verdict: Verdict, reason: str = "", **kw: Any) -> DetectabilityCertificate:
        if fragile and verdict is Verdict.INCONCLUSIVE:
            reason = f"{reason}; {fragile}"
        route = kw.pop("route", attempts[-1].split(":")[0] if attempts else "structure")
        if not robust and "distance" not in kw:
            kw["distance"] = _plain_distance(sys, rate, kw.get("margins", {}), kw.get("witness"),
                                             rep if verdict is Verdict.DETECTABLE else None)
            if not any(n.startswith("robust=False") for n in notes):
                notes.append("robust=False: the verdict is about the binary64 numbers as given, "
                             "not about the data within its precision")
        solver = SolverRecord(route, tuple(attempts), kw.pop("raw_status", ""),
                              time.perf_counter() - t0)
        return DetectabilityCertificate(verdict=verdict, reason=reason, system=sys,
                                        solver=solver, requested_rate=rate, notes=tuple(notes),
                                        structure=rep, exact=ex, **kw)

    # structural position of the unobservable spectrum relative to the requested rate
    shifted = [stability_of(_shift_eig(complex(z), rate, sys.discrete), rep.stability_margin, sys.discrete)
               for z in rep.unobservable_eigenvalues]
    clearly_bad = any(s is False for s in shifted)
    near = any(s is None for s in shifted)
    if rep.rank_evidence.weak and rep.rank < rep.n:
        near = True
        notes.append(rep.reason or "weak rank evidence")
    fragile = rep.rank_evidence.describe(rep.rank, tol.gap_warn)
    if fragile:
        # a verified verdict stands on its own evidence; the note says what it was computed on
        notes.append(fragile)
        alt = [stability_of(_shift_eig(complex(z), rate, sys.discrete), rep.stability_margin,
                            sys.discrete) for z in rep.rank_evidence.alternative_eigenvalues]
        near = near or any(c is not True for c in alt)

    # exact structure: when asked for, or automatically near the boundary (small n)
    ex = None
    plain_rate = rate == (1.0 if sys.discrete else 0.0)
    if exact or (near and not clearly_bad and sys.n <= EXACT_AUTO_MAX_N):
        from ..structure.exact import exact_observability

        ex = exact_observability(sys.A, sys.C, sys.dt)
        attempts.append(f"exact-structure: rank {ex.rank}, {ex.verdict}")
        if ex.rank != rep.rank:
            notes.append(
                f"exact rank {ex.rank} of the binary64 data differs from the tolerance-based "
                f"rank {rep.rank}: rounding has removed (or tolerance has added) structure")

    if ex is not None:
        notes.append(f"exact procedure (the binary64 numbers as given): rank {ex.rank}, "
                     f"{ex.verdict.replace('_', ' ')}")
    if robust:
        # an exact witness is preferred where the structure is near the boundary, as on the
        # fast route (a clearly unstable mode gets the floating-point perturbation witness)
        return _robust_verdict(sys, rep, rate, tol, method, mode,
                               None if clearly_bad else ex, plain_rate, attempts, notes,
                               result, lmi_settings, clearly_bad)

    # ---- refutation
    if clearly_bad:
        wit, why = _float_witness(sys, rep, rate, tol)
        if wit is None and ex is not None and plain_rate:
            wit = _exact_witness(sys, ex)
        attempts.append("witness: " + ("verified" if wit else why))
        if wit is not None:
            return result(Verdict.NOT_DETECTABLE, witness=wit,
                          verification="exact" if wit.exact else "rigorous-float", route="witness")
        return result(Verdict.INCONCLUSIVE, "an unobservable mode looks unstable but " + why)
    if ex is not None and plain_rate and ex.verdict == "not_detectable":
        wit = _exact_witness(sys, ex)
        attempts.append("exact-witness: " + ("verified" if wit else "none found (irrational boundary eigenvalue)"))
        if wit is not None:
            return result(Verdict.NOT_DETECTABLE, witness=wit, verification="exact", route="exact-witness")

    # ---- certificate (P, L)
    found: _Verified | None = None
    certified_rate = rate
    raw_status = ""
    if method in ("auto", "lyapunov"):
        room = decay_headroom(rep)
        has_room = room < rate if sys.discrete else room > rate
        cand = lyapunov_candidate(rep, rate) if has_room else None
        if cand is None:
            attempts.append("structure+riccati: skipped (no headroom above the requested rate)")
        else:
            chk, why, certified_rate = _verify_best(sys, cand.P, cand.L, rate, mode)
            if chk is None and cand.P is None:
                why = cand.note
            attempts.append("structure+riccati: " + ("verified" if chk is not None and chk.ok else why))
            if chk is not None and chk.ok:
                found = _Verified(cand.P, cand.L, chk, "structure+riccati")
    if found is None and method in ("auto", "lmi"):
        P, L, raw_status, status = _lmi_candidate(rep, rate, lmi_settings)
        chk, why, certified_rate = _verify_best(sys, P, L, rate, mode)
        attempts.append(f"lmi: {status}, " + ("verified" if chk is not None and chk.ok else why))
        if chk is not None and chk.ok:
            found = _Verified(P, L, chk, "lmi")
    if found is None:
        hint = ("the structure puts an unobservable mode within the stability margin; "
                if near else "")
        return result(Verdict.INCONCLUSIVE,
                      hint + "no candidate passed verification (" + "; ".join(attempts) +
                      "); try method='lmi', exact=True, or check the model's scaling",
                      raw_status=raw_status, route=attempts[-1].split(":")[0])
    return result(Verdict.DETECTABLE, P=frozen(found.P), L=frozen(found.L),
                  decay_rate=certified_rate, margins=_margins(sys, found, certified_rate),
                  verification=found.check.mode, route=found.route, raw_status=raw_status)
