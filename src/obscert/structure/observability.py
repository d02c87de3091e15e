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

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._arrays import frozen, json_safe
from ..system import LinearSystem
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from .balance import Balancing, balance_pair
from .decomposition import (
    FourPartDecomposition,
    KalmanDecomposition,
    four_part_decomposition,
    kalman_decomposition,
)
from .named import Combination, coordinate_presence, reduced_directions
from .pbh import Mode, coincides, pbh_sigma_min, stability_of
from .staircase import StaircaseStep, controllability_staircase

__all__ = ["RankEvidence", "ObservabilityReport", "observability", "pbh_modes", "COORDINATE_ATOL"]

#: A state counts as touched by the unobservable subspace when the row norm of the
#: orthonormal basis (balanced coordinates) exceeds this; exact structural zeros give
#: ~1e-16, genuine participation is O(1e-3) or more in the bundled models.
COORDINATE_ATOL = 1e-8


@dataclass(frozen=True, eq=False)
class RankEvidence:
    """Why the rank is what it is.

    Attributes
    ----------
    steps : tuple of StaircaseStep
        Singular values and decision of every staircase step.
    threshold : float
        Absolute singular-value threshold on the balanced data.
    scale : float
        ``max(||A_bal||_2, ||C_bal||_2)``; ``threshold = rank_rtol * scale``.
    smallest_kept, largest_dropped : float
        Over all steps, relative to ``scale``.
    gap : float
        ``smallest_kept / largest_dropped`` (``inf`` when nothing was dropped).
    weak : bool
        True when ``gap < Tolerances.gap_warn``: the rank depends on the tolerance.
    deciding_ratio : float
        How far the closest decision is from the threshold ``t``:
        ``min(sigma_kept_min / t, t / sigma_dropped_max)`` over all steps (absolute values;
        ``inf`` when nothing was kept or dropped, or ``t = 0``).
    fragile : bool
        True when ``deciding_ratio < Tolerances.gap_warn``: a change of the threshold by
        that factor changes the rank.
    alternative_rank : int or None
        The rank the neighbouring decision gives (the closest kept value dropped, or the
        closest dropped value kept, and the staircase run again); ``None`` unless fragile.
    alternative_eigenvalues : ndarray (complex)
        The unobservable spectrum of that neighbouring decision (empty unless fragile).
    alternative_verdict : str or None
        The structural verdict of the neighbouring decision; ``None`` unless fragile.
    """

    steps: tuple[StaircaseStep, ...]
    threshold: float
    scale: float
    smallest_kept: float
    largest_dropped: float
    gap: float
    weak: bool
    deciding_ratio: float = float("inf")
    fragile: bool = False
    alternative_rank: int | None = None
    alternative_eigenvalues: NDArray[np.complex128] = field(
        default_factory=lambda: frozen(np.zeros(0, complex)))
    alternative_verdict: str | None = None

    def describe(self, rank: int, gap_warn: float) -> str:
        """One sentence on a fragile decision (empty when the evidence is not fragile)."""
        if not self.fragile:
            return ""
        eigs = ", ".join(_fmt(z) for z in self.alternative_eigenvalues) or "none"
        return (f"fragile rank: the observable dimension {rank} was decided within a factor "
                f"{self.deciding_ratio:.3g} of the threshold {self.threshold:.3g} (below gap_warn "
                f"{gap_warn:g}); the neighbouring decision gives rank "
                f"{self.alternative_rank} (unobservable eigenvalues: {eigs}; structural verdict "
                f"{self.alternative_verdict})")

    def to_dict(self) -> dict:
        return {
            "threshold": self.threshold, "scale": self.scale,
            "smallest_kept": self.smallest_kept, "largest_dropped": self.largest_dropped,
            "gap": self.gap, "weak": self.weak,
            "deciding_ratio": self.deciding_ratio, "fragile": self.fragile,
            "alternative_rank": self.alternative_rank,
            "alternative_eigenvalues": [[z.real, z.imag] for z in
                                        np.asarray(self.alternative_eigenvalues, complex)],
            "alternative_verdict": self.alternative_verdict,
            "steps": [{"singular_values": s.singular_values.tolist(), "rank": s.rank,
                       "gap": s.gap} for s in self.steps],
        }


