"""The argument parser of the ``obscert`` command and its ``--data-rtol`` option."""

from __future__ import annotations

import argparse
import math

from ..problems import OBJECTIVES
from ..problems.imported_builder import IMPORT_WARNING
from .certify_cmds import certify_command, synthesize_command
from .check_cmd import check_command
from .crosscheck_cmd import SDP_CHOICES, cross_check_command
from .init_cmd import add_init_arguments, init_command
from .parametric_cmd import parametric_command
from .report_cmds import bench_command, report_command


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    from .. import __version__

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-v", "--verbose", action="store_true", default=argparse.SUPPRESS,
                        help="show the traceback of internal errors")
    common.add_argument("--quiet", action="store_true", default=argparse.SUPPRESS,
                        help="no progress bar and no informational output")
    parser = argparse.ArgumentParser(
        prog="obscert", parents=[common],
        description="Certified observability and detectability of linear error models.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="exit codes: 0 certified/all expectations hold, 1 refuted/expectation failed, "
               "2 usage error, 3 inconclusive, 4 invalid input, 5 internal error\n"
               + _examples("obscert --quiet check problems/", "obscert --verbose certify model.toml",
                           "obscert COMMAND --help"))
    parser.add_argument("--version", action="version", version=f"obscert {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("certify", parents=[common], help="certify detectability of one problem",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Certify detectability of one problem file.\n"
                                   f"Note: {IMPORT_WARNING}.",
                       epilog=_examples(
                           "obscert certify problems/examples/explicit-continuous.toml",
                           "obscert certify model.toml --json > cert.json",
                           "obscert certify model.toml --exact --data-rtol 1e-6",
                           "obscert certify their_model.toml --no-import"))
    p.add_argument("file", metavar="PROBLEM.toml")
    _no_import_option(p)
    p.add_argument("--json", action="store_true",
                   help="print one JSON document (verdict, exit_code, problem, file, certificate)")
    p.add_argument("--exact", action="store_true", help="verify in exact rational arithmetic")
    _data_rtol_option(p)
    p.set_defaults(func=certify_command)

    p = sub.add_parser("synthesize", parents=[common], help="design a verified observer gain",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog=_examples(
                           "obscert synthesize problems/examples/explicit-continuous.toml",
                           "obscert synthesize model.toml --objective h2 --json > design.json",
                           "obscert synthesize model.toml --export c -o observer_gain.h",
                           "obscert synthesize model.toml --export c --dt 0.01 --form filter "
                           "--dtype float32 -o filter.h",
                           "obscert synthesize model.toml --export json --dt 0.1 --form predictor",
                           "obscert synthesize model.toml --data-rtol 1e-6"))
    p.add_argument("file", metavar="PROBLEM.toml")
    p.add_argument("--objective", choices=OBJECTIVES, default=None,
                   help="override [synthesize] objective")
    p.add_argument("--export", choices=("c", "json"), default=None,
                   help="export the gain, or with --dt / --form the complete discrete-time filter")
    p.add_argument("-o", "--output", metavar="FILE", default=None,
                   help="write the export here (default: standard output)")
    p.add_argument("--dt", type=_sample_time, default=None,
                   help="sample time of the exported filter (continuous-time models)")
    p.add_argument("--form", choices=("filter", "predictor"), default=None,
                   help="exported filter form: predict-then-update or one-step predictor")
    p.add_argument("--dtype", choices=("float32", "float64"), default=None,
                   help="number format of the export (default float32)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON document (verdict, exit_code, problem, file, design)")
    _data_rtol_option(p)
    p.set_defaults(func=synthesize_command)

    p = sub.add_parser("check", parents=[common], help="run every [expect] table (regression gate)",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Run every [expect] table of the problem files (a regression "
                                   f"gate).\nNote: {IMPORT_WARNING}.",
                       epilog=_examples("obscert check", "obscert check problems/paper --json",
                                        "obscert check their_problems/ --no-import",
                                        "obscert check problems --data-rtol 1e-6"))
    _no_import_option(p)
    p.add_argument("paths", nargs="*", metavar="PATH", default=["problems"],
                   help="problem files or folders (searched for *.toml); default: ./problems")
    p.add_argument("--json", action="store_true",
                   help="print one JSON document with one record per file")
    _data_rtol_option(p)
    p.set_defaults(func=check_command)

    p = sub.add_parser("cross-check", parents=[common],
                       help="run the independent detectability tests side by side",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Run the independent detectability tests of one problem side "
                                   "by side and report whether they agree.\n"
                                   f"Note: {IMPORT_WARNING}.",
                       epilog=_examples(
                           "obscert cross-check problems/paper/c1-single-channel.toml",
                           "obscert cross-check model.toml --json > check.json",
                           "obscert cross-check big_model.toml --sdp always",
                           "obscert cross-check model.toml --sdp never --data-rtol 1e-6",
                           "obscert cross-check their_model.toml --no-import"))
    p.add_argument("file", metavar="PROBLEM.toml")
    _no_import_option(p)
    p.add_argument("--json", action="store_true",
                   help="print one JSON document (verdict, consistent, exit_code, problem, file, "
                        "skipped, cross_check)")
    p.add_argument("--sdp", choices=SDP_CHOICES, default="auto",
                   help="when the LMI item (an SDP) runs: auto (default) unless its size-based "
                        "cost estimate is over 10x that of the other tests (about n >= 50), "
                        "always, or never")
    _data_rtol_option(p)
    p.set_defaults(func=cross_check_command)

    p = sub.add_parser("parametric", parents=[common],
                       help="generic rank and exact rank-drop locus over symbolic parameters",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog=_examples("obscert parametric problems/parametric/single-channel.toml",
                                        "obscert parametric problems/parametric/sins16-markov-rates.toml"
                                        " --json"))
    p.add_argument("file", metavar="PROBLEM.toml")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(func=parametric_command)

    p = sub.add_parser("report", parents=[common], help="write Markdown/JSON reports",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog=_examples("obscert report problems/paper -o reports/",
                                        "obscert report problems/flights --output out/"))
    p.add_argument("paths", nargs="*", metavar="PATH", default=["problems"],
                   help="problem files or folders; default: ./problems")
    p.add_argument("-o", "--output", metavar="DIR", required=True, help="output directory")
    p.set_defaults(func=report_command)

    p = sub.add_parser("bench", parents=[common], help="run the benchmarks",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog=_examples("obscert bench", "obscert bench --quick -o /tmp/bench",
                                        "obscert bench reliability --count 1000 --seed 7 --workers 2",
                                        "obscert bench sweep --points 400 --rounds 2 --no-dask",
                                        "obscert bench sweep --quick --output /tmp/sweep-bench",
                                        "obscert bench --systems 'cdplayer,fewmodes-*' -o /tmp/bench",
                                        "obscert bench scale --case scale-n1000-p100-m4-ct"))
    p.add_argument("suite", nargs="?", choices=("timings", "reliability", "sweep", "scale"),
                   default="timings",
                   help="timings (default), the reliability run on planted systems, the sweep "
                        "benchmark (rates, overhead and scaling of obscert.sweep), or the scale "
                        "benchmark (1,000 and 2,000 states, reports/scale.md)")
    p.add_argument("--case", action="append", default=None, metavar="KEY",
                   help="scale: run this case only (repeatable; its row replaces the same key "
                        "in an existing scale.json)")
    p.add_argument("--quick", action="store_true",
                   help="small sizes only (sweep: 200 points in 2 rounds)")
    p.add_argument("--points", type=int, default=None,
                   help="sweep: grid points (default 2000)")
    p.add_argument("--rounds", type=int, default=None, help="sweep: paired rounds (default 4)")
    p.add_argument("--no-dask", action="store_true", help="sweep: skip the Dask LocalCluster runs")
    p.add_argument("--count", type=int, default=None,
                   help="reliability: number of planted systems (default 10000)")
    p.add_argument("--seed", type=int, default=None,
                   help="reliability: seed (default: a new one, printed and recorded)")
    p.add_argument("--workers", type=int, default=1, help="reliability: worker processes")
    p.add_argument("--systems", metavar="KEYS", default=None,
                   help="timings: only the systems with these keys (comma-separated, * "
                        "matches any text, e.g. cdplayer,fewmodes-*), without the contention "
                        "and bracket runs; needs -o (a partial report)")
    p.add_argument("-o", "--output", metavar="DIR", default=None,
                   help="output directory (default: the benchmark's own, reports/)")
    p.set_defaults(func=bench_command)

    p = sub.add_parser("init", parents=[common], help="write a problem file from a model")
    add_init_arguments(p)
    p.set_defaults(func=init_command)

    from ..sweep import command as sweep_command

    p = sub.add_parser("sweep", parents=[common], help="certify every point of an envelope sweep")
    sweep_command.add_arguments(p)
    p.set_defaults(func=sweep_command.sweep_command)
    p = sub.add_parser("sweep-report", parents=[common], help="maps and summary of a finished sweep")
    sweep_command.add_report_arguments(p)
    p.set_defaults(func=sweep_command.sweep_report_command)
    return parser


def _sample_time(text: str) -> float:
    """``--dt``: a finite positive number (a usage error otherwise)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, found {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite positive number, found {text!r}")
    return value


def _examples(*lines: str) -> str:
    """An ``examples:`` epilog (one command a line)."""
    return "examples:\n" + "\n".join(f"  {line}" for line in lines)


def _no_import_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--no-import", action="store_true",
                   help="refuse problem files whose builder is \"package.module:function\" "
                        "(loading one imports and runs that code): for files from someone else")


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

