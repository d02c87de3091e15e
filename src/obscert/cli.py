"""The ``obscert`` command: ``run(argv) -> int``, wrapped by :func:`main`.

Subcommands (DESIGN.md, "Command line")::

    obscert certify PROBLEM.toml [--json] [--exact] [--data-rtol X]
    obscert synthesize PROBLEM.toml [--objective decay|region|h2|hinf] [--export c|json] [-o FILE]
                                    [--data-rtol X]
    obscert check [PATH ...] [--data-rtol X]   (default: problems/)
    obscert report [PATH ...] -o DIR
    obscert bench [--quick] [-o DIR]
    obscert bench reliability [--count N] [--seed S] [--workers W] [-o DIR]
    obscert sweep SWEEP.toml -o DIR [--workers N | --scheduler ADDRESS | --dask-local N] [--csv]
    obscert sweep-report DIR [-x PARAM] [-y PARAM] [--fix PARAM=K] [-o DIR]

``sweep`` and ``sweep-report`` live in :mod:`obscert.sweep.command` (their exit codes are
documented there); this module only wires their arguments.

Global options (before or after the subcommand): ``--version``, ``-v/--verbose``
(traceback of internal errors), ``--quiet`` (no progress bar, no informational lines).

A ``[flight]`` problem (:mod:`obscert.problems.flight`) is certified by its rank over the
interval: verdict ``observable`` (exit 0), ``not_observable`` (1) or ``inconclusive`` (3).

``--data-rtol X`` overrides the file's ``[tolerances] data_rtol``: the relative precision
of the data, at which verdicts are decided (every system within it) and exported gains
must keep their proven robustness radius.  ``certify`` shows the proven bracket of the
relative distance to non-detectability in one line (``distance`` in ``--json``).

Exit codes: 0 certified / every expectation holds; 1 refuted (not detectable) / an
expectation fails; 2 usage error; 3 inconclusive; 4 invalid input (a malformed problem
file, a bad matrix, a missing file); 5 internal error (an unexpected exception: its class
and message are printed, the traceback only with ``-v``).

``check`` processes every file and collects every failure.  Its exit code combines them
with the precedence 1 (an expectation failed) > 4 (a file was invalid) > 5 (a problem
raised an internal error) > 0, so a regression gate sees a real regression first.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from ._arrays import json_safe
from .errors import ModelError, ProblemFileError
from .problems import (
    OBJECTIVES,
    Problem,
    ProblemOutcome,
    discover,
    evaluate_problem,
    load_problem,
    problem_error,
)
from .tolerances import ROUNDING_LEVEL, fmt_bracket, fmt_rate, fmt_small, margin_texts

__all__ = ["run", "main", "build_parser", "format_summary", "EXIT_CODES"]

EXIT_OK, EXIT_REFUTED, EXIT_USAGE, EXIT_INCONCLUSIVE, EXIT_INVALID, EXIT_INTERNAL = range(6)
EXIT_CODES = {"ok": EXIT_OK, "refuted": EXIT_REFUTED, "usage": EXIT_USAGE,
              "inconclusive": EXIT_INCONCLUSIVE, "invalid": EXIT_INVALID, "internal": EXIT_INTERNAL}
_VERDICT_EXIT = {"detectable": EXIT_OK, "not_detectable": EXIT_REFUTED,
                 "inconclusive": EXIT_INCONCLUSIVE,
                 "observable": EXIT_OK, "not_observable": EXIT_REFUTED}  # [flight] problems


class _Console:
    """Where output goes; streams are looked up at call time (testable with capsys)."""

    def __init__(self, quiet: bool, verbose: bool) -> None:
        self.quiet, self.verbose = quiet, verbose

    def out(self, text: str = "") -> None:
        print(text, file=sys.stdout)

    def info(self, text: str) -> None:
        if not self.quiet:
            print(text, file=sys.stdout)

    def error(self, text: str) -> None:
        print(f"obscert: error: {text}", file=sys.stderr)

    def internal(self, exc: BaseException) -> None:
        print(f"obscert: internal error: {type(exc).__name__}: {exc}", file=sys.stderr)
        if self.verbose:
            traceback.print_exception(exc, file=sys.stderr)
        else:
            print("obscert: run with -v for the traceback", file=sys.stderr)


class _Progress:
    """The progress bar (:func:`obscert.sweep.progress.progress_bar`, tqdm) on stderr,
    drawn only on a terminal and for several items."""

    def __init__(self, total: int, console: _Console, stream: TextIO | None = None) -> None:
        from .sweep.progress import progress_bar

        self.total = total
        self.bar = progress_bar(total, enabled=not console.quiet, stream=stream)
        self.enabled = not self.bar.disable

    def show(self, done: int, label: str) -> None:
        if not self.enabled:
            return
        if self.bar.total != self.total:
            self.bar.total = self.total
        self.bar.n = done
        self.bar.set_description_str(label, refresh=False)
        self.bar.refresh()

    def clear(self) -> None:
        if self.enabled:
            self.bar.clear()


# --------------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    from . import __version__

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-v", "--verbose", action="store_true", default=argparse.SUPPRESS,
                        help="show the traceback of internal errors")
    common.add_argument("--quiet", action="store_true", default=argparse.SUPPRESS,
                        help="no progress bar and no informational output")
    parser = argparse.ArgumentParser(
        prog="obscert", parents=[common],
        description="Certified observability and detectability of linear error models.",
        epilog="exit codes: 0 certified/all expectations hold, 1 refuted/expectation failed, "
               "2 usage error, 3 inconclusive, 4 invalid input, 5 internal error")
    parser.add_argument("--version", action="version", version=f"obscert {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("certify", parents=[common], help="certify detectability of one problem")
    p.add_argument("file", metavar="PROBLEM.toml")
    p.add_argument("--json", action="store_true",
                   help="print one JSON document (verdict, exit_code, problem, file, certificate)")
    p.add_argument("--exact", action="store_true", help="verify in exact rational arithmetic")
    _data_rtol_option(p)
    p.set_defaults(func=_cmd_certify)

    p = sub.add_parser("synthesize", parents=[common], help="design a verified observer gain")
    p.add_argument("file", metavar="PROBLEM.toml")
    p.add_argument("--objective", choices=OBJECTIVES, default=None,
                   help="override [synthesize] objective")
    p.add_argument("--export", choices=("c", "json"), default=None, help="export the gain")
    p.add_argument("-o", "--output", metavar="FILE", default=None,
                   help="write the export here (default: standard output)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON document (verdict, exit_code, problem, file, design)")
    _data_rtol_option(p)
    p.set_defaults(func=_cmd_synthesize)

    p = sub.add_parser("check", parents=[common], help="run every [expect] table (regression gate)")
    p.add_argument("paths", nargs="*", metavar="PATH", default=["problems"],
                   help="problem files or folders (searched for *.toml); default: ./problems")
    p.add_argument("--json", action="store_true",
                   help="print one JSON document with one record per file")
    _data_rtol_option(p)
    p.set_defaults(func=_cmd_check)

    p = sub.add_parser("report", parents=[common], help="write Markdown/JSON reports")
    p.add_argument("paths", nargs="*", metavar="PATH", default=["problems"],
                   help="problem files or folders; default: ./problems")
    p.add_argument("-o", "--output", metavar="DIR", required=True, help="output directory")
    p.set_defaults(func=_cmd_report)

    p = sub.add_parser("bench", parents=[common], help="run the benchmarks")
    p.add_argument("suite", nargs="?", choices=("timings", "reliability"), default="timings",
                   help="timings (default) or the reliability run on planted systems")
    p.add_argument("--quick", action="store_true", help="small sizes only")
    p.add_argument("--count", type=int, default=None,
                   help="reliability: number of planted systems (default 10000)")
    p.add_argument("--seed", type=int, default=None,
                   help="reliability: seed (default: a new one, printed and recorded)")
    p.add_argument("--workers", type=int, default=1, help="reliability: worker processes")
    p.add_argument("-o", "--output", metavar="DIR", default=None,
                   help="output directory (default: the benchmark's own, reports/)")
    p.set_defaults(func=_cmd_bench)

    from .sweep import command as sweep_command

    p = sub.add_parser("sweep", parents=[common], help="certify every point of an envelope sweep")
    sweep_command.add_arguments(p)
    p.set_defaults(func=sweep_command.sweep_command)
    p = sub.add_parser("sweep-report", parents=[common], help="maps and summary of a finished sweep")
    sweep_command.add_report_arguments(p)
    p.set_defaults(func=sweep_command.sweep_report_command)
    return parser


def _data_rtol_value(text: str) -> float:
    """``--data-rtol``: a number in ``[0, 1)`` (a usage error otherwise)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, found {text!r}") from None
    if not 0.0 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"must be a number in [0, 1), found {text!r}")
    return value


