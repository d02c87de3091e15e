"""The command line run in-process, with its exit code and captured streams."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from obscert.cli import run


@pytest.fixture
def cli(capsys: pytest.CaptureFixture[str]) -> Callable[..., tuple[int, str, str]]:
    """``cli(*argv)``: run ``obscert argv`` in-process; return (exit code, stdout, stderr)."""

    def invoke(*argv: str) -> tuple[int, str, str]:
        code = run(list(argv))
        out, err = capsys.readouterr()
        return code, out, err

    return invoke
