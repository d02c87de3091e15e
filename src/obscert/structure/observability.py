"""``observability(sys)``: rank, subspaces, named states, modes and a structural verdict.

Pipeline (every step orthogonal or exact):

1. balance the pair by a power-of-two diagonal similarity (:mod:`.balance`);
2. orthogonal staircase of the dual pair (:mod:`.staircase`): observable dimension with
   the singular values of every step as evidence;
3. unobservable basis mapped back to original coordinates and re-orthonormalised; the
   observability form with orthogonal ``T`` (:mod:`.decomposition`, seed eq. 10);
4. modes: eigenvalues of the observable and unobservable blocks with PBH distances
   (:mod:`.pbh`);
5. the seed's coordinate criterion (eq. 6-7) and reduced unobservable directions
   (:mod:`.named`);
6. a detectability verdict from the unobservable spectrum against the stability margin.
   This verdict is *structural* (tolerance-based); :func:`obscert.certify_detectability`
   turns it into a verified certificate.
"""


from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen
from ..entry import entry_point
from ..system import LinearSystem
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from .balance import balance_pair
from .named import coordinate_presence
from .observability_report import DeferredEvidence, ObservabilityReport, RankEvidence  # re-exported
from .pbh import Mode, stability_of
from .staircase import StaircaseStep, controllability_staircase

__all__ = ["RankEvidence", "ObservabilityReport", "observability", "pbh_modes", "COORDINATE_ATOL"]

#: A state counts as touched by the unobservable subspace when the row norm of the
#: orthonormal basis (balanced coordinates) exceeds this; exact structural zeros give
#: ~1e-16, genuine participation is O(1e-3) or more in the bundled models.
COORDINATE_ATOL = 1e-8


def _deciding_ratio(steps: tuple[StaircaseStep, ...], threshold: float) -> tuple[float, float]:
    """``(ratio, alternative threshold)`` of the decision closest to ``threshold``.

    The ratio is ``min(kept / threshold, threshold / dropped)`` over every singular value of
    every step; the alternative threshold makes the neighbouring decision: the closest kept
    value counts as zero (threshold equal to it), or the closest dropped one as nonzero
    (threshold just below it).
    """
    if not threshold > 0:
        return float("inf"), threshold
    kept = min((st.smallest_kept for st in steps if st.rank > 0), default=float("inf"))
    dropped = max((st.largest_dropped for st in steps), default=0.0)
    up = kept / threshold
    down = threshold / dropped if dropped > 0 else float("inf")
    if up <= down:
        return up, kept
    return down, float(np.nextafter(dropped, 0.0))


def _structural_verdict(eigs: NDArray, margin: float, discrete: bool) -> tuple[str, str]:
    if eigs.size == 0:
        return "detectable", ""
    classes = [stability_of(complex(z), margin, discrete) for z in eigs]
    if any(c is False for c in classes):
        return "not_detectable", ""
    if any(c is None for c in classes):
        near = [complex(z) for z, c in zip(eigs, classes) if c is None]
        where = "unit circle" if discrete else "imaginary axis"
        return "inconclusive", (
            f"unobservable eigenvalue(s) {', '.join(f'{z:.3g}' for z in near)} lie within the "
            f"stability margin {margin:.3g} of the {where}; tighten Tolerances.stability_rtol/"
            "stability_atol only if the model's data justify it"
        )
    return "detectable", ""



