"""The result of :func:`obscert.structure.observability.observability`: the report and its evidence.

:class:`ObservabilityReport` holds the rank, the unobservable subspace and states, the
decomposition and the structural verdict; :class:`RankEvidence` the singular values of the
staircase behind the rank and how close the decision was.  The PBH modes (Hautus test, one
SVD per eigenvalue), the Kalman decomposition (seed eq. 10) and the four-part decomposition
(seed eq. 9) are evaluated on first access from what :class:`DeferredEvidence` keeps.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen, json_safe
from ..entry import blas_thread_limit
from ..system import LinearSystem
from ..tolerances import Tolerances
from .balance import Balancing
from .decomposition import (
    FourPartDecomposition,
    KalmanDecomposition,
    four_part_decomposition,
    kalman_decomposition,
)
from .named import Combination, reduced_directions
from .pbh import Mode, coincides, pbh_smallest, stability_of
from .staircase import StaircaseStep, controllability_staircase

__all__ = ["RankEvidence", "ObservabilityReport"]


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
        Reduced unobservable directions in named states (computed on first access).
    decomposition : KalmanDecomposition
        The observability form of seed eq. 10 (computed on first access).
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
    unobservable_eigenvalues: NDArray[np.complex128]
    stability_margin: float
    verdict: str
    reason: str
    balancing: Balancing
    discrete: bool
    _deferred: DeferredEvidence = field(repr=False, compare=False)

    @cached_property
    def combinations(self) -> tuple[Combination, ...]:
        """Reduced unobservable directions in named states (:func:`.named.reduced_directions`
        of the balanced basis mapped to original coordinates); computed on first access."""
        d = self._deferred
        return reduced_directions(d.bal.states_to_original(d.Z2), d.sys.state_names)

    @cached_property
    def modes(self) -> tuple[Mode, ...]:
        """Every eigenvalue of A with its PBH evidence (observable ones first).

        Computed on first access (:func:`~obscert.structure.pbh.pbh_smallest`: one SVD per
        eigenvalue, from 200 states on one Schur form and a QR update each) and then kept;
        under the library's BLAS thread limit (:func:`obscert.entry.blas_thread_limit`), as
        inside a public call, since the first access may come after it returned.
        """
        with blas_thread_limit():
            return self._deferred.modes()

    @cached_property
    def decomposition(self) -> KalmanDecomposition:
        """The observability form ``T' A T``, ``C T`` of seed eq. 10 (orthogonal ``T``).

        Computed on first access (an orthonormal completion and the transformed blocks).
        """
        with blas_thread_limit():
            return kalman_decomposition(self._deferred.sys.A, self._deferred.sys.C,
                                        self._deferred.V_orig)

    @cached_property
    def four_part(self) -> FourPartDecomposition | None:
        """The four-part decomposition of seed eq. 9, or None without inputs.

        Computed on first access (a controllability staircase of ``(A, B)``).
        """
        with blas_thread_limit():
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



@dataclass(frozen=True, eq=False)
class DeferredEvidence:
    """What the PBH modes and the four-part decomposition need, kept for lazy evaluation.

    They, and the Kalman decomposition, are evidence beside the structural answer, not
    inputs to it, and cost more than the staircase itself (one SVD per eigenvalue, from 200
    states on a QR update each; a second staircase): certification does not need them,
    reports do.  The eigenvalues and
    eigenvectors are real or complex arrays (numpy returns a real array when every
    eigenvalue is real).  The observable block's eigenvalues are computed with the modes,
    from ``K_obs = Z1' A_s Z1`` (balanced data).
    """

    sys: LinearSystem
    bal: Balancing
    Z2: NDArray[np.float64]
    K_obs: NDArray[np.float64]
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
        eig_obs = np.linalg.eigvals(self.K_obs) if self.K_obs.size else np.zeros(0, complex)
        pbh = pbh_smallest(As, Cs, [complex(z) for z in eig_obs]
                           + [complex(z) for z in self.eig_unobs])
        for lam, (s, v) in zip(eig_obs, pbh):
            x = bal.states_to_original(v)
            pbh_zero = s / self.ref <= limit and not coincides(lam, self.eig_unobs, self.ref)
            out.append(Mode(complex(lam), s / self.ref, not pbh_zero,
                            stability_of(complex(lam), self.margin, dt_discrete),
                            frozen(x / np.linalg.norm(x)), True, limit))
        for j, (lam, (s, _)) in enumerate(zip(self.eig_unobs, pbh[len(eig_obs):])):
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
