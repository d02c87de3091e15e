"""The ``obscert`` command: ``run(argv) -> int``, wrapped by :func:`main`.

Subcommands (docs/reference/cli.md)::

    obscert certify PROBLEM.toml [--json] [--exact] [--data-rtol X]
    obscert synthesize PROBLEM.toml [--objective decay|region|h2|hinf] [--export c|json] [-o FILE]
                                    [--data-rtol X]
    obscert check [PATH ...] [--data-rtol X]   (default: problems/)
    obscert report [PATH ...] -o DIR
    obscert cross-check PROBLEM.toml [--json] [--sdp auto|always|never] [--data-rtol X]
    obscert parametric PROBLEM.toml [--json]
    obscert init PROBLEM.toml --model BUILDER [--param NAME=VALUE ...] [--name NAME] [--force]
    obscert bench [--quick] [-o DIR]
    obscert bench reliability [--count N] [--seed S] [--workers W] [-o DIR]
    obscert bench sweep [--points N] [--rounds R] [--no-dask] [-o DIR]
    obscert bench scale [--case KEY ...] [-o DIR]
    obscert sweep SWEEP.toml -o DIR [--workers N | --scheduler ADDRESS | --dask-local N] [--csv]
    obscert sweep-report DIR [-x PARAM] [-y PARAM] [--fix PARAM=K] [-o DIR]

``sweep`` and ``sweep-report`` live in :mod:`obscert.sweep.command` (their exit codes are
documented there); this package only wires their arguments.

Global options (before or after the subcommand): ``--version``, ``-v/--verbose``
(traceback of internal errors), ``--quiet`` (no progress bar, no informational lines).

A ``[flight]`` problem (:mod:`obscert.problems.flight_table`) is certified by its rank over the
interval: verdict ``observable`` (exit 0), ``not_observable`` (1) or ``inconclusive`` (3).

``--data-rtol X`` overrides the file's ``[tolerances] data_rtol``: the relative precision
of the data, at which verdicts are decided (every system within it) and exported gains
must keep their proven robustness radius.  ``certify`` shows the proven bracket of the
relative distance to non-detectability in one line (``distance`` in ``--json``).

Exit codes: 0 certified / every expectation holds; 1 refuted (not detectable) / an
expectation fails; 2 usage error (also a bad ``OBSCERT_BLAS_THREADS``); 3 inconclusive;
4 invalid input (a malformed problem file, a bad matrix, a missing file); 5 internal
error (an unexpected exception: its class and message are printed, the traceback only
with ``-v``); 130 interrupted (Ctrl-C) and 143 terminated (SIGTERM), each with one line
on standard error.

Every command runs with one BLAS thread unless ``OBSCERT_BLAS_THREADS`` says otherwise
(:mod:`obscert.entry`).

``check`` processes every file and collects every failure.  Its exit code combines them
with the precedence 1 (an expectation failed) > 4 (a file was invalid) > 5 (a problem
raised an internal error) > 0, so a regression gate sees a real regression first.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ..entry import Terminated, blas_threads_setting, entry_point, terminate_as_interrupt
from ..errors import ConfigurationError, ModelError, ProblemFileError
from .console import (
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_INVALID,
    EXIT_TERMINATED,
    EXIT_USAGE,
    Console,
    emit_json,
    failure_record,
)
from .parser import build_parser

__all__ = ["run", "main"]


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
    console = Console(getattr(args, "quiet", False), getattr(args, "verbose", False))
    if args.command is None:
        parser.print_usage(sys.stderr)
        console.error("a command is required "
                      "(certify, synthesize, check, parametric, report, bench, init, sweep, "
                      "sweep-report)")
        return EXIT_USAGE
    try:
        blas_threads_setting()
    except ConfigurationError as exc:
        console.error(str(exc))
        return EXIT_USAGE
    failure: Exception
    try:
        with terminate_as_interrupt():
            return _dispatch(args, console)
    except Terminated:
        print("obscert: terminated (SIGTERM)", file=sys.stderr)
        return EXIT_TERMINATED
    except KeyboardInterrupt:
        print("obscert: interrupted (Ctrl-C)", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (ProblemFileError, ModelError) as exc:
        console.error(str(exc))
        code, failure = EXIT_INVALID, exc
    except Exception as exc:  # noqa: BLE001 - top level: the promised exit 5, traceback with -v
        console.internal(exc)
        code, failure = EXIT_INTERNAL, exc
    if getattr(args, "json", False):  # --json promises one document on standard output
        emit_json(console, failure_record(args.command, getattr(args, "file", None), code, failure))
    return code


@entry_point(models=())
def _dispatch(args: argparse.Namespace, console: Console) -> int:
    """Run the chosen command under the BLAS thread limit of obscert (:mod:`obscert.entry`)."""
    return int(args.func(args, console))


def main() -> None:
    """Console-script entry point: ``sys.exit(run())``."""
    sys.exit(run())
