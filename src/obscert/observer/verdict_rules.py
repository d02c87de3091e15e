"""The verdict of a design at the data's precision: the same rules as a certificate.

A design's evidence at the binary64 numbers (its verified ``(P, L)``) is not yet a statement
about the data within their precision ``data_rtol``.  The rules (shared with
:func:`obscert.certify_detectability` through :func:`obscert.certify.decision.decide_bracket`):

* ``"designed"`` only when the robustness radius proven for the design's own gain (the
  smallest over the vertices, :mod:`obscert.observer.design_radius`) exceeds ``data_rtol``:
  then every pair within the data's precision is stabilised by the gain;
* otherwise (and for every design that did not succeed) the detectability decision of
  :func:`obscert.certify_detectability` on the same data is consulted, vertex by vertex:
  a pair that is not detectable within the data's precision makes the design
  ``"not_detectable"`` with that certificate (the same witness and verdict as ``certify``);
* a verified obstruction of the objective (``"infeasible"``) stands when the pair is
  detectable;
* ``"inconclusive"`` remains only where the design's bracket straddles ``data_rtol`` (a
  verified gain whose proven radius is not above it, the pair's distance being above it)
  or where the objective was not reached; the reason is one sentence, not the concatenation
  of every attempt.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from ..certify.certificate import DetectabilityCertificate, Verdict
from ..certify.decision import BracketDecision, decide_bracket
from ..tolerances import Tolerances, fmt_lower, fmt_small, fmt_upper
from .design import DesignVerdict, ObserverDesign

__all__ = ["settle_verdict", "refuting_certificate"]


def refuting_certificate(design: ObserverDesign, tol: Tolerances
                         ) -> tuple[int, DetectabilityCertificate | None]:
    """The first vertex (index, certificate) that :func:`obscert.certify_detectability`
    proves not detectable within the data's precision; ``(0, certificate of the nominal
    system)`` when none is, so that the caller can quote it."""
    from ..certify.pipeline import certify_detectability

    first: DetectabilityCertificate | None = None
    for i, sys in enumerate(design.systems):
        cert = certify_detectability(sys, tol=tol)
        if cert.verdict is Verdict.NOT_DETECTABLE:
            return i, cert
        if first is None:
            first = cert
    return 0, first


def _not_detectable(design: ObserverDesign, where: int, cert: DetectabilityCertificate,
                    hint: str) -> ObserverDesign:
    multi = len(design.systems) > 1
    prefix = f"vertex {where}: " if multi else ""
    why = cert.reason
    w = cert.witness
    if not why and w is not None:
        why = ("an unobservable mode on or beyond the stability boundary holds exactly in the "
               "numbers given" if w.exact else
               f"a perturbation of relative size {fmt_small(w.backward_error)} makes a mode "
               "on or beyond the stability boundary unobservable")
        why += " (the witness of detectability.witness)"
    reason = (f"{prefix}the pair is not detectable within the data's precision "
              f"(data_rtol = {design.data_rtol:g}): {why}; no gain can stabilise the error "
              "dynamics")
    if hint:
        reason += f". {hint}"
    return dataclasses.replace(design, verdict=DesignVerdict.NOT_DETECTABLE, reason=reason,
                               L=None, P=None, closed_loop_eigenvalues=None, bound=None,
                               distance=cert.distance, robust=None, vertex_robust=(),
                               detectability=cert)


def _straddles(design: ObserverDesign, cert: DetectabilityCertificate | None, hint: str
               ) -> ObserverDesign:
    assert design.distance is not None and design.data_rtol is not None
    radius = design.distance.lower
    own = (f"the robustness radius proven for this gain, {fmt_lower(radius)} (relative), is "
           if radius > 0 else "no robustness radius above 0 was proven for this gain, which is ")
    pair = ""
    if cert is not None and cert.distance is not None and cert.verdict is Verdict.DETECTABLE:
        pair = (f", while the pair's distance to non-detectability is at least "
                f"{fmt_lower(cert.distance.lower)}")
    elif cert is not None and cert.distance is not None:
        pair = (f", and the pair's distance to non-detectability lies in "
                f"[{fmt_lower(cert.distance.lower)}, {fmt_upper(cert.distance.upper)}]")
    reason = (f"{own}not above the data precision data_rtol = {design.data_rtol:g}{pair}: the "
              "gain does not stand for every system within the data's precision")
    reason += f". {hint}" if hint else "; a decay or region design places the poles with margin"
    return dataclasses.replace(design, verdict=DesignVerdict.INCONCLUSIVE, reason=reason,
                               detectability=cert)


def settle_verdict(design: ObserverDesign, tol: Tolerances, hint: str = "") -> ObserverDesign:
    """Apply the rules of the module docstring to a fresh design (``distance`` attached).

    Parameters
    ----------
    design : ObserverDesign
    tol : Tolerances
        ``data_rtol`` and the thresholds of the detectability decision.
    hint : str
        One sentence on the cause and the remedy, when the caller knows one (e.g. a mode on
        the stability boundary that the noise does not excite,
        :func:`obscert.filters.kalman_data.boundary_obstruction`); appended to the reason
        of a design that is not ``"designed"``.
    """
    data_rtol = tol.data_rtol
    if design.designed:
        lower = design.distance.lower if design.distance is not None else 0.0
        upper = design.distance.upper if design.distance is not None else float("inf")
        if decide_bracket(lower, upper, data_rtol) is BracketDecision.PROVEN:
            return design
    where, cert = refuting_certificate(design, tol)
    if cert is not None and cert.verdict is Verdict.NOT_DETECTABLE:
        return _not_detectable(design, where, cert, hint)
    if design.designed:
        if design.distance is None:
            design = dataclasses.replace(design, distance=_zero_bracket(design, cert))
        return _straddles(design, cert, hint)
    if design.verdict is DesignVerdict.INCONCLUSIVE:
        reason = design.reason
        if cert is not None and cert.verdict is Verdict.INCONCLUSIVE:
            reason = f"the detectability of the pair is not decided at the data's precision: {cert.reason}"
        if hint and hint not in reason:
            reason = f"{reason}. {hint}"
        return dataclasses.replace(design, reason=reason, detectability=cert)
    return design


def _zero_bracket(design: ObserverDesign, cert: DetectabilityCertificate | None) -> Any:
    """A bracket with no proven radius for a designed gain whose radius could not be tried."""
    from ..distance.bracket import DistanceBracket

    if cert is not None and cert.distance is not None:
        d = cert.distance
        return DistanceBracket(0.0, d.upper, d.norm, d.scaling, d.minimiser,
                               "no radius proven for the design's gain", d.upper_method)
    raise ValueError("a designed observer without a bracket needs the certificate's")
