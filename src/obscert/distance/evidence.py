r"""The evidence of robust verdicts, stored and re-checked without any solver.

A robust verdict is a statement about every pair within relative distance ``data_rtol``
of the balanced data (docs/guide/verdicts.md, the rules).  At a requested decay rate the pair is the
shifted one (:func:`~obscert.distance.pair.shifted_matrix`), and the rounding of the
shift (:func:`~obscert.distance.pair.shift_error_bound`) is subtracted from a
lower bound and added to an upper bound.

* :class:`Perturbation`: the upper-bound witness.  For ``lambda`` exactly in the unstable
  region ``Omega`` and ``v != 0`` of the scaled pair ``(A_s, C_s)``, the perturbation
  ``-r v^H / ||v||^2`` with ``r = [A_s - lambda I; C_s] v`` makes ``(lambda, v)`` an exactly
  unobservable eigenpair (Eising 1984; :mod:`obscert.distance.witness_bound`); its size is
  bounded rigorously by :func:`~obscert.distance.witness_bound.witness_residual_upper`.
* :class:`RobustEvidence`: the lower bound.  Either a bounded-real certificate
  ``(Y, L)`` of the scaled pair with radius ``delta`` (:mod:`obscert.distance.bounded_real`:
  every pair within ``delta`` is detectable, one gain for all), or the global covering bound
  (:mod:`obscert.distance.covering`), which is re-run on re-checking, over the region bounded by
  a re-verified witness, or the continuous-time level-set bound
  (:mod:`obscert.distance.level_set`): its lines ``x`` and squared levels ``q`` are stored, and
  re-checking re-proves each line (one eigenvalue solve and the rigorous Bauer-Fike
  exclusion of :mod:`obscert.distance.axis_exclusion`, no search and no solver) and
  recomputes the bound between them (Lipschitz or chord) over the region of the re-verified
  witness.

Malformed evidence (wrong shapes, scale factors that are not powers of two, a non-symmetric
``Y``) raises :class:`~obscert.errors.ModelError` from the checks, which the certificate
check reports as a named defect.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import ROUND_FLOOR, Decimal
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen, frozen_or_none, matrix_from_json, matrix_to_json
from ..errors import ModelError
from ..system import LinearSystem
from ..verify.floating import down, up
from .bounded_real import verify_bounded_real
from .covering import covering_lower_bound
from .level_set import check_level_set
from .pair import ScaledPair, pair_from_scales, shift_error_bound, shifted_matrix
from .witness_bound import in_region, witness_residual_upper

__all__ = [
    "EvidenceKind", "Perturbation", "RobustEvidence", "CoveringRun", "check_perturbation",
    "check_robust_evidence", "stored_pair", "claimed_lower", "CLAIM_DIGITS",
    "STORED_COVERING_EVALUATIONS",
]

Array = NDArray[np.float64]

CLAIM_DIGITS = 6
"""Significant digits of a stored lower bound (:func:`claimed_lower`)."""

STORED_COVERING_EVALUATIONS = 200_000
"""Budget of the covering re-run for evidence stored without its :class:`CoveringRun`
(files written before the arguments were stored): the default
``Tolerances.covering_evaluations``."""
STORED_TARGET_MARGIN = 1.01
STORED_TARGET_MIN = 1e-6
STORED_TARGET_MAX = 0.99
"""The covering re-run's target for such evidence: 1 % above the stored claim (relative to
the re-verified witness), kept inside ``(0, 1)`` as the covering requires."""


def claimed_lower(x: float, digits: int = CLAIM_DIGITS) -> float:
    """A proven lower bound ``x`` rounded *down* to ``digits`` significant decimal digits.

    What a certificate claims and a re-check must prove again.  The re-check repeats the
    same rigorous computation, but another BLAS may round its last bits differently; a
    claim ``10^-6`` (relative) below the issued bound leaves room for that and stays proven
    (any number below a lower bound is one).
    """
    x = float(x)
    if not (x > 0 and math.isfinite(x)):
        return x
    d = Decimal(x)
    q = float(d.quantize(Decimal(1).scaleb(d.adjusted() - digits + 1), rounding=ROUND_FLOOR))
    return q if q <= x else math.nextafter(q, -math.inf)


def _hexf(x: float) -> str:
    return float(x).hex()


def _vec(d: dict[str, Any], key: str) -> Array:
    v = matrix_from_json(d.get(key))
    if v is None or v.ndim != 1:
        raise ModelError(f"robust evidence: {key!r} must be a stored vector")
    return v


def _float(d: dict[str, Any], key: str) -> float:
    x = d.get(key)
    if not isinstance(x, str):
        raise ModelError(f"robust evidence: {key!r} must be a float.hex string, found {x!r}")
    try:
        return float.fromhex(x)
    except ValueError:
        raise ModelError(f"robust evidence: {key!r} is not a float.hex string: {x!r}") from None


@dataclass(frozen=True, eq=False)
class Perturbation:
    """A verified witness perturbation of the scaled (shifted) pair.

    Attributes
    ----------
    eigenvalue : complex
        ``lambda`` for the scaled pair (exactly in ``Omega``).
    vector : ndarray (n,), complex
        ``v`` in the scaled coordinates.
    state_scale, output_scale : ndarray
        Diagonals of ``D`` and ``E`` (powers of two).
    time_scale : float
        ``tau`` (1 in discrete time).
    size : float
        Proven upper bound of the relative size ``||[dA; dC]||_2 / ||[A_b; C_b]||_2`` of a
        perturbation after which the pair has an exactly unobservable mode in ``Omega``.
    """

    eigenvalue: complex
    vector: NDArray[np.complex128]
    state_scale: Array
    output_scale: Array
    time_scale: float
    size: float

    def to_dict(self) -> dict[str, Any]:
        return {"eigenvalue": [_hexf(self.eigenvalue.real), _hexf(self.eigenvalue.imag)],
                "vector": matrix_to_json(self.vector),
                "state_scale": matrix_to_json(self.state_scale),
                "output_scale": matrix_to_json(self.output_scale),
                "time_scale": _hexf(self.time_scale), "size": _hexf(self.size)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Perturbation:
        """Inverse of :meth:`to_dict`; ``ModelError`` names a missing or malformed key."""
        if not isinstance(d, dict):
            raise ModelError(f"robust evidence: perturbation must be a table, found {d!r}")
        lam = d.get("eigenvalue")
        if not (isinstance(lam, list) and len(lam) == 2 and all(isinstance(x, str) for x in lam)):
            raise ModelError(f"robust evidence: 'eigenvalue' must be two float.hex strings, "
                             f"found {lam!r}")
        vec = matrix_from_json(d.get("vector"))
        if vec is None or vec.ndim != 1:
            raise ModelError("robust evidence: 'vector' must be a stored vector")
        return cls(complex(float.fromhex(lam[0]), float.fromhex(lam[1])),
                   frozen(np.asarray(vec, dtype=complex)), frozen(_vec(d, "state_scale")),
                   frozen(_vec(d, "output_scale")), _float(d, "time_scale"), _float(d, "size"))


@dataclass(frozen=True, eq=False)
class CoveringRun:
    """The arguments of the covering that proved a stored lower bound.

    The covering (:func:`~obscert.distance.covering.covering_lower_bound`) is a function of the
    scaled pair and these arguments alone (it reads no clock), so re-running it with them on
    the rebuilt pair reproduces the issued bound, on any machine.

    Attributes
    ----------
    upper_abs : float
        The upper bound of the balanced pair's distance that sized the region.
    target_ratio : float
        The covering's target, in ``(0, 1)``.
    max_evaluations : int
        Its budget of evaluated centres.
    """

    upper_abs: float
    target_ratio: float
    max_evaluations: int

    def to_dict(self) -> dict[str, Any]:
        return {"upper_abs": _hexf(self.upper_abs), "target_ratio": _hexf(self.target_ratio),
                "max_evaluations": int(self.max_evaluations)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> CoveringRun:
        """Inverse of :meth:`to_dict`; ``ModelError`` names a missing or malformed key."""
        if not isinstance(d, dict):
            raise ModelError(f"robust evidence: 'covering_run' must be a table, found {d!r}")
        budget = d.get("max_evaluations")
        if isinstance(budget, bool) or not isinstance(budget, int) or budget < 1:
            raise ModelError(f"robust evidence: covering_run 'max_evaluations' must be a positive "
                             f"integer, found {budget!r}")
        ratio = _float(d, "target_ratio")
        if not 0.0 < ratio < 1.0:
            raise ModelError(f"robust evidence: covering_run 'target_ratio' must be in (0, 1), "
                             f"found {ratio!r}")
        return cls(_float(d, "upper_abs"), ratio, budget)


class EvidenceKind(StrEnum):
    """Which proof a :class:`RobustEvidence` stores (a ``str``: compares, stores and prints
    as its value)."""

    BOUNDED_REAL = "bounded-real"
    COVERING = "covering"
    LEVEL_SET = "level-set"

    def __repr__(self) -> str:
        return repr(self.value)


@dataclass(frozen=True, eq=False)
class RobustEvidence:
    """The proof of a lower bound of the distance to non-detectability.

    Attributes
    ----------
    kind : EvidenceKind
        ``"bounded-real"`` (``Y``, ``L``, ``delta`` below), ``"covering"`` (the global
        bound, re-run when re-checked, over the region bounded by ``upper_witness``) or
        ``"level-set"`` (``lines``, ``levels`` below, over the region bounded by
        ``upper_witness``).
    Y, L : ndarray or None
        Certificate matrix and gain of the scaled pair (bounded-real).
    state_scale, output_scale : ndarray
    time_scale : float
    delta : float
        The radius claimed for the scaled pair (bounded-real; 0 for the covering).
    lower : float
        The relative lower bound claimed (after the shift's rounding).
    upper_witness : Perturbation or None
        For the covering and the level sets: the witness whose size bounds the region.
    covering_run : CoveringRun or None
        For the covering: the arguments it ran with (re-run with them when re-checked);
        ``None`` only in evidence read from files written before they were stored.
    lines, levels : ndarray or None
        For the level sets: the lines ``Re lambda = x`` of the scaled pair (increasing from
        0) and the squared levels ``q`` proven on them (0: none).
    """

    kind: EvidenceKind
    Y: Array | None
    L: Array | None
    state_scale: Array
    output_scale: Array
    time_scale: float
    delta: float
    lower: float
    upper_witness: Perturbation | None = None
    covering_run: CoveringRun | None = None
    lines: Array | None = None
    levels: Array | None = None

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "kind", EvidenceKind(self.kind))
        except ValueError:
            raise ModelError(f"robust evidence: 'kind' must be one of "
                             f"{', '.join(repr(k) for k in EvidenceKind)}, found {self.kind!r}") from None

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "Y": matrix_to_json(self.Y), "L": matrix_to_json(self.L),
                "state_scale": matrix_to_json(self.state_scale),
                "output_scale": matrix_to_json(self.output_scale),
                "time_scale": _hexf(self.time_scale), "delta": _hexf(self.delta),
                "lower": _hexf(self.lower),
                "upper_witness": None if self.upper_witness is None else
                self.upper_witness.to_dict(),
                "covering_run": None if self.covering_run is None else self.covering_run.to_dict(),
                "lines": matrix_to_json(self.lines), "levels": matrix_to_json(self.levels)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RobustEvidence:
        """Inverse of :meth:`to_dict`; ``ModelError`` names a missing or malformed key."""
        if not isinstance(d, dict):
            raise ModelError(f"robust evidence must be a table, found {d!r}")
        kind = d.get("kind")
        if kind not in tuple(EvidenceKind):
            raise ModelError(f"robust evidence: 'kind' must be 'bounded-real', 'covering' or "
                             f"'level-set', found {kind!r}")
        uw, run = d.get("upper_witness"), d.get("covering_run")
        return cls(kind, frozen_or_none(matrix_from_json(d.get("Y"))),
                   frozen_or_none(matrix_from_json(d.get("L"))), frozen(_vec(d, "state_scale")),
                   frozen(_vec(d, "output_scale")), _float(d, "time_scale"),
                   _float(d, "delta"), _float(d, "lower"),
                   None if uw is None else Perturbation.from_dict(uw),
                   None if run is None else CoveringRun.from_dict(run),
                   frozen_or_none(matrix_from_json(d.get("lines"))),
                   frozen_or_none(matrix_from_json(d.get("levels"))))


# --------------------------------------------------------------------------- checks
def stored_pair(sys: LinearSystem, rate: float, state_scale: Array, output_scale: Array,
                time_scale: float) -> tuple[ScaledPair, float]:
    """The scaled shifted pair for stored scales and the shift's rounding bound (balanced
    units)."""
    shifted = shifted_matrix(sys.A, rate, sys.discrete)
    if sys.discrete and time_scale != 1.0:
        raise ModelError(f"robust evidence: time_scale must be 1 in discrete time, found "
                         f"{time_scale!r}")
    pair = pair_from_scales(shifted, sys.C, state_scale, output_scale, time_scale,
                            discrete=sys.discrete)
    return pair, shift_error_bound(sys.A, shifted, rate, pair)


def _pair_for_scales(sys: LinearSystem, rate: float, state_scale: Array, output_scale: Array,
                     time_scale: float, pair: ScaledPair | None) -> tuple[ScaledPair, float]:
    """:func:`stored_pair` for these scales, or ``pair`` with the shift's rounding bound when
    it is the scaled shifted pair of ``sys`` at ``rate`` with exactly these scales
    (:func:`~obscert.distance.pair.scaled_pair` gives the same exact rescaling and norm
    bounds as :func:`stored_pair`)."""
    if (pair is not None and pair.time_scale == time_scale
            and np.array_equal(pair.state_scale, state_scale)
            and np.array_equal(pair.output_scale, output_scale)):
        return pair, shift_error_bound(sys.A, shifted_matrix(sys.A, rate, sys.discrete), rate,
                                       pair)
    return stored_pair(sys, rate, state_scale, output_scale, time_scale)


def check_perturbation(p: Perturbation, sys: LinearSystem, rate: float,
                       pair: ScaledPair | None = None) -> tuple[bool, str, float]:
    """Re-prove a witness perturbation: ``(ok, reason, size)`` with ``size`` the recomputed
    proven relative bound (``inf`` when not proven).

    ``pair``, when given, is the scaled shifted pair of ``sys`` at ``rate`` that the caller
    has just built for exactly ``p``'s scales (:func:`~obscert.distance.pair.scaled_pair`
    gives the same exact rescaling and norm bounds as :func:`stored_pair`); it is used only
    if its scales are those of ``p``, otherwise the pair is rebuilt.
    """
    pair, err = _pair_for_scales(sys, rate, p.state_scale, p.output_scale, p.time_scale, pair)
    if p.vector.shape != (sys.n,):
        raise ModelError(f"robust evidence: witness vector must have shape ({sys.n},), found "
                         f"{p.vector.shape}")
    if not (math.isfinite(p.eigenvalue.real) and math.isfinite(p.eigenvalue.imag)):
        return False, "witness eigenvalue is not finite", math.inf
    if not in_region(p.eigenvalue, sys.discrete):
        return False, (f"witness eigenvalue {p.eigenvalue} is not in the unstable region of the "
                       "scaled pair"), math.inf
    res = witness_residual_upper(np.asarray(pair.A), np.asarray(pair.C), p.eigenvalue,
                                 np.asarray(p.vector))
    if not pair.norm_lower > 0:
        return False, "the pair has norm 0", math.inf
    size = float(up(up(res + float(up(err / pair.time_scale))) / pair.norm_lower))
    if not size <= p.size:
        return False, (f"witness perturbation: recomputed size {size:.3e} exceeds the stored "
                       f"{p.size:.3e}"), size
    return True, "", size


def check_robust_evidence(ev: RobustEvidence, sys: LinearSystem, rate: float,
                          pair: ScaledPair | None = None) -> tuple[bool, str, float]:
    """Re-prove a lower bound: ``(ok, reason, lower)`` with ``lower`` the recomputed proven
    relative bound (0 when not proven).

    ``pair``, optional, is the scaled shifted pair of ``sys`` at ``rate`` that the caller has
    built; as in :func:`check_perturbation` it is used only if its scales are those of
    ``ev``, otherwise the pair is rebuilt, so the result is the same either way.
    """
    pair, err = _pair_for_scales(sys, rate, ev.state_scale, ev.output_scale, ev.time_scale,
                                 pair)
    nu_up = float(up(pair.time_scale * pair.norm_upper))
    err_rel = float(up(err / nu_up)) if err else 0.0
    if ev.kind is EvidenceKind.BOUNDED_REAL:
        if ev.Y is None or ev.L is None:
            raise ModelError("robust evidence: a bounded-real certificate needs Y and L")
        if not (math.isfinite(ev.delta) and ev.delta > 0):
            raise ModelError(f"robust evidence: delta must be a finite positive number, found "
                             f"{ev.delta!r}")
        shifted = shifted_matrix(sys.A, rate, sys.discrete)
        chk = verify_bounded_real(shifted, sys.C, ev.Y, ev.L, state_scale=ev.state_scale,
                                  output_scale=ev.output_scale, time_scale=ev.time_scale,
                                  dt=sys.dt, delta=ev.delta)
        if not chk.ok:
            return False, f"bounded-real inequality: {chk.reason}", 0.0
        lower = float(down(chk.delta_rel - err_rel))
    elif ev.kind is EvidenceKind.LEVEL_SET:
        if ev.upper_witness is None or ev.lines is None or ev.levels is None:
            raise ModelError("robust evidence: a level-set bound needs its upper witness, "
                             "lines and levels")
        if sys.discrete:
            raise ModelError("robust evidence: a level-set bound is for continuous time")
        ok, why, size = check_perturbation(ev.upper_witness, sys, rate, pair)
        if not ok:
            return False, f"level-set region: {why}", 0.0
        lower_s = check_level_set(pair, float(up(size * nu_up)), ev.lines.tolist(),
                                  ev.levels.tolist())
        nu_s = float(pair.norm_upper)
        lower = (max(float(down(float(down(lower_s / nu_s)) - err_rel)), 0.0)
                 if lower_s > 0 and nu_s > 0 else 0.0)
    else:
        if ev.upper_witness is None:
            raise ModelError("robust evidence: a covering bound needs its upper witness")
        ok, why, size = check_perturbation(ev.upper_witness, sys, rate, pair)
        if not ok:
            return False, f"covering region: {why}", 0.0
        run = ev.covering_run
        if run is None:  # evidence stored before the covering's arguments were
            upper_abs = float(up(size * nu_up))
            ratio = (min(STORED_TARGET_MAX, max(STORED_TARGET_MIN, STORED_TARGET_MARGIN
                                                 * (ev.lower + err_rel) / size))
                     if size > 0 else 0.5)
            run = CoveringRun(upper_abs, ratio, STORED_COVERING_EVALUATIONS)
        # the same pair and arguments give the same covering (it reads no clock), so the
        # issued bound comes back; the covering caps its bound at the region's upper_abs,
        # so a stored upper_abs cannot inflate it
        cov = covering_lower_bound(pair, run.upper_abs, target_ratio=run.target_ratio,
                                   max_evaluations=run.max_evaluations)
        lower = max(float(down(cov.lower - err_rel)), 0.0)
        if run is not ev.covering_run:
            # the verdict needs only ``lower > data_rtol``, which the certificate check compares
            return True, "", lower
    if not lower >= ev.lower:
        return False, (f"robust evidence proves a relative radius {lower:.3e} below the stored "
                       f"{ev.lower:.3e}"), max(lower, 0.0)
    return True, "", lower
