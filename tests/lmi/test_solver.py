"""Tests of obscert.lmi.solver: status map, settings, retries, injected outcomes."""

from __future__ import annotations

import json
import sys
import types

import clarabel
import cvxpy as cp
import numpy as np
import pytest

from obscert.errors import ModelError, SolverError
from obscert.lmi import ClarabelSettings, SolveStatus, solve, status_from_raw


def small_sdp() -> tuple[cp.Problem, cp.Variable]:
    """min trace X s.t. X >= I (2x2): optimum X = I, value 2 (by inspection)."""
    X = cp.Variable((2, 2), symmetric=True)
    prob = cp.Problem(cp.Minimize(cp.trace(X)), [X - np.eye(2) >> 0])
    return prob, X


class Recorder:
    """Replacement for clarabel.DefaultSolver: builds the real solver, records its
    settings, and optionally rewrites the status of the result it returns."""

    def __init__(self, rewrite=None, raise_exc: BaseException | None = None) -> None:
        self.rewrite = rewrite  # callable(settings) -> raw status string or None
        self.raise_exc = raise_exc
        self.settings: list[tuple[str, bool, int]] = []
        self.real = clarabel.DefaultSolver

    def __call__(self, P, q, A, b, cones, settings):
        self.settings.append((settings.direct_solve_method, settings.equilibrate_enable,
                              settings.max_iter))
        solver = self.real(P, q, A, b, cones, settings)
        outer = self

        class Wrapped:
            def solve(self):
                if outer.raise_exc is not None:
                    raise outer.raise_exc
                res = solver.solve()
                status = outer.rewrite(settings) if outer.rewrite else None
                if status is None:
                    return res
                return types.SimpleNamespace(
                    status=status, x=res.x, z=res.z, s=res.s, obj_val=res.obj_val,
                    obj_val_dual=res.obj_val_dual, solve_time=res.solve_time,
                    iterations=res.iterations, r_prim=res.r_prim, r_dual=res.r_dual)

        return Wrapped()


def install(monkeypatch, recorder: Recorder) -> Recorder:
    monkeypatch.setattr(clarabel, "DefaultSolver", recorder)
    return recorder


# --------------------------------------------------------------------- SolveStatus
def test_status_messages_unique_and_empty_only_for_success():
    values = [s.value for s in SolveStatus]
    assert len(set(values)) == len(values)  # no enum aliasing
    for s in SolveStatus:
        assert (s.value == "") == (s is SolveStatus.SOLVED)


def test_status_groups_partition():
    for s in SolveStatus:
        assert [s.solved_like, s.infeasible_like, s.failed].count(True) == 1
    assert SolveStatus.INACCURATE.solved_like and SolveStatus.INACCURATE.inaccurate
    assert SolveStatus.INFEASIBLE_INACCURATE.infeasible_like
    assert SolveStatus.UNBOUNDED.failed and SolveStatus.SOLVER_ERROR.failed
    assert {s for s in SolveStatus if s.retryable} == {
        SolveStatus.NUMERICAL_FAILURE, SolveStatus.INSUFFICIENT_PROGRESS}


def test_status_from_raw_covers_every_clarabel_status():
    # every status Clarabel's Python enum defines maps somewhere, known ones not to UNKNOWN
    names = [n for n in dir(clarabel.SolverStatus) if not n.startswith("_")]
    assert "Solved" in names
    for name in names:
        status = status_from_raw(name)
        assert isinstance(status, SolveStatus)
        if name not in ("Unsolved", "CallbackTerminated"):
            assert status is not SolveStatus.UNKNOWN, name
    assert status_from_raw("SomethingNew") is SolveStatus.UNKNOWN


# --------------------------------------------------------------------- settings
def test_default_settings_match_clarabel_except_time_limit():
    ours, theirs = ClarabelSettings(), ClarabelSettings.clarabel_defaults()
    differing = {k for k, v in ours.to_options().items() if theirs.to_options()[k] != v}
    assert differing == {"time_limit"}
    assert ours.time_limit == 600.0 and theirs.time_limit == float("inf")