def _data_rtol_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--data-rtol", type=_data_rtol_value, default=None, metavar="X",
                   help="relative precision of the data (overrides [tolerances] data_rtol): "
                        "verdicts hold for every system within it")


def _with_data_rtol(problem: Problem, data_rtol: float | None) -> Problem:
    """``problem`` with ``--data-rtol`` applied to its tolerances."""
    if data_rtol is None:
        return problem
    return dataclasses.replace(problem, tolerances=problem.tolerances.with_(data_rtol=data_rtol))


# --------------------------------------------------------------------------- entry points
def run(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit code.

    Never raises :class:`SystemExit`: argparse's own exits (usage errors, ``--help``,
    ``--version``) come back as return values.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(None if argv is None else list(argv))
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    console = _Console(getattr(args, "quiet", False), getattr(args, "verbose", False))
    if args.command is None:
        parser.print_usage(sys.stderr)
        console.error("a command is required "
                      "(certify, synthesize, check, report, bench, sweep, sweep-report)")
        return EXIT_USAGE
    failure: Exception
    try:
        return int(args.func(args, console))
    except (ProblemFileError, ModelError) as exc:
        console.error(str(exc))
        code, failure = EXIT_INVALID, exc
    except Exception as exc:  # noqa: BLE001 - top level: the promised exit 5, traceback with -v
        console.internal(exc)
        code, failure = EXIT_INTERNAL, exc
    if getattr(args, "json", False):  # --json promises one document on standard output
        _emit_json(console, _failure_record(args.command, getattr(args, "file", None), code, failure))
    return code


