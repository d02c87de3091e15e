"""``lower / upper`` of the default certificate's distance bracket over planted families.

The bracket of :func:`obscert.certify_detectability` encloses the relative distance to
non-detectability of the balanced pair, ``lower <= d / ||[A_b; C_b]||_2 <= upper``
(R. Eising, Systems & Control Letters 4 (1984), for the distance).  ``upper`` is a verified
witness perturbation (a pair at that distance is not detectable), an argument independent of
the lower end's proof (a bounded-real certificate, the level sets of
:mod:`obscert.distance.level_set` in continuous time, or the covering), so ``lower / upper`` in
``(0, 1]`` is a proven lower bound of ``lower / d``: how close the proven lower end is to the
distance itself.  It is measured over detectable planted systems (n 3-40, 1-6 stable
unobservable modes, ill-scaling up to 1e6), per time domain, together with the proof that
gave each lower end and the number of wrong verdicts (every system is detectable by
construction).  Targets (:data:`BRACKET_TARGETS`): continuous time median >= 0.8 and worst
>= 0.3, discrete time median >= 0.9, no wrong verdict.
"""

from __future__ import annotations

import statistics
from typing import Any

from ..testing.planted import detectable_family

__all__ = ["BRACKET_FAMILY_COUNT", "BRACKET_TARGETS", "BRACKET_MAX_MODES", "bracket_ratios",
           "ratio_stats"]

BRACKET_FAMILY_COUNT = 20
"""Planted systems per time domain in :func:`bracket_ratios`."""
BRACKET_MAX_MODES = 6
"""Unobservable modes per planted system at most."""
BRACKET_TARGETS: dict[str, dict[str, float]] = {
    "continuous": {"median": 0.8, "worst": 0.3},
    "discrete": {"median": 0.9, "worst": 0.0},
    "all": {"median": 0.5, "worst": 0.01},
}


def bracket_ratios(seed: int, count: int = BRACKET_FAMILY_COUNT) -> dict[str, Any]:
    """``lower / upper`` of the default certificate's distance bracket over planted families.

    Continuous and discrete time (``dt = 0.1``), ``count`` detectable systems each (seeded
    by ``seed + 1`` and ``seed + 2``); the bracket is ``cert.distance`` where the
    certificate carries one, else :func:`obscert.distance_to_non_detectability`.

    Returns
    -------
    dict
        Per time domain (``"continuous"``, ``"discrete"``) and over both (``"all"``):
        ``count``, ``median``, ``worst``, ``wrong`` (verdicts other than detectable),
        ``methods`` (how many lower ends each proof gave, by
        :class:`~obscert.distance.bracket.LowerBoundMethod` value) and ``met`` (the
        :data:`BRACKET_TARGETS` of the domain, and no wrong verdict).
    """
    from ..certify.certificate import Verdict
    from ..certify.pipeline import certify_detectability
    from ..distance.bracket import distance_to_non_detectability

    out: dict[str, Any] = {}
    every: list[float] = []
    every_methods: dict[str, int] = {}
    wrong_all = 0
    for name, dt, off in (("continuous", None, 1), ("discrete", 0.1, 2)):
        ratios = []
        methods: dict[str, int] = {}
        wrong = 0
        for sys in detectable_family(dt, seed + off, count, max_modes=BRACKET_MAX_MODES,
                                     min_states=3):
            cert = certify_detectability(sys)
            wrong += cert.verdict is not Verdict.DETECTABLE
            dist = getattr(cert, "distance", None)
            if dist is None or not hasattr(dist, "lower"):
                dist = distance_to_non_detectability(sys)
            ratios.append(float(dist.ratio))
            key = dist.lower_kind.value
            methods[key] = methods.get(key, 0) + 1
            every_methods[key] = every_methods.get(key, 0) + 1
        every += ratios
        wrong_all += wrong
        out[name] = ratio_stats(ratios, wrong, methods, BRACKET_TARGETS[name])
    out["all"] = ratio_stats(every, wrong_all, every_methods, BRACKET_TARGETS["all"])
    return out


def ratio_stats(xs: list[float], wrong: int, methods: dict[str, int],
                target: dict[str, float]) -> dict[str, Any]:
    """Count, median, worst, wrong verdicts, methods and whether ``target`` is met."""
    med, worst = float(statistics.median(xs)), float(min(xs))
    return {"count": len(xs), "median": med, "worst": worst, "wrong": wrong,
            "methods": dict(sorted(methods.items())),
            "met": bool(med >= target["median"] and worst >= target["worst"] and wrong == 0)}
