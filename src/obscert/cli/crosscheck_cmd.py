"""``obscert cross-check PROBLEM.toml``: the independent detectability tests side by side.

Runs :func:`obscert.cross_check` on the problem's system with its tolerances and prints the
table (or, with ``--json``, one document whose ``cross_check`` is
:meth:`obscert.crosscheck.CrossCheck.to_dict`).  ``--sdp`` says when the LMI item (an SDP)
runs: ``auto`` (default) unless its size-based cost estimate is far above that of the other
tests (:mod:`obscert.crosscheck.sdp_plan`), ``always``, or ``never``; a skipped item states
both estimates.  From :data:`~obscert.cli.console.PROGRESS_MIN_STATES` states on each phase
is named on standard error as it starts (``--quiet`` silences it).  Exit codes: 0
consistent; 1 the tests disagree; 2 usage error (also a ``[flight]`` problem, which has no
cross-check); 4 invalid input.
"""

from __future__ import annotations

import argparse
import dataclasses

from ..crosscheck import SdpPolicy, cross_check
from ..problems import load_problem
from .console import EXIT_OK, EXIT_REFUTED, EXIT_USAGE, Console, emit_json, phase_printer

__all__ = ["SDP_CHOICES", "cross_check_command"]

SDP_CHOICES = tuple(p.value for p in SdpPolicy)
"""Values of ``--sdp``."""


def cross_check_command(args: argparse.Namespace, console: Console) -> int:
    """``obscert cross-check``: the table or the JSON document; the exit code (module docstring)."""
    problem = load_problem(args.file, allow_imports=not args.no_import)
    if args.data_rtol is not None:
        problem = dataclasses.replace(problem,
                                      tolerances=problem.tolerances.with_(data_rtol=args.data_rtol))
    if problem.flight is not None:
        console.error(f"{args.file}: a [flight] problem is time-varying; cross-check applies to "
                      "time-invariant problems")
        return EXIT_USAGE
    with phase_printer(console, "cross-check", problem.system.n):
        chk = cross_check(problem.system, tol=problem.tolerances, sdp=args.sdp)
    code = EXIT_OK if chk.consistent else EXIT_REFUTED
    skipped = [it.name for it in chk.items if it.skipped]
    if args.json:
        emit_json(console, {"command": "cross-check", "verdict": chk.verdict,
                             "consistent": chk.consistent, "exit_code": code,
                             "problem": problem.name, "file": str(args.file),
                             "skipped": skipped, "cross_check": chk.to_dict()})
    elif console.quiet:
        state = "consistent" if chk.consistent else f"{len(chk.disagreements)} disagreement(s)"
        console.out(f"{problem.name}: {chk.verdict}, {state}"
                    + (f" ({', '.join(skipped)} not run)" if skipped else ""))
    else:
        console.out(f"{problem.name}")
        console.out(str(chk))
    return code