def main() -> None:
    """Console-script entry point: ``sys.exit(run())``."""
    sys.exit(run())


# --------------------------------------------------------------------------- certify
def _cmd_certify(args: argparse.Namespace, console: _Console) -> int:
    problem = _with_data_rtol(load_problem(args.file), args.data_rtol)
    if problem.flight is not None:
        return _certify_flight(args, console, problem)
    outcome = _evaluate(problem, exact=True if args.exact else None)
    cert, report = outcome.certificate, outcome.report
    code = _VERDICT_EXIT[str(cert.verdict)]
    if args.json:
        _emit_json(console, {
            "command": "certify", "verdict": str(cert.verdict), "exit_code": code,
            "problem": problem.name, "file": str(args.file),
            "verification": cert.verification, "reason": cert.reason,
            "distance": _distance_record(cert), "certificate": cert.to_dict(),
            "observability": report.to_dict()})
    elif console.quiet:
        console.out(f"{problem.name}: {cert.verdict}")
    else:
        console.out(format_summary(cert, report, problem))
    return code


def _emit_json(console: _Console, payload: dict[str, Any]) -> None:
    """One strict JSON document on standard output (no NaN/Infinity literals)."""
    console.out(json.dumps(json_safe(payload), indent=1, allow_nan=False))


def _error_detail(exc: BaseException) -> dict[str, Any]:
    """What went wrong, for a JSON record: class, message and, for a problem file, key and line."""
    out: dict[str, Any] = {"type": type(exc).__name__, "message": str(exc)}
    if isinstance(exc, ProblemFileError):
        out.update(key=exc.key, line=exc.line)
    return out


