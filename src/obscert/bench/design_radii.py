"""How much of its gain's stability radius each design kind proves, and that no design of a
pair that is not detectable is called designed.

For a designed gain ``L`` the reference is the complex stability radius of the error
dynamics on the balanced pair ``(A_b, C_b) = (D^-1 A D, E^-1 C D)``
(:func:`obscert.structure.balance_pair`), relative to ``||[A_b; C_b]||_2``:

    r(L) = 1 / (sup_w ||(jwI - (A_b - L_b C_b))^-1 [I, -L_b]||  ||[A_b; C_b]||_2),
    L_b = D^-1 L E

(Hinrichsen and Pritchard 1986; discrete time ``z = e^{jw}``).  The supremum is the larger
of the level-set H-infinity norm (:func:`obscert.filters.hinf.hinf_norm`) and a dense
frequency sweep (:func:`obscert.filters.hinf.hinf_lower_bound_sweep`), computed here on the
balanced pair without the time scaling or the exact rescaling the certificate uses.  The
measured quantity is ``design.distance.lower / r(L)`` (for vertices: against the smallest
``r(L)`` over the vertices).  :data:`RADIUS_TARGETS`: every ratio at least 0.5, the median
at least 0.8.

Systems: the planted families of :func:`obscert.testing.planted.detectable_family`
(continuous and discrete time, ``n`` up to ``max_n``, ill-scaled up to ``1e6``), the seed
paper's 16-state model (printed data, and with stable Markov rates) and the 15-state NED
model (Markov time constants 3600 s).  Planted pairs with an unstable unobservable mode
(not detectable by construction) count the designs called "designed" (must be 0).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..system import LinearSystem

__all__ = ["RADIUS_TARGETS", "DESIGN_KINDS", "reference_radius", "design_radius_ratios"]

VERTEX_PERTURBATION = 1e-3
"""Relative size (to ``||A||_2``) of the random change that makes the second vertex of a design."""

RADIUS_TARGETS = {"worst": 0.5, "median": 0.8}
DESIGN_KINDS = ("decay", "region", "h2", "hinf", "vertices")


def reference_radius(sys: LinearSystem, L: Any) -> float:
    """The relative stability radius ``r(L)`` of the module docstring (0 when ``A - L C``
    is not stable)."""
    from ..filters.hinf import hinf_lower_bound_sweep, hinf_norm
    from ..structure.balance import balance_pair

    bal = balance_pair(np.asarray(sys.A), np.asarray(sys.C))
    d, e = np.asarray(bal.state_scale), np.asarray(bal.output_scale)
    Ab, Cb = np.asarray(bal.A), np.asarray(bal.C)
    Lb = (np.asarray(L, dtype=float) * e[None, :]) / d[:, None]
    F = Ab - Lb @ Cb
    n = sys.n
    B = np.hstack([np.eye(n), -Lb])
    h = float(hinf_norm(F, B, np.eye(n), dt=sys.dt).value)
    if not math.isfinite(h):
        return 0.0
    sweep = float(hinf_lower_bound_sweep(F, B, np.eye(n), dt=sys.dt, points=400).value)
    nu = float(np.linalg.norm(np.vstack([Ab, Cb]), 2))
    return 1.0 / (max(h, sweep) * nu)


def _arguments(kind: str, sys: LinearSystem, rng: np.random.Generator) -> dict[str, Any]:
    from ..lmi.regions import disk, half_plane

    if kind == "h2":
        return {"Q": np.eye(sys.n), "R": np.eye(sys.p)}
    if kind == "region":
        return {"region": disk(0.0, 0.97) if sys.discrete else half_plane(0.01)}
    if kind == "vertices":
        A = np.asarray(sys.A)
        other = LinearSystem(A + VERTEX_PERTURBATION * np.linalg.norm(A, 2) * rng.standard_normal(A.shape)
                             / math.sqrt(A.size), sys.C, dt=sys.dt)
        return {"vertices": [sys, other]}
    return {}


def _systems(seed: int, count: int, max_n: int, models: bool
             ) -> list[tuple[str, LinearSystem]]:
    from ..testing.planted import detectable_family

    out: list[tuple[str, LinearSystem]] = []
    for name, dt, off in (("continuous", None, 1), ("discrete", 0.1, 2)):
        fam = [s for s in detectable_family(dt, seed + off, 25 * count) if s.n <= max_n][:count]
        out += [(f"planted-{name}-{i}", s) for i, s in enumerate(fam)]
    if models:
        from ..models import ned15, sins16
        from .systems import SINS16_PARAMS

        out += [("sins16-printed", sins16()), ("sins16", sins16(**SINS16_PARAMS)),
                ("ned15", ned15(0.7, tau_gyro=3600.0, tau_accel=3600.0))]
    return out


def _not_detectable(seed: int, count: int, max_n: int) -> list[tuple[str, LinearSystem]]:
    from ..testing.planted import planted_system

    rng = np.random.default_rng(seed + 3)
    out = []
    for i in range(count):
        dt = None if i % 2 == 0 else 0.1
        n = int(rng.integers(4, max_n + 1))
        lam = rng.uniform(0.0, 0.5) if dt is None else rng.uniform(1.0, 1.5)
        ps = planted_system(n, [lam], p=max(1, n // 4), spread=10.0 ** rng.uniform(0, 4),
                            dt=dt, rng=rng)
        out.append((f"not-detectable-{i}", ps.system))
    return out


def design_radius_ratios(seed: int = 1, count: int = 4, *, max_n: int = 40,
                         kinds: Sequence[str] = DESIGN_KINDS, models: bool = True,
                         refuted: int = 4) -> dict[str, Any]:
    """Measure ``proven radius / r(L)`` per design kind (module docstring).

    Parameters
    ----------
    seed : int
        Seeds the planted families (``seed + 1``, ``seed + 2``, ``seed + 3``).
    count : int
        Planted systems per time domain (``n <= max_n``).
    max_n : int
    kinds : sequence of str
        Among :data:`DESIGN_KINDS` (``"vertices"``: a decay design for the system and a
        perturbed copy).
    models : bool
        Include sins16 (both variants) and ned15.
    refuted : int
        Planted pairs that are not detectable (an unstable unobservable mode).

    Returns
    -------
    dict
        Per kind: ``count`` (designed), ``median``, ``worst``, ``met`` (the
        :data:`RADIUS_TARGETS`), ``rows`` (system, verdict, ratio or None, proven radius,
        reference) and ``refuted_designed`` (designs of not-detectable pairs called
        "designed"; must be 0).
    """
    from ..observer import synthesize_observer

    rng = np.random.default_rng(seed)
    systems = _systems(seed, count, max_n, models)
    bad = _not_detectable(seed, refuted, min(max_n, 12))
    out: dict[str, Any] = {}
    for kind in kinds:
        objective = "decay" if kind == "vertices" else kind
        rows: list[dict[str, Any]] = []
        for name, sys in systems:
            des = synthesize_observer(sys, objective, **_arguments(kind, sys, rng))
            row: dict[str, Any] = {"system": name, "n": sys.n, "verdict": str(des.verdict),
                                   "ratio": None, "radius": None, "reference": None}
            if des.designed and des.L is not None and des.distance is not None:
                ref = min(reference_radius(v, des.L) for v in des.systems)
                row.update(radius=float(des.distance.lower), reference=ref,
                           ratio=float(des.distance.lower) / ref if ref > 0 else math.inf)
            rows.append(row)
        refuted_designed = sum(
            1 for _, sys in bad
            if synthesize_observer(sys, objective, **_arguments(kind, sys, rng)).designed)
        ratios = [r["ratio"] for r in rows if r["ratio"] is not None]
        med = float(statistics.median(ratios)) if ratios else math.nan
        worst = float(min(ratios)) if ratios else math.nan
        out[kind] = {"count": len(ratios), "median": med, "worst": worst,
                     "met": bool(ratios and worst >= RADIUS_TARGETS["worst"]
                                 and med >= RADIUS_TARGETS["median"] and refuted_designed == 0),
                     "rows": rows, "refuted_designed": refuted_designed}
    return out
