"""TOML problem files: the schema, loading and validation, and the [expect] checks.

Public: load_problem, parse_problem, discover, Problem (and its option tables),
check_expectations, evaluate_problem, ExpectationResult, ProblemOutcome, VERDICTS, OBJECTIVES.
May import: every package below it (core up to export).
"""

from __future__ import annotations

from .expectations import ExpectationResult, ProblemOutcome, check_expectations, evaluate_problem
from .loading import (
    CertifyOptions,
    Expectation,
    Problem,
    SynthesizeOptions,
    discover,
    load_problem,
    parse_problem,
    problem_error,
)
from .schema import CERTIFY_METHODS, OBJECTIVES, VERDICTS

__all__ = [
    "Problem", "CertifyOptions", "SynthesizeOptions", "Expectation", "ExpectationResult",
    "ProblemOutcome", "load_problem", "parse_problem", "discover", "check_expectations",
    "evaluate_problem", "problem_error",
    "VERDICTS", "OBJECTIVES", "CERTIFY_METHODS",
]
