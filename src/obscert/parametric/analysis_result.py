"""Typed results of the parametric observability analysis.

:class:`ParametricObservability` (what :func:`obscert.parametric_observability` returns)
holds the generic rank and the rank-drop :class:`Component` s, each with its equations,
its rank, its unobservable directions by name, a :class:`ModeVerdict` on the unobservable
modes there (:class:`Detectability`), the components inside it where the rank drops
further, and the :class:`PointCheck` s that compared it with the float
:func:`obscert.observability` at random points.  Everything is frozen and serialisable
(``to_dict``); expressions are strings in the parameters' names, parseable by
:mod:`obscert.parametric.expressions`.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Any

__all__ = ["Detectability", "ModeVerdict", "PointCheck", "Component", "ParametricObservability"]


class Detectability(str, Enum):
    """Verdict on the unobservable modes of a family of models (its generic points)."""

    DETECTABLE = "detectable"
    NOT_DETECTABLE = "not_detectable"
    CONDITIONAL = "conditional"
    """Detectable exactly where every one of :attr:`ModeVerdict.conditions` holds."""
    UNDECIDED = "undecided"
    """The characteristic polynomial of the unobservable block is not decided exactly."""


@dataclass(frozen=True, eq=False)
class ModeVerdict:
    """The unobservable block's characteristic polynomial and what it decides.

    Attributes
    ----------
    verdict : Detectability
    characteristic_polynomial : str
        In the variable ``s`` (``"1"`` when everything is observable).
    eigenvalues : tuple of str
        The unobservable eigenvalues that are rational functions of the parameters.
    conditions : tuple of str
        For ``CONDITIONAL``: detectable exactly where all hold (``"alpha_gyro < 0"``).
    reason : str
        Empty when decided; else what is not decided.
    """

    verdict: Detectability
    characteristic_polynomial: str
    eigenvalues: tuple[str, ...] = ()
    conditions: tuple[str, ...] = ()
    reason: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"verdict": self.verdict.value, "characteristic_polynomial": self.characteristic_polynomial,
                "eigenvalues": list(self.eigenvalues), "conditions": list(self.conditions),
                "reason": self.reason}


@dataclass(frozen=True, eq=False)
class PointCheck:
    """One point: the rank expected from the analysis, the exact rank of the rational
    model there and the float :func:`obscert.observability` rank of its binary64 rounding."""

    point: tuple[tuple[str, str], ...]
    expected_rank: int
    exact_rank: int
    float_rank: int

    @property
    def agrees(self) -> bool:
        return self.expected_rank == self.exact_rank == self.float_rank

    def to_dict(self) -> dict[str, Any]:
        return {"point": dict(self.point), "expected_rank": self.expected_rank,
                "exact_rank": self.exact_rank, "float_rank": self.float_rank, "agrees": self.agrees}


@dataclass(frozen=True, eq=False)
class Component:
    """An irreducible piece of the rank-drop locus, rationally parametrised.

    Attributes
    ----------
    condition : tuple of str
        Its polynomial equations, ``"alpha_accel - alpha_gyro = 0"`` (primitive integer
        polynomials in the parameters).
    substitution : tuple of (str, str)
        The parametrisation: each eliminated parameter as a polynomial in ``free``.
    free : tuple of str
        The parameters that stay free on it.
    rank : int
        The rank at its generic points (every point off its sub-components).
    unobservable_directions : tuple of str
        A basis of the unobservable subspace there, as combinations of the state names
        with polynomial coefficients.
    unobservable_states : tuple of str
        States that take part in some unobservable direction.
    modes : ModeVerdict
        Detectability of the unobservable modes at its generic points.
    components : tuple of Component
        The pieces inside it where the rank drops further.
    cross_check : tuple of PointCheck
        Random points on it (and on no sub-component).
    real_points : bool
        Whether it has real points (False: complex parameter values only, an algebraic
        component whose last equation has no real root).
    """

    condition: tuple[str, ...]
    substitution: tuple[tuple[str, str], ...]
    free: tuple[str, ...]
    rank: int
    unobservable_directions: tuple[str, ...]
    unobservable_states: tuple[str, ...]
    modes: ModeVerdict
    components: tuple[Component, ...] = ()
    cross_check: tuple[PointCheck, ...] = ()
    real_points: bool = True

    @property
    def codimension(self) -> int:
        return len(self.substitution)

    def to_dict(self) -> dict[str, Any]:
        return {"condition": list(self.condition), "substitution": dict(self.substitution),
                "free": list(self.free), "rank": self.rank, "codimension": self.codimension,
                "unobservable_directions": list(self.unobservable_directions),
                "unobservable_states": list(self.unobservable_states), "modes": self.modes.to_dict(),
                "components": [c.to_dict() for c in self.components],
                "cross_check": [p.to_dict() for p in self.cross_check], "real_points": self.real_points}


@dataclass(frozen=True, eq=False)
class ParametricObservability:
    """Generic rank and rank-drop locus of a model with symbolic parameters.

    Attributes
    ----------
    params : tuple of str
    n : int
    generic_rank : int
        The rank at every parameter point off :attr:`components` (and where the model is
        defined).
    components : tuple of Component
        The rank-drop locus: the parameter points with rank below :attr:`generic_rank`
        are exactly the union of these (when :attr:`complete`).
    unobservable_directions, unobservable_states : tuple of str
        At generic points.
    modes : ModeVerdict
        At generic points.
    undefined : str
        ``"... = 0"``: where a denominator of the model vanishes (outside the analysis);
        empty for a polynomial model.
    unresolved : tuple of str
        Equations of sets that were not decided; they may hold further rank-drop points
        (empty: the locus is complete).
    cross_check : tuple of PointCheck
        Random generic points.
    largest_terms, models_analysed : int
        What the exact route spent (the budget's measures).
    no_real_points : tuple of str
        Equations of sets proven to have no real points other than those on
        :attr:`components` (each such real point is a component, or proven not to drop the
        rank); the rank at their complex points is not decided.
    """

    params: tuple[str, ...]
    n: int
    generic_rank: int
    components: tuple[Component, ...]
    unobservable_directions: tuple[str, ...]
    unobservable_states: tuple[str, ...]
    modes: ModeVerdict
    undefined: str
    unresolved: tuple[str, ...]
    cross_check: tuple[PointCheck, ...]
    largest_terms: int
    models_analysed: int
    no_real_points: tuple[str, ...] = ()

    @property
    def generically_observable(self) -> bool:
        return self.generic_rank == self.n

    @property
    def complete(self) -> bool:
        """No set is left undecided: every real rank-drop point lies on :attr:`components`
        (complex points of :attr:`no_real_points` sets excepted)."""
        return not self.unresolved

    @property
    def consistent(self) -> bool:
        """Every cross-checked point agrees (exact, expected and float ranks)."""
        def walk(cs: tuple[Component, ...]) -> bool:
            return all(all(p.agrees for p in c.cross_check) and walk(c.components) for c in cs)
        return all(p.agrees for p in self.cross_check) and walk(self.components)

    def to_dict(self) -> dict[str, Any]:
        return {"params": list(self.params), "n": self.n, "generic_rank": self.generic_rank,
                "generically_observable": self.generically_observable,
                "components": [c.to_dict() for c in self.components],
                "unobservable_directions": list(self.unobservable_directions),
                "unobservable_states": list(self.unobservable_states), "modes": self.modes.to_dict(),
                "undefined": self.undefined, "unresolved": list(self.unresolved),
                "no_real_points": list(self.no_real_points),
                "complete": self.complete, "consistent": self.consistent,
                "cross_check": [p.to_dict() for p in self.cross_check],
                "largest_terms": self.largest_terms, "models_analysed": self.models_analysed}