def _failure_record(command: str, file: Any, code: int, exc: BaseException) -> dict[str, Any]:
    """The JSON document of a run that ended in invalid input (4) or an internal error (5)."""
    return {"command": command, "verdict": None, "exit_code": code, "problem": None,
            "file": None if file is None else str(file), "error": _error_detail(exc)}


def _certify_flight(args: argparse.Namespace, console: _Console, problem: Problem) -> int:
    """A [flight] problem: the rank over its interval (obscert.problems.flight_check)."""
    if args.exact:
        console.error("--exact applies to time-invariant problems; a [flight] problem has no "
                      "exact route")
        return EXIT_USAGE
    outcome = evaluate_problem(problem)
    code = _VERDICT_EXIT[outcome.verdict]
    if args.json:
        payload = {"command": "certify", "exit_code": code, **outcome.to_dict()}
        console.out(json.dumps(payload, indent=1, allow_nan=False))
    elif console.quiet:
        console.out(f"{problem.name}: {outcome.verdict}")
    else:
        console.out(outcome.summary())
    return code


def _evaluate(problem: Problem, exact: bool | None = None) -> ProblemOutcome:
    """:func:`evaluate_problem`, with a bad ``[certify]`` value reported against the file."""
    try:
        return evaluate_problem(problem, exact=exact)
    except ProblemFileError:
        raise
    except ModelError as exc:
        raise problem_error(problem, "certify", exc) from None


def _distance_record(cert: Any) -> dict[str, Any] | None:
    """The bracket for ``--json``: proven bounds (exact binary64 values) and the precision."""
    dist = getattr(cert, "distance", None)
    if dist is None:
        return None
    return {"lower": dist.lower, "upper": dist.upper, "data_rtol": cert.data_rtol}


def distance_text(bracket: Any, data_rtol: float | None) -> str:
    """``"[lower, upper] relative (data precision X)"``: the proven bracket of the relative
    distance to non-detectability, ``lower`` rounded down and ``upper`` up to 2 significant
    digits, a bound at rounding level replaced by a weaker one
    (:func:`obscert.tolerances.fmt_bracket`), so no platform-dependent digit is shown.

    Parameters
    ----------
    bracket : DistanceBracket
    data_rtol : float or None
        The precision the verdict was decided at (``None``: a verdict about the binary64
        numbers only, ``robust=False``).
    """
    prec = (f"data precision {data_rtol:g}" if data_rtol is not None else
            "verdict about the binary64 numbers, robust=False")
    return f"{fmt_bracket(bracket.lower, bracket.upper)} relative ({prec})"


