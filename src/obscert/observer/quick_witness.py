"""A cheap verified upper end for a design's distance bracket: witnesses at a few points.

For ``lambda`` in the unstable region ``Omega`` (``Re >= 0``; discrete ``|.| >= 1``) and the
right singular vector ``v`` of ``sigma_min([A_s - lambda I; C_s])`` the perturbation
``-r v^H`` with ``r = [A_s - lambda I; C_s] v`` makes ``(lambda, v)`` an exactly unobservable
eigenpair (Eising 1984), so its size, bounded rigorously
(:func:`obscert.certify.witnesses.point_perturbation`), is an upper bound of the distance to
non-detectability.  A design needs the upper end only to show how close its gain comes to
the best any gain can do (its verdict rests on the proven radius), so instead of the global
search of :func:`obscert.distance.witness_bound.witness_upper_bound` the points are
``lambda = 0`` (``1``) and the projections onto the boundary of the
:data:`POINTS` eigenvalues of ``A_s`` nearest it; the point of the smallest computed
``sigma_min`` is verified (the next one if it does not verify).
"""

from __future__ import annotations

import math

import numpy as np

from ..distance.bracket import point_perturbation
from ..distance.pair import ScaledPair
from ..system import LinearSystem

__all__ = ["POINTS", "quick_upper"]

POINTS = 6
"""Eigenvalues of ``A_s`` nearest the stability boundary whose projections are evaluated."""


def _boundary_points(pair: ScaledPair) -> list[complex]:
    A = np.asarray(pair.A)
    ev = np.linalg.eigvals(A) if A.size else np.zeros(0, dtype=complex)
    if pair.discrete:
        far = np.abs(np.abs(ev) - 1.0)
        near = ev[np.argsort(far, kind="stable")[:POINTS]]
        pts = [1.0 + 0j] + [complex(z / abs(z)) if abs(z) < 1.0 else complex(z)
                            for z in near if abs(z) > 0]
    else:
        near = ev[np.argsort(np.abs(ev.real), kind="stable")[:POINTS]]
        pts = [0j] + [complex(max(z.real, 0.0), z.imag) for z in near]
    out: list[complex] = []
    for z in pts:
        if z not in out:
            out.append(z)
    return out


def quick_upper(sys: LinearSystem, pair: ScaledPair) -> tuple[float, complex, str]:
    """``(upper, lambda, method)``: the smallest verified witness size at the points of the
    module docstring (relative to ``||[A_b; C_b]||_2``), its ``lambda`` in the units of
    ``A``; ``inf`` when none verified."""
    rate = 1.0 if sys.discrete else 0.0
    n = pair.n
    A, C = np.asarray(pair.A), np.asarray(pair.C)
    points = _boundary_points(pair)
    found = []
    for lam in points:
        _, s, vh = np.linalg.svd(np.vstack([A - lam * np.eye(n), C]))
        found.append((float(s[-1]), lam, vh[-1].conj()))
    # the smallest computed value first: the first point that verifies gives the bound
    for _, lam, v in sorted(found, key=lambda t: t[0]):
        pert, _ = point_perturbation(sys, rate, lam, v, pair)
        if pert is not None:
            method = (f"witness perturbation at the best of {len(points)} boundary point(s) "
                      "(no global search), residual bounded rigorously")
            return float(pert.size), complex(lam * pair.time_scale), method
    return math.inf, 0j, "no witness perturbation verified at the boundary points"
