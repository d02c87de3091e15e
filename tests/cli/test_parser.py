"""The argument parser: usage errors (exit 2), ``--version``/``--help``, ``--data-rtol`` validation."""

from __future__ import annotations

from pathlib import Path

import pytest

import obscert
import obscert.certify.detectability

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "problems" / "paper"


# --------------------------------------------------------------------------- usage errors
@pytest.mark.parametrize(
    "argv",
    [[], ["frobnicate"], ["certify"], ["certify", "a.toml", "--fast"],
     ["synthesize", "a.toml", "--objective", "lqr"], ["synthesize", "a.toml", "--export", "xml"],
     ["report", "problems"]],
    ids=["no-command", "unknown-command", "missing-file-arg", "unknown-option", "bad-objective",
         "bad-export", "report-without-output"],
)
def test_usage_errors_return_2(cli, argv: list[str]) -> None:
    code, out, err = cli(*argv)
    assert code == 2
    assert "usage: obscert" in err and out == ""


def test_version_and_help_return_0(cli) -> None:
    code, out, _ = cli("--version")
    assert code == 0 and out.strip() == f"obscert {obscert.__version__}"
    code, out, _ = cli("--help")
    assert code == 0 and "exit codes" in out and "certify" in out


@pytest.mark.parametrize("value", ["2", "-1", "abc", "nan"])
def test_data_rtol_option_is_validated(cli, value: str) -> None:
    for command in ("certify", "check", "synthesize"):
        args = [command, str(PAPER / "c1-single-channel.toml"), "--data-rtol", value]
        code, _, err = cli(*args)
        assert code == 2 and "--data-rtol" in err
