"""The readable certify summary and the proven distance bracket, free of rounding-level digits.

:func:`format_summary` is what ``obscert certify`` prints; :func:`distance_text` is the
one-line bracket of the relative distance to non-detectability (also in the synthesis
summary).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..problems import Problem
from ..tolerances import ROUNDING_LEVEL, fmt_bracket, fmt_rate, fmt_small, margin_texts

__all__ = ["format_summary", "distance_text"]


def distance_record(cert: Any) -> dict[str, Any] | None:
    """The bracket for ``--json``: proven bounds (exact binary64 values) and the precision."""
    dist = getattr(cert, "distance", None)
    if dist is None:
        return None
    return {"lower": dist.lower, "upper": dist.upper, "data_rtol": cert.data_rtol}


def distance_text(bracket: Any, data_rtol: float | None) -> str:
    """``"[lower, upper] relative (data precision X)"``: the proven bracket of the relative
    distance to non-detectability, ``lower`` rounded down and ``upper`` up to 2 significant
    digits, a bound at rounding level replaced by a weaker one
    (:func:`obscert.tolerances.fmt_bracket`), so no platform-dependent digit is shown.

    Parameters
    ----------
    bracket : DistanceBracket
    data_rtol : float or None
        The precision the verdict was decided at (``None``: a verdict about the binary64
        numbers only, ``robust=False``).
    """
    prec = (f"data precision {data_rtol:g}" if data_rtol is not None else
            "verdict about the binary64 numbers, robust=False")
    return f"{fmt_bracket(bracket.lower, bracket.upper)} relative ({prec})"


def direction_text(combination: Any) -> str:
    """An unobservable direction as a vector with named components, ``[phi_N: 1, ba_E: 9.81]``
    (the nonzero components, 6 significant digits): the state can move along it unseen."""
    return "[" + ", ".join(f"{name}: {value:.6g}" for name, value in combination.coefficients) + "]"


def format_summary(certificate: Any, report: Any = None, problem: Problem | None = None, *,
                   verbose: bool = False) -> str:
    """Readable multi-line summary of a certificate and its observability report.

    Unobservable directions are shown as vectors with named components
    (:func:`direction_text`).  ``verbose`` adds what matters to a specialist only: the
    singular values at the rank decision of an observable system and the certificate's
    margins (``cond_P`` and the residual bounds).

    Nothing in it depends on digits at rounding level (:data:`obscert.tolerances.ROUNDING_LEVEL`):
    a dropped singular value, an eigenvalue part or a backward error at rounding level is
    written as such (``"below 1e-12"``, ``"~0"``), proven lower bounds (rate, margins) are
    rounded down (the factor of a discrete-time certificate up) to few significant digits
    (:func:`obscert.tolerances.fmt_rate`),
    and the solver time is left out (it is in ``--json``).
    """
    rep = certificate.structure if report is None else report
    sys_ = certificate.system
    scale = _scale(sys_)
    lines: list[str] = []
    if problem is not None:
        lines.append(f"problem:      {problem.name}" + (f"  ({problem.path})" if problem.path else ""))
        if problem.source:
            lines.append(f"source:       {problem.source}")
    domain = "continuous time" if sys_.dt is None else f"discrete time, dt = {sys_.dt:g}"
    outputs = f"{sys_.p} output" + ("" if sys_.p == 1 else "s")
    lines.append(f"system:       {sys_.n} states, {outputs}, {domain}")
    lines.append(f"verdict:      {certificate.verdict}")
    dist = getattr(certificate, "distance", None)
    if dist is not None:
        lines.append("distance to non-detectability: "
                     + distance_text(dist, getattr(certificate, "data_rtol", None)))
    if rep is not None:
        ev = rep.rank_evidence
        lines.append(f"rank:         {rep.rank} of {rep.n} ({_rank_text(rep, verbose)})")
        if ev.fragile:
            lines.append(f"fragile rank: decided within a factor {ev.deciding_ratio:.3g} of the "
                         f"threshold; the neighbouring decision gives rank {ev.alternative_rank}")
        if not rep.observable:
            lines.append("unobservable states: " + (", ".join(rep.unobservable_states) or "(none)"))
            lines.append("unobservable directions (vectors the state moves along unseen):")
            lines.extend(f"    {direction_text(c)}" for c in rep.combinations)
            lines.append("unobservable eigenvalues: "
                         + ", ".join(format_complex(z, scale) for z in rep.unobservable_eigenvalues))
    if str(certificate.verdict) == "detectable":
        what = ("rate a (errors decay like exp(-a t))" if sys_.dt is None else
                "factor rho (errors decay like rho^k)")
        alt = certificate.alternative
        by_alt = (f" (by the {alt.route} pair; the bounded-real gain L is certified at the "
                  f"requested rate)" if alt is not None and alt.decay_rate
                  == certificate.best_decay_rate != certificate.decay_rate else "")
        lines.append(f"certified decay {what}: "
                     f"{fmt_rate(certificate.best_decay_rate, scale, sys_.dt is not None)}{by_alt}")
        norm_p = float(np.linalg.norm(np.asarray(certificate.P), 2)) if certificate.P is not None else 1.0
        margins = [f"{k} {t}" for k, t in margin_texts(certificate.margins, scale, norm_p).items()]
        if margins and verbose:
            lines.append("margins:      " + ", ".join(margins))
    wit = certificate.witness
    if wit is not None:
        kind = "exact" if wit.exact else f"backward error {fmt_small(wit.backward_error)}"
        shown = format_complex(wit.eigenvalue, 0.0 if wit.exact else scale)
        lines.append(f"witness:      eigenvalue {shown} "
                     f"with A v = lambda v, C v = 0 ({kind})")
    solver = certificate.solver
    lines.append(f"verified:     {certificate.verification} (route {solver.method})")
    for note in getattr(certificate, "notes", ()):
        lines.append(f"note:         {note}")
    if certificate.reason:
        lines.append(f"reason:       {certificate.reason}")
    return "\n".join(lines)


def _scale(system: Any) -> float:
    """``||A||_2`` (at least 1 when ``A = 0``): the scale of eigenvalue parts at rounding level."""
    norm = float(np.linalg.norm(np.asarray(system.A), 2)) if system.n else 0.0
    return norm if norm > 0.0 else 1.0


def _rank_text(rep: Any, verbose: bool = False) -> str:
    """Observability and the singular-value gap at the rank decision, without rounding noise.

    When the largest dropped singular value is at rounding level relative to the scale of the
    staircase, the gap is a ratio to noise: the text says so instead of printing it.
    """
    ev = rep.rank_evidence
    state = "observable" if rep.observable else "not observable"
    if rep.observable and not verbose:
        return state
    # the evidence's kept and dropped values are relative to its scale already
    kept = (f"smallest kept {ev.smallest_kept:.2g}" if math.isfinite(ev.smallest_kept)
            else "nothing kept")
    if rep.observable and ev.largest_dropped == 0.0:
        return f"{state}; no singular value dropped, {kept} of the scale"
    weak = " (weak)" if ev.weak else ""
    if ev.largest_dropped <= ROUNDING_LEVEL:     # an exact zero reads as rounding level does
        return (f"{state}; dropped singular values below {ROUNDING_LEVEL:g} of the scale, "
                f"{kept}{weak}")
    return f"{state}; singular-value gap {ev.gap:.2g}{weak}"


def format_complex(z: complex, scale: float = 0.0) -> str:
    """``z`` with 6 significant digits; a part of magnitude at most ``ROUNDING_LEVEL * scale``
    is written ``~0`` (an exact zero stays ``0``)."""
    z = complex(z)

    def part(x: float) -> str:
        if x != 0.0 and abs(x) <= ROUNDING_LEVEL * scale:
            return "~0"
        return f"{x:.6g}"

    tiny_imag = z.imag == 0.0 or abs(z.imag) <= ROUNDING_LEVEL * scale
    if tiny_imag:
        return part(z.real)
    return f"{part(z.real)}{'+' if z.imag > 0 else '-'}{abs(z.imag):.6g}j"

