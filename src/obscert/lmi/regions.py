"""LMI regions of the complex plane (Chilali & Gahinet) for pole placement.

An *LMI region* is a set

    D = { z in C :  f_D(z) = L_D + M_D z + M_D' conj(z) < 0 }

with ``L_D`` real symmetric and ``M_D`` real, both ``k x k`` (M. Chilali and P. Gahinet,
"H-infinity design with pole placement constraints: an LMI approach", IEEE TAC 41(3),
1996, 358-367, Definition 2.1).  Every LMI region is convex and symmetric about the real
axis, and intersections are LMI regions again (block-diagonal stacking of ``L_D``, ``M_D``).
Their Theorem 2.2: every eigenvalue of a real matrix ``F`` lies in ``D`` exactly when some
``X > 0`` satisfies ``L_D (x) X + M_D (x) (F X) + M_D' (x) (X F') < 0``.  With ``P = X^{-1}``
and the congruence ``I_k (x) P`` this is

    L_D (x) P + M_D (x) (P F) + M_D' (x) (F' P) < 0,

the form used for observers ``F = A - L C``: with ``Y = P L`` the products
``P F = P A - Y C`` are affine in ``(P, Y)`` (built in :mod:`obscert.lmi.observer_problem`,
verified in :mod:`obscert.observer.design_check`).

Constructors (all open sets):

* :func:`half_plane` ``(alpha)``: ``Re z < -alpha``;  ``f = 2 alpha + z + conj(z)``;
* :func:`disk` ``(center, radius)``: ``|z - center| < radius``, real center;
  ``f = [[-r, z - c], [conj(z) - c, -r]]`` with eigenvalues ``-r +- |z - c|``;
* :func:`sector` ``(theta)``: ``|Im z| tan(theta) < -Re z``, ``0 <= theta < pi/2``, a
  minimum-damping cone with apex 0: every eigenvalue has damping ratio ``> sin(theta)``
  (``theta`` is the least angle between an eigenvalue and the imaginary axis; Chilali &
  Gahinet's half-angle is ``pi/2 - theta``);
  ``f = [[cos t (z + conj z), sin t (z - conj z)], [sin t (conj z - z), cos t (z + conj z)]]``
  with eigenvalues ``2 (cos t Re z +- sin t |Im z|)``;
* :func:`vertical_strip` ``(alpha1, alpha2)``: ``-alpha2 < Re z < -alpha1`` (decay rates
  between ``alpha1`` and ``alpha2``);
* :func:`custom_region` ``(L_D, M_D)``: any characteristic function;
* :func:`intersection` ``(*regions)`` or ``region_1 & region_2``.

Discrete-time observers use a disk inside the unit circle (``|center| + radius <= 1``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen, matrix_from_json, matrix_to_json
from ..errors import ModelError
from ..system import as_real_matrix

__all__ = [
    "Region",
    "RegionPart",
    "half_plane",
    "disk",
    "sector",
    "vertical_strip",
    "custom_region",
    "intersection",
    "decay_region",
]

_KINDS = ("half_plane", "disk", "sector", "vertical_strip", "custom")


@dataclass(frozen=True, eq=False)
class RegionPart:
    """One basic LMI region (see the module docstring for the formulas).

    Attributes
    ----------
    kind : str
        ``"half_plane"``, ``"disk"``, ``"sector"``, ``"vertical_strip"`` or ``"custom"``.
    params : tuple of float
        The constructor's arguments (empty for ``"custom"``).
    L, M : ndarray, shape (k, k)
        ``L_D`` (symmetric) and ``M_D`` (read-only).
    """

    kind: str
    params: tuple[float, ...]
    L: NDArray[np.float64]
    M: NDArray[np.float64]

    @property
    def size(self) -> int:
        """Order ``k`` of the characteristic function."""
        return int(self.L.shape[0])

    def characteristic(self, z: complex) -> NDArray[np.complex128]:
        """``f_D(z) = L + M z + M' conj(z)`` (Hermitian)."""
        z = complex(z)
        return self.L + self.M * z + self.M.T * z.conjugate()

    def depth(self, z: complex) -> float:
        """Signed depth of ``z``: positive inside, negative outside.

        For the named kinds this is the Euclidean distance to the boundary (negated
        outside).  For ``"custom"`` it is ``-lambda_max(f_D(z)) / (2 ||M_D||_2)``, a lower
        bound on the distance to the complement inside (``f_D(z + d) = f_D(z) + M d + M'
        conj(d)`` moves ``lambda_max`` by at most ``2 ||M|| |d|``).
        """
        z = complex(z)
        x, y = z.real, abs(z.imag)
        p = self.params
        if self.kind == "half_plane":
            return -p[0] - x
        if self.kind == "disk":
            return p[1] - abs(z - p[0])
        if self.kind == "vertical_strip":
            return min(-p[0] - x, x + p[1])
        if self.kind == "sector":
            return -(math.cos(p[0]) * x + math.sin(p[0]) * y)
        lam = float(np.linalg.eigvalsh(self.characteristic(z))[-1])
        norm_m = float(np.linalg.norm(self.M, 2))
        return -lam / (2.0 * norm_m) if norm_m > 0 else (math.inf if lam < 0 else -math.inf)

    def stable(self, discrete: bool) -> bool:
        """Whether this part alone lies in the open stability region (sufficient test).

        Continuous: ``Re z < 0`` on the whole part; discrete: ``|z| < 1``.  ``"custom"``
        parts are never claimed stable.
        """
        p = self.params
        if discrete:
            return self.kind == "disk" and abs(p[0]) + p[1] <= 1.0
        if self.kind == "half_plane":
            return p[0] >= 0.0
        if self.kind == "disk":
            return p[0] + p[1] <= 0.0
        if self.kind == "vertical_strip":
            return p[0] >= 0.0
        return self.kind == "sector"

    def describe(self) -> str:
        """Human-readable definition."""
        p = self.params
        if self.kind == "half_plane":
            return f"Re z < {-p[0]:g}"
        if self.kind == "disk":
            return f"|z - {p[0]:g}| < {p[1]:g}"
        if self.kind == "sector":
            return f"|Im z| tan({p[0]:g}) < -Re z"
        if self.kind == "vertical_strip":
            return f"{-p[1]:g} < Re z < {-p[0]:g}"
        return f"custom LMI region of order {self.size}"

    def to_dict(self) -> dict[str, Any]:
        """Lossless JSON-ready dictionary."""
        out: dict[str, Any] = {"kind": self.kind, "params": [float(v).hex() for v in self.params]}
        if self.kind == "custom":
            out["L"], out["M"] = matrix_to_json(self.L), matrix_to_json(self.M)
        return out

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RegionPart:
        """Inverse of :meth:`to_dict`."""
        kind = d.get("kind")
        if kind not in _KINDS:
            raise ModelError(f"region part kind must be one of {_KINDS}, found {kind!r}")
        params = [float.fromhex(h) for h in d.get("params", [])]
        if kind == "custom":
            return custom_region(matrix_from_json(d["L"]), matrix_from_json(d["M"])).parts[0]
        builders: dict[str, Callable[..., Region]] = {
            "half_plane": half_plane, "disk": disk, "sector": sector, "vertical_strip": vertical_strip}
        return builders[kind](*params).parts[0]


