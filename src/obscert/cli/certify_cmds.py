"""``obscert certify`` and ``obscert synthesize``: one problem file, one verdict.

``certify`` prints the certificate summary (or one JSON document) of a time-invariant
problem, or the rank over the interval of a ``[flight]`` problem; ``synthesize`` designs,
verifies and optionally exports an observer gain.

Large models.  From :data:`PROGRESS_MIN_STATES` states on, ``certify`` names each phase
on standard error as it starts (``--quiet`` silences it), and before starting it warns
when :func:`estimated_seconds` (a function of the size only, never of a clock) reaches
:data:`WARN_SECONDS`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ModelError, ProblemFileError
from ..problems import Problem, ProblemOutcome, evaluate_problem, load_problem, problem_error
from ..tolerances import fmt_small
from .console import (
    EXIT_INCONCLUSIVE,
    EXIT_OK,
    EXIT_REFUTED,
    EXIT_USAGE,
    PROGRESS_MIN_STATES,
    VERDICT_EXIT,
    Console,
    emit_json,
    phase_printer,
)
from .summary import distance_record, distance_text, format_complex, format_summary


def with_data_rtol(problem: Problem, data_rtol: float | None) -> Problem:
    """``problem`` with ``--data-rtol`` applied to its tolerances."""
    if data_rtol is None:
        return problem
    return dataclasses.replace(problem, tolerances=problem.tolerances.with_(data_rtol=data_rtol))



WARN_SECONDS = 60.0
"""Estimated seconds from which ``obscert certify`` warns before starting."""
ROBUST_SECONDS_AT_100, ROBUST_EXPONENT = 0.23, 3.16
"""Size model of the robust certificate: ``0.23 s * (n / 100) ** 3.16``, through two
measurements on a shared 2-core machine with one BLAS thread (100 states: 0.23 s; 1,000
states, 100 outputs: 329 s, ``reports/scale.md``).  An order of magnitude, for the warning
only."""
FAST_SECONDS_AT_100, FAST_EXPONENT = 0.05, 3.0
"""Size model of ``robust = false`` (dense cubic kernels)."""


def estimated_seconds(n: int, robust: bool) -> float:
    """Order-of-magnitude run time of ``certify_detectability`` for ``n`` states (by size
    only: the model above; a warning, never a decision)."""
    base, power = ((ROBUST_SECONDS_AT_100, ROBUST_EXPONENT) if robust
                   else (FAST_SECONDS_AT_100, FAST_EXPONENT))
    return float(base * (max(n, 1) / 100.0) ** power)


def _large_model_notes(problem: Problem, console: Console) -> Any:
    """Warn before a long run; a listener that prints each phase (a large model only)."""
    n = problem.system.n
    if not (console.quiet or n < PROGRESS_MIN_STATES):
        robust = problem.certify.robust
        guess = estimated_seconds(n, robust)
        if guess >= WARN_SECONDS:
            hint = "; robust = false in [certify] is much faster" if robust else ""
            print(f"obscert: warning: {n} states: this certificate is estimated (by size) to "
                  f"take {_duration(guess)}{hint}", file=sys.stderr)
    return phase_printer(console, "certify", n)


def _duration(seconds: float) -> str:
    if seconds < 3600:
        return f"about {max(1, round(seconds / 60))} minute(s)"
    if seconds < 86400:
        return f"about {round(seconds / 3600)} hour(s)"
    return "more than a day"


def certify_command(args: argparse.Namespace, console: Console) -> int:
    """``obscert certify``: certify one problem file, print the summary; the verdict's exit code."""
    problem = with_data_rtol(load_problem(args.file, allow_imports=not args.no_import),
                             args.data_rtol)
    if problem.flight is not None:
        return _certify_flight(args, console, problem)
    with _large_model_notes(problem, console):
        outcome = evaluate_problem_file(problem, exact=True if args.exact else None)
    cert, report = outcome.certificate, outcome.report
    code = VERDICT_EXIT[str(cert.verdict)]
    if args.json:
        emit_json(console, {
            "command": "certify", "verdict": str(cert.verdict), "exit_code": code,
            "problem": problem.name, "file": str(args.file),
            "verification": cert.verification, "reason": cert.reason,
            "distance": distance_record(cert), "certificate": cert.to_dict(),
            "observability": report.to_dict()})
    elif console.quiet:
        console.out(f"{problem.name}: {cert.verdict}")
    else:
        console.out(format_summary(cert, report, problem, verbose=console.verbose))
    return code



