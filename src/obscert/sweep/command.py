"""The ``obscert sweep`` and ``obscert sweep-report`` subcommands (cli.py only wires them).

``obscert sweep FILE.toml -o DIR [--workers N | --scheduler ADDRESS | --dask-local N]
[--csv] [--fresh]`` runs the sweep file (local process pool by default), saving chunks in
``DIR`` and merging them into ``DIR/results.parquet``; rerunning the same command after
an interruption computes only the missing points.

Exit codes (docs/reference/cli.md), combined over the points with the precedence 1 > 3 > 4 > 5 > 0:
0 every point certified detectable; 1 some point certified not detectable; 3 some point
inconclusive; 4 invalid input (a bad sweep file, results of another sweep in ``DIR``, or a
point whose builder rejected its values); 5 a point raised another exception; 2 usage
(including a missing optional dependency); 130 interrupted (Ctrl-C) and 143 terminated
(SIGTERM): the finished chunks are kept (rerun to continue), the worker processes are
stopped, and one line says how many points are saved.  Worker processes never outlive
the driver: a killed driver's workers end too (:mod:`obscert.sweep.executors`).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

__all__ = ["sweep_command", "sweep_report_command", "sweep_exit_code", "add_arguments",
           "add_report_arguments"]

EXIT_OK, EXIT_REFUTED, EXIT_USAGE, EXIT_INCONCLUSIVE, EXIT_INVALID, EXIT_INTERNAL = range(6)
EXIT_INTERRUPTED, EXIT_TERMINATED = 130, 143


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``obscert sweep``."""
    from ..problems.imported_builder import IMPORT_WARNING

    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.description = ("Certify every point of an envelope sweep (a [sweep] file).\n"
                     f"Note: {IMPORT_WARNING.split(': use')[0]}.")
    p.epilog = ("examples:\n  obscert sweep problems/sweeps/sins16-attitude-envelope.toml -o out/\n"
                "  obscert sweep FILE.toml -o out/ --workers 2 --csv\n"
                "  obscert sweep FILE.toml -o out/ --dask-local 2\n"
                "  obscert sweep FILE.toml -o out/ --scheduler tcp://host:8786\n"
                "  obscert sweep FILE.toml -o out/ --fresh\n"
                "  obscert sweep FILE.toml -o out/ --serial")
    p.add_argument("file", metavar="SWEEP.toml")
    p.add_argument("-o", "--output", metavar="DIR", required=True,
                   help="output directory (chunks, results.parquet)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N", default=None,
                       help="local worker processes (default: the usable CPUs)")
    where.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="run on the Dask cluster of this scheduler (e.g. tcp://host:8786)")
    where.add_argument("--dask-local", type=int, metavar="N", default=None,
                       help="run on a local Dask cluster of N worker processes")
    where.add_argument("--serial", action="store_true", help="run in this process")
    p.add_argument("--csv", action="store_true", help="also write results.csv")
    p.add_argument("--fresh", action="store_true",
                   help="discard saved chunks and results in DIR and start again")


def add_report_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``obscert sweep-report``."""
    p.add_argument("directory", metavar="DIR", help="output directory of `obscert sweep`")
    p.add_argument("-x", metavar="PARAM", default=None, help="grid parameter across (columns)")
    p.add_argument("-y", metavar="PARAM", default=None, help="grid parameter down (rows)")
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.description = "Maps (verdict, decay rate, distance) and a Markdown summary of a finished sweep."
    p.epilog = ("examples:\n  obscert sweep-report out/\n"
                "  obscert sweep-report out/ -x angles -y alpha_gyro\n"
                "  obscert sweep-report out/ --fix tau_accel=300      (a grid value, or the nearest)\n"
                "  obscert sweep-report out/ --fix tau_accel=2        (an index, if 2 is no grid value)\n"
                "  obscert sweep-report out/ -o report/")
    p.add_argument("--fix", metavar="PARAM=VALUE", action="append", default=[],
                   help="hold another grid parameter at one value instead of taking the worst "
                        "case over it: a grid value (exact, else the nearest; the choice is "
                        "printed) or a 0-based index; repeatable")
    p.add_argument("-o", "--output", metavar="DIR", default=None,
                   help="where to write the report (default: DIR/report)")


def sweep_exit_code(table: Any) -> int:
    """The exit code of a finished sweep's table (precedence in the module docstring)."""
    verdicts = table.column("verdict").to_pylist()
    errors = [e for e in table.column("error").to_pylist() if e is not None]
    if "not_detectable" in verdicts:
        return EXIT_REFUTED
    if "inconclusive" in verdicts:
        return EXIT_INCONCLUSIVE
    if any(e.startswith(("ModelError:", "ValueError:", "TypeError:")) for e in errors):
        return EXIT_INVALID
    return EXIT_INTERNAL if errors else EXIT_OK


