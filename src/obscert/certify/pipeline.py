"""``certify_detectability``: a verdict that stands only on verified evidence.

**Robust verdicts (default, ``robust=True``).**  The verdict is a statement about every
pair within the data's precision ``Tolerances.data_rtol`` of the balanced data (docs/guide/verdicts.md,
the rules), decided by the proven bracket ``lower <= d <= upper`` of the relative
distance to non-detectability (:mod:`obscert.distance.bracket`):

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
Decision procedure (docs/guide/verdicts.md, the rules before data precision):

1. Structure (:func:`obscert.structure.observability`): rank, unobservable spectrum, and a
   tolerance-based structural verdict.  This only chooses what to try.
2. Not detectable at the requested rate (an unobservable mode with ``Re lambda >= -a`` in
   continuous time, ``|lambda| >= rho`` in discrete time): build the witness from that
   mode and verify it (:func:`obscert.verify.verify_witness`; accepted when its backward
   error is below ``Tolerances.rank_rtol``, the same relative size the rank decision
   treats as zero).  Where the data have exact structure, the exact procedure
   (:mod:`obscert.structure.exact`) gives a rational witness, which is a proof.
3. Otherwise: candidates (P, L) in the order of :mod:`obscert.certify.lyapunov_pair`
   (Riccati on the observable part with a block-diagonal ``P``, the same gain with a
   closed-loop Lyapunov matrix, the Kalman gain of the scaled pair, a bounded-real
   certificate's gain), each verified on the original data
   (:func:`obscert.verify.verify_lyapunov`); only if every one fails, the LMI on balanced,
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
from typing import Any

import numpy as np

from ..arrays import frozen
from ..distance.bounded_real import bounded_real_candidate, robust_certificate
from ..distance.bracket import DistanceBracket, LowerBoundMethod, pair_scales
from ..distance.pair import ScaledPair, scaled_pair, shifted_matrix
from ..distance.pair import plain_rate as _is_plain_rate
from ..entry import announce_phase, entry_point
from ..errors import ModelError
from ..structure.observability import ObservabilityReport, observability
from ..structure.pbh import stability_of
from ..system import LinearSystem
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from ..verify.floating import down, up
from ..verify.inputs import Verification
from ..verify.norms import norm2_upper, spectral_norm
from .certificate import DetectabilityCertificate, SolverRecord, Verdict, Witness
from .decision import robust_verdict
from .lyapunov_pair import ROUTES, certificate_margins, find_verified_pair
from .witnesses import exact_witness, float_witness, point_perturbation, shift_eig

__all__ = ["certify_detectability", "EXACT_AUTO_MAX_N"]

#: Largest n for which the exact procedure runs automatically (near the boundary).
EXACT_AUTO_MAX_N = 100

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


def _plain_distance(sys: LinearSystem, rate: float, margins: dict[str, float],
                    witness: Witness | None, rep: ObservabilityReport,
                    detectable: bool) -> DistanceBracket:
    """The bracket of a ``robust=False`` certificate (cheap bounds only).

    ``lower``: the plain certificate's own proven radius ``r`` (``margins["robustness_radius"]``,
    original coordinates) in balanced units: ``||[D dA_b D^-1; E dC_b D^-1]|| <=
    max(d, e) / min(d) ||[dA_b; dC_b]||``, so ``r_b = r min(d) / max(d, e)``, divided by a
    proven upper bound of ``||[A_b; C_b]||``.  ``upper``: a witness perturbation at the
    refuting mode, or at ``lambda = 0`` (``1``), verified; for a detectable verdict it is
    not computed (``inf``), which keeps the fast route fast: the balancing of the structure
    step gives the scales of ``lower`` (and, at the plain rate, of the witness's pair).
    """
    if detectable and rep.balancing is not None:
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
        return DistanceBracket(lower, math.inf, spectral_norm(
            np.vstack([np.asarray(bal.A), np.asarray(bal.C)])), frozen(d), 0j, how,
            "robust=False: not computed (a detectable verdict needs no witness)",
            output_scale=frozen(e), rate=float(rate), lower_kind=_plain_kind(lower))
    lam_s = v_s = None
    pair = None
    # the structure step balanced (A, C) itself: the shifted pair's balancing at the plain rate
    known = rep.balancing if _is_plain_rate(rate, sys.discrete) else None
    r = margins.get("robustness_radius", 0.0)
    need_upper = r > 0                  # the pair's norm upper bound serves ``lower`` only
    if witness is not None and not witness.exact:
        pair = scaled_pair(shifted_matrix(sys.A, rate, sys.discrete), sys.C,
                           discrete=sys.discrete, balancing=known, upper=need_upper)
        lam = complex(witness.eigenvalue)
        lam_b = lam / rate if sys.discrete else lam + rate
        lam_s = complex(lam_b.real / pair.time_scale, lam_b.imag / pair.time_scale)
        v_s = np.asarray(witness.vector) / np.asarray(pair.state_scale)
    pert, pair = point_perturbation(sys, rate, lam_s, v_s, pair, known, upper=need_upper)
    if pert is None and lam_s is not None:
        pert, pair = point_perturbation(sys, rate, pair=pair)
    upper = pert.size if pert is not None else math.inf
    d, e = np.asarray(pair.state_scale), np.asarray(pair.output_scale)
    lower, how = 0.0, "robust=False: no lower bound (not detectable or not certified)"
    nu_up = float(up(pair.time_scale * pair.norm_upper)) if need_upper else math.inf
    if r > 0 and nu_up > 0:
        big = max(float(np.max(d)), float(np.max(e)) if e.size else 0.0)
        lower = float(down(down(down(r * float(np.min(d))) / big) / nu_up))
        how = ("robust=False: the plain certificate's proven robustness radius (original "
               "coordinates) mapped to the balanced ones")
    lower = min(lower, upper)
    lam = pert.eigenvalue * pert.time_scale if pert is not None else 0j
    return DistanceBracket(lower, upper, pair.norm, frozen(pair.state_scale), complex(lam), how,
                           "robust=False: witness perturbation at one point, residual bounded "
                           "rigorously" if pert is not None else "not computed",
                           **pair_scales(pair), rate=float(rate), lower_kind=_plain_kind(lower))


def _plain_kind(lower: float) -> LowerBoundMethod:
    """The proof of a ``robust=False`` bracket's lower end: the plain radius, or none."""
    return LowerBoundMethod.PLAIN_RADIUS if lower > 0 else LowerBoundMethod.NONE



# --------------------------------------------------------------------------- main entry
@entry_point()
def certify_detectability(
    sys: LinearSystem,
    decay_rate: float | None = None,
    method: str = "auto",
    exact: bool = False,
    *,
    robust: bool = True,
    tol: Tolerances | None = None,
    lmi_settings: Any = None,
    blas_threads: int | None = None,
) -> DetectabilityCertificate:
    """Certify detectability of ``(A, C)`` (at a decay rate), or refute it with a witness.

    Parameters
    ----------
    sys : LinearSystem
    decay_rate : float, optional
        Continuous time: the rate ``a >= 0`` asked for (default 0: plain detectability,
        strict); discrete time: the factor ``0 < rho <= 1`` (default 1).
    method : {"auto", "lyapunov", "lmi"}
        ``robust=False``: "lyapunov": the closed-form and Riccati candidates only; "lmi":
        the LMI only; "auto": those candidates, then the LMI if every one fails
        verification.  ``robust=True``: the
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
    blas_threads : int, optional
        BLAS threads for this call (default: ``OBSCERT_BLAS_THREADS``, else 1; ignored
        inside another obscert call; :mod:`obscert.entry`).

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
    mode = Verification.EXACT if exact else Verification.RIGOROUS_FLOAT
    announce_phase("observability structure")
    rep = observability(sys, tol)
    attempts: list[str] = []
    notes: list[str] = []

    def result(verdict: Verdict, reason: str = "", **kw: Any) -> DetectabilityCertificate:
        if fragile and verdict is Verdict.INCONCLUSIVE:
            reason = f"{reason}; {fragile}"
        route = kw.pop("route", attempts[-1].split(":")[0] if attempts else "structure")
        if not robust and "distance" not in kw:
            kw["distance"] = _plain_distance(sys, rate, kw.get("margins", {}), kw.get("witness"),
                                             rep, verdict is Verdict.DETECTABLE)
            if not any(n.startswith("robust=False") for n in notes):
                notes.append("robust=False: the verdict is about the binary64 numbers as given, "
                             "not about the data within its precision")
        solver = SolverRecord(route, tuple(attempts), kw.pop("raw_status", ""),
                              time.perf_counter() - t0)
        return DetectabilityCertificate(verdict=verdict, reason=reason, system=sys,
                                        solver=solver, requested_rate=rate, notes=tuple(notes),
                                        structure=rep, exact=ex, **kw)

    # structural position of the unobservable spectrum relative to the requested rate
    shifted = [stability_of(shift_eig(complex(z), rate, sys.discrete), rep.stability_margin, sys.discrete)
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
        alt = [stability_of(shift_eig(complex(z), rate, sys.discrete), rep.stability_margin,
                            sys.discrete) for z in rep.rank_evidence.alternative_eigenvalues]
        near = near or any(c is not True for c in alt)

    # exact structure: when asked for, or automatically near the boundary (small n)
    ex = None
    plain_rate = rate == (1.0 if sys.discrete else 0.0)
    if exact or (near and not clearly_bad and sys.n <= EXACT_AUTO_MAX_N):
        from ..structure.exact import exact_observability

        announce_phase("exact structure (rational arithmetic)")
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
        announce_phase("distance bracket and robust certificate")
        return robust_verdict(sys, rep, rate, tol, method, mode,
                               None if clearly_bad else ex, plain_rate, attempts, notes,
                               result, lmi_settings, clearly_bad)

    # ---- refutation
    if clearly_bad:
        wit, why = float_witness(sys, rep, rate, tol)
        if wit is None and ex is not None and plain_rate:
            wit = exact_witness(sys, ex)
        attempts.append("witness: " + ("verified" if wit else why))
        if wit is not None:
            return result(Verdict.NOT_DETECTABLE, witness=wit,
                          verification=Verification.EXACT if wit.exact else Verification.RIGOROUS_FLOAT,
                          route="witness")
        return result(Verdict.INCONCLUSIVE, "an unobservable mode looks unstable but " + why)
    if ex is not None and plain_rate and ex.verdict == "not_detectable":
        wit = exact_witness(sys, ex)
        attempts.append("exact-witness: "
                        + ("verified" if wit else "none found (irrational boundary eigenvalue)"))
        if wit is not None:
            return result(Verdict.NOT_DETECTABLE, witness=wit, verification=Verification.EXACT,
                          route="exact-witness")

    # ---- certificate (P, L): the closed-form and Riccati candidates, the SDP last
    announce_phase("certificate (P, L) and its verification")
    routes = {"auto": ROUTES, "lyapunov": ROUTES[:-1], "lmi": ("lmi",)}[method]
    shifted_a = shifted_matrix(sys.A, rate, sys.discrete)
    cache: dict[str, ScaledPair] = {}

    def scaled() -> ScaledPair:
        if "pair" not in cache:
            cache["pair"] = scaled_pair(shifted_a, sys.C, discrete=sys.discrete,
                                        balancing=rep.balancing if plain_rate else None)
        return cache["pair"]

    def bounded_real() -> tuple[Any, Any]:
        cert = robust_certificate(shifted_a, sys.C, dt=sys.dt, pair=scaled())
        return bounded_real_candidate(cert, rate, sys.discrete)

    got = find_verified_pair(sys, rep, rate, mode, routes, attempts, scaled=scaled,
                             robust=bounded_real, lmi_settings=lmi_settings)
    found, certified_rate, raw_status = got.pair, got.rate, got.raw_status
    if found is None:
        hint = ("the structure puts an unobservable mode within the stability margin; "
                if near else "")
        return result(Verdict.INCONCLUSIVE,
                      hint + "no candidate passed verification (" + "; ".join(attempts) +
                      "); try method='lmi', exact=True, or check the model's scaling",
                      raw_status=raw_status, route=attempts[-1].split(":")[0])
    return result(Verdict.DETECTABLE, P=frozen(found.P), L=frozen(found.L),
                  decay_rate=certified_rate, margins=certificate_margins(sys, found, certified_rate),
                  verification=found.check.mode, route=found.route, raw_status=raw_status)