def _certify_flight(args: argparse.Namespace, console: Console, problem: Problem) -> int:
    """A [flight] problem: the rank over its interval (obscert.problems.flight_check)."""
    if args.exact:
        console.error("--exact applies to time-invariant problems; a [flight] problem has no "
                      "exact route")
        return EXIT_USAGE
    outcome = evaluate_problem(problem)
    code = VERDICT_EXIT[outcome.verdict]
    if args.json:
        payload = {"command": "certify", "exit_code": code, **outcome.to_dict()}
        console.out(json.dumps(payload, indent=1, allow_nan=False))
    elif console.quiet:
        console.out(f"{problem.name}: {outcome.verdict}")
    else:
        console.out(outcome.summary())
    return code


def evaluate_problem_file(problem: Problem, exact: bool | None = None) -> ProblemOutcome:
    """:func:`evaluate_problem`, with a bad ``[certify]`` value reported against the file."""
    try:
        return evaluate_problem(problem, exact=exact)
    except ProblemFileError:
        raise
    except ModelError as exc:
        raise problem_error(problem, "certify", exc) from None



# --------------------------------------------------------------------------- synthesize
def synthesize_command(args: argparse.Namespace, console: Console) -> int:
    """``obscert synthesize``: design the file's observer, print it, export it on request."""
    from ..export import ExportError, export_filter, export_gain
    from ..observer import OBJECTIVE_KEYWORDS, synthesize_observer

    problem = with_data_rtol(load_problem(args.file), args.data_rtol)
    if problem.flight is not None:
        raise ProblemFileError("synthesize designs a gain for a time-invariant [model] or [system]; "
                               "a [flight] problem has none", file=str(problem.path), key="flight")
    plan = _export_plan(args, problem)
    if plan is None:
        console.error("--dt / --form export a filter: give --export c or --export json (or "
                      "format in the file's [export] table)")
        return EXIT_USAGE
    args.export, args.output = plan.fmt, plan.output
    if args.json and args.export is not None and not args.output:
        console.error("--json and --export both write to standard output; give -o FILE for the export")
        return EXIT_USAGE
    opts = problem.synthesize
    objective = args.objective or opts.objective
    kwargs: dict[str, Any] = {}
    for key in ("decay_rate", "Q", "R", "G", "N", "weight", "E", "max_gain_norm"):
        value = getattr(opts, key)
        if value is not None:
            kwargs[key] = value
    if opts.maximize_decay:
        kwargs["maximize_decay"] = True
    if opts.region is not None:
        kwargs["region"] = _region(opts.region)
    if opts.vertices:
        kwargs["vertices"] = [problem.system, *opts.vertices]
    if args.objective and args.objective != opts.objective:
        ignored = sorted(k for k in kwargs if k not in OBJECTIVE_KEYWORDS[objective])
        if ignored:
            console.info(f"note: --objective {objective} replaces the file's objective "
                         f"{opts.objective!r}; [synthesize] keys not used by {objective}: "
                         + ", ".join(ignored))
        kwargs = {k: v for k, v in kwargs.items() if k in OBJECTIVE_KEYWORDS[objective]}
    try:
        design = synthesize_observer(problem.system, objective=objective,
                                     tol=problem.tolerances, **kwargs)
    except ProblemFileError:
        raise
    except ModelError as exc:  # a [synthesize] value the objective cannot use
        raise problem_error(problem, "synthesize", exc) from None
    evidence = bool(design.verify())
    verdict = str(design.verdict)
    to_stdout = args.export is not None and not args.output
    summary = _design_summary(problem, objective, design, evidence)
    if not to_stdout and not args.json:
        console.info(summary)
    record: dict[str, Any] = {"command": "synthesize", "verdict": verdict, "verified": evidence,
                              "exit_code": EXIT_OK, "problem": problem.name, "file": str(args.file),
                              "objective": objective, "reason": str(design.reason or "")}
    if args.export is not None:
        record["export"] = {"format": args.export, "path": args.output, "written": False}
    code = EXIT_OK
    if verdict != "designed" or not evidence:
        if args.export is not None:
            if to_stdout and not console.quiet:  # standard output is reserved for the export
                print(summary, file=sys.stderr)
            console.error(f"no verified gain ({verdict}); nothing exported")
            record["export"]["error"] = f"no verified gain ({verdict})"
        code = (EXIT_REFUTED if verdict in ("infeasible", "not_detectable") and evidence
                else EXIT_INCONCLUSIVE)
    elif args.export is not None:
        try:
            if plan.filter:
                text = export_filter(design, dt=plan.dt, form=plan.form or "filter",
                                     dtype=plan.dtype, fmt=args.export, path=args.output,
                                     problem=problem.name)
            else:
                text = export_gain(design, fmt=args.export, path=args.output,
                                   dtype=plan.dtype, problem=problem.name)
        except ExportError as exc:
            console.error(f"export refused: {exc}")
            record["export"]["error"] = f"export refused: {exc}"
            code = EXIT_INCONCLUSIVE
        else:
            record["export"]["written"] = True
            if to_stdout:
                console.out(text.rstrip("\n"))
            elif not args.json:
                console.info(f"wrote the {args.export} export to {args.output}")
    if args.json:
        record["exit_code"] = code
        to_dict = getattr(design, "to_dict", None)
        record["design"] = to_dict() if callable(to_dict) else None
        emit_json(console, record)
    return code


