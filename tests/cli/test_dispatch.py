"""The entry points: the exit-code table, invalid input (4), internal errors (5), ``python -m``."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import obscert
import obscert.certify.pipeline
from obscert.cli import EXIT_CODES

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parents[1] / "data" / "problems"
VALID = DATA / "valid"
INVALID = sorted((DATA / "invalid").glob("*.toml"))
PAPER = ROOT / "problems" / "paper"


def test_exit_code_table_matches_design() -> None:
    assert EXIT_CODES == {"ok": 0, "refuted": 1, "usage": 2, "inconclusive": 3, "invalid": 4,
                          "internal": 5}


# --------------------------------------------------------------------------- invalid input
@pytest.mark.parametrize("path", INVALID, ids=lambda p: p.stem)
def test_invalid_files_exit_4_with_golden_message(cli, path: Path) -> None:
    golden = path.with_suffix(".expected").read_text(encoding="utf-8").strip()
    code, out, err = cli("certify", str(path))
    assert code == 4 and out == ""
    assert err == f"obscert: error: {golden.replace('{file}', str(path))}\n"


def test_missing_file_exit_4(cli, tmp_path: Path) -> None:
    code, _, err = cli("certify", str(tmp_path / "nope.toml"))
    assert code == 4 and "nope.toml" in err and "cannot read problem file" in err
    code, _, err = cli("check", str(tmp_path / "nope"))
    assert code == 4 and "no such file or directory" in err


# --------------------------------------------------------------------------- internal error
def _boom(*args, **kwargs):
    raise RuntimeError("boom")


def test_internal_error_exit_5_traceback_only_with_verbose(cli, monkeypatch) -> None:
    monkeypatch.setattr(obscert.certify, "certify_detectability", _boom)
    path = str(VALID / "hand-written.toml")
    code, out, err = cli("certify", path)
    assert code == 5
    assert "obscert: internal error: RuntimeError: boom" in err
    assert "Traceback" not in err and "-v" in err
    code, out, err = cli("certify", "-v", path)
    assert code == 5 and "Traceback (most recent call last)" in err and "RuntimeError: boom" in err


# --------------------------------------------------------------------------- subprocess
@pytest.mark.slow
def test_python_dash_m_and_entry_point(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "obscert", "check", str(VALID)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1].startswith("check: 4 problem file(s): 4 passed")
    exe = shutil.which("obscert")
    if exe is None:
        pytest.skip("the obscert console script is not on PATH (package not installed)")
    proc = subprocess.run([exe, "certify", str(PAPER / "c2-equal-alphas-paper-sign.toml")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1 and "not_detectable" in proc.stdout
    proc = subprocess.run([exe, "certify"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "usage: obscert" in proc.stderr


# --------------------------------------------------------------------------- --json at the top level
def _json_run(*argv: str) -> tuple[int, dict]:
    """Run the real command in a subprocess: the process exit code and its parsed stdout."""
    proc = subprocess.run([sys.executable, "-m", "obscert", *argv], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)
    return proc.returncode, json.loads(proc.stdout)  # exactly one strict JSON document


@pytest.mark.slow
def test_certify_and_synthesize_json_on_invalid_input_exit_4() -> None:
    bad = DATA / "invalid" / "unknown-key.toml"
    for command in ("certify", "synthesize"):
        exit_code, doc = _json_run(command, str(bad), "--json")
        assert exit_code == doc["exit_code"] == 4
        assert doc["command"] == command and doc["verdict"] is None and doc["file"] == str(bad)
        assert doc["error"]["type"] == "ProblemFileError" and doc["error"]["key"] == "certify.solver"
        assert doc["error"]["line"] == 9


# --------------------------------------------------------------------------- interruptions
def test_ctrl_c_during_certify_exits_130_with_one_line(cli, monkeypatch, tmp_path: Path) -> None:
    from obscert.cli import certify_cmds

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(certify_cmds, "evaluate_problem_file", interrupted)
    path = tmp_path / "p.toml"
    path.write_text('[problem]\nname = "t"\n[model]\nbuilder = "sins16"\n', encoding="utf-8")
    code, out, err = cli("certify", str(path))
    assert code == 130 and out == ""
    assert err.count("\n") == 1 and "interrupted" in err and "Traceback" not in err


def _as_from_a_terminal() -> None:
    """In the child before exec: SIGINT as a terminal gives it.  A job started in the
    background by a non-interactive shell inherits SIGINT ignored, and Python then keeps
    ignoring it, so Ctrl-C would never arrive (a CI runner can start the tests that way)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


SLOW_BUILDER = """
import pathlib, time
def build():
    (pathlib.Path(__file__).parent / "started").touch()
    time.sleep(120)
"""


@pytest.mark.slow
@pytest.mark.parametrize(("sig", "code", "word"), [("SIGINT", 130, "interrupted"),
                                                    ("SIGTERM", 143, "terminated")])
def test_a_signal_to_obscert_certify_exits_with_one_line(tmp_path: Path, sig, code, word) -> None:
    import os
    import signal
    import subprocess
    import sys
    import time

    (tmp_path / "slow_certify.py").write_text(SLOW_BUILDER, encoding="utf-8")
    path = tmp_path / "p.toml"
    path.write_text('[problem]\nname = "t"\n[model]\nbuilder = "slow_certify:build"\n',
                    encoding="utf-8")
    src = str(Path(__file__).resolve().parents[2] / "src")
    proc = subprocess.Popen([sys.executable, "-m", "obscert", "certify", str(path)],
                            env={**os.environ, "PYTHONPATH": src}, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=_as_from_a_terminal)
    try:
        for _ in range(600):  # until the builder runs (obscert imported, handlers set)
            if (tmp_path / "started").exists() or proc.poll() is not None:
                break
            time.sleep(0.1)
        proc.send_signal(getattr(signal, sig))
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == code, err
    assert err.count("\n") == 1 and word in err and "Traceback" not in err