@dataclass(frozen=True, eq=False)
class ObservabilityReport:
    """Observability structure of a linear system (see :func:`observability`).

    Attributes
    ----------
    n, rank : int
    observable : bool
    tol : Tolerances
    rank_evidence : RankEvidence
    unobservable_basis : ndarray (n, n - rank)
        Orthonormal, original coordinates.
    unobservable_states : tuple of str
        Names of the states touched by the unobservable subspace (seed eq. 6-7).
    state_presence : ndarray (n,)
        Row norms behind ``unobservable_states`` (0: untouched, 1: fully unobservable).
    combinations : tuple of Combination
        Reduced unobservable directions in named states.
    decomposition : KalmanDecomposition
    four_part : FourPartDecomposition or None
        Present when the system has inputs (seed eq. 9).
    unobservable_eigenvalues : ndarray (complex)
    modes : tuple of Mode
        Every eigenvalue of A (observable ones first).
    stability_margin : float
        Absolute width of the inconclusive band used for ``verdict``.
    verdict : str
        "detectable", "not_detectable" or "inconclusive" (structural, tolerance-based).
    reason : str
        Empty when there is nothing to say; otherwise why the verdict is inconclusive
        and, for fragile rank evidence (``rank_evidence.fragile``), how close the decision
        was and what the neighbouring decision gives.
    balancing : Balancing
    discrete : bool
    """

    n: int
    rank: int
    observable: bool
    tol: Tolerances
    rank_evidence: RankEvidence
    unobservable_basis: NDArray[np.float64]
    unobservable_states: tuple[str, ...]
    state_presence: NDArray[np.float64]
    combinations: tuple[Combination, ...]
    decomposition: KalmanDecomposition
    unobservable_eigenvalues: NDArray[np.complex128]
    stability_margin: float
    verdict: str
    reason: str
    balancing: Balancing
    discrete: bool
    _deferred: _Deferred = field(repr=False, compare=False)

    @cached_property
    def modes(self) -> tuple[Mode, ...]:
        """Every eigenvalue of A with its PBH evidence (observable ones first).

        Computed on first access (one SVD per eigenvalue) and then kept.
        """
        return self._deferred.modes()

    @cached_property
    def four_part(self) -> FourPartDecomposition | None:
        """The four-part decomposition of seed eq. 9, or None without inputs.

        Computed on first access (a controllability staircase of ``(A, B)``).
        """
        return self._deferred.four_part()

    def to_dict(self) -> dict:
        """JSON-ready summary (strict JSON: non-finite numbers as "inf"/"nan" strings)."""
        return json_safe({
            "n": self.n, "rank": self.rank, "observable": self.observable,
            "verdict": self.verdict, "reason": self.reason,
            "unobservable_states": list(self.unobservable_states),
            "combinations": [c.to_dict() for c in self.combinations],
            "unobservable_eigenvalues": [[z.real, z.imag] for z in self.unobservable_eigenvalues],
            "stability_margin": self.stability_margin,
            "rank_evidence": self.rank_evidence.to_dict(),
            "decomposition_residual": self.decomposition.residual,
            "modes": [m.to_dict() for m in self.modes],
            "discrete": self.discrete,
        })


def _fmt(z: complex) -> str:
    z = complex(z)
    return f"{z.real + 0.0:.4g}" if z.imag == 0 else f"{z.real + 0.0:.4g}{z.imag:+.4g}j"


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


