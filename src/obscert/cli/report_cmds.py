"""``obscert report`` and ``obscert bench``: the commands that write report files.

``report`` writes the Markdown/JSON reports and figures of problem files
(:func:`obscert.report.write_reports`); ``bench`` runs the timing benchmarks, the
reliability run on planted systems or the sweep benchmark (:mod:`obscert.bench`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ..problems import discover, load_problem
from .console import EXIT_INVALID, EXIT_OK, EXIT_REFUTED, EXIT_USAGE, Console, Progress, progress_callback


def report_command(args: argparse.Namespace, console: Console) -> int:
    """``obscert report``: write the Markdown and JSON reports of the problem files found."""
    from ..report import write_reports

    files = discover(args.paths)
    if not files:
        console.error(f"no problem files (*.toml) found in {', '.join(args.paths)}")
        return EXIT_INVALID
    problems = [load_problem(f) for f in files]
    progress = Progress(len(problems), console)
    written = write_reports(problems, Path(args.output), progress=progress_callback(progress))
    progress.clear()
    figures = [p for p in written or () if Path(p).suffix == ".png"]
    for item in written or ():
        if item not in figures:
            console.info(f"wrote {item}")
    if figures:
        console.info(f"wrote {len(figures)} figure(s) in {Path(figures[0]).parent}")
    return EXIT_OK


def bench_command(args: argparse.Namespace, console: Console) -> int:
    """``obscert bench``: run one benchmark suite and write its reports."""
    if args.suite == "reliability":
        return _cmd_reliability(args, console)
    if args.suite == "sweep":
        return _cmd_sweep_bench(args, console)
    if args.suite == "scale":
        return _cmd_scale_bench(args, console)
    from ..bench import run_benchmarks

    kwargs: dict[str, Any] = {"quick": args.quick}
    if args.output is not None:
        kwargs["out_dir"] = Path(args.output)
    if args.systems is not None:
        if args.output is None:
            console.error("--systems writes a partial report: give its directory with -o")
            return EXIT_USAGE
        kwargs["only"] = [k.strip() for k in args.systems.split(",") if k.strip()]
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


def _cmd_scale_bench(args: argparse.Namespace, console: Console) -> int:
    from ..bench.scale import run_scale, select_cases

    try:
        cases = select_cases(args.case)
    except ValueError as exc:
        console.error(str(exc))
        return EXIT_USAGE
    progress = (lambda msg: None) if console.quiet else (lambda msg: print(msg, file=sys.stderr,
                                                                            flush=True))
    for path in run_scale(cases, Path(args.output or "reports"), progress=progress):
        console.info(f"wrote {path}")
    return EXIT_OK


def _cmd_sweep_bench(args: argparse.Namespace, console: Console) -> int:
    from ..bench.sweep import run_sweep_benchmarks, write_sweep_benchmarks

    points = args.points if args.points is not None else (200 if args.quick else 2000)
    rounds = args.rounds if args.rounds is not None else (2 if args.quick else 4)
    progress = None if console.quiet else (lambda msg: print(msg, file=sys.stderr))
    result = run_sweep_benchmarks(points, rounds, dask=not args.no_dask, progress=progress)
    for path in write_sweep_benchmarks(result, Path(args.output or "reports")):
        console.info(f"wrote {path}")
    console.info("sweep targets: " + ("all met" if result.all_targets_met
                                      else "NOT all met (see the report)"))
    return EXIT_OK


def _cmd_reliability(args: argparse.Namespace, console: Console) -> int:
    from ..bench.reliability import DEFAULT_COUNT, run_reliability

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

