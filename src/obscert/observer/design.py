"""The result of observer synthesis: :class:`ObserverDesign`, its verdicts and its JSON form.

:func:`obscert.observer.synthesize_observer` returns an :class:`ObserverDesign` for the
gain ``L`` of ``x_hat' = A x_hat + L (y - C x_hat)``: the Lyapunov matrix ``P``, the
closed-loop spectrum of ``A - L C``, the certified bound and the evidence behind the verdict
(:class:`DesignVerdict`):

* ``"designed"``: ``(P, L)`` verified on the original data of every system, and the
  robustness radius proven for the gain above the data precision ``data_rtol``;
* ``"not_detectable"``: the pair (or a vertex) is not detectable within the data's
  precision: the certificate of :func:`obscert.certify_detectability` with its witness
  (``detectability``), the same verdict and witness as ``certify`` gives;
* ``"infeasible"``: a verified obstruction, an unobservable mode ``A v = lambda v``,
  ``C v = 0`` outside the region (an eigenvalue of ``A - L C`` for every ``L``, Hautus
  1969) or a checked Farkas certificate of the common-P LMI for a vertex subset;
* ``"inconclusive"``: anything else, with the reason.

A designed observer also carries ``distance``, the proven bracket of the relative distance
of the (nominal) pair to non-detectability whose ``lower`` end is the robustness radius
proven for the design's own gain (:mod:`obscert.observer.design_radius`), with its evidence
``robust``, and the data precision ``data_rtol`` it is to be compared with.

:meth:`ObserverDesign.verify` re-checks the evidence without any solver
(:func:`obscert.observer.design_check.check_design`).  :meth:`ObserverDesign.to_dict` is lossless
(matrices as ``float.hex``) and carries the format name :data:`DESIGN_FORMAT` and version
:data:`DESIGN_VERSION`; :meth:`ObserverDesign.from_dict` refuses another format or systems
whose fingerprints do not match.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen, matrix_from_json, matrix_to_json, parse_json_text
from ..certify.certificate import DetectabilityCertificate
from ..distance.bracket import DistanceBracket
from ..distance.evidence import RobustEvidence
from ..errors import ModelError, VerificationError
from ..system import LinearSystem

if TYPE_CHECKING:  # obscert.lmi loads cvxpy: imported where needed, so `import obscert` stays light
    from ..lmi.regions import Region
    from ..lmi.solver import SolveOutcome
    from ..verify.inputs import Verification
    from .design_check import InfeasibilityWitness

__all__ = ["DesignVerdict", "ObserverDesign", "DESIGN_FORMAT", "DESIGN_VERSION"]

DESIGN_FORMAT = "obscert-observer-design"
DESIGN_VERSION = 1


class DesignVerdict(str, Enum):
    """The design verdicts; compares equal to the plain strings.

    ``"not_detectable"`` is the verdict of :func:`obscert.certify_detectability` on the
    same data (the pair, or a vertex, is not detectable within the data's precision; its
    witness is in ``ObserverDesign.detectability``): no gain can be designed.
    """

    DESIGNED = "designed"
    INFEASIBLE = "infeasible"
    NOT_DETECTABLE = "not_detectable"
    INCONCLUSIVE = "inconclusive"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True, eq=False)
class ObserverDesign:
    """Outcome of :func:`obscert.observer.synthesize_observer`.

    Attributes
    ----------
    objective : str
        ``"decay"``, ``"region"``, ``"h2"`` or ``"hinf"``.
    verdict : DesignVerdict
    reason : str
        Empty only when the design is verified.
    systems : tuple of LinearSystem
        The systems designed for (the vertices, or the one system).
    L, P : ndarray or None
        Gain and Lyapunov matrix (original coordinates, read-only).
    closed_loop_eigenvalues : ndarray or None
        Eigenvalues of ``A - L C``: shape ``(n,)`` for one system, ``(k, n)`` for ``k``
        vertices (row ``i`` for vertex ``i``).
    bound : float or None
        ``"decay"``: the certified rate (``a`` continuous, ``rho`` discrete); ``"h2"``: the
        cost ``trace(W X)``; ``"hinf"``: gamma; ``"region"``: None.
    region : Region or None
        The region certified (for ``"decay"`` the equivalent ``half_plane(a)`` /
        ``disk(0, rho)``).
    max_gain_norm : float or None
        The requested bound on ``||L||_2`` (verified when set).
    breaking_vertices : tuple of int or None
        A vertex subset that is already infeasible (indices into ``systems``).
    witness : InfeasibilityWitness or None
    verification : dict
        Mode and the proven numbers per vertex (see :func:`obscert.observer.design_check.check_design`).
    outcome : SolveOutcome or None
        The last solver outcome that mattered (not serialised beyond its dictionary).
    steps : tuple of (float, bool, str)
        Rates tried by ``maximize_decay``: ``(rate, accepted, solver status)``.
    noise : dict
        H2/H-infinity data needed to re-check the bound (``G``, ``Q``, ``R``, ...).
    seconds : float
    details : object
        The delegated result object (h2/hinf, not serialised), or ``{"duals": W}``: the
        Farkas multipliers ``W[vertex][part]`` of an infeasible vertex subset in the
        solver's coordinates (:func:`obscert.lmi.vertex_duals.check_dual`; serialised).
    distance : DistanceBracket or None
        Designed observers: ``lower`` is the relative robustness radius proven for THIS
        gain (every pair within it of the balanced nominal pair ``(A_b, C_b)`` is
        stabilised by ``L``; bounded-real inequality, :mod:`obscert.observer.design_radius`),
        ``upper`` the verified witness bound of the pair (no gain does better).  With
        vertices: of the nominal system.  ``None`` for other verdicts.
    robust : RobustEvidence or None
        The evidence of the radius at the nominal system (re-checked by :meth:`verify`).
    vertex_robust : tuple of RobustEvidence or None
        With vertices: the evidence of the radius at each further vertex (``distance.lower``
        is the smallest of all).
    detectability : DetectabilityCertificate or None
        ``"not_detectable"``: the certificate of :func:`obscert.certify_detectability`
        (verdict, witness, bracket) of the pair that is not detectable; otherwise the one
        consulted when the design alone did not decide, if any.
    data_rtol : float or None
        The data precision (``Tolerances.data_rtol``) the design was made with; an export
        refuses a gain whose rounded radius is not above it.
    """

    objective: str
    verdict: DesignVerdict
    reason: str
    systems: tuple[LinearSystem, ...]
    L: NDArray[np.float64] | None = None
    P: NDArray[np.float64] | None = None
    closed_loop_eigenvalues: NDArray[np.complex128] | None = None
    bound: float | None = None
    region: Region | None = None
    max_gain_norm: float | None = None
    breaking_vertices: tuple[int, ...] | None = None
    witness: InfeasibilityWitness | None = None
    verification: dict[str, Any] = field(default_factory=dict)
    outcome: SolveOutcome | None = None
    steps: tuple[tuple[float, bool, str], ...] = ()
    noise: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    seconds: float = 0.0
    details: Any = field(default=None, repr=False)
    distance: DistanceBracket | None = None
    robust: RobustEvidence | None = None
    data_rtol: float | None = None
    vertex_robust: tuple[RobustEvidence | None, ...] = ()
    detectability: DetectabilityCertificate | None = field(default=None, repr=False)

    @property
    def designed(self) -> bool:
        """True for a verified design."""
        return self.verdict is DesignVerdict.DESIGNED

    @property
    def system(self) -> LinearSystem:
        """The first (nominal) system."""
        return self.systems[0]

    def verify(self, mode: Verification | str | None = None) -> bool:
        """Re-check the evidence on the stored systems, without any solver.

        ``"designed"``: the certificate at every vertex (and the gain bound); ``"infeasible"``:
        the witness (or the Farkas check of the vertex subset); ``"inconclusive"``: False.

        Parameters
        ----------
        mode
            ``"rigorous-float"`` or ``"exact"``; default the mode used at design time.
        """
        from .design_check import check_design

        return check_design(self, mode).ok

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        """Lossless JSON-ready dictionary (matrices as ``float.hex``)."""
        return {
            "format": DESIGN_FORMAT,
            "version": DESIGN_VERSION,
            "objective": self.objective,
            "verdict": self.verdict.value,
            "reason": self.reason,
            "system_fingerprints": [s.fingerprint() for s in self.systems],
            "systems": [s.to_dict() for s in self.systems],
            "L": matrix_to_json(self.L),
            "P": matrix_to_json(self.P),
            "closed_loop_eigenvalues": matrix_to_json(self.closed_loop_eigenvalues),
            "bound": None if self.bound is None else float(self.bound).hex(),
            "region": None if self.region is None else self.region.to_dict(),
            "max_gain_norm": None if self.max_gain_norm is None else float(self.max_gain_norm).hex(),
            "breaking_vertices": None if self.breaking_vertices is None else list(self.breaking_vertices),
            "witness": None if self.witness is None else self.witness.to_dict(),
            "verification": _plain(self.verification),
            "outcome": None if self.outcome is None else self.outcome.to_dict(),
            "steps": [[float(r).hex(), bool(a), str(s)] for r, a, s in self.steps],
            "noise": {k: matrix_to_json(v) for k, v in self.noise.items()},
            "seconds": self.seconds,
            "duals": _duals_to_json(self.details),
            "distance": None if self.distance is None else self.distance.to_dict(),
            "robust": None if self.robust is None else self.robust.to_dict(),
            "data_rtol": None if self.data_rtol is None else float(self.data_rtol).hex(),
            "vertex_robust": [None if e is None else e.to_dict() for e in self.vertex_robust],
            "detectability": None if self.detectability is None else self.detectability.to_dict(),
        }

    def to_json(self, **kwargs: Any) -> str:
        """JSON text of :meth:`to_dict` (``kwargs`` go to :func:`json.dumps`)."""
        kwargs.setdefault("indent", 1)
        return json.dumps(self.to_dict(), **kwargs)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ObserverDesign:
        """Rebuild from :meth:`to_dict` (the solver outcome is not rebuilt: ``None``)."""
        from ..lmi.regions import Region
        from .design_check import InfeasibilityWitness

        if not isinstance(d, dict):
            raise VerificationError(f"not an obscert observer design: expected a JSON object, "
                                    f"found {type(d).__name__}")
        if d.get("format") != DESIGN_FORMAT or d.get("version") != DESIGN_VERSION \
                or type(d.get("version")) is not int:
            raise VerificationError(f"not an obscert observer design (format {d.get('format')!r}, "
                                    f"version {d.get('version')!r})")

        def field(key: str, read: Any, default: Any = None, required: bool = False) -> Any:
            """``read(d[key])`` (``default`` when absent or null); a malformed value raises
            ``VerificationError`` naming the key."""
            value = d.get(key)
            if value is None:
                if required:
                    raise VerificationError(f"malformed observer design: key {key!r} is missing")
                return default
            try:
                return read(value)
            except (ModelError, ValueError, TypeError, KeyError, AttributeError, IndexError) as exc:
                raise VerificationError(f"malformed observer design: key {key!r}: {exc}") from None

        def listed(x: Any) -> list[Any]:
            if not isinstance(x, list):
                raise ModelError(f"must be a list, found {type(x).__name__}")
            return x

        def table(x: Any) -> dict[str, Any]:
            if not isinstance(x, dict):
                raise ModelError(f"must be a table, found {type(x).__name__}")
            return x

        def hexfloat(x: Any) -> float:
            if not isinstance(x, str):
                raise ModelError(f"must be a float.hex string, found {type(x).__name__}")
            return float.fromhex(x)

        def text(x: Any) -> str:
            if not isinstance(x, str):
                raise ModelError(f"must be a string, found {type(x).__name__}")
            return x

        def matrix(x: Any) -> Any:
            return frozen(matrix_from_json(table(x)))

        systems = field("systems", lambda v: tuple(LinearSystem.from_dict(s) for s in listed(v)),
                        required=True)
        prints = field("system_fingerprints", listed, required=True)
        if [s.fingerprint() for s in systems] != prints:
            raise VerificationError("observer design is corrupt: system fingerprints do not match")
        return cls(
            objective=field("objective", text, required=True),
            verdict=field("verdict", DesignVerdict, required=True),
            reason=field("reason", text, ""),
            systems=systems, L=field("L", matrix), P=field("P", matrix),
            closed_loop_eigenvalues=field("closed_loop_eigenvalues", matrix),
            bound=field("bound", hexfloat),
            region=field("region", Region.from_dict),
            max_gain_norm=field("max_gain_norm", hexfloat),
            breaking_vertices=field("breaking_vertices",
                                    lambda v: tuple(int(i) for i in listed(v))),
            witness=field("witness", InfeasibilityWitness.from_dict),
            verification=field("verification", lambda v: dict(table(v)), {}), outcome=None,
            steps=field("steps", lambda v: tuple((hexfloat(r), bool(a), str(t))
                                                  for r, a, t in listed(v)), ()),
            noise=field("noise", lambda v: {str(k): matrix(m) for k, m in table(v).items()}, {}),
            seconds=field("seconds", float, 0.0),
            details=field("duals", lambda v: {"duals": tuple(tuple(matrix(w) for w in listed(row))
                                                             for row in listed(v))}),
            distance=field("distance", DistanceBracket.from_dict),
            robust=field("robust", RobustEvidence.from_dict),
            data_rtol=field("data_rtol", hexfloat),
            vertex_robust=field("vertex_robust", lambda v: tuple(
                None if e is None else RobustEvidence.from_dict(e) for e in listed(v)), ()),
            detectability=field("detectability", DetectabilityCertificate.from_dict),
        )

    @classmethod
    def from_json(cls, text: str) -> ObserverDesign:
        """Rebuild from :meth:`to_json` text (``VerificationError`` naming what is malformed)."""
        try:
            doc = parse_json_text(text)
        except ModelError as exc:
            raise VerificationError(f"observer design text: {exc}") from None
        return cls.from_dict(doc)


def _duals_to_json(details: Any) -> list[list[Any]] | None:
    """The Farkas multipliers of an infeasible vertex design (solver coordinates), if any."""
    duals = details.get("duals") if isinstance(details, dict) else None
    return None if duals is None else [[matrix_to_json(w) for w in row] for row in duals]


def _plain(x: Any) -> Any:
    """JSON-safe copy of the verification dictionary (numpy scalars to Python)."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    return x
