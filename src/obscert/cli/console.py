"""Exit codes, the console (standard output and error) and the progress bar of the CLI.

Output streams are looked up at call time, so tests capture them with ``capsys``; every
``--json`` document goes through :func:`emit_json` (strict JSON, no NaN literals).
"""

from __future__ import annotations

import json
import sys
import traceback
from collections.abc import Callable
from typing import Any, TextIO

from ..arrays import json_safe
from ..errors import ProblemFileError

EXIT_OK, EXIT_REFUTED, EXIT_USAGE, EXIT_INCONCLUSIVE, EXIT_INVALID, EXIT_INTERNAL = range(6)
EXIT_CODES = {"ok": EXIT_OK, "refuted": EXIT_REFUTED, "usage": EXIT_USAGE,
              "inconclusive": EXIT_INCONCLUSIVE, "invalid": EXIT_INVALID, "internal": EXIT_INTERNAL}
#: A run cut short by a signal exits as a shell reports it: 128 + SIGINT (Ctrl-C), 128 + SIGTERM.
SIGNAL_EXITS = {"interrupted": 130, "terminated": 143}
EXIT_INTERRUPTED, EXIT_TERMINATED = SIGNAL_EXITS["interrupted"], SIGNAL_EXITS["terminated"]
#: Exit code of each verdict of a certify run (``obscert certify``, ``obscert check``).
VERDICT_EXIT = {"detectable": EXIT_OK, "not_detectable": EXIT_REFUTED,
                "inconclusive": EXIT_INCONCLUSIVE,
                "observable": EXIT_OK, "not_observable": EXIT_REFUTED}  # [flight] problems



class Console:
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


class Progress:
    """The progress bar (:func:`obscert.sweep.progress.progress_bar`, tqdm) on stderr,
    drawn only on a terminal and for several items."""

    def __init__(self, total: int, console: Console, stream: TextIO | None = None) -> None:
        from ..sweep.progress import progress_bar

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


def emit_json(console: Console, payload: dict[str, Any]) -> None:
    """One strict JSON document on standard output (no NaN/Infinity literals)."""
    console.out(json.dumps(json_safe(payload), indent=1, allow_nan=False))


def error_detail(exc: BaseException) -> dict[str, Any]:
    """What went wrong, for a JSON record: class, message and, for a problem file, key and line."""
    out: dict[str, Any] = {"type": type(exc).__name__, "message": str(exc)}
    if isinstance(exc, ProblemFileError):
        out.update(key=exc.key, line=exc.line)
    return out


def failure_record(command: str, file: Any, code: int, exc: BaseException) -> dict[str, Any]:
    """The JSON document of a run that ended in invalid input (4) or an internal error (5)."""
    return {"command": command, "verdict": None, "exit_code": code, "problem": None,
            "file": None if file is None else str(file), "error": error_detail(exc)}



def progress_callback(progress: Progress) -> Callable[[int, int, str], None]:
    """A ``(done, total, label)`` callback that advances ``progress``."""
    def step(done: int, total: int, label: str) -> None:
        progress.total = max(total, 1)
        progress.show(done, label)
    return step


PROGRESS_MIN_STATES = 200
"""States from which ``obscert certify`` and ``obscert cross-check`` show their phases on
standard error."""


def phase_printer(console: Console, command: str, n: int) -> Any:
    """A context in which each announced phase (:func:`obscert.entry.announce_phase`) is
    printed on standard error with the seconds since it began: from
    :data:`PROGRESS_MIN_STATES` states on and unless ``--quiet`` (else a null context).
    The elapsed time is reported, never used."""
    import contextlib
    import time

    from ..entry import phase_listener

    if console.quiet or n < PROGRESS_MIN_STATES:
        return contextlib.nullcontext()
    start = time.perf_counter()

    def phase(name: str) -> None:
        print(f"obscert: {command}: {name} ({n} states, {time.perf_counter() - start:.0f} s so "
              "far)", file=sys.stderr, flush=True)

    return phase_listener(phase)

