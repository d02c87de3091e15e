"""Re-verification of an exported observer gain after rounding it to the filter's number format.

An embedded filter stores the gain in its own number format, usually IEEE binary32.  The
exported gain is therefore ``L_r = fl_dtype(L)`` (round to nearest), and the certificate is
re-checked for ``L_r`` with the *same* ``P`` and the same rate (or region, or bound) on the
original binary64 system, without any solver:

* detectability certificate (:class:`obscert.DetectabilityCertificate`):
  :func:`obscert.verify.verify_lyapunov` at the certified rate;
* observer design (:class:`obscert.observer.ObserverDesign`):
  :func:`obscert.observer.design_check.check_design` of the design with ``L`` replaced by ``L_r``
  (Lyapunov/Stein inequality at every vertex for ``"decay"``, the Chilali-Gahinet
  inequality for ``"region"``, stability plus the recomputed cost for ``"h2"``, the
  Hamiltonian test for ``"hinf"``).

Rounding to binary32 changes each entry by at most ``2^-24`` relative in the normal range
(IEEE 754-2008, round to nearest), so the closed loop ``A - L_r C`` differs from ``A - L C``
by ``(L - L_r) C``; a certificate whose proven margin is below the effect of that change
can fail (:class:`RoundingCheck`).  The margin is that of
:class:`obscert.verify.LyapunovCheck`: ``min(lambda_min(P), lambda_min(R)) / ||P||_2``
(proven lower bounds), reported before and after rounding.

The robustness radius is re-proven too: the relative radius within which every pair
``(A_b + dA, C_b + dC)`` near the balanced pair is stabilised by the gain (bounded-real
inequality, :func:`obscert.observer.design_radius.gain_radius`), for ``L`` and for
``L_r``, the stored certificate matrix of the source (``robust.Y``) tried first.  The
rounded gain must keep a radius above the data precision ``data_rtol`` (the source's, or
the one given): a gain that no longer stands for every system within the data's precision
is refused like one that fails its certificate.  :class:`ExportError` is the refusal of an
export.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen
from ..certify.certificate import DetectabilityCertificate, Verdict
from ..entry import entry_point
from ..errors import ObscertError
from ..system import LinearSystem
from ..verify.inputs import Verification, verification_mode

__all__ = ["ExportError", "RoundingCheck", "check_rounding", "radius_refusal", "DTYPES"]

DTYPES = ("float32", "float64")


class ExportError(ObscertError, ValueError):
    """A gain cannot be exported: bad arguments, no verified gain, or rounding breaks it.

    Attributes
    ----------
    check : RoundingCheck, FilterCheck or None
        The failed re-verification, when that is the reason (a
        :class:`~obscert.export.filter_check.FilterCheck` for :func:`obscert.export_filter`).
    """

    def __init__(self, message: str, *, check: Any = None) -> None:
        super().__init__(message)
        self.check = check


@dataclass(frozen=True, eq=False)
class RoundingCheck:
    """Re-verification of a certificate after rounding its gain to ``dtype``.

    Attributes
    ----------
    dtype : str
        ``"float32"`` or ``"float64"``.
    L_rounded : ndarray (n, p), float64, read-only
        ``fl_dtype(L)`` held exactly in binary64.
    max_abs_change, max_rel_change : float
        ``max |L_r - L|`` and ``max |L_r - L| / |L|`` over the nonzero entries.
    ok_before, ok_after : bool
        The certificate verifies with ``L`` / with ``L_r``.
    margin_before, margin_after : float
        Smallest proven margin ``min(lambda_min(P), lambda_min(R)) / ||P||_2`` over the
        vertices (``nan`` where not proven).
    margin_lost : float
        ``margin_before - margin_after`` (``nan`` unless both are proven).
    residual_before, residual_after : float
        Smallest proven lower bound of ``lambda_min(R)`` over the vertices, relative to
        ``||P||_2``: the part of the margin that the gain affects (``P`` is unchanged).
    mode : str
        Verification mode used (that of the source).
    what : str
        What was checked (rate, region or bound).
    reason : str
        Empty when both verify; else why the source (``"before rounding: ..."``) or the
        rounded gain fails.
    radius_before, radius_after : float
        Proven relative robustness radius of ``L`` and of ``L_r`` (0 when none was proven;
        see the module docstring).
    data_rtol : float
        The data precision the radius after rounding must exceed.
    radius_reason : str
        Why no radius was proven for ``L_r`` (empty when one was).
    """

    dtype: str
    L_rounded: NDArray[np.float64]
    max_abs_change: float
    max_rel_change: float
    ok_before: bool
    ok_after: bool
    margin_before: float
    margin_after: float
    margin_lost: float
    residual_before: float
    residual_after: float
    mode: str
    what: str
    reason: str
    radius_before: float = 0.0
    radius_after: float = 0.0
    data_rtol: float = math.nan
    radius_reason: str = ""

    @property
    def radius_ok(self) -> bool:
        """The rounded gain's proven radius exceeds ``data_rtol``."""
        return bool(self.radius_after > self.data_rtol)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (numbers as plain floats, ``nan`` as ``None``)."""
        num = lambda x: None if not math.isfinite(x) else float(x)  # noqa: E731
        return {"dtype": self.dtype, "ok_before": self.ok_before, "ok_after": self.ok_after,
                "margin_before": num(self.margin_before), "margin_after": num(self.margin_after),
                "margin_lost": num(self.margin_lost),
                "residual_before": num(self.residual_before),
                "residual_after": num(self.residual_after), "max_abs_change": self.max_abs_change,
                "max_rel_change": self.max_rel_change, "mode": self.mode, "what": self.what,
                "reason": self.reason, "radius_before": self.radius_before,
                "radius_after": self.radius_after, "data_rtol": num(self.data_rtol),
                "radius_ok": self.radius_ok, "radius_reason": self.radius_reason}


# --------------------------------------------------------------------------- sources
@dataclass(frozen=True)
class GainSource:
    """A verified gain to export and what certifies it (``P``, objective, rate, mode, source)."""

    L: NDArray[np.float64]
    P: NDArray[np.float64]
    system: LinearSystem
    objective: str
    rate: float | None
    mode: Verification
    obj: Any


def gain_source(obj: Any) -> GainSource:
    """The :class:`GainSource` of a detectable certificate or a designed observer.

    Anything else, or a certificate or design without a verified gain, raises
    :class:`ExportError`.
    """
    if isinstance(obj, DetectabilityCertificate):
        if obj.verdict is not Verdict.DETECTABLE or obj.L is None or obj.P is None:
            raise ExportError(f"the certificate is {obj.verdict.value!r}, not 'detectable': "
                              "it holds no verified gain to export")
        mode = Verification.EXACT if obj.verification == "exact" else Verification.RIGOROUS_FLOAT
        return GainSource(np.asarray(obj.L, float), np.asarray(obj.P, float), obj.system,
                          "detectability certificate", obj.decay_rate, mode, obj)
    from ..observer.design import ObserverDesign

    if isinstance(obj, ObserverDesign):
        if not obj.designed or obj.L is None or obj.P is None:
            raise ExportError(f"the observer design is {obj.verdict.value!r}, not 'designed': "
                              "it holds no verified gain to export")
        mode = verification_mode(obj.verification.get("mode", Verification.RIGOROUS_FLOAT))
        rate = obj.bound if obj.objective == "decay" else None
        return GainSource(np.asarray(obj.L, float), np.asarray(obj.P, float), obj.system,
                          obj.objective, rate, mode, obj)
    raise ExportError("export_gain expects a DetectabilityCertificate or an ObserverDesign, "
                      f"found {type(obj).__name__}")


def _rate_text(rate: float | None, discrete: bool) -> str:
    if rate is None:
        return "none"
    return (f"rho = {rate!r} (|eig(A - L C)| < rho)" if discrete
            else f"a = {rate!r} (Re eig(A - L C) < -a)")


def _smallest(values: list[float]) -> float:
    return min(values) if values and all(math.isfinite(v) for v in values) else math.nan


def _verify_with(src: GainSource, L: NDArray[np.float64]) -> tuple[bool, float, float, str, str]:
    """(ok, margin, residual bound / ||P||, reason, what) of the certificate with gain ``L``."""
    norm_p = float(np.linalg.norm(src.P, 2))
    if isinstance(src.obj, DetectabilityCertificate):
        from ..verify import verify_lyapunov

        s = src.system
        chk = verify_lyapunov(s.A, s.C, src.P, L, decay_rate=src.rate, dt=s.dt, mode=src.mode)
        return (chk.ok, chk.margin, chk.residual_lower_bound / norm_p, chk.reason,
                "Lyapunov/Stein inequality at " + _rate_text(src.rate, s.discrete))
    from ..observer.design_check import check_design

    # the radius is re-proven separately (:func:`_radii`); its stored evidence is about ``L``
    dchk = check_design(dataclasses.replace(src.obj, L=frozen(L), robust=None), src.mode)
    margin = _smallest([float(v.get("margin", math.nan)) for v in dchk.vertices])
    resid = _smallest([float(v.get("residual_lower_bound", math.nan)) / norm_p
                       for v in dchk.vertices])
    return dchk.ok, margin, resid, dchk.reason, f"the {src.objective!r} design certificate"


def radius_refusal(chk: RoundingCheck) -> str:
    """The message of an export refused for its robustness radius (bounds rounded down)."""
    from ..tolerances import fmt_lower

    before, after = fmt_lower(chk.radius_before), fmt_lower(chk.radius_after)
    why = f" ({chk.radius_reason})" if chk.radius_reason else ""
    if not chk.radius_before > chk.data_rtol:
        head = (f"the gain's proven robustness radius {before} (relative) is not above the data "
                f"precision data_rtol = {chk.data_rtol:g} even before rounding (after rounding "
                f"to {chk.dtype}: {after}{why})")
    else:
        head = (f"rounding L to {chk.dtype} leaves a proven robustness radius {after}{why}, not "
                f"above the data precision data_rtol = {chk.data_rtol:g} (before rounding: "
                f"{before})")
    return (head + ": the gain does not stand for every system within the data's precision. "
            "Export as float64, give a larger data_rtol if the data are less precise, or pass "
            "force=True to export anyway")


def _stored_y(obj: Any) -> Any:
    """The certificate matrix of the source's robustness evidence for its gain, if any: a
    design's ``robust.Y``; a certificate's bounded-real ``Y`` at the plain rate (at another
    rate it is about the shifted pair)."""
    ev = getattr(obj, "robust", None)
    if ev is None or ev.kind != "bounded-real" or ev.Y is None:
        return None
    if isinstance(obj, DetectabilityCertificate):
        plain = 1.0 if obj.system.discrete else 0.0
        if obj.requested_rate != plain:
            return None
    return ev.Y


def _data_rtol(obj: Any, data_rtol: float | None) -> float:
    if data_rtol is not None:
        if isinstance(data_rtol, bool) or not isinstance(data_rtol, (int, float)) or not (
                0.0 <= float(data_rtol) < 1.0):
            raise ExportError(f"data_rtol must be a number in [0, 1), found {data_rtol!r}")
        return float(data_rtol)
    own = getattr(obj, "data_rtol", None)
    if own is not None:
        return float(own)
    from ..tolerances import DEFAULT_TOLERANCES

    return DEFAULT_TOLERANCES.data_rtol


def _radii(src: GainSource, L_r: NDArray[np.float64]) -> tuple[float, float, str]:
    """Proven radius of ``L`` and of ``L_r`` (module docstring) and why none for ``L_r``."""
    from ..errors import ModelError
    from ..observer.design_radius import gain_radius

    try:
        before = gain_radius(src.system, src.L, P=src.P, Y=_stored_y(src.obj))
        y = before.evidence.Y if before.evidence is not None else None
        after = gain_radius(src.system, L_r, P=src.P, Y=y, pair=before.pair)
    except ModelError as exc:
        return 0.0, 0.0, str(exc)
    return before.radius, after.radius, "" if after.evidence is not None else after.label


@entry_point(models=())
def check_rounding(design_or_certificate: Any, dtype: str = "float32", *,
                   data_rtol: float | None = None) -> RoundingCheck:
    """Round the gain to ``dtype`` and re-check the same certificate (same ``P``, same rate)
    and the gain's robustness radius (module docstring).

    Parameters
    ----------
    design_or_certificate : DetectabilityCertificate or ObserverDesign
        A verified certificate ("detectable") or design ("designed").
    dtype : {"float32", "float64"}
    data_rtol : float, optional
        The data precision the rounded gain's radius must exceed; default the source's
        ``data_rtol`` (``Tolerances().data_rtol`` when it has none).

    Returns
    -------
    RoundingCheck

    Raises
    ------
    ExportError
        For an unverified source, a non-finite gain, an unknown ``dtype`` or a bad
        ``data_rtol``.
    """
    if dtype not in DTYPES:
        raise ExportError(f"dtype must be one of {DTYPES}, found {dtype!r}")
    src = gain_source(design_or_certificate)
    limit = _data_rtol(src.obj, data_rtol)
    if not np.all(np.isfinite(src.L)):
        raise ExportError("the gain L has non-finite entries")
    with np.errstate(over="ignore"):
        L_r = src.L.astype(dtype).astype(float)
    if not np.all(np.isfinite(L_r)):
        raise ExportError(f"the gain L overflows {dtype} (largest |entry| "
                          f"{np.max(np.abs(src.L)):.3e})")
    diff = np.abs(L_r - src.L)
    nz = src.L != 0
    rel = float(np.max(diff[nz] / np.abs(src.L[nz]))) if np.any(nz) else 0.0
    ok0, m0, r0, why0, what = _verify_with(src, src.L)
    ok1, m1, r1, why1, _ = _verify_with(src, L_r)
    lost = m0 - m1 if math.isfinite(m0) and math.isfinite(m1) else math.nan
    why = f"before rounding: {why0}" if not ok0 else ("" if ok1 else why1)
    rad0, rad1, rad_why = _radii(src, L_r)
    return RoundingCheck(dtype, frozen(L_r), float(np.max(diff, initial=0.0)), rel, ok0, ok1,
                         m0, m1, lost, r0, r1, src.mode, what, why, rad0, rad1, limit, rad_why)
