"""The one interface to the conic solver: Clarabel, called through cvxpy.

Every solve in obscert goes through :func:`solve`: Clarabel (Goulart & Chen, "Clarabel: An
interior-point solver for conic programs with quadratic objectives", arXiv:2405.12762) runs
with explicit :class:`ClarabelSettings`; its own status string is kept and translated into a
:class:`~obscert.lmi.status.SolveStatus`; no solver outcome raises, and an SDP whose
estimated memory exceeds :data:`SDP_MEMORY_LIMIT` is not started (nor compiled: the sizes of
its PSD constraints are read first, since compiling a large LMI exhausts the memory on its
own); one whose size-based
flop estimate is large is announced first (:func:`obscert.lmi.sdp_cost.announce_sdp_cost`,
a :class:`~obscert.lmi.sdp_cost.LargeSdpWarning`).  A status is a hint, never a verdict.

:func:`solve` uses cvxpy's documented pipeline ``get_problem_data`` -> ``solve_via_data``
-> ``unpack_results`` rather than ``Problem.solve`` (cvxpy 1.9, Clarabel 0.11):

* ``Problem.solve`` turns ``NumericalError``/``InsufficientProgress`` into a raised
  ``cvxpy.error.SolverError`` and the raw status is lost; here the raw result is held first;
* with ``warm_start`` cvxpy re-uses its cached Clarabel solver and merges new options into
  the old settings; here each attempt builds a fresh solver from the full settings;
* after a failed solve cvxpy leaves the previous solve's values in the variables; here they
  are cleared, so no stale candidate can be read.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import cvxpy as cp
import numpy as np

from ..errors import ModelError, SolverError
from .sdp_cost import announce_sdp_cost, sdp_cost_estimate
from .status import SolveStatus, status_from_raw

__all__ = ["SolveStatus", "ClarabelSettings", "SolveAttempt", "SolveOutcome", "solve",
           "status_from_raw", "psd_sizes_before_compiling"]


_DIRECT_METHODS = ("auto", "qdldl", "faer", "mkl", "panua")


@dataclass(frozen=True)
class ClarabelSettings:
    """Clarabel settings passed explicitly on every solve.

    Field names are Clarabel's own (``clarabel.DefaultSettings``); the defaults are
    Clarabel 0.11's except where noted.

    Parameters
    ----------
    max_iter
        Interior-point iteration limit (200).  These SDPs take 7-12 iterations.
    time_limit
        Wall-clock limit in seconds.  obscert default ``600.0`` (Clarabel: infinite), so an
        embedded tool chain never hangs; the plain SDP takes ~300 s at n = 128.
    tol_gap_abs, tol_gap_rel, tol_feas, tol_infeas_abs, tol_infeas_rel, tol_ktratio
        Full-accuracy termination tolerances (1e-8, 1e-8, 1e-8, 1e-8, 1e-8, 1e-6).
    reduced_tol_gap_abs, reduced_tol_gap_rel, reduced_tol_feas, reduced_tol_infeas_abs, \
