"""Cross-check items read from the structure: decomposition, PBH and the Riccati filter.

* ``decomposition``: the Kalman decomposition ``T' A T = [[A11, 0], [A21, A22]]`` and the
  spectrum of ``A22`` (seed paper eq. 8-11; :func:`obscert.observability`);
* ``pbh``: the Popov-Belevitch-Hautus evidence per mode (Hautus 1969): detectable iff every
  unobservable mode (of ``A22``, or with ``sigma_min`` at most the staircase's threshold
  ``rank_rtol``; :class:`obscert.structure.pbh.Mode`) is strictly stable; ``value`` is the
  smallest relative
  ``sigma_min([A - lambda I; C])`` over the modes that are not clearly stable, a distance
  estimate to non-detectability at the computed eigenvalues;
* ``riccati``: a stabilising solution of the filter Riccati equation with ``G = I``,
  ``Q = I``, ``R = I`` (the default of :func:`obscert.crosscheck.cross_check`) exists iff
  ``(A, C)`` is detectable, since ``(A, I)`` is controllable (Kucera 1972;
  :func:`obscert.kalman_filter`).  A missing solution is ``"not_detectable"``
  only when an offending unobservable mode is unstable by more than the stability margin;
  when every such mode lies within the margin of the boundary
  (:func:`boundary_distance`) the item is ``"inconclusive"`` (boundary), like the
  decomposition and PBH items.
"""

from __future__ import annotations

from typing import Any

from ..filters.riccati import KalmanFilter, RiccatiError, kalman_filter
from ..structure.observability import ObservabilityReport
from ..system import LinearSystem
from ..tolerances import Tolerances
from .result import CheckItem

__all__ = ["format_complex", "decomposition_item", "pbh_item", "boundary_distance",
           "riccati_item"]


def format_complex(z: complex) -> str:
    """``z`` to 4 significant digits; the imaginary part only when it is nonzero."""
    z = complex(z)
    return f"{z.real:.4g}" if z.imag == 0 else f"{z.real:.4g}{z.imag:+.4g}j"


def decomposition_item(rep: ObservabilityReport) -> CheckItem:
    """The decomposition item: the report's verdict, its rank and the spectrum of ``A22``."""
    ev = rep.rank_evidence
    eigs = ", ".join(format_complex(z) for z in rep.unobservable_eigenvalues) or "none"
    fragile = (f", fragile: deciding ratio {ev.deciding_ratio:.3g}, neighbouring rank "
               f"{ev.alternative_rank}" if ev.fragile else "")
    detail = (f"rank {rep.rank} of {rep.n} (gap {ev.gap:.3g}{', weak' if ev.weak else ''}"
              f"{fragile}); "
              f"eig(A22): {eigs}; stability margin {rep.stability_margin:.3g}")
    if rep.reason:
        detail += f"; {rep.reason}"
    return CheckItem("decomposition", rep.verdict, float(rep.rank), detail)


def pbh_item(rep: ObservabilityReport) -> CheckItem:
    """The PBH item: the verdict per unobservable mode and the smallest ``sigma_min``."""
    bad = [m for m in rep.modes if not m.observable and m.stable is False]
    edge = [m for m in rep.modes if not m.observable and m.stable is None]
    watch = [m for m in rep.modes if m.stable is not True]
    dist = min((m.sigma_min for m in watch), default=None)
    watch.sort(key=lambda m: (m.observable, m.sigma_min))
    listed = "; ".join(f"{format_complex(m.value)}: "
                       f"{'observable' if m.observable else 'UNOBSERVABLE'}"
                       f"{' (PBH; the staircase kept it)' if m.pbh_conflict else ''}, "
                       f"sigma_min {m.sigma_min + 0.0:.3g}"
                       f"{f' <= threshold {m.threshold:.3g}' if m.pbh_conflict else ''}"
                       for m in watch[:6])
    listed = (listed + (f"; ({len(watch) - 6} more)" if len(watch) > 6 else "")
              if watch else "every mode strictly stable")
    if bad:
        return CheckItem("pbh", "not_detectable", dist, f"unobservable unstable mode(s); {listed}")
    if edge:
        where = "unit circle" if rep.discrete else "imaginary axis"
        return CheckItem("pbh", "inconclusive", dist,
                         f"unobservable mode(s) within the stability margin "
                         f"{rep.stability_margin:.3g} of the {where}: "
                         f"{', '.join(format_complex(m.value) for m in edge)}; {listed}")
    return CheckItem("pbh", "detectable", dist,
                     f"no unobservable mode outside the stable region; {listed}")


def boundary_distance(z: complex, discrete: bool) -> float:
    """Distance of ``z`` from the imaginary axis (continuous) or the unit circle (discrete)."""
    z = complex(z)
    return abs(abs(z) - 1.0) if discrete else abs(z.real)


def riccati_item(sys: LinearSystem, rep: ObservabilityReport, Q: Any, R: Any, G: Any, N: Any,
                  tol: Tolerances
                  ) -> tuple[CheckItem, KalmanFilter | None, RiccatiError | None]:
    """The Riccati item; a missing solution caused only by boundary modes is inconclusive.

    Parameters
    ----------
    sys : LinearSystem
    rep : ObservabilityReport
        Supplies the stability margin that separates a boundary mode from an unstable one.
    Q, R, G, N : array_like or None
        Noise model passed to :func:`obscert.kalman_filter`.
    tol : Tolerances

    Returns
    -------
    item : CheckItem
    kf : KalmanFilter or None
    error : RiccatiError or None
    """
    if sys.p == 0:
        item = CheckItem("riccati", "inconclusive", None, "no outputs: no filter to solve for")
        return item, None, None
    try:
        kf = kalman_filter(sys, Q, R, G, N, tol=tol)
    except RiccatiError as exc:
        if exc.kind == "not_detectable":
            m = rep.stability_margin
            dist = [boundary_distance(z, sys.discrete) for z in exc.values]
            if dist and max(dist) <= m:
                where = "unit circle" if sys.discrete else "imaginary axis"
                modes = ", ".join(f"{format_complex(z)} ({d:.3g} from the {where})"
                                  for z, d in zip(exc.values, dist))
                detail = (f"boundary: no stabilising solution, but every offending unobservable "
                          f"mode lies within the stability margin {m:.3g} of the {where}: "
                          f"{modes}; a mode that close to the boundary may be stable or not, so "
                          f"the Riccati test is inconclusive ({exc})")
                return CheckItem("riccati", "inconclusive", None, detail), None, exc
            item = CheckItem("riccati", "not_detectable", None, f"no stabilising solution: {exc}")
            return item, None, exc
        why = ("the noise model leaves a boundary mode unexcited, which says nothing about "
               "detectability" if exc.kind == "unreachable_boundary_mode" else "solver trouble")
        return CheckItem("riccati", "inconclusive", None, f"{exc.kind} ({why}): {exc}"), None, exc
    detail = (f"stabilising solution, relative residual {kf.residual:.2g}, closed-loop margin "
              f"{kf.stability_margin:.4g} > required {kf.required_margin:.3g}")
    return CheckItem("riccati", "detectable", kf.stability_margin, detail), kf, None