@dataclass(frozen=True, eq=False)
class Region:
    """An LMI region: the intersection of its :class:`RegionPart` s.

    Attributes
    ----------
    parts : tuple of RegionPart
        Basic regions; the characteristic function is their block-diagonal stack.
    """

    parts: tuple[RegionPart, ...]

    @property
    def L(self) -> NDArray[np.float64]:
        """Stacked ``L_D`` (block diagonal)."""
        return sla.block_diag(*(p.L for p in self.parts))

    @property
    def M(self) -> NDArray[np.float64]:
        """Stacked ``M_D`` (block diagonal)."""
        return sla.block_diag(*(p.M for p in self.parts))

    def characteristic(self, z: complex) -> NDArray[np.complex128]:
        """``f_D(z)`` of the intersection (block diagonal, Hermitian)."""
        return sla.block_diag(*(p.characteristic(z) for p in self.parts))

    def depth(self, z: complex) -> float:
        """Smallest part depth: the distance of ``z`` to the complement of the intersection
        (exact for named parts, since the complement is the union of the parts'
        complements), negative outside."""
        return min(p.depth(z) for p in self.parts)

    def contains(self, z: ArrayLike, margin: float = 0.0) -> bool:
        """Whether every point of ``z`` lies in the region deeper than ``margin``.

        Parameters
        ----------
        z : complex or array_like of complex
        margin : float
            Required depth (:meth:`depth`); ``0`` asks for membership of the open set.
        """
        pts = np.atleast_1d(np.asarray(z, dtype=complex)).ravel()
        return bool(all(self.depth(complex(w)) > margin for w in pts))

    def stable(self, discrete: bool) -> bool:
        """Whether the region provably lies in the open left half-plane (continuous) or
        the open unit disk (discrete): some part does."""
        return any(p.stable(discrete) for p in self.parts)

    def __and__(self, other: Region) -> Region:
        return intersection(self, other)

    def describe(self) -> str:
        """Human-readable definition."""
        return " and ".join(p.describe() for p in self.parts)

    def __repr__(self) -> str:
        return f"Region({self.describe()})"

    def to_dict(self) -> dict[str, Any]:
        """Lossless JSON-ready dictionary."""
        return {"parts": [p.to_dict() for p in self.parts], "description": self.describe()}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Region:
        """Inverse of :meth:`to_dict`."""
        parts = d.get("parts")
        if not parts:
            raise ModelError("region dictionary must list at least one part")
        return cls(tuple(RegionPart.from_dict(p) for p in parts))