def format_summary(certificate: Any, report: Any = None, problem: Problem | None = None) -> str:
    """Readable multi-line summary of a certificate and its observability report.

    Nothing in it depends on digits at rounding level (:data:`obscert.tolerances.ROUNDING_LEVEL`):
    a dropped singular value, an eigenvalue part or a backward error at rounding level is
    written as such (``"below 1e-12"``, ``"~0"``), proven lower bounds (rate, margins) are
    rounded down (the factor of a discrete-time certificate up) to few significant digits
    (:func:`obscert.tolerances.fmt_rate`),
    and the solver time is left out (it is in ``--json``).
    """
    rep = certificate.structure if report is None else report
    sys_ = certificate.system
    scale = _scale(sys_)
    lines: list[str] = []
    if problem is not None:
        lines.append(f"problem:      {problem.name}" + (f"  ({problem.path})" if problem.path else ""))
        if problem.source:
            lines.append(f"source:       {problem.source}")
    domain = "continuous time" if sys_.dt is None else f"discrete time, dt = {sys_.dt:g}"
    outputs = f"{sys_.p} output" + ("" if sys_.p == 1 else "s")
    lines.append(f"system:       {sys_.n} states, {outputs}, {domain}")
    lines.append(f"verdict:      {certificate.verdict}")
    dist = getattr(certificate, "distance", None)
    if dist is not None:
        lines.append("distance to non-detectability: "
                     + distance_text(dist, getattr(certificate, "data_rtol", None)))
    if rep is not None:
        ev = rep.rank_evidence
        lines.append(f"rank:         {rep.rank} of {rep.n} ({_rank_text(rep)})")
        if ev.fragile:
            lines.append(f"fragile rank: decided within a factor {ev.deciding_ratio:.3g} of the "
                         f"threshold; the neighbouring decision gives rank {ev.alternative_rank}")
        if not rep.observable:
            lines.append("unobservable states: " + (", ".join(rep.unobservable_states) or "(none)"))
            lines.append("unobservable directions:")
            lines.extend(f"    {c}" for c in rep.combinations)
            lines.append("unobservable eigenvalues: "
                         + ", ".join(_fmt_complex(z, scale) for z in rep.unobservable_eigenvalues))
    if str(certificate.verdict) == "detectable":
        what = ("rate a (errors decay like exp(-a t))" if sys_.dt is None else
                "factor rho (errors decay like rho^k)")
        lines.append(f"certified decay {what}: "
                     f"{fmt_rate(certificate.decay_rate, scale, sys_.dt is not None)}")
        norm_p = float(np.linalg.norm(np.asarray(certificate.P), 2)) if certificate.P is not None else 1.0
        margins = [f"{k} {t}" for k, t in margin_texts(certificate.margins, scale, norm_p).items()]
        if margins:
            lines.append("margins:      " + ", ".join(margins))
    wit = certificate.witness
    if wit is not None:
        kind = "exact" if wit.exact else f"backward error {fmt_small(wit.backward_error)}"
        lines.append(f"witness:      eigenvalue {_fmt_complex(wit.eigenvalue, 0.0 if wit.exact else scale)} "
                     f"with A v = lambda v, C v = 0 ({kind})")
    solver = certificate.solver
    lines.append(f"verified:     {certificate.verification} (route {solver.method})")
    for note in getattr(certificate, "notes", ()):
        lines.append(f"note:         {note}")
    if certificate.reason:
        lines.append(f"reason:       {certificate.reason}")
    return "\n".join(lines)


def _scale(system: Any) -> float:
    """``||A||_2`` (at least 1 when ``A = 0``): the scale of eigenvalue parts at rounding level."""
    norm = float(np.linalg.norm(np.asarray(system.A), 2)) if system.n else 0.0
    return norm if norm > 0.0 else 1.0


def _rank_text(rep: Any) -> str:
    """Observability and the singular-value gap at the rank decision, without rounding noise.

    When the largest dropped singular value is at rounding level relative to the scale of the
    staircase, the gap is a ratio to noise: the text says so instead of printing it.
    """
    ev = rep.rank_evidence
    state = "observable" if rep.observable else "not observable"
    if math.isinf(ev.gap):
        return state
    weak = " (weak)" if ev.weak else ""
    if ev.largest_dropped <= ROUNDING_LEVEL * ev.scale:
        return (f"{state}; dropped singular values {fmt_small(ev.largest_dropped / ev.scale)} of the "
                f"scale, smallest kept {ev.smallest_kept / ev.scale:.2g}{weak}")
    return f"{state}; singular-value gap {ev.gap:.2g}{weak}"


def _fmt_complex(z: complex, scale: float = 0.0) -> str:
    """``z`` with 6 significant digits; a part of magnitude at most ``ROUNDING_LEVEL * scale``
    is written ``~0`` (an exact zero stays ``0``)."""
    z = complex(z)

    def part(x: float) -> str:
        if x != 0.0 and abs(x) <= ROUNDING_LEVEL * scale:
            return "~0"
        return f"{x:.6g}"

    tiny_imag = z.imag == 0.0 or abs(z.imag) <= ROUNDING_LEVEL * scale
    if tiny_imag:
        return part(z.real)
    return f"{part(z.real)}{'+' if z.imag > 0 else '-'}{abs(z.imag):.6g}j"