def test_every_option_is_a_clarabel_setting():
    raw = clarabel.DefaultSettings()
    for key, value in ClarabelSettings().to_options().items():
        setattr(raw, key, value)  # raises AttributeError/TypeError on a wrong name or type
        assert getattr(raw, key) == value


@pytest.mark.parametrize("change", [
    {"direct_solve_method": "cholmod"}, {"max_iter": 0}, {"max_iter": 1.5},
    {"tol_feas": -1e-8}, {"tol_feas": float("nan")}, {"tol_gap_abs": float("inf")},
    {"equilibrate_enable": 1}, {"time_limit": 0.0},
])
def test_bad_settings_raise(change):
    with pytest.raises(ModelError, match=next(iter(change))):
        ClarabelSettings().with_(**change)


# --------------------------------------------------------------------- real solves
def test_real_solve_succeeds_with_residual_check():
    prob, X = small_sdp()
    out = solve(prob)
    assert out.status is SolveStatus.SOLVED and out.raw_status == "Solved"
    assert out.message == ""
    assert len(out.attempts) == 1 and out.iterations >= 1
    assert out.wall_time >= out.solve_time > 0.0
    np.testing.assert_allclose(X.value, np.eye(2), atol=1e-6)  # optimum by inspection
    json.dumps(out.to_dict())


def test_real_iteration_limit():
    prob, X = small_sdp()
    out = solve(prob, settings=ClarabelSettings(max_iter=1))
    assert out.status is SolveStatus.ITERATION_LIMIT and out.raw_status == "MaxIterations"
    assert out.status.failed and out.message.startswith(SolveStatus.ITERATION_LIMIT.value)


def test_real_infeasible_keeps_certificate():
    x = cp.Variable((2, 2), symmetric=True)
    con = x >> 0
    prob = cp.Problem(cp.Minimize(0), [con, cp.trace(x) == -1])
    out = solve(prob)
    assert out.status is SolveStatus.INFEASIBLE and out.raw_status == "PrimalInfeasible"
    assert x.value is None
    Z = con.dual_value  # Farkas: Z >= 0, nonzero (pairs with trace x = -1)
    assert np.linalg.eigvalsh((Z + Z.T) / 2)[0] >= -1e-8 and np.trace(Z) > 0.1


# --------------------------------------------------------------------- injected outcomes
INJECTED = [
    ("Solved", SolveStatus.SOLVED, True),
    ("AlmostSolved", SolveStatus.INACCURATE, True),
    ("PrimalInfeasible", SolveStatus.INFEASIBLE, False),
    ("AlmostPrimalInfeasible", SolveStatus.INFEASIBLE_INACCURATE, False),
    ("DualInfeasible", SolveStatus.UNBOUNDED, False),
    ("AlmostDualInfeasible", SolveStatus.UNBOUNDED_INACCURATE, False),
    ("MaxIterations", SolveStatus.ITERATION_LIMIT, True),
    ("MaxTime", SolveStatus.TIME_LIMIT, True),
    ("NumericalError", SolveStatus.NUMERICAL_FAILURE, False),
    ("InsufficientProgress", SolveStatus.INSUFFICIENT_PROGRESS, False),
    ("Unsolved", SolveStatus.UNKNOWN, False),
]


@pytest.mark.parametrize("raw, expected, has_values", INJECTED)
def test_injected_status_maps_and_keeps_raw(monkeypatch, raw, expected, has_values):
    rec = install(monkeypatch, Recorder(rewrite=lambda s: raw))
    prob, X = small_sdp()
    X.value = 5.0 * np.eye(2)  # a stale value must never survive a failed solve
    out = solve(prob, retry=False)
    assert out.status is expected
    assert out.raw_status == raw and out.attempts[0].raw_status == raw
    assert len(out.attempts) == 1 and len(rec.settings) == 1
    assert (X.value is not None) == has_values
    if has_values:
        np.testing.assert_allclose(X.value, np.eye(2), atol=1e-6)
    assert (out.message == "") == (expected is SolveStatus.SOLVED)
    if expected is not SolveStatus.SOLVED:
        assert raw in out.message