# --------------------------------------------------------------------------- constructors
def _real(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ModelError(f"region parameter {name} must be a real number, found {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ModelError(f"region parameter {name} must be finite, found {value!r}")
    return out


def _single(kind: str, params: tuple[float, ...], L: ArrayLike, M: ArrayLike) -> Region:
    return Region((RegionPart(kind, params, frozen(np.asarray(L, dtype=float)),
                              frozen(np.asarray(M, dtype=float))),))


def half_plane(alpha: float) -> Region:
    """``{Re z < -alpha}``: decay rate above ``alpha`` (``L_D = 2 alpha``, ``M_D = 1``)."""
    a = _real("alpha", alpha)
    return _single("half_plane", (a,), [[2.0 * a]], [[1.0]])


def disk(center: float, radius: float) -> Region:
    """``{|z - center| < radius}`` with a real ``center`` and ``radius > 0``.

    ``L_D = [[-r, -c], [-c, -r]]``, ``M_D = [[0, 1], [0, 0]]``.
    """
    if isinstance(center, complex) or np.iscomplexobj(center):
        raise ModelError(f"disk center must be real (LMI regions are symmetric about the "
                         f"real axis), found {center!r}")
    c, r = _real("center", center), _real("radius", radius)
    if r <= 0.0:
        raise ModelError(f"disk radius must be positive, found {radius!r}")
    return _single("disk", (c, r), [[-r, -c], [-c, -r]], [[0.0, 1.0], [0.0, 0.0]])


def sector(theta: float) -> Region:
    """Minimum-damping cone ``{|Im z| tan(theta) < -Re z}``, ``0 <= theta < pi/2``.

    Damping ratio of every point ``> sin(theta)``; ``theta = 0`` is the open left
    half-plane.  ``L_D = 0``, ``M_D = [[cos t, sin t], [-sin t, cos t]]``.
    """
    t = _real("theta", theta)
    if not 0.0 <= t < math.pi / 2:
        raise ModelError(f"sector angle theta must satisfy 0 <= theta < pi/2, found {theta!r}")
    c, s = math.cos(t), math.sin(t)
    return _single("sector", (t,), np.zeros((2, 2)), [[c, s], [-s, c]])


def vertical_strip(alpha1: float, alpha2: float) -> Region:
    """``{-alpha2 < Re z < -alpha1}`` with ``alpha1 < alpha2`` (decay rates in between).

    ``L_D = diag(2 alpha1, -2 alpha2)``, ``M_D = diag(1, -1)``.
    """
    a1, a2 = _real("alpha1", alpha1), _real("alpha2", alpha2)
    if not a1 < a2:
        raise ModelError(f"vertical_strip needs alpha1 < alpha2, found {alpha1!r}, {alpha2!r}")
    return _single("vertical_strip", (a1, a2), np.diag([2.0 * a1, -2.0 * a2]), np.diag([1.0, -1.0]))


def custom_region(L_D: ArrayLike, M_D: ArrayLike) -> Region:
    """Any LMI region ``{L_D + M_D z + M_D' conj(z) < 0}`` (``L_D`` symmetric, real)."""
    L = as_real_matrix("L_D", L_D)
    k = L.shape[0]
    if L.shape != (k, k) or not np.array_equal(L, L.T):
        raise ModelError(f"matrix L_D must be square and exactly symmetric, found shape {L.shape}")
    M = as_real_matrix("M_D", M_D, (k, k))
    return _single("custom", (), L, M)


def intersection(*regions: Region) -> Region:
    """Intersection of LMI regions (block-diagonal stacking of their parts)."""
    if not regions:
        raise ModelError("intersection needs at least one region")
    for i, r in enumerate(regions):
        if not isinstance(r, Region):
            raise ModelError(f"intersection argument {i} must be a Region, found {type(r).__name__}")
    return Region(tuple(p for r in regions for p in r.parts))


def decay_region(rate: float, discrete: bool) -> Region:
    """The region of the decay objective: ``half_plane(a)`` or ``disk(0, rho)``."""
    return disk(0.0, rate) if discrete else half_plane(rate)
