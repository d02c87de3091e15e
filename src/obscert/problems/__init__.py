"""TOML problem files: the schema, loading and validation, and the [expect] checks.

Public: load_problem, parse_problem, discover, Problem (and its tables), check_expectations,
evaluate_problem, problem_error, is_sweep_file, ExpectationResult, ProblemOutcome, VERDICTS,
OBJECTIVES; [flight]: FlightSpec, DegreeInputs, FlightOutcome, evaluate_flight, rank_steps, ...
May import: every package below it (core up to export).
"""

from __future__ import annotations

from .expectations import ExpectationResult, ProblemOutcome, check_expectations, evaluate_problem
from .files import discover, is_sweep_file, load_problem
from .flight_check import FlightOutcome, check_flight_expectations, evaluate_flight, rank_steps
from .flight_table import DegreeInputs, FlightSpec
from .loading import parse_problem
from .parametric_table import ParametricSpec
from .problem import CertifyOptions, Expectation, Problem, SynthesizeOptions, problem_error
from .schema import CERTIFY_METHODS, FLIGHT_VERDICTS, MANOEUVRES, OBJECTIVES, VERDICTS

__all__ = [
    "Problem", "CertifyOptions", "SynthesizeOptions", "Expectation", "ExpectationResult",
    "ProblemOutcome", "load_problem", "parse_problem", "discover", "check_expectations",
    "evaluate_problem", "problem_error", "is_sweep_file",
    "VERDICTS", "OBJECTIVES", "CERTIFY_METHODS",
    "FlightSpec", "DegreeInputs", "FlightOutcome", "evaluate_flight", "check_flight_expectations",
    "rank_steps", "FLIGHT_VERDICTS", "MANOEUVRES", "ParametricSpec",
]
