"""Parametric observability: the generic rank and exactly where in parameter space it drops.

Public: parametric_observability, sampled_generic_rank (float route), the results
(ParametricObservability, Component, ModeVerdict, Detectability, PointCheck), Budget,
ExactRouteTooLarge, SymbolicSystem, symbolic_system, symbolic_from_builder, parsers.
May import: the core, verify, structure, models.
"""

from __future__ import annotations

from .analysis import parametric_observability, sampled_generic_rank
from .analysis_result import Component, Detectability, ModeVerdict, ParametricObservability, PointCheck
from .builders import symbolic_from_builder
from .expressions import parse_condition, parse_expression
from .fraction_free import Budget, ExactRouteTooLarge
from .rational_functions import RationalFunction
from .symbolic import SymbolicSystem, symbolic_system

__all__ = [
    "parametric_observability", "sampled_generic_rank", "ParametricObservability", "Component",
    "ModeVerdict", "Detectability", "PointCheck", "Budget", "ExactRouteTooLarge", "SymbolicSystem",
    "symbolic_system", "symbolic_from_builder", "RationalFunction", "parse_expression",
    "parse_condition",
]
