"""``lower / upper`` of the default certificate's distance bracket over planted families.

The bracket of :func:`obscert.certify_detectability` encloses the relative distance to
non-detectability of the balanced pair, ``lower <= d / ||[A_b; C_b]||_2 <= upper``
(R. Eising, Systems & Control Letters 4 (1984), for the distance; the lower end is the
proven radius of the certificate's ``(P, L)``).  How tight it is, ``lower / upper`` in
``(0, 1]``, is measured here over detectable planted systems of both time domains; the
targets (:data:`BRACKET_TARGETS`) are a median of at least 0.5 and no ratio below 0.01.
"""

from __future__ import annotations

import statistics
from typing import Any

from ..testing.planted import detectable_family

__all__ = ["BRACKET_FAMILY_COUNT", "BRACKET_TARGETS", "bracket_ratios"]

BRACKET_FAMILY_COUNT = 12
"""Planted systems per time domain in :func:`bracket_ratios`."""
BRACKET_TARGETS = {"median": 0.5, "worst": 0.01}


def bracket_ratios(seed: int, count: int = BRACKET_FAMILY_COUNT) -> dict[str, Any]:
    """``lower / upper`` of the default certificate's distance bracket over planted families.

    Continuous and discrete time (``dt = 0.1``), ``count`` detectable systems each (seeded
    by ``seed + 1`` and ``seed + 2``); the bracket is ``cert.distance`` where the
    certificate carries one, else :func:`obscert.distance_to_non_detectability`.

    Returns
    -------
    dict
        Per time domain (``"continuous"``, ``"discrete"``) and over both (``"all"``):
        ``count``, ``median``, ``worst``, and ``met`` (the :data:`BRACKET_TARGETS`).
    """
    from ..certify.bracket import distance_to_non_detectability
    from ..certify.detectability import certify_detectability

    out: dict[str, Any] = {}
    every: list[float] = []
    for name, dt, off in (("continuous", None, 1), ("discrete", 0.1, 2)):
        ratios = []
        for sys in detectable_family(dt, seed + off, count):
            cert = certify_detectability(sys)
            dist = getattr(cert, "distance", None)
            if dist is None or not hasattr(dist, "lower"):
                dist = distance_to_non_detectability(sys)
            ratios.append(float(dist.ratio))
        every += ratios
        out[name] = _ratio_stats(ratios)
    out["all"] = _ratio_stats(every)
    return out


def _ratio_stats(xs: list[float]) -> dict[str, Any]:
    med, worst = float(statistics.median(xs)), float(min(xs))
    return {"count": len(xs), "median": med, "worst": worst,
            "met": bool(med >= BRACKET_TARGETS["median"] and worst >= BRACKET_TARGETS["worst"])}
