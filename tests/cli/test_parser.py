"""The argument parser: usage errors (exit 2), ``--version``/``--help``, ``--data-rtol`` validation."""

from __future__ import annotations

from pathlib import Path

import pytest

import obscert
import obscert.certify.pipeline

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


def _subparsers():
    import argparse

    from obscert.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))  # noqa: SLF001
    return parser, sub.choices


def _shown(option_strings: list[str], epilog: str) -> bool:
    words = epilog.split()
    return any(s in words or any(w.startswith(s + "=") for w in words) for s in option_strings)


def test_every_option_of_every_command_has_an_example_in_its_help() -> None:
    """``--help`` of each command ends with examples, and every option of the command (the
    common -v/--quiet are shown in ``obscert --help``) occurs in one of them."""
    parser, commands = _subparsers()
    common = {"-v", "--verbose", "--quiet"}
    assert parser.epilog is not None and all(_shown([o], parser.epilog) for o in ("--quiet", "--verbose"))
    for name, p in commands.items():
        assert p.epilog and p.epilog.startswith("examples:"), name
        missing = [a.option_strings for a in p._actions  # noqa: SLF001
                   if a.option_strings and "-h" not in a.option_strings
                   and not set(a.option_strings) & common and not _shown(a.option_strings, p.epilog)]
        assert missing == [], f"obscert {name} --help shows no example of {missing}"
        for line in p.epilog.splitlines()[1:]:
            assert line.strip().startswith("obscert "), (name, line)