reduced_tol_infeas_rel, reduced_tol_ktratio
        Tolerances for the "Almost" (reduced accuracy) statuses (5e-5, 5e-5, 1e-4, 5e-12,
        5e-5, 1e-4).
    equilibrate_enable
        Ruiz equilibration of the KKT data (True).  Disabling it is the second retry.
    direct_solve_method
        Sparse LDL factorisation: ``"auto"`` (default), ``"qdldl"`` (built in; the first
        retry, ~3x slower at n = 32), ``"faer"``, or the optional ``"mkl"``/``"panua"``.
    presolve_enable, chordal_decomposition_enable, max_threads, verbose
        Presolve and chordal decomposition of sparse PSD cones (both True); threads of the
        factorisation (0: Clarabel chooses); solver printout (False).
    """

    max_iter: int = 200
    time_limit: float = 600.0
    tol_gap_abs: float = 1e-8
    tol_gap_rel: float = 1e-8
    tol_feas: float = 1e-8
    tol_infeas_abs: float = 1e-8
    tol_infeas_rel: float = 1e-8
    tol_ktratio: float = 1e-6
    reduced_tol_gap_abs: float = 5e-5
    reduced_tol_gap_rel: float = 5e-5
    reduced_tol_feas: float = 1e-4
    reduced_tol_infeas_abs: float = 5e-12
    reduced_tol_infeas_rel: float = 5e-5
    reduced_tol_ktratio: float = 1e-4
    equilibrate_enable: bool = True
    direct_solve_method: str = "auto"
    presolve_enable: bool = True
    chordal_decomposition_enable: bool = True
    max_threads: int = 0
    verbose: bool = False

    def __post_init__(self) -> None:
        for f in fields(self):
            v, bad = getattr(self, f.name), None
            if f.type == "bool" and not isinstance(v, bool):
                bad = "True or False"
            elif f.type == "int" and (isinstance(v, bool) or not isinstance(v, int) or v < 0):
                bad = "an integer >= 0"
            elif f.type == "float" and (isinstance(v, bool) or not isinstance(v, (int, float))
                                        or not v > 0.0 or (math.isinf(v) and f.name != "time_limit")):
                bad = "a positive finite number" if f.name != "time_limit" else "a positive number"
            if bad:
                raise ModelError(f"setting {f.name} must be {bad}, found {v!r}")
        if self.max_iter < 1:
            raise ModelError(f"setting max_iter must be >= 1, found {self.max_iter!r}")
        if self.direct_solve_method not in _DIRECT_METHODS:
            raise ModelError(f"setting direct_solve_method must be one of {_DIRECT_METHODS}, "
                             f"found {self.direct_solve_method!r}")

    @classmethod
    def clarabel_defaults(cls) -> ClarabelSettings:
        """Clarabel's own defaults as installed (what ``Problem.solve`` uses), quiet."""
        import clarabel

        raw = clarabel.DefaultSettings()
        values = {f.name: getattr(raw, f.name) for f in fields(cls)}
        values["verbose"] = False
        values["time_limit"] = float(values["time_limit"])
        return cls(**values)

    def with_(self, **changes: Any) -> ClarabelSettings:
        """Return a copy with some settings changed (validated again)."""
        return replace(self, **changes)

    def to_options(self) -> dict[str, Any]:
        """Keyword options for cvxpy's Clarabel interface (every field, explicitly)."""
        return asdict(self)


@dataclass(frozen=True, eq=False)
class SolveAttempt:
    """One run of Clarabel.

    ``settings``: what this run was built with.  ``status``, ``raw_status``: obscert's
    status and Clarabel's own string (``"solver_error"`` when the solver raised,
    ``"compile_error"`` when cvxpy could not build the data).  ``cvxpy_status``: cvxpy's
    status after unpacking (``"solver_error"`` when it refused).  ``wall_time``,
    ``compile_time``, ``solve_time``: seconds for the attempt, cvxpy's compilation and
    Clarabel's own timer.  ``iterations``, ``primal_residual``, ``dual_residual``: Clarabel's
    counts; these and ``solve_time`` are ``None`` when the solver did not return.
    ``error``: ``"ExceptionType: text"`` of an exception, else empty.
    """

    settings: ClarabelSettings
    status: SolveStatus
    raw_status: str
    cvxpy_status: str | None
    wall_time: float
    compile_time: float
    solve_time: float | None
    iterations: int | None
    error: str = ""
    primal_residual: float | None = None
    dual_residual: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (status by name)."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out.update(settings=self.settings.to_options(), status=self.status.name)
        return out


@dataclass(frozen=True, eq=False)
class SolveOutcome:
    """Result of :func:`solve`: what ran, what it said, how long it took.

    ``status``, ``raw_status``, ``settings``, ``solve_time`` and ``iterations`` are those
    of the last attempt; ``attempts`` lists every attempt in order; ``wall_time`` is their
    total (compilation included); ``solver`` names the backend and ``versions`` the
    versions of Clarabel and cvxpy.  ``message`` is empty only for
    :attr:`SolveStatus.SOLVED`.
    """

    status: SolveStatus
    raw_status: str
    solver: str
    settings: ClarabelSettings
    wall_time: float
    solve_time: float | None
    iterations: int | None
    attempts: tuple[SolveAttempt, ...]
    message: str
    versions: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (status by name, every attempt)."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out.update(status=self.status.name, settings=self.settings.to_options(),
                   attempts=[a.to_dict() for a in self.attempts])
        return out


def _physical_memory() -> int | None:
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return None


KKT_BYTES_PER_ENTRY = 64
"""Bytes per entry of the dense PSD blocks, ``(k(k+1)/2)**2`` for a ``k x k`` cone, that a
Clarabel solve allocates: the KKT matrix, its LDL factor and workspace, about eight dense
copies of 8-byte numbers (a discrete-time Stein LMI at n = 98, cones of 196 and 98, asked
for single blocks of 1.6 and 3.8 GB and grew past 22 GB: 0.4e9 block entries)."""