def test_public_cvxpy_solve_loses_raw_status(monkeypatch):
    # the reason solve() avoids Problem.solve: cvxpy raises and the raw status is gone
    install(monkeypatch, Recorder(rewrite=lambda s: "InsufficientProgress"))
    prob, _ = small_sdp()
    with pytest.raises(cp.error.SolverError):
        prob.solve(solver=cp.CLARABEL)
    out = solve(prob, retry=False)
    assert out.raw_status == "InsufficientProgress"
    assert out.attempts[0].cvxpy_status == "solver_error"


class FakePanic(BaseException):
    """Stands for pyo3's PanicException, which derives from BaseException."""


@pytest.mark.parametrize("exc", [RuntimeError("boom"), FakePanic("rust panic")])
def test_injected_exception_becomes_solver_error(monkeypatch, exc):
    install(monkeypatch, Recorder(raise_exc=exc))
    prob, X = small_sdp()
    X.value = np.eye(2)
    out = solve(prob)
    assert out.status is SolveStatus.SOLVER_ERROR and out.raw_status == "solver_error"
    assert type(exc).__name__ in out.attempts[0].error and str(exc) in out.message
    assert out.iterations is None and X.value is None
    assert len(out.attempts) == 1  # exceptions are not retried


def test_keyboard_interrupt_is_not_swallowed(monkeypatch):
    install(monkeypatch, Recorder(raise_exc=KeyboardInterrupt()))
    with pytest.raises(KeyboardInterrupt):
        solve(small_sdp()[0])


# --------------------------------------------------------------------- retries
def test_retry_really_runs_with_qdldl(monkeypatch):
    rec = install(monkeypatch, Recorder(
        rewrite=lambda s: "NumericalError" if s.direct_solve_method != "qdldl" else None))
    prob, X = small_sdp()
    out = solve(prob)
    assert [a.raw_status for a in out.attempts] == ["NumericalError", "Solved"]
    assert [s[0] for s in rec.settings] == ["auto", "qdldl"]  # what Clarabel was built with
    assert out.settings.direct_solve_method == "qdldl" and out.status is SolveStatus.SOLVED
    np.testing.assert_allclose(X.value, np.eye(2), atol=1e-6)


def test_retry_then_disables_equilibration(monkeypatch):
    rec = install(monkeypatch, Recorder(
        rewrite=lambda s: "InsufficientProgress" if s.equilibrate_enable else None))
    out = solve(small_sdp()[0])
    assert rec.settings[:3] == [("auto", True, 200), ("qdldl", True, 200), ("qdldl", False, 200)]
    assert out.status is SolveStatus.SOLVED and len(out.attempts) == 3
    assert out.attempts[-1].settings.equilibrate_enable is False


def test_retry_gives_up_after_plan(monkeypatch):
    install(monkeypatch, Recorder(rewrite=lambda s: "NumericalError"))
    out = solve(small_sdp()[0])
    assert len(out.attempts) == 3 and out.status is SolveStatus.NUMERICAL_FAILURE
    assert "3 attempts" in out.message
    out = solve(small_sdp()[0], settings=ClarabelSettings(direct_solve_method="qdldl",
                                                          equilibrate_enable=False))
    assert len(out.attempts) == 1  # nothing left to change


def test_resolve_of_cached_problem_uses_new_settings(monkeypatch):
    rec = install(monkeypatch, Recorder())
    prob, _ = small_sdp()
    solve(prob, settings=ClarabelSettings(max_iter=50))
    solve(prob, settings=ClarabelSettings(max_iter=77, direct_solve_method="qdldl"))
    assert rec.settings == [("auto", True, 50), ("qdldl", True, 77)]


def test_resolve_of_cached_problem_real_solver_obeys_new_settings():
    prob, X = small_sdp()
    assert solve(prob).status is SolveStatus.SOLVED
    assert solve(prob, settings=ClarabelSettings(max_iter=1)).status is SolveStatus.ITERATION_LIMIT
    out = solve(prob, settings=ClarabelSettings(direct_solve_method="qdldl"))
    assert out.status is SolveStatus.SOLVED and out.settings.direct_solve_method == "qdldl"
    np.testing.assert_allclose(X.value, np.eye(2), atol=1e-6)


