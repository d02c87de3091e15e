"""The ``obscert`` command line: :func:`run` (argv -> exit code) and :func:`main`.

Parser (parser), run and its entry point (dispatch), console and exit codes (console), the certify
summary (summary) and the commands (certify_cmds, check_cmd, report_cmds).
May import every package of obscert (it is the top of the order).
"""

from __future__ import annotations

from .console import (
    EXIT_CODES,
    EXIT_INCONCLUSIVE,
    EXIT_INTERNAL,
    EXIT_INVALID,
    EXIT_OK,
    EXIT_REFUTED,
    EXIT_USAGE,
)
from .dispatch import main, run
from .parser import build_parser
from .summary import distance_text, format_summary

__all__ = ["run", "main", "build_parser", "format_summary", "EXIT_CODES", "EXIT_OK",
           "EXIT_REFUTED", "EXIT_USAGE", "EXIT_INCONCLUSIVE", "EXIT_INVALID", "EXIT_INTERNAL",
           "distance_text"]