def _missing(console: Any, what: str) -> int:
    console.error(f"{what} needs the optional dependencies of obscert[sweep] "
                  "(python -m pip install \"obscert[sweep]\")")
    return EXIT_USAGE


def sweep_command(args: argparse.Namespace, console: Any) -> int:
    """Run ``obscert sweep`` (see the module docstring)."""
    from .driver import run_spec
    from .sweep_file import load_sweep

    spec = load_sweep(args.file)
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return _missing(console, "obscert sweep")
    for name in ("workers", "dask_local"):
        value = getattr(args, name)
        if value is not None and value < 1:
            console.error(f"--{name.replace('_', '-')} must be at least 1, found {value}")
            return EXIT_USAGE
    client = cluster = None
    executor: Any = "serial" if args.serial else "process"
    if args.scheduler is not None or args.dask_local is not None:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            return _missing(console, "--scheduler / --dask-local")
        if args.scheduler is not None:
            client = Client(args.scheduler, timeout="20s")
        else:
            cluster = LocalCluster(n_workers=args.dask_local, threads_per_worker=1,
                                   processes=True, dashboard_address=":0")
            client = Client(cluster)
        executor = client
    out = Path(args.output)
    console.info(f"sweep {spec.name}: {len(spec.points)} points of {spec.builder_name} "
                 f"({', '.join(spec.parameters)}) -> {out}")
    try:
        result = run_spec(spec, executor=executor, workers=args.workers, out=out,
                          resume=not args.fresh, csv=args.csv, progress=not console.quiet,
                          log=console.info)
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM as obscert.entry.Terminated
        from ..entry import Terminated
        from .store import ChunkStore

        saved = len(ChunkStore(out, spec).done_points())
        what = "terminated (SIGTERM)" if isinstance(exc, Terminated) else "interrupted"
        console.error(f"{what}: {saved} of {len(spec.points)} points are saved in {out}; "
                      "run the same command again to compute the rest")
        return EXIT_TERMINATED if isinstance(exc, Terminated) else EXIT_INTERRUPTED
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    counts = result.counts()
    console.out(f"sweep {spec.name}: {len(result)} points ({result.computed} computed, "
                f"{result.reused} reused) in {result.seconds:.1f} s: "
                f"{counts['detectable']} detectable, {counts['not_detectable']} not detectable, "
                f"{counts['inconclusive']} inconclusive, {counts['error']} error(s)")
    console.info(f"wrote {out / 'results.parquet'}" + (f" and {out / 'results.csv'}" if args.csv else ""))
    return sweep_exit_code(result.table)


def sweep_report_command(args: argparse.Namespace, console: Any) -> int:
    """Run ``obscert sweep-report``: maps and a Markdown summary of a finished sweep.

    A bad ``-x``, ``-y`` or ``--fix`` (not a grid parameter, no such value or index) is a
    usage error (exit 2); a directory without a finished sweep is invalid input (4).
    """
    from ..errors import ModelError
    from .report import resolve_fix, write_sweep_report
    from .store import read_manifest

    directory = Path(args.directory)
    manifest = read_manifest(directory) if args.fix else None
    fix: dict[str, int] = {}
    for item in args.fix:
        name, sep, text = item.partition("=")
        if not sep or not name.strip() or not text.strip():
            console.error(f"--fix wants PARAM=VALUE (a grid value, or the 0-based index of one), "
                          f"found {item!r}")
            return EXIT_USAGE
        try:
            fix[name.strip()], note = resolve_fix(manifest or {}, name.strip(), text)
        except ModelError as exc:
            console.error(str(exc))
            return EXIT_USAGE
        console.info(f"--fix {note}")
    try:
        written = write_sweep_report(directory, x=args.x, y=args.y, fix=fix,
                                     out_dir=None if args.output is None else Path(args.output))
    except ModelError as exc:  # -x / -y / --fix that do not fit this sweep's grid
        console.error(str(exc))
        return EXIT_USAGE
    for path in written:
        console.info(f"wrote {path}")
    return EXIT_OK