SDP_MEMORY_LIMIT = max(2**30, (_physical_memory() or 2**33) // 2)
"""Largest estimated Clarabel memory (bytes) a solve may ask for: half the physical memory
(at least 1 GiB; 4 GiB when it cannot be read).  A larger SDP is not started: the attempt
ends with :attr:`SolveStatus.SOLVER_ERROR` and says how much it would need."""


def kkt_memory_estimate(psd_sizes: list[int] | tuple[int, ...]) -> int:
    """Estimated bytes Clarabel allocates for PSD cones of the given matrix sizes:
    ``KKT_BYTES_PER_ENTRY * sum((k(k+1)/2)**2)`` (the dense block each cone makes in the
    KKT system, see the solver notes on the ``n**4`` growth)."""
    return KKT_BYTES_PER_ENTRY * sum((k * (k + 1) // 2) ** 2 for k in psd_sizes)


def psd_sizes_before_compiling(problem: cp.Problem) -> list[int]:
    """Matrix sizes of the PSD constraints of ``problem`` as written (``X >> 0`` on a
    ``k x k`` expression), read from the constraints without compiling them."""
    return [int(c.args[0].shape[0]) for c in problem.constraints
            if isinstance(c, cp.constraints.PSD) and c.args[0].ndim == 2]


def _memory_refusal(psd: list[int], need: int, what: str) -> str:
    return (f"{what}: PSD cones of sizes {psd} would need about {need / 2**30:.3g} GiB in "
            f"Clarabel's dense KKT blocks, above the limit of {SDP_MEMORY_LIMIT / 2**30:.3g} "
            "GiB (obscert.lmi.solver.SDP_MEMORY_LIMIT)")


def _clear_values(problem: cp.Problem) -> None:
    """Forget primal and dual values so no stale candidate survives a failed solve."""
    for var in problem.variables() + [d for c in problem.constraints for d in c.dual_variables]:
        var.value = None


def _number(raw: Any, name: str, kind: type = float) -> Any:
    value = getattr(raw, name, None)
    try:
        return None if value is None else kind(value)
    except (TypeError, ValueError):
        return None


def _run_once(problem: cp.Problem, settings: ClarabelSettings) -> SolveAttempt:
    """Compile, run a fresh Clarabel solver, unpack; never raises for solver trouble."""
    options = settings.to_options()
    start = time.perf_counter()

    def attempt(status: SolveStatus, raw_status: str, **kw: Any) -> SolveAttempt:
        return SolveAttempt(settings=settings, status=status, raw_status=raw_status,
                            wall_time=time.perf_counter() - start, **kw)

    # the cones' sizes are known before compiling, which for a large LMI (n^2 unknowns, n^3
    # nonzeros of A P) would itself exhaust the memory: the same limit, applied first
    written = psd_sizes_before_compiling(problem)
    early = kkt_memory_estimate(written)
    if early > SDP_MEMORY_LIMIT:
        _clear_values(problem)
        return attempt(SolveStatus.SOLVER_ERROR, "memory_limit", cvxpy_status=None,
                       compile_time=0.0, solve_time=None, iterations=None,
                       error=_memory_refusal(written, early, "not compiled"))
    try:
        data, chain, inverse = problem.get_problem_data(cp.CLARABEL, solver_opts=options)
    except cp.error.SolverError as exc:
        _clear_values(problem)
        return attempt(SolveStatus.SOLVER_ERROR, "compile_error", cvxpy_status=None,
                       compile_time=time.perf_counter() - start, solve_time=None,
                       iterations=None, error=f"{type(exc).__name__}: {exc}")
    compile_time = float(problem.compilation_time or 0.0)
    psd = [int(k) for k in getattr(data.get("dims"), "psd", ()) or ()]
    # size-based cost, stated before a large solve starts (obscert.lmi.sdp_cost)
    announce_sdp_cost(sdp_cost_estimate(int(np.size(data.get("c", ()))), psd))
    need = kkt_memory_estimate(psd)
    if need > SDP_MEMORY_LIMIT:
        _clear_values(problem)
        return attempt(SolveStatus.SOLVER_ERROR, "memory_limit", cvxpy_status=None,
                       compile_time=compile_time, solve_time=None, iterations=None,
                       error=_memory_refusal(psd, need, "not started"))
    try:
        raw = chain.solve_via_data(problem, data, False, False, options)
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as exc:  # noqa: BLE001 - Rust panics arrive as BaseException
        _clear_values(problem)
        return attempt(SolveStatus.SOLVER_ERROR, "solver_error", cvxpy_status=None,
                       compile_time=compile_time, solve_time=None, iterations=None,
                       error=f"{type(exc).__name__}: {exc}")
    raw_status = str(getattr(raw, "status", "Unsolved"))
    status = status_from_raw(raw_status)
    stats = dict(compile_time=compile_time, solve_time=_number(raw, "solve_time"),
                 iterations=_number(raw, "iterations", int),
                 primal_residual=_number(raw, "r_prim"), dual_residual=_number(raw, "r_dual"))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # cvxpy's "may be inaccurate": the status says it
            problem.unpack_results(raw, chain, inverse)
    except cp.error.SolverError:
        _clear_values(problem)
        return attempt(status, raw_status, cvxpy_status="solver_error", **stats)
    except Exception as exc:  # noqa: BLE001 - a result cvxpy cannot invert
        _clear_values(problem)
        return attempt(SolveStatus.SOLVER_ERROR, raw_status, cvxpy_status=None,
                       error=f"{type(exc).__name__}: {exc}", **stats)
    return attempt(status, raw_status, cvxpy_status=str(problem.status), **stats)


def _retry_settings(settings: ClarabelSettings) -> list[ClarabelSettings]:
    """Settings for the retries: qdldl first, then qdldl without equilibration."""
    plan, current = [], settings
    if current.direct_solve_method != "qdldl":
        current = current.with_(direct_solve_method="qdldl")
        plan.append(current)
    if current.equilibrate_enable:
        plan.append(current.with_(equilibrate_enable=False))
    return plan


def _message(last: SolveAttempt, count: int) -> str:
    if last.status is SolveStatus.SOLVED:
        return ""
    if last.raw_status == "memory_limit":  # obscert's own refusal: the solver never ran
        return f"the SDP was too large to run ({last.error})"
    detail = f"Clarabel status {last.raw_status!r}"
    detail += f" after {last.iterations} iterations" if last.iterations is not None else ""
    detail += f"; {last.error}" if last.error else ""
    detail += f"; {count} attempts (see attempts)" if count > 1 else ""
    return f"{last.status.value} ({detail})"


def solve(problem: cp.Problem, *, settings: ClarabelSettings | None = None,
          retry: bool = True) -> SolveOutcome:
    """Solve a cvxpy problem with Clarabel and report what happened.

    Parameters
    ----------
    problem
        A DCP cvxpy problem.  Its variables hold the solution afterwards when the status
        leaves one (solved, inaccurate, iteration or time limit), else they are ``None``;
        after an infeasibility claim the constraints' ``dual_value`` hold Clarabel's
        infeasibility certificate.
    settings
        Clarabel settings; ``None`` means ``ClarabelSettings()``.
    retry
        On ``NumericalError`` or ``InsufficientProgress`` retry with
        ``direct_solve_method="qdldl"``, then additionally with ``equilibrate_enable=False``.

    Returns
    -------
    SolveOutcome
        Failures are statuses, never exceptions.

    Raises
    ------
    SolverError
        When Clarabel cannot be imported.
    ModelError
        When ``problem`` is not a DCP cvxpy problem or ``settings`` has the wrong type.
    """
    if not isinstance(problem, cp.Problem):
        raise ModelError(f"problem must be a cvxpy.Problem, found {type(problem).__name__}")
    if not problem.is_dcp():
        raise ModelError("problem must follow the DCP rules (cvxpy is_dcp() is False)")
    settings = ClarabelSettings() if settings is None else settings
    if not isinstance(settings, ClarabelSettings):
        raise ModelError(f"settings must be ClarabelSettings or None, found {type(settings).__name__}")
    try:
        import clarabel
    except ImportError as exc:
        raise SolverError(f"the Clarabel solver cannot be imported ({exc}); install clarabel") from None

    attempts = [_run_once(problem, settings)]
    if retry:
        for next_settings in _retry_settings(settings):
            if not attempts[-1].status.retryable:
                break
            attempts.append(_run_once(problem, next_settings))
    last = attempts[-1]
    return SolveOutcome(
        status=last.status, raw_status=last.raw_status, solver="CLARABEL",
        settings=last.settings, wall_time=sum(a.wall_time for a in attempts),
        solve_time=last.solve_time, iterations=last.iterations, attempts=tuple(attempts),
        message=_message(last, len(attempts)),
        versions=f"clarabel {getattr(clarabel, '__version__', '?')}; cvxpy {cp.__version__}")
