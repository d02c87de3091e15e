"""The detectability certificate: its parts, its lossless JSON form and its re-check without any solver.

**The parts.**  The :class:`Verdict`, the :class:`Witness` of a not_detectable verdict and
the :class:`SolverRecord` of what ran (rendered from the typed :class:`Route` and
:class:`Attempt`), with their JSON forms.

A witness is an unobservable mode on the unstable side, ``A v = lambda v``, ``C v = 0``
(the Popov-Belevitch-Hautus test; Hautus, "Stabilization, controllability and
observability of linear autonomous systems", Proc. KNAW A 73, 1970); floats are stored
as ``float.hex`` (bit-exact), as in :class:`~obscert.certify.certificate.DetectabilityCertificate`.

**The certificate and its lossless JSON form.**

A :class:`DetectabilityCertificate` carries a tri-state :class:`Verdict` and the evidence
that makes it checkable by anyone:

* ``detectable``: a gain ``L`` and a matrix ``P = P' > 0`` with
      continuous:  (A - L C)' P + P (A - L C) + 2 a P < 0        (certified rate a >= 0)
      discrete:    (A - L C)' P (A - L C) - rho^2 P < 0          (certified factor rho <= 1)
  so every error trajectory of the observer ``A - L C`` decays at least like
  ``exp(-a t)`` (``rho^k``) in the norm ``sqrt(e' P e)`` (Lyapunov; Boyd et al., "Linear
  Matrix Inequalities in System and Control Theory", SIAM 1994, sec. 5.1).
* ``not_detectable``: an eigenpair ``A v = lambda v, C v = 0`` with ``lambda`` on the
  unstable side (PBH), and the dual (Farkas) matrix ``W = Re(v v*)``.
* ``inconclusive``: neither could be verified; ``reason`` says what failed and what to try.

Robust certificates (the default of :func:`~obscert.certify.certify_detectability`) add
``distance``, a proven bracket of the relative distance to non-detectability of the
balanced pair, and the evidence of both bounds (:mod:`obscert.distance.evidence`): a
bounded-real certificate or a covering bound for ``lower`` (``robust``), a witness
perturbation for ``upper`` (``witness.perturbation`` of a not_detectable certificate).
The verdict is then about every pair within ``data_rtol`` (docs/guide/verdicts.md): re-checking proves
``lower > data_rtol`` for "detectable" and ``upper <= data_rtol`` for "not_detectable".

The JSON form stores every matrix as ``float.hex`` (bit-exact), the system itself and its
SHA-256 fingerprint, and a format version.

**Re-checking a stored certificate against a system, without any solver.**

``verify_certificate(cert_or_json, sys)`` accepts a :class:`DetectabilityCertificate`, its
dictionary or its JSON text, and re-derives the verdict's evidence from the raw numbers
with :mod:`obscert.verify.lyapunov`:

* detectable: ``P > 0`` and the Lyapunov (Stein) inequality at the stored rate, rigorously
  in floating point or exactly;
* not detectable: the witness identities ``A v = lambda v``, ``C v = 0`` (exactly for a
  rational witness; otherwise with the backward error recomputed and required to stay
  below ``rank_rtol``) and ``lambda`` on the unstable side of the requested rate;
* inconclusive: there is nothing to verify (``ok`` is False).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from enum import Enum, StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import verify as _verify
from ..arrays import frozen, frozen_or_none, matrix_from_json, matrix_to_json, parse_json_text
from ..distance.bracket import DistanceBracket, LowerBoundMethod, Measurement, MeasureStep
from ..distance.evidence import (
    EvidenceKind,
    Perturbation,
    RobustEvidence,
    check_perturbation,
    check_robust_evidence,
)
from ..entry import entry_point
from ..errors import ModelError, VerificationError
from ..system import LinearSystem
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from ..verify.inputs import Verification, verification_mode
from ..verify.rational import parse_rational

__all__ = [
    "Verdict", "CandidateRoute", "Step", "Route", "Attempt", "Witness", "SolverRecord", "AlternativePair",
    "DetectabilityCertificate", "CERTIFICATE_FORMAT", "CERTIFICATE_VERSION", "CertificateCheck",
    "check_certificate", "verify_certificate",
]


class Verdict(str, Enum):
    """The three verdicts; compares equal to the plain strings."""

    DETECTABLE = "detectable"
    NOT_DETECTABLE = "not_detectable"
    INCONCLUSIVE = "inconclusive"

    def __str__(self) -> str:
        return self.value


class CandidateRoute(StrEnum):
    """How a Lyapunov candidate ``(P, L)`` was found (:mod:`obscert.certify.lyapunov_pair`)."""

    STRUCTURE_RICCATI = "structure+riccati"
    STRUCTURE_GAIN = "structure-gain"
    KALMAN = "kalman"
    ROBUST = "robust"
    LMI = "lmi"


class Step(StrEnum):
    """A step of :func:`~obscert.certify.certify_detectability` (the bracket's own steps
    are :class:`~obscert.distance.bracket.Measurement`)."""

    STRUCTURE = "structure"
    EXACT_STRUCTURE = "exact-structure"
    WITNESS = "witness"
    EXACT_WITNESS = "exact-witness"
    WITNESS_PERTURBATION = "witness-perturbation"
    CANDIDATE = "candidate"
    """A candidate ``(P, L)`` of the fast route, named by its :class:`CandidateRoute`."""
    LYAPUNOV = "lyapunov"
    """A Lyapunov ``(P, L)`` after a robust verdict: ``"lyapunov-<route>"``."""
    ROBUST = "robust"
    """A robust verdict: ``"robust-<lower-bound proof>[, P and L by <route>]"``."""


@dataclass(frozen=True)
class Route:
    """What ran, typed; ``str(route)`` is its name in ``SolverRecord`` (module docstring).

    Attributes
    ----------
    step : Step or Measurement
    pair : CandidateRoute or None
        The route of ``(P, L)`` (steps ``CANDIDATE``, ``LYAPUNOV``, ``ROBUST``).
    evidence : LowerBoundMethod or None
        The proof of the bracket's lower end (step ``ROBUST``).

    Examples
    --------
    >>> str(Route(Step.ROBUST, CandidateRoute.ROBUST, LowerBoundMethod.BOUNDED_REAL))
    'robust-bounded-real, P and L by robust'
    >>> str(Route(Step.LYAPUNOV, CandidateRoute.KALMAN))
    'lyapunov-kalman'
    """

    step: Step | Measurement
    pair: CandidateRoute | None = None
    evidence: LowerBoundMethod | None = None

    def __str__(self) -> str:
        if self.step is Step.CANDIDATE:
            return str(self.pair)
        if self.step is Step.LYAPUNOV:
            return f"lyapunov-{self.pair}"
        if self.step is Step.ROBUST:
            text = f"robust-{self.evidence}"
            return text if self.pair is None else f"{text}, P and L by {self.pair}"
        return str(self.step)


@dataclass(frozen=True)
class Attempt:
    """One route tried and its outcome; ``str()`` is the entry of ``SolverRecord.attempts``.

    Examples
    --------
    >>> str(Attempt(Route(Step.CANDIDATE, CandidateRoute.KALMAN), "verified"))
    'kalman: verified'
    """

    route: Route
    outcome: str

    @classmethod
    def of(cls, step: MeasureStep) -> Attempt:
        """The attempt of one step of the bracket driver."""
        return cls(Route(step.what), step.outcome)

    def __str__(self) -> str:
        return f"{self.route}: {self.outcome}"


def _hex(x: float | None) -> str | None:
    return None if x is None else float(x).hex()


def _unhex(s: str | None) -> float | None:
    return None if s is None else float.fromhex(s)


@dataclass(frozen=True, eq=False)
class Witness:
    """An unobservable mode on the unstable side: ``A v = lambda v``, ``C v = 0``.

    Attributes
    ----------
    eigenvalue : complex
    vector : ndarray (n,), complex, unit 2-norm
    residual_eig, residual_output : float
        ``||A v - lambda v|| / (||A|| ||v||)`` and ``||C v|| / (||C|| ||v||)``.
    backward_error : float
        ``||[A v - lambda v; C v]|| / (||[A; C]|| ||v||)``: a relative perturbation of the
        data of this size makes the pair exactly non-detectable.
    exact : bool
        True when the identities hold exactly in rational arithmetic on the given data
        (then ``backward_error`` is 0 and the witness is a proof).
    dual : ndarray (n, n) or None
        The Farkas certificate ``W = Re(v v*) >= 0`` with ``C W = 0`` and
        ``A W + W A' >= 0`` (discrete: ``A W A' - W >= 0``) up to the same residual level.
    rational : (str, tuple of str) or None
        For an exact witness: ``lambda`` and ``v`` as exact ``"p/q"`` strings (``vector``
        is then their binary64 rounding, for display).
    perturbation : Perturbation or None
        For a robust witness: the witness perturbation of the scaled pair
        (:class:`~obscert.distance.evidence.Perturbation`) whose proven relative size
        (``perturbation.size``, also ``backward_error``) is the bracket's ``upper``;
        ``eigenvalue`` and ``vector`` are then its mode in the units and coordinates of
        ``A`` (at a requested rate: of the shifted pair, mapped back), residuals those of
        the unperturbed data.
    """

    eigenvalue: complex
    vector: NDArray[np.complex128]
    residual_eig: float
    residual_output: float
    backward_error: float
    exact: bool = False
    dual: NDArray[np.float64] | None = None
    rational: tuple[str, tuple[str, ...]] | None = None
    perturbation: Perturbation | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "perturbation": None if self.perturbation is None else self.perturbation.to_dict(),
            "eigenvalue": [_hex(self.eigenvalue.real), _hex(self.eigenvalue.imag)],
            "vector": matrix_to_json(self.vector),
            "residual_eig": self.residual_eig,
            "residual_output": self.residual_output,
            "backward_error": self.backward_error,
            "exact": self.exact,
            "dual": matrix_to_json(self.dual),
            "rational": None if self.rational is None else
            {"eigenvalue": self.rational[0], "vector": list(self.rational[1])},
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Witness:
        re, im = d["eigenvalue"]
        vec = matrix_from_json(d["vector"])
        rat = d.get("rational")
        pert = d.get("perturbation")
        return cls(complex(float.fromhex(re), float.fromhex(im)), frozen(np.asarray(vec, complex)),
                   float(d["residual_eig"]), float(d["residual_output"]),
                   float(d["backward_error"]), bool(d.get("exact", False)),
                   frozen_or_none(matrix_from_json(d.get("dual"))),
                   None if rat is None else (rat["eigenvalue"], tuple(rat["vector"])),
                   None if pert is None else Perturbation.from_dict(pert))


@dataclass(frozen=True, eq=False)
class SolverRecord:
    """What ran to find the evidence.

    Attributes
    ----------
    method : str
        "structure+lyapunov", "lmi", ...: the route that produced the verified evidence
        (or the last route tried).
    attempts : tuple of str
        Every route tried, in order, each with its outcome.
    raw_status : str
        The LMI solver's own status when an LMI ran, else "".
    seconds : float
        Wall time of the whole certification.
    """

    method: str
    attempts: tuple[str, ...] = ()
    raw_status: str = ""
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"method": self.method, "attempts": list(self.attempts),
                "raw_status": self.raw_status, "seconds": self.seconds}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SolverRecord:
        return cls(d["method"], tuple(d.get("attempts", ())), d.get("raw_status", ""),
                   float(d.get("seconds", 0.0)))


@dataclass(frozen=True, eq=False)
class AlternativePair:
    """A second verified Lyapunov pair of a robust detectable certificate.

    The certificate's own ``(P, L)`` is the gain whose bounded-real inequality proves the
    bracket's lower end (the pair the guarantee is about).  Where the structural route
    (Riccati on the observable part) gives a pair that certifies a higher decay rate, it is
    kept here under its name: a faster gain for the stored numbers, without the radius.

    Attributes
    ----------
    route : str
        The route that found it (``"structure+riccati"``).
    P, L : ndarray
        The Lyapunov matrix and gain, verified on the original data.
    decay_rate : float
        The rate they certify (continuous ``a``, discrete ``rho``).
    """

    route: str
    P: NDArray[np.float64]
    L: NDArray[np.float64]
    decay_rate: float

    def to_dict(self) -> dict[str, Any]:
        return {"route": self.route, "P": matrix_to_json(self.P), "L": matrix_to_json(self.L),
                "decay_rate": _hex(self.decay_rate)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> AlternativePair:
        """Inverse of :meth:`to_dict`; ``ValueError`` names a missing or malformed key."""
        if not isinstance(d, dict):
            raise ValueError(f"alternative pair must be a table, found {d!r}")
        P, L, rate = matrix_from_json(d.get("P")), matrix_from_json(d.get("L")), d.get("decay_rate")
        if P is None or L is None or not isinstance(rate, str):
            raise ValueError("alternative pair needs 'P', 'L' and a float.hex 'decay_rate'")
        return cls(str(d.get("route", "")), frozen(P), frozen(L), float.fromhex(rate))


CERTIFICATE_FORMAT = "obscert-detectability-certificate"
CERTIFICATE_VERSION = 1


@dataclass(frozen=True, eq=False)
class DetectabilityCertificate:
    """Outcome of :func:`obscert.certify_detectability` (see the module docstring).

    Attributes
    ----------
    verdict : Verdict
    reason : str
        Empty only when the verdict is certified.
    system : LinearSystem
        The system certified (fingerprint checked on reload).
    P, L : ndarray or None
        The Lyapunov matrix and observer gain (detectable).
    decay_rate : float or None
        Continuous time: the certified rate ``a`` (>= 0); discrete time: the certified
        factor ``rho`` (<= 1).  ``None`` unless detectable.
    margins : dict
        Proven lower bounds from the verification (``p_lower_bound``,
        ``residual_lower_bound``, ``evaluation_bound``, ``margin``), ``cond_P``,
        ``robustness_radius`` (perturbations of A and C of 2-norm below it keep the same
        P, L valid) and ``distance_to_non_detectability`` where computed; for the gain of a
        bounded-real certificate also ``gain_radius`` (perturbations of ``[A; C]`` of 2-norm
        below it keep ``A - L C`` stable at the rate, with another Lyapunov matrix) and
        ``gain_radius_relative`` (the same in the balanced coordinates, relative: the
        bracket's lower end).
    witness : Witness or None
        (not_detectable)
    verification : Verification
        How ``(P, L)`` or the witness was checked: ``RIGOROUS_FLOAT``, ``EXACT``, or ``NONE``
        (inconclusive); a ``str`` with those values ("rigorous-float", "exact", "none").
    solver : SolverRecord
    requested_rate : float
        The rate asked for (continuous: ``a``, default 0; discrete: ``rho``, default 1).
        "not_detectable" then means: no gain achieves it (an unobservable mode with
        ``Re lambda >= -a`` / ``|lambda| >= rho``).
    notes : tuple of str
        Findings beside the verdict (e.g. exact and floating-point structure disagree).
    structure : object
        The :class:`~obscert.structure.ObservabilityReport` used (not serialised).
    distance : DistanceBracket or None
        Proven bracket ``lower <= d / ||[A_b; C_b]||_2 <= upper`` of the relative distance
        of the balanced pair to non-detectability (at a requested rate: of the shifted pair
        ``(A + a I, C)`` resp. ``(A / rho, C)``, i.e. to the nearest pair for which no gain
        achieves the rate).  ``None`` only on certificates stored before brackets existed.
    robust : RobustEvidence or None
        The evidence of ``distance.lower`` (robust detectable certificates).
    data_rtol : float or None
        The data precision the verdict was decided at (``Tolerances.data_rtol``); ``None``
        for a verdict about the binary64 numbers only (``robust=False``).
    exact : object
        The :class:`~obscert.structure.ExactObservability` facts when the exact procedure
        ran (not serialised; its findings are in ``notes`` and ``solver.attempts``).
    alternative : AlternativePair or None
        Robust certificates whose lower end a bounded-real certificate proves: ``(P, L)``
        is that certificate's gain and Lyapunov matrix (original coordinates), and a
        structural pair that certifies a higher decay rate is kept here under its name.

    Notes
    -----
    Which ``(P, L)`` a robust ``detectable`` carries: when ``distance.lower`` comes from a
    bounded-real certificate (``robust.kind == "bounded-real"``), its gain ``L`` and its
    Lyapunov matrix ``P`` in the original coordinates, so the pair a user exports is the one
    the radius is about (``margins["gain_radius"]`` is its proven radius).  When
    it comes from the covering (``robust.kind == "covering"``), no single gain carries the
    bound: ``(P, L)`` is then a verified pair for the stored numbers (structural or Kalman),
    and ``notes`` says so.  :attr:`proofs` lists what was proven how.
    """

    verdict: Verdict
    reason: str
    system: LinearSystem
    P: NDArray[np.float64] | None = None
    L: NDArray[np.float64] | None = None
    decay_rate: float | None = None
    margins: dict[str, float] = field(default_factory=dict)
    witness: Witness | None = None
    verification: Verification = Verification.NONE
    solver: SolverRecord = field(default_factory=lambda: SolverRecord("none"))
    requested_rate: float = 0.0
    notes: tuple[str, ...] = ()
    structure: Any = field(default=None, repr=False)
    distance: DistanceBracket | None = None
    robust: RobustEvidence | None = None
    data_rtol: float | None = None
    exact: Any = field(default=None, repr=False)
    alternative: AlternativePair | None = None

    @property
    def best_decay_rate(self) -> float | None:
        """The fastest certified rate: of ``(P, L)`` or of the :attr:`alternative` pair
        (continuous: the larger ``a``; discrete: the smaller ``rho``); ``None`` unless
        detectable.  Robust certificates verify the bounded-real gain at the requested
        rate; a faster structural pair is the alternative."""
        rates = [r for r in (self.decay_rate, None if self.alternative is None
                             else self.alternative.decay_rate) if r is not None]
        if not rates:
            return None
        return min(rates) if self.system.discrete else max(rates)

    @property
    def proofs(self) -> tuple[tuple[str, Verification], ...]:
        """What was proven how: ``(claim, "exact" | "rigorous-float")`` pairs.

        ``verification`` names how ``(P, L)`` (or the witness) was checked; the robust
        evidence (bounded-real inequality, level sets, covering) is always checked in rigorous floating
        point, and the exact structure, when it ran, is exact.
        """
        out: list[tuple[str, Verification]] = []
        if self.P is not None and self.L is not None:
            out.append(("Lyapunov pair (P, L) at the certified decay rate", self.verification))
        if self.witness is not None:
            out.append(("witness of an unobservable mode at or beyond the rate",
                        Verification.EXACT if self.witness.exact else Verification.RIGOROUS_FLOAT))
        if self.robust is not None:
            what = {EvidenceKind.BOUNDED_REAL: "bounded-real inequality of one gain",
                    EvidenceKind.LEVEL_SET: "level sets over the closed right half-plane",
                    EvidenceKind.COVERING: "covering of the unstable region"}[self.robust.kind]
            out.append((f"lower bound of the distance to non-detectability ({what})",
                        Verification.RIGOROUS_FLOAT))
        if self.exact is not None:
            out.append(("rank and stability of the exact structure of the binary64 data",
                        Verification.EXACT))
        return tuple(out)

    @property
    def certified(self) -> bool:
        """True for a verified "detectable" or "not_detectable"."""
        return self.verdict is not Verdict.INCONCLUSIVE

    def verify(self, mode: str | None = None) -> bool:
        """Re-check the evidence on the stored system, without any solver.

        Parameters
        ----------
        mode
            "rigorous-float" or "exact"; default: the mode the certificate was made with.
        """
        return check_certificate(self, self.system, mode=mode).ok

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        """Lossless JSON-ready dictionary."""
        return {
            "format": CERTIFICATE_FORMAT,
            "version": CERTIFICATE_VERSION,
            "verdict": self.verdict.value,
            "reason": self.reason,
            "system_fingerprint": self.system.fingerprint(),
            "system": self.system.to_dict(),
            "P": matrix_to_json(self.P),
            "L": matrix_to_json(self.L),
            "decay_rate": _hex(self.decay_rate),
            "margins": dict(self.margins),
            "witness": None if self.witness is None else self.witness.to_dict(),
            "verification": self.verification,
            "solver": self.solver.to_dict(),
            "requested_rate": _hex(self.requested_rate),
            "notes": list(self.notes),
            "distance": None if self.distance is None else self.distance.to_dict(),
            "robust": None if self.robust is None else self.robust.to_dict(),
            "data_rtol": _hex(self.data_rtol),
            "alternative": None if self.alternative is None else self.alternative.to_dict(),
        }

    def to_json(self, **kwargs: Any) -> str:
        """JSON text of :meth:`to_dict` (``kwargs`` go to :func:`json.dumps`)."""
        kwargs.setdefault("indent", 1)
        return json.dumps(self.to_dict(), **kwargs)

    @classmethod
    def from_dict(cls, d: dict[str, Any], system: LinearSystem | None = None) -> DetectabilityCertificate:
        """Rebuild from :meth:`to_dict` output.

        Parameters
        ----------
        system
            When given, the certificate must be about this system (fingerprint match);
            otherwise the embedded system is used.
        """
        if not isinstance(d, dict):
            raise VerificationError(f"not an obscert certificate: expected a JSON object, found "
                                    f"{type(d).__name__}")
        if d.get("format") != CERTIFICATE_FORMAT:
            raise VerificationError(
                f"not an obscert certificate: format is {d.get('format')!r}, expected {CERTIFICATE_FORMAT!r}")
        version = d.get("version")
        if type(version) is not int or version != CERTIFICATE_VERSION:
            raise VerificationError(
                f"certificate format version {version!r} is not supported (expected the "
                f"integer {CERTIFICATE_VERSION})")
        for key in ("system_fingerprint", "verdict"):
            if not isinstance(d.get(key), str):
                raise VerificationError(
                    f"malformed certificate: key {key!r} must be a string, found {d.get(key)!r}")
        try:
            verdict = Verdict(d["verdict"])
        except ValueError:
            raise VerificationError(
                f"malformed certificate: verdict {d['verdict']!r} is not one of "
                f"{[v.value for v in Verdict]}") from None

        def field(key: str, read: Any, default: Any = None) -> Any:
            """``read(d[key])`` (``default`` when absent or null); a malformed value raises
            ``VerificationError`` naming the key."""
            value = d.get(key)
            if value is None:
                return default
            try:
                return read(value)
            except (ModelError, ValueError, TypeError, KeyError, AttributeError, IndexError) as exc:
                raise VerificationError(f"malformed certificate: key {key!r}: {exc}") from None

        def hexfloat(x: Any) -> float | None:
            if not isinstance(x, str):
                raise ModelError(f"must be a float.hex string, found {type(x).__name__}")
            return _unhex(x)

        def strings(x: Any) -> tuple[str, ...]:
            if not (isinstance(x, list) and all(isinstance(v, str) for v in x)):
                raise ModelError("must be a list of strings")
            return tuple(x)

        def numbers(x: Any) -> dict[str, float]:
            if not isinstance(x, dict):
                raise ModelError("must be a table of numbers")
            return {str(k): float(v) for k, v in x.items()}

        def matrix(x: Any) -> NDArray[np.float64]:
            m = matrix_from_json(x if isinstance(x, dict) else {"not a table": x})
            return frozen(m)

        def text(x: Any) -> str:
            if not isinstance(x, str):
                raise ModelError(f"must be a string, found {type(x).__name__}")
            return x

        embedded = field("system", LinearSystem.from_dict)
        sys_ = system if system is not None else embedded
        if sys_ is None:
            raise VerificationError("certificate stores no system and none was given")
        if sys_.fingerprint() != d["system_fingerprint"]:
            raise VerificationError(
                "certificate is about a different system: fingerprint "
                f"{d['system_fingerprint'][:12]}... != {sys_.fingerprint()[:12]}...")
        return cls(
            verdict=verdict,
            reason=field("reason", text, ""),
            system=sys_,
            P=field("P", matrix),
            L=field("L", matrix),
            decay_rate=field("decay_rate", hexfloat),
            margins=field("margins", numbers, {}),
            witness=field("witness", Witness.from_dict),
            verification=field("verification", lambda x: Verification(text(x)), Verification.NONE),
            solver=field("solver", SolverRecord.from_dict, SolverRecord("none")),
            requested_rate=field("requested_rate", hexfloat, 0.0) or 0.0,
            notes=field("notes", strings, ()),
            distance=field("distance", DistanceBracket.from_dict),
            robust=field("robust", RobustEvidence.from_dict),
            data_rtol=field("data_rtol", hexfloat),
            alternative=field("alternative", AlternativePair.from_dict),
        )

    @classmethod
    def from_json(cls, text: str, system: LinearSystem | None = None) -> DetectabilityCertificate:
        """Rebuild from :meth:`to_json` text (``VerificationError`` for text that is not a
        certificate, naming the malformed key)."""
        try:
            doc = parse_json_text(text)
        except ModelError as exc:
            raise VerificationError(f"certificate text: {exc}") from None
        return cls.from_dict(doc, system)


# ------------------------------------------------------------------ re-checking
@dataclass(frozen=True)
class CertificateCheck:
    """Outcome of re-checking a certificate: ``ok`` and, when not ok, why."""

    ok: bool
    mode: Verification
    reason: str = ""

    def __bool__(self) -> bool:
        return self.ok


def check_certificate(cert: DetectabilityCertificate, sys: LinearSystem, *,
                      mode: str | None = None, tol: Tolerances | None = None) -> CertificateCheck:
    """Re-check ``cert`` on ``sys`` (see the module docstring).

    Malformed evidence (an asymmetric ``P``, a zero witness vector, matrices of the wrong
    shape) fails the check with the defect named in ``reason``; it is never passed.
    """
    mode_ = None if mode is None else verification_mode(mode)
    try:
        return _check(cert, sys, mode=mode_, tol=tol)
    except ModelError as exc:
        return CertificateCheck(False, mode_ or cert.verification, f"malformed evidence: {exc}")



def _check(cert: DetectabilityCertificate, sys: LinearSystem, *,
           mode: Verification | None, tol: Tolerances | None) -> CertificateCheck:
    tol = DEFAULT_TOLERANCES if tol is None else tol
    if sys.fingerprint() != cert.system.fingerprint():
        return CertificateCheck(False, Verification.NONE, "the certificate is about a different system")
    mode = mode or (cert.verification if cert.verification is not Verification.NONE else
                    Verification.RIGOROUS_FLOAT)
    if cert.verdict is Verdict.DETECTABLE:
        robust = cert.data_rtol is not None
        if robust and cert.robust is None:
            return CertificateCheck(False, mode, "robust detectable certificate without its "
                                    "robust evidence (bounded-real certificate or covering)")
        if not robust and (cert.P is None or cert.L is None):
            return CertificateCheck(False, mode, "detectable certificate without P, L or decay rate")
        if cert.decay_rate is None:
            return CertificateCheck(False, mode, "detectable certificate without a decay rate")
        if cert.P is not None or cert.L is not None:
            if cert.P is None or cert.L is None:
                return CertificateCheck(False, mode, "detectable certificate with only one of P, L")
            chk = _verify.verify_lyapunov(sys.A, sys.C, cert.P, cert.L,
                                          decay_rate=cert.decay_rate, dt=sys.dt,
                                          mode=mode)
            if not chk.ok:
                return CertificateCheck(False, mode, chk.reason)
        alt = cert.alternative
        if alt is not None:
            chk = _verify.verify_lyapunov(sys.A, sys.C, alt.P, alt.L, decay_rate=alt.decay_rate,
                                          dt=sys.dt, mode=mode)
            if not chk.ok:
                return CertificateCheck(False, mode, f"alternative pair ({alt.route}): {chk.reason}")
        if not robust:
            return CertificateCheck(True, mode, "")
        assert cert.robust is not None and cert.data_rtol is not None
        ok, why, lower = check_robust_evidence(cert.robust, sys, cert.requested_rate)
        if not ok:
            return CertificateCheck(False, Verification.RIGOROUS_FLOAT, f"robust evidence: {why}")
        if not lower > cert.data_rtol:
            return CertificateCheck(False, Verification.RIGOROUS_FLOAT,
                                    f"robust evidence proves a relative radius {lower:.3e}, not "
                                    f"above data_rtol {cert.data_rtol:.3e}")
        # (P, L) were checked in ``mode``; the bounded-real and covering checks run in
        # rigorous floating point only (DetectabilityCertificate.proofs)
        return CertificateCheck(True, mode, "")
    if cert.verdict is Verdict.NOT_DETECTABLE:
        w = cert.witness
        if w is None:
            return CertificateCheck(False, mode, "not_detectable certificate without a witness")
        rate = cert.requested_rate
        if w.rational is not None:
            lam_q = parse_rational(w.rational[0])
            vec_q = np.array([parse_rational(x) for x in w.rational[1]], dtype=object)
            plain = rate == (1.0 if sys.discrete else 0.0)
            if not plain:
                return CertificateCheck(False, Verification.EXACT,
                                        "exact witnesses are stored for the plain rate only")
            exact_ok = _verify.verify_witness_exact(sys.A, sys.C, lam_q, vec_q, dt=sys.dt)
            return CertificateCheck(bool(exact_ok), Verification.EXACT,
                                    "" if exact_ok else "exact witness identities fail")
        if w.perturbation is not None:
            limit = cert.data_rtol if cert.data_rtol is not None else tol.data_rtol
            pt = w.perturbation
            ok, why, size = check_perturbation(pt, sys, rate)
            if ok:  # the shown mode (units and coordinates of A) must be a witness itself
                v = np.asarray(w.vector, dtype=complex)
                if v.shape != (sys.n,):
                    raise ModelError(f"witness vector must have shape ({sys.n},), found {v.shape}")
                lam = complex(w.eigenvalue)
                lam_b = lam / rate if sys.discrete else lam + rate
                lam_s = complex(lam_b.real / pt.time_scale, lam_b.imag / pt.time_scale)
                v_s = np.asarray(v / np.asarray(pt.state_scale), dtype=complex)
                shown_pt = Perturbation(lam_s, v_s, pt.state_scale,
                                        pt.output_scale, pt.time_scale, float(limit))
                ok, why, _ = check_perturbation(shown_pt, sys, rate)
                why = f"the shown witness (eigenvalue {lam}, vector): {why}" if not ok else ""
            if not ok:
                return CertificateCheck(False, Verification.RIGOROUS_FLOAT, why)
            if not size <= limit:
                return CertificateCheck(False, Verification.RIGOROUS_FLOAT,
                                        f"witness perturbation of relative size {size:.3e} "
                                        f"exceeds data_rtol {limit:.3e}")
            return CertificateCheck(True, Verification.RIGOROUS_FLOAT, "")
        margin = 1.0 - rate if sys.discrete else rate
        wchk = _verify.verify_witness(sys.A, sys.C, w.eigenvalue, w.vector, dt=sys.dt,
                                      margin=margin, tolerances=tol)
        return CertificateCheck(wchk.ok, Verification.RIGOROUS_FLOAT, wchk.reason)
    return CertificateCheck(False, Verification.NONE, "an inconclusive certificate carries nothing to verify")


@entry_point()
def verify_certificate(obj: DetectabilityCertificate | dict | str, sys: LinearSystem | None = None,
                       *, mode: str | None = None, tol: Tolerances | None = None) -> CertificateCheck:
    """Re-check a certificate given as object, dictionary or JSON text.

    Parameters
    ----------
    obj
        The certificate.
    sys
        The system it must certify; default the system embedded in the certificate.
        A certificate about another system (fingerprint mismatch) raises
        :class:`VerificationError` when loaded from text, and fails the check otherwise.
    mode
        "rigorous-float" or "exact"; default: the certificate's own.
    """
    if isinstance(obj, str):
        try:
            obj = parse_json_text(obj)
        except ModelError as exc:
            raise VerificationError(f"certificate text: {exc}") from None
    if isinstance(obj, dict):
        obj = DetectabilityCertificate.from_dict(obj, sys)
    if not isinstance(obj, DetectabilityCertificate):
        raise VerificationError(f"expected a certificate, found {type(obj).__name__}")
    return check_certificate(obj, sys if sys is not None else obj.system, mode=mode, tol=tol)