@dataclass(frozen=True)
class _ExportPlan:
    """What ``synthesize`` exports: the options first, then the file's ``[export]`` table."""

    fmt: str | None
    output: str | None
    dtype: str
    dt: float | None
    form: str | None

    @property
    def filter(self) -> bool:
        """The complete discrete-time filter (else the gain)."""
        return self.dt is not None or self.form is not None


def _export_plan(args: argparse.Namespace, problem: Problem) -> _ExportPlan | None:
    """The export asked for, or ``None`` for filter options without a format."""
    opts = problem.export
    plan = _ExportPlan(args.export or opts.format, args.output or opts.output,
                       args.dtype or opts.dtype or "float32",
                       args.dt if args.dt is not None else opts.dt, args.form or opts.form)
    return None if plan.filter and plan.fmt is None else plan


def _design_summary(problem: Problem, objective: str, design: Any, evidence: bool) -> str:
    what = {"designed": "gain and certificate", "infeasible": "infeasibility witness",
            "not_detectable": "detectability certificate and its witness"}.get(
        str(design.verdict), "nothing to verify")
    lines = [f"problem:    {problem.name}", f"objective:  {objective}",
             f"verdict:    {design.verdict}", f"verified:   {evidence} ({what})"]
    if len(getattr(design, "systems", ())) > 1:
        lines.append(f"vertices:   {len(design.systems)} (one gain, one common P)")
    if design.bound is not None:
        lines.append(f"bound:      {design.bound:.6g}")
    dist = getattr(design, "distance", None)
    if dist is not None and str(design.verdict) == "not_detectable":
        lines.append("distance to non-detectability: " + distance_text(dist, design.data_rtol))
    elif dist is not None:
        lines.append("robustness radius of this gain, and the distance to non-detectability: "
                     + distance_text(dist, design.data_rtol))
    eigs = design.closed_loop_eigenvalues
    if eigs is not None:
        rows = np.atleast_2d(np.asarray(eigs))
        for i, row in enumerate(rows):
            label = "closed-loop eigenvalues" + (f" (vertex {i})" if len(rows) > 1 else "")
            lines.append(f"{label}: " + ", ".join(format_complex(z) for z in row))
    cert = getattr(design, "detectability", None)
    if str(design.verdict) == "not_detectable" and cert is not None and cert.witness is not None:
        wit = cert.witness
        kind = "exact" if wit.exact else f"backward error {fmt_small(wit.backward_error)}"
        scale = float(np.linalg.norm(np.asarray(cert.system.A), 2))
        lines.append(f"witness:    eigenvalue {format_complex(wit.eigenvalue, 0.0 if wit.exact else scale)}"
                     f" with A v = lambda v, C v = 0 ({kind}), as obscert certify gives")
    if design.reason:
        lines.append(f"reason:     {design.reason}")
    return "\n".join(lines)


def _region(parts: Any) -> Any:
    """``[synthesize.region]`` entries -> one :class:`obscert.lmi.regions.Region`."""
    from ..lmi import regions

    made = [getattr(regions, kind)(*(value if isinstance(value, tuple) else (value,)))
            for kind, value in parts.items()]
    return made[0] if len(made) == 1 else regions.intersection(*made)