@entry_point()
def observability(
    sys: LinearSystem, tol: Tolerances | None = None, *, balance: bool = True,
    blas_threads: int | None = None,
) -> ObservabilityReport:
    """Observability structure of ``sys`` by an orthogonal staircase on balanced data.

    Parameters
    ----------
    sys : LinearSystem
    tol : Tolerances, optional
        Rank and stability thresholds; default :data:`obscert.DEFAULT_TOLERANCES`.
    balance
        Balance the pair first (default).  Off only for comparisons.
    blas_threads : int, optional
        BLAS threads for this call (default: ``OBSCERT_BLAS_THREADS``, else 1; ignored
        inside another obscert call; :mod:`obscert.entry`).

    Returns
    -------
    ObservabilityReport

    Notes
    -----
    The rank equals ``rank [C; CA; ...; CA^(n-1)]`` (Kalman's criterion, seed section 2)
    in exact arithmetic, but no power of A is ever formed.  Rank threshold:
    ``rank_rtol * max(||A_bal||, ||C_bal||)``.
    """
    if not isinstance(sys, LinearSystem):
        raise TypeError(f"observability expects a LinearSystem, found {type(sys).__name__}")
    tol = DEFAULT_TOLERANCES if tol is None else tol
    A, C = sys.A, sys.C
    n = sys.n
    bal = balance_pair(A, C, enabled=balance)
    As, Cs = bal.A, bal.C
    nA_s = bal.norm_A
    scale = max(nA_s, bal.norm_C)
    threshold = tol.rank_rtol * scale if scale > 0 else 0.0
    sc = controllability_staircase(As.T, Cs.T, threshold)
    r = sc.rank
    Z1, Z2 = sc.Z[:, :r], sc.Z[:, r:]

    kept = [st.smallest_kept for st in sc.steps if st.rank > 0]
    dropped = [st.largest_dropped for st in sc.steps]
    smallest_kept = min(kept) / scale if kept and scale > 0 else float("inf")
    largest_dropped = max(dropped) / scale if dropped and scale > 0 else 0.0
    if r == n and not any(st.rank < st.singular_values.size for st in sc.steps):
        largest_dropped = 0.0
    gap = float("inf") if largest_dropped == 0 else smallest_kept / largest_dropped
    margin = tol.stability_margin(nA_s, sys.discrete)
    ratio, alt_threshold = _deciding_ratio(sc.steps, threshold)
    alternative: dict = {}
    if ratio < tol.gap_warn:
        # the neighbouring decision, run to the end: later steps may change with it
        alt = controllability_staircase(As.T, Cs.T, alt_threshold)
        Z2a = alt.Z[:, alt.rank:]
        alt_eigs = (np.linalg.eigvals(Z2a.T @ As @ Z2a) if alt.rank < n
                    else np.zeros(0, complex)).astype(complex)
        alternative = dict(fragile=True, alternative_rank=alt.rank,
                           alternative_eigenvalues=frozen(alt_eigs),
                           alternative_verdict=_structural_verdict(alt_eigs, margin,
                                                                   sys.discrete)[0])
    evidence = RankEvidence(sc.steps, threshold, scale, smallest_kept, largest_dropped, gap,
                            bool(gap < tol.gap_warn), deciding_ratio=ratio, **alternative)

    # unobservable basis in original coordinates, re-orthonormalised
    V_orig = bal.states_to_original(Z2)
    if V_orig.shape[1]:
        V_orig, _ = np.linalg.qr(V_orig)

    # spectra from the balanced blocks (similarity-invariant, better conditioned)
    K_obs = Z1.T @ As @ Z1
    K_unobs = Z2.T @ As @ Z2
    eig_unobs, w_unobs = (np.linalg.eig(K_unobs) if r < n
                          else (np.zeros(0, complex), np.zeros((0, 0))))
    ref = scale if scale > 0 else 1.0
    deferred = DeferredEvidence(sys, bal, Z2, K_obs, eig_unobs, w_unobs, V_orig, margin, ref,
                                nA_s, tol)

    presence = coordinate_presence(Z2)
    unobs_states = tuple(nm for nm, pr in zip(sys.state_names, presence) if pr > COORDINATE_ATOL)

    verdict, reason = _structural_verdict(eig_unobs, margin, sys.discrete)
    if verdict != "inconclusive" and evidence.weak and r < n:
        verdict, reason = "inconclusive", (
            f"the observable dimension {r} rests on a weak singular-value gap "
            f"({evidence.gap:.3g} < {tol.gap_warn:.3g}); the rank depends on the tolerance"
        )
    if evidence.fragile:
        note = evidence.describe(r, tol.gap_warn)
        if verdict != "inconclusive" and evidence.alternative_verdict != verdict:
            verdict, reason = "inconclusive", (
                f"{note}; the two decisions reach different verdicts, so the structural "
                "verdict depends on rank_rtol")
        else:
            reason = f"{reason}; {note}" if reason else note
    return ObservabilityReport(
        n=n, rank=r, observable=(r == n), tol=tol, rank_evidence=evidence,
        unobservable_basis=frozen(V_orig), unobservable_states=unobs_states,
        state_presence=presence,
        unobservable_eigenvalues=frozen(eig_unobs.astype(complex)),
        stability_margin=margin, verdict=verdict, reason=reason,
        balancing=bal, discrete=sys.discrete, _deferred=deferred,
    )


def pbh_modes(
    A: NDArray, C: NDArray, *, dt: float | None = None, tol: Tolerances | None = None
) -> tuple[Mode, ...]:
    """Every eigenvalue of A with its PBH evidence and structural observability.

    Convenience wrapper around :func:`observability`; see
    :class:`Mode`.
    """
    return observability(LinearSystem(A, C, dt=dt), tol=tol).modes
