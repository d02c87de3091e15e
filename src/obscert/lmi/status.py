"""What a Clarabel solve ended with, as obscert understands it.

:class:`SolveStatus` groups Clarabel's status strings (Clarabel 0.11: ``Solved``,
``AlmostSolved``, ``PrimalInfeasible``, ...) into what a caller may build on (a solution,
an infeasibility claim, or nothing) with a user-facing message for each;
:func:`status_from_raw` translates a raw string.  A status is a hint, never a verdict:
:mod:`obscert.lmi.solver` keeps the raw string beside it.
"""

from __future__ import annotations

from enum import Enum

__all__ = ["SolveStatus", "status_from_raw"]


class SolveStatus(Enum):
    """What the solver reported, as obscert understands it.

    The value is the user-facing message; it is empty only for :attr:`SOLVED`.  Callers test
    the groups :attr:`solved_like`, :attr:`infeasible_like` and :attr:`failed`, never the
    raw solver strings.
    """

    SOLVED = ""
    INACCURATE = ("solver stopped with reduced accuracy (tolerances relaxed); "
                  "result kept only if verification passes")
    INFEASIBLE = ("solver reports the problem infeasible; a hint, not a verdict: only a "
                  "verified dual certificate or witness refutes")
    INFEASIBLE_INACCURATE = ("solver reports infeasibility at reduced accuracy; the pair may be "
                             "close to the boundary; check the dual certificate")
    UNBOUNDED = ("solver reports dual infeasibility (unbounded); for a feasibility LMI this "
                 "points to a modelling or scaling error")
    UNBOUNDED_INACCURATE = ("solver reports dual infeasibility at reduced accuracy; "
                            "check the scaling of the data")
    ITERATION_LIMIT = "solver reached its iteration limit; raise max_iter or balance the data"
    TIME_LIMIT = "solver reached its time limit; raise time_limit or reduce the problem size"
    NUMERICAL_FAILURE = ("solver hit a numerical error in its linear algebra; balance the data "
                         "or retry with direct_solve_method='qdldl' or without equilibration")
    INSUFFICIENT_PROGRESS = ("solver stopped making progress; the problem is likely ill-posed "
                             "or badly scaled near the feasibility boundary")
    SOLVER_ERROR = "solver raised an exception; see the attempt log for the error text"
    UNKNOWN = "solver returned a status obscert does not recognise; see the raw status"

    @property
    def solved_like(self) -> bool:
        """A primal candidate is available (full or reduced accuracy)."""
        return self in (SolveStatus.SOLVED, SolveStatus.INACCURATE)

    @property
    def infeasible_like(self) -> bool:
        """The solver claims primal infeasibility (full or reduced accuracy)."""
        return self in (SolveStatus.INFEASIBLE, SolveStatus.INFEASIBLE_INACCURATE)

    @property
    def failed(self) -> bool:
        """Neither a solution nor an infeasibility claim: nothing to build on."""
        return not (self.solved_like or self.infeasible_like)

    @property
    def inaccurate(self) -> bool:
        """Reduced-accuracy termination (tolerances relaxed by Clarabel)."""
        return self in (SolveStatus.INACCURATE, SolveStatus.INFEASIBLE_INACCURATE,
                        SolveStatus.UNBOUNDED_INACCURATE)

    @property
    def retryable(self) -> bool:
        """A failure of the linear algebra that other solver settings may cure."""
        return self in (SolveStatus.NUMERICAL_FAILURE, SolveStatus.INSUFFICIENT_PROGRESS)


_RAW_MAP: dict[str, SolveStatus] = {
    "Solved": SolveStatus.SOLVED, "AlmostSolved": SolveStatus.INACCURATE,
    "PrimalInfeasible": SolveStatus.INFEASIBLE,
    "AlmostPrimalInfeasible": SolveStatus.INFEASIBLE_INACCURATE,
    "DualInfeasible": SolveStatus.UNBOUNDED,
    "AlmostDualInfeasible": SolveStatus.UNBOUNDED_INACCURATE,
    "MaxIterations": SolveStatus.ITERATION_LIMIT, "MaxTime": SolveStatus.TIME_LIMIT,
    "NumericalError": SolveStatus.NUMERICAL_FAILURE,
    "InsufficientProgress": SolveStatus.INSUFFICIENT_PROGRESS,
}


def status_from_raw(raw_status: str) -> SolveStatus:
    """Translate a Clarabel status string (``str(solution.status)``) into a SolveStatus.

    ``Unsolved``, ``CallbackTerminated`` and any unlisted string map to
    :attr:`SolveStatus.UNKNOWN`.
    """
    return _RAW_MAP.get(str(raw_status), SolveStatus.UNKNOWN)
