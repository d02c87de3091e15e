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