# --------------------------------------------------------------------------- synthesize
def _cmd_synthesize(args: argparse.Namespace, console: _Console) -> int:
    from .export import ExportError, export_gain
    from .observer import OBJECTIVE_KEYWORDS, synthesize_observer

    if args.json and args.export is not None and not args.output:
        console.error("--json and --export both write to standard output; give -o FILE for the export")
        return EXIT_USAGE
    problem = _with_data_rtol(load_problem(args.file), args.data_rtol)
    if problem.flight is not None:
        raise ProblemFileError("synthesize designs a gain for a time-invariant [model] or [system]; "
                               "a [flight] problem has none", file=str(problem.path), key="flight")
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
        code = EXIT_REFUTED if verdict == "infeasible" and evidence else EXIT_INCONCLUSIVE
    elif args.export is not None:
        try:
            text = export_gain(design, fmt=args.export, path=args.output, problem=problem.name)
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
        _emit_json(console, record)
    return code


def _design_summary(problem: Problem, objective: str, design: Any, evidence: bool) -> str:
    what = {"designed": "gain and certificate", "infeasible": "infeasibility witness"}.get(
        str(design.verdict), "nothing to verify")
    lines = [f"problem:    {problem.name}", f"objective:  {objective}",
             f"verdict:    {design.verdict}", f"verified:   {evidence} ({what})"]
    if len(getattr(design, "systems", ())) > 1:
        lines.append(f"vertices:   {len(design.systems)} (one gain, one common P)")
    if design.bound is not None:
        lines.append(f"bound:      {design.bound:.6g}")
    dist = getattr(design, "distance", None)
    if dist is not None:
        lines.append("robustness radius of this gain, and the distance to non-detectability: "
                     + distance_text(dist, design.data_rtol))
    eigs = design.closed_loop_eigenvalues
    if eigs is not None:
        rows = np.atleast_2d(np.asarray(eigs))
        for i, row in enumerate(rows):
            label = "closed-loop eigenvalues" + (f" (vertex {i})" if len(rows) > 1 else "")
            lines.append(f"{label}: " + ", ".join(_fmt_complex(z) for z in row))
    if design.reason:
        lines.append(f"reason:     {design.reason}")
    return "\n".join(lines)


def _region(parts: Any) -> Any:
    """``[synthesize.region]`` entries -> one :class:`obscert.lmi.regions.Region`."""
    from .lmi import regions

    made = [getattr(regions, kind)(*(value if isinstance(value, tuple) else (value,)))
            for kind, value in parts.items()]
    return made[0] if len(made) == 1 else regions.intersection(*made)


# --------------------------------------------------------------------------- check
def _cmd_check(args: argparse.Namespace, console: _Console) -> int:
    files = discover(args.paths)
    if not files:
        console.error(f"no problem files (*.toml) found in {', '.join(args.paths)}")
        if args.json:
            _emit_json(console, {"command": "check", "exit_code": EXIT_INVALID,
                                 "counts": {k: 0 for k in _CHECK_EXIT}, "files": [],
                                 "error": {"type": "ProblemFileError",
                                           "message": f"no problem files (*.toml) found in "
                                                      f"{', '.join(args.paths)}"}})
        return EXIT_INVALID
    progress = _Progress(len(files), console)
    counts = dict.fromkeys(_CHECK_EXIT, 0)
    records = []
    for i, path in enumerate(files):
        progress.show(i, path.name)
        line, record = _check_one(path, console, args.data_rtol)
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
        _emit_json(console, {"command": "check", "exit_code": code, "counts": counts, "files": records})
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


