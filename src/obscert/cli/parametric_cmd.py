"""``obscert parametric PROBLEM.toml``: the generic rank and where it drops, exactly.

The problem's ``[parametric]`` table (:mod:`obscert.problems.parametric_table`) names the
symbolic parameters.  Exit codes: 0 computed (and ``generic_rank`` / ``conditions`` of
``[parametric]`` hold, when given); 1 an expectation fails or the cross-check disagrees;
3 the exact route is beyond its budget (the float route's generic rank is printed) or
part of the locus is unresolved; 4 invalid input (no ``[parametric]`` table, a bad file).
"""

from __future__ import annotations

import argparse

from ..parametric import ExactRouteTooLarge, parametric_observability, sampled_generic_rank
from ..parametric.text_rendering import render
from ..problems import load_problem
from ..problems.parametric_check import parametric_results
from .console import EXIT_INCONCLUSIVE, EXIT_INVALID, EXIT_OK, EXIT_REFUTED, Console, emit_json


def parametric_command(args: argparse.Namespace, console: Console) -> int:
    """``obscert parametric``: the parametric observability of the file's ``[parametric]`` table."""
    problem = load_problem(args.file)
    spec = problem.parametric
    if spec is None:
        console.error(f"{args.file}: no [parametric] table (params = [...] names the symbolic parameters)")
        return EXIT_INVALID
    try:
        result = parametric_observability(spec.model)
    except ExactRouteTooLarge as exc:
        rank = sampled_generic_rank(spec.model)
        console.error(str(exc))
        console.out(f"float route: generic rank {rank} of {spec.model.n} at sampled points")
        if args.json:
            emit_json(console, {"problem": problem.name, "exit_code": EXIT_INCONCLUSIVE,
                                "error": str(exc), "sampled_generic_rank": rank})
        return EXIT_INCONCLUSIVE
    found = frozenset(", ".join(c.condition) for c in result.components)
    unconfirmed = not result.complete and spec.conditions == found  # exit 3, not a failure
    failures = [r.message for r in parametric_results(spec, result)
                if not r.ok and not (unconfirmed and r.key == "parametric.conditions")]
    code = EXIT_REFUTED if failures else (EXIT_OK if result.complete else EXIT_INCONCLUSIVE)
    if args.json:
        emit_json(console, {"problem": problem.name, "exit_code": code, "failures": failures,
                            "result": result.to_dict()})
        return code
    console.out(f"{problem.name}")
    console.out(render(result))
    for f in failures:
        console.out(f"FAILED {f}")
    return code


__all__ = ["parametric_command"]
