"""The console's progress bar: drawn only on a terminal and for several files."""

from __future__ import annotations

import io
import sys
from pathlib import Path

from obscert.cli import run

DATA = Path(__file__).resolve().parents[1] / "data" / "problems"
VALID = DATA / "valid"


class _FakeTTY(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_only_on_a_terminal_for_several_files(capsys, monkeypatch) -> None:
    tty = _FakeTTY()
    monkeypatch.setattr(sys, "stderr", tty)
    assert run(["check", str(VALID)]) == 0
    assert "\r[" in tty.getvalue() and "/4 " in tty.getvalue()
    tty = _FakeTTY()
    monkeypatch.setattr(sys, "stderr", tty)
    assert run(["check", str(VALID / "no-expect.toml")]) == 0  # one file: no bar
    assert tty.getvalue() == ""
    tty = _FakeTTY()
    monkeypatch.setattr(sys, "stderr", tty)
    assert run(["--quiet", "check", str(VALID)]) == 0
    assert tty.getvalue() == ""
    capsys.readouterr()
    assert run(["check", str(VALID)]) == 0  # captured stderr is not a terminal
    assert "\r[" not in capsys.readouterr().err


def test_phase_printer_prints_phases_of_large_models_only(capsys) -> None:
    from obscert.cli.console import PROGRESS_MIN_STATES, Console, phase_printer
    from obscert.entry import announce_phase

    loud, quiet = Console(quiet=False, verbose=False), Console(quiet=True, verbose=False)
    with phase_printer(loud, "certify", PROGRESS_MIN_STATES):
        announce_phase("witness search")
    err = capsys.readouterr().err
    assert err.startswith(f"obscert: certify: witness search ({PROGRESS_MIN_STATES} states, ")
    assert "s so far)" in err
    for console, n in ((loud, PROGRESS_MIN_STATES - 1), (quiet, PROGRESS_MIN_STATES)):
        with phase_printer(console, "certify", n):
            announce_phase("witness search")
        assert capsys.readouterr().err == ""