def _check_one(path: Path, console: _Console,
               data_rtol: float | None = None) -> tuple[str, dict[str, Any]]:
    """The text line and the JSON record of one problem file under ``obscert check``."""
    record: dict[str, Any] = {"file": str(path), "problem": None, "status": "", "exit_code": 0,
                              "verdict": None, "passed": [], "failed": [], "error": None}

    def done(status: str, line: str) -> tuple[str, dict[str, Any]]:
        record.update(status=status, exit_code=_CHECK_EXIT[status])
        return line, record

    try:
        problem = _with_data_rtol(load_problem(path), data_rtol)
        record["problem"] = problem.name
        outcome = _evaluate(problem)
    except (ProblemFileError, ModelError) as exc:
        record["error"] = _error_detail(exc)
        named = isinstance(exc, ProblemFileError) and exc.file is not None
        return done("invalid", f"INVALID {exc}" if named else f"INVALID {path}: {exc}")
    except Exception as exc:  # noqa: BLE001 - per-file boundary: collected, reported, turned into exit 5
        if console.verbose:
            traceback.print_exception(exc, file=sys.stderr)
        record["error"] = _error_detail(exc)
        return done("error", f"ERROR   {path}: internal error {type(exc).__name__}: {exc}")
    verdict = str(outcome.verdict)
    record["verdict"] = verdict
    record["distance"] = _distance_record(outcome.certificate)
    bad = [r for r in outcome.results if not r.ok]
    record["passed"] = [_expectation_record(r) for r in outcome.results if r.ok]
    record["failed"] = [_expectation_record(r) for r in bad]
    if bad:
        return done("fail", f"FAIL    {problem.name} [{verdict}] {path}: "
                    + "; ".join(r.message for r in bad))
    checked = ", ".join(r.key for r in outcome.results) or "no expectations"
    return done("pass", f"PASS    {problem.name} [{verdict}] ({checked})")


# --------------------------------------------------------------------------- report, bench
def _cmd_report(args: argparse.Namespace, console: _Console) -> int:
    from .report import write_reports

    files = discover(args.paths)
    if not files:
        console.error(f"no problem files (*.toml) found in {', '.join(args.paths)}")
        return EXIT_INVALID
    problems = [load_problem(f) for f in files]
    progress = _Progress(len(problems), console)
    written = write_reports(problems, Path(args.output), progress=_callback(progress))
    progress.clear()
    figures = [p for p in written or () if Path(p).suffix == ".png"]
    for item in written or ():
        if item not in figures:
            console.info(f"wrote {item}")
    if figures:
        console.info(f"wrote {len(figures)} figure(s) in {Path(figures[0]).parent}")
    return EXIT_OK


def _cmd_bench(args: argparse.Namespace, console: _Console) -> int:
    if args.suite == "reliability":
        return _cmd_reliability(args, console)
    from .bench import run_benchmarks

    kwargs: dict[str, Any] = {"quick": args.quick}
    if args.output is not None:
        kwargs["out_dir"] = Path(args.output)
    progress = None if console.quiet else (lambda msg: print(msg, file=sys.stderr))
    result = run_benchmarks(progress=progress, **kwargs)
    for attr in ("markdown_path", "json_path"):
        path = getattr(result, attr, None)
        if path is not None:
            console.info(f"wrote {path}")
    met = getattr(result, "all_targets_met", None)
    if met is not None:
        console.info("performance targets: " + ("all met" if met else "NOT all met (see the report)"))
    return EXIT_OK


def _cmd_reliability(args: argparse.Namespace, console: _Console) -> int:
    from .bench.reliability import DEFAULT_COUNT, run_reliability

    progress = None if console.quiet else (lambda msg: print(msg, file=sys.stderr))
    result = run_reliability(count=DEFAULT_COUNT if args.count is None else args.count,
                             seed=args.seed, workers=args.workers,
                             out_dir=Path(args.output or "reports"), progress=progress)
    for path in result.get("paths", ()):
        console.info(f"wrote {path}")
    targets = result["summary"]["targets"]
    console.info(f"seed {result['config']['seed']}; targets: " + ("all met" if all(targets.values())
                 else "NOT met: " + "; ".join(k for k, v in targets.items() if not v)))
    return EXIT_OK if all(targets.values()) else EXIT_REFUTED


def _callback(progress: _Progress) -> Callable[[int, int, str], None]:
    def step(done: int, total: int, label: str) -> None:
        progress.total = max(total, 1)
        progress.show(done, label)
    return step