@dataclass(frozen=True, eq=False)
class _Deferred:
    """What the PBH modes and the four-part decomposition need, kept for lazy evaluation.

    Both are evidence beside the structural answer, not inputs to it, and cost more than
    the staircase itself (one SVD per eigenvalue; a second staircase): certification does
    not need them, reports do.  The eigenvalues and eigenvectors are real or complex arrays
    (numpy returns a real array when every eigenvalue is real).
    """

    sys: LinearSystem
    bal: Balancing
    Z2: NDArray[np.float64]
    eig_obs: NDArray[np.inexact[Any]]
    eig_unobs: NDArray[np.inexact[Any]]
    w_unobs: NDArray[np.inexact[Any]]
    V_orig: NDArray[np.float64]
    margin: float
    ref: float
    norm_A: float
    tol: Tolerances

    def modes(self) -> tuple[Mode, ...]:
        As, Cs, bal, dt_discrete = self.bal.A, self.bal.C, self.bal, self.sys.discrete
        limit = self.tol.rank_rtol  # the staircase's threshold, relative to self.ref
        out: list[Mode] = []
        for lam in self.eig_obs:
            s, v = pbh_sigma_min(As, Cs, complex(lam))
            x = bal.states_to_original(v)
            pbh_zero = s / self.ref <= limit and not coincides(lam, self.eig_unobs, self.ref)
            out.append(Mode(complex(lam), s / self.ref, not pbh_zero,
                            stability_of(complex(lam), self.margin, dt_discrete),
                            frozen(x / np.linalg.norm(x)), True, limit))
        for j, lam in enumerate(self.eig_unobs):
            s, _ = pbh_sigma_min(As, Cs, complex(lam))
            x = bal.states_to_original(self.Z2 @ self.w_unobs[:, j])
            out.append(Mode(complex(lam), s / self.ref, False,
                            stability_of(complex(lam), self.margin, dt_discrete),
                            frozen(x / np.linalg.norm(x)), False, limit))
        return tuple(out)

    def four_part(self) -> FourPartDecomposition | None:
        sys, bal = self.sys, self.bal
        if sys.m == 0:
            return None
        Bs = sys.B / bal.state_scale[:, None]
        cscale = max(self.norm_A, float(np.linalg.norm(Bs, 2)))
        csc = controllability_staircase(bal.A, Bs, self.tol.rank_rtol * cscale)
        R_orig = bal.states_to_original(csc.Z[:, :csc.rank])
        if R_orig.shape[1]:
            R_orig, _ = np.linalg.qr(R_orig)
        return four_part_decomposition(sys.A, sys.B, sys.C, R_orig, self.V_orig)


def observability(
    sys: LinearSystem, tol: Tolerances | None = None, *, balance: bool = True
) -> ObservabilityReport:
    """Observability structure of ``sys`` by an orthogonal staircase on balanced data.

    Parameters
    ----------
    sys : LinearSystem
    tol : Tolerances, optional
        Rank and stability thresholds; default :data:`obscert.DEFAULT_TOLERANCES`.
    balance
        Balance the pair first (default).  Off only for comparisons.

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
    nA_s = float(np.linalg.norm(As, 2))
    scale = max(nA_s, float(np.linalg.norm(Cs, 2)))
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
    decomp = kalman_decomposition(A, C, V_orig)

    # spectra from the balanced blocks (similarity-invariant, better conditioned)
    K_obs = Z1.T @ As @ Z1
    K_unobs = Z2.T @ As @ Z2
    eig_obs = np.linalg.eigvals(K_obs) if r else np.zeros(0, complex)
    eig_unobs, w_unobs = (np.linalg.eig(K_unobs) if r < n
                          else (np.zeros(0, complex), np.zeros((0, 0))))
    ref = scale if scale > 0 else 1.0
    deferred = _Deferred(sys, bal, Z2, eig_obs, eig_unobs, w_unobs, V_orig, margin, ref,
                         nA_s, tol)

    presence = coordinate_presence(Z2)
    unobs_states = tuple(nm for nm, pr in zip(sys.state_names, presence) if pr > COORDINATE_ATOL)
    combos = reduced_directions(bal.states_to_original(Z2), sys.state_names)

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
        state_presence=presence, combinations=combos, decomposition=decomp,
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
