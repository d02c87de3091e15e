"""``obscert check``: every ``[expect]`` table of every problem file (the regression gate).

The ``[parametric]`` expectations (``generic_rank``, ``conditions``) are checked too, on
the exact route (:mod:`obscert.problems.parametric_check`), as any other expectation.

Each file is processed and every failure collected; the exit code combines the files with
the precedence 1 (an expectation failed) > 4 (a file was invalid) > 5 (an internal error) > 0.
"""

from __future__ import annotations

import argparse
import sys
import traceback
from pathlib import Path
from typing import Any

from ..errors import ModelError, ProblemFileError
from ..problems import discover, load_problem
from ..problems.parametric_check import check_parametric, has_parametric_expectations
from .certify_cmds import evaluate_problem_file, with_data_rtol
from .console import (
    EXIT_INTERNAL,
    EXIT_INVALID,
    EXIT_OK,
    EXIT_REFUTED,
    Console,
    Progress,
    emit_json,
    error_detail,
)
from .summary import distance_record


def check_command(args: argparse.Namespace, console: Console) -> int:
    """``obscert check``: evaluate every problem file found against its ``[expect]`` table."""
    files = discover(args.paths)
    if not files:
        console.error(f"no problem files (*.toml) found in {', '.join(args.paths)}")
        if args.json:
            emit_json(console, {"command": "check", "exit_code": EXIT_INVALID,
                                "counts": {k: 0 for k in _CHECK_EXIT}, "files": [],
                                "error": {"type": "ProblemFileError",
                                          "message": f"no problem files (*.toml) found in "
                                                      f"{', '.join(args.paths)}"}})
        return EXIT_INVALID
    progress = Progress(len(files), console)
    counts = dict.fromkeys(_CHECK_EXIT, 0)
    records = []
    for i, path in enumerate(files):
        progress.show(i, path.name)
        line, record = _check_one(path, console, args.data_rtol, not args.no_import)
        progress.clear()
        status = record["status"]
        if not args.json and (status != "pass" or not console.quiet):
            console.out(line)
        counts[status] += 1
        records.append(record)
    progress.clear()
    if counts["fail"]:
        code = EXIT_REFUTED
    elif counts["invalid"]:
        code = EXIT_INVALID
    else:
        code = EXIT_INTERNAL if counts["error"] else EXIT_OK
    if args.json:
        emit_json(console, {"command": "check", "exit_code": code, "counts": counts, "files": records})
    else:
        console.out(f"check: {len(files)} problem file(s): {counts['pass']} passed, {counts['fail']} "
                    f"failed, {counts['invalid']} invalid, {counts['error']} internal error(s)")
    return code


#: Status of one file in ``obscert check`` -> its exit code (the run combines them: 1 > 4 > 5 > 0).
_CHECK_EXIT = {"pass": EXIT_OK, "fail": EXIT_REFUTED, "invalid": EXIT_INVALID, "error": EXIT_INTERNAL}


def _expectation_record(result: Any) -> dict[str, Any]:
    def plain(v: Any) -> Any:  # sets of state names as sorted lists
        return sorted(v) if isinstance(v, (set, frozenset)) else v

    return {"key": result.key, "expected": plain(result.expected), "found": plain(result.found),
            "message": result.message}


def _check_one(path: Path, console: Console, data_rtol: float | None = None,
               allow_imports: bool = True) -> tuple[str, dict[str, Any]]:
    """The text line and the JSON record of one problem file under ``obscert check``."""
    record: dict[str, Any] = {"file": str(path), "problem": None, "status": "", "exit_code": 0,
                              "verdict": None, "passed": [], "failed": [], "error": None}

    def done(status: str, line: str) -> tuple[str, dict[str, Any]]:
        record.update(status=status, exit_code=_CHECK_EXIT[status])
        return line, record

    try:
        problem = with_data_rtol(load_problem(path, allow_imports=allow_imports), data_rtol)
        record["problem"] = problem.name
        outcome = evaluate_problem_file(problem)
        results = list(outcome.results)
        spec = problem.parametric
        if spec is not None and has_parametric_expectations(spec):
            results.extend(check_parametric(spec))
    except (ProblemFileError, ModelError) as exc:
        record["error"] = error_detail(exc)
        named = isinstance(exc, ProblemFileError) and exc.file is not None
        return done("invalid", f"INVALID {exc}" if named else f"INVALID {path}: {exc}")
    except Exception as exc:  # noqa: BLE001 - per-file boundary: collected, reported, turned into exit 5
        if console.verbose:
            traceback.print_exception(exc, file=sys.stderr)
        record["error"] = error_detail(exc)
        return done("error", f"ERROR   {path}: internal error {type(exc).__name__}: {exc}")
    verdict = str(outcome.verdict)
    record["verdict"] = verdict
    record["distance"] = distance_record(outcome.certificate)
    bad = [r for r in results if not r.ok]
    record["passed"] = [_expectation_record(r) for r in results if r.ok]
    record["failed"] = [_expectation_record(r) for r in bad]
    if bad:
        return done("fail", f"FAIL    {problem.name} [{verdict}] {path}: "
                    + "; ".join(r.message for r in bad))
    checked = ", ".join(r.key for r in results) or "no expectations"
    return done("pass", f"PASS    {problem.name} [{verdict}] ({checked})")