# --------------------------------------------------------------------- bad input
def test_bad_inputs_raise_model_error():
    with pytest.raises(ModelError, match="cvxpy.Problem"):
        solve("not a problem")  # type: ignore[arg-type]
    x = cp.Variable(2)
    with pytest.raises(ModelError, match="DCP"):
        solve(cp.Problem(cp.Maximize(cp.norm(x)), [x <= 1]))
    with pytest.raises(ModelError, match="settings"):
        solve(small_sdp()[0], settings={"max_iter": 3})  # type: ignore[arg-type]


def test_missing_backend_raises_solver_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "clarabel", None)
    with pytest.raises(SolverError, match="Clarabel"):
        solve(small_sdp()[0])


# --------------------------------------------------------------------- memory limit
def test_kkt_memory_estimate_counts_the_dense_cone_blocks():
    from obscert.lmi.solver import KKT_BYTES_PER_ENTRY, kkt_memory_estimate

    assert kkt_memory_estimate([]) == 0
    assert kkt_memory_estimate([2]) == KKT_BYTES_PER_ENTRY * 9  # 3 entries, 3**2
    # the discrete-time Stein LMI at n = 98 (cones 196 and 98) that grew past 22 GB
    assert kkt_memory_estimate([196, 98]) > 22 * 2**30


def test_sdp_above_the_memory_limit_is_not_started(monkeypatch):
    import obscert.lmi.solver as solver_module

    rec = install(monkeypatch, Recorder())
    monkeypatch.setattr(solver_module, "SDP_MEMORY_LIMIT", 100)  # bytes: below the 2x2 cone's
    prob, X = small_sdp()
    X.value = np.eye(2)
    out = solve(prob)
    assert rec.settings == []  # Clarabel never ran
    assert out.status is SolveStatus.SOLVER_ERROR and out.raw_status == "memory_limit"
    assert "PSD cones of sizes [2]" in out.message and "SDP_MEMORY_LIMIT" in out.message
    assert len(out.attempts) == 1 and X.value is None
    monkeypatch.setattr(solver_module, "SDP_MEMORY_LIMIT", 10**6)
    assert solve(prob).status is SolveStatus.SOLVED


def test_sdp_above_the_memory_limit_is_not_even_compiled(monkeypatch):
    """The limit is applied from the PSD constraints' sizes before cvxpy compiles the
    problem (compiling a 1,000-state LMI exhausts the memory by itself)."""
    import obscert.lmi.solver as solver_module

    prob, X = small_sdp()

    def no_compile(*args, **kwargs):
        raise AssertionError("the problem was compiled")

    monkeypatch.setattr(solver_module, "SDP_MEMORY_LIMIT", 100)
    monkeypatch.setattr(cp.Problem, "get_problem_data", no_compile)
    out = solve(prob)
    assert out.status is SolveStatus.SOLVER_ERROR and out.raw_status == "memory_limit"
    assert out.message.startswith("the SDP was too large to run (not compiled: PSD cones of "
                                  "sizes [2]")
    assert out.attempts[0].compile_time == 0.0 and X.value is None


def test_psd_sizes_are_read_from_the_constraints_as_compiled():
    from obscert.lmi.solver import psd_sizes_before_compiling

    rng = np.random.default_rng(4)
    A, Cm = rng.standard_normal((5, 5)), rng.standard_normal((2, 5))
    P, Y = cp.Variable((5, 5), symmetric=True), cp.Variable((5, 2))
    lyap = P @ A - Y @ Cm
    stein = cp.bmat([[P, (P @ A - Y @ Cm).T], [P @ A - Y @ Cm, P]])
    for cons, sizes in (([P >> np.eye(5), -(lyap + lyap.T) >> np.eye(5)], [5, 5]),
                        ([P >> np.eye(5), stein >> 0], [5, 10]),
                        ([cp.trace(P) == 1, P >> 0], [5])):
        prob = cp.Problem(cp.Minimize(0), cons)
        data, _, _ = prob.get_problem_data(cp.CLARABEL)
        assert psd_sizes_before_compiling(prob) == sizes == [int(k) for k in data["dims"].psd]
