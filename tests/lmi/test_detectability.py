"""Tests of obscert.lmi.detectability on planted pairs with known unobservable spectra.

Known answers: the unobservable eigenvalues of a planted pair are the ones planted in its
block A22 (obscert.testing.planted.planted_system); an observable pair admits any closed-loop
spectrum (pole placement, Wonham 1967), so the supremum of the certifiable decay rate is
-max Re(lambda_unobs) in continuous time and 1 - max |lambda_unobs| in discrete time.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

from obscert.errors import ModelError
from obscert.lmi import (
    ClarabelSettings,
    SolveStatus,
    detectability_dual,
    detectability_lmi,
    max_decay_rate_lmi,
    plain_detectability_sdp,
)
from obscert.lmi.detectability import _Primal
from obscert.testing.planted import planted_system

# Constraint satisfaction: Clarabel's feasibility tolerance is 1e-8 relative; we allow
# 1e-6 relative to max(1, ||P||) -- two orders above it, far below the O(1) margins.
REL = 1e-6
# Dual certificates are normalised to trace 1; residuals allowed at 1e-6 absolute.
DUAL_TOL = 1e-6


def planted_pair(seed, n_obs, eigs, p=1):
    """``(A, C)`` with ``n_obs`` observable states and the unobservable spectrum ``eigs``."""
    ps = planted_system(n_obs + len(eigs), eigs, p=p, rng=np.random.default_rng(seed))
    assert ps.rank == n_obs
    return np.asarray(ps.system.A), np.asarray(ps.system.C)


def observable_pair(seed, n, p=1):
    """A generic (hence observable) Gaussian pair of O(1) scale."""
    return planted_pair(seed, n, [], p=p)


def conj_pair(real, imag):
    """The conjugate pair ``real +/- i imag``."""
    return [complex(real, imag), complex(real, -imag)]


def sym_eigs(M):
    return np.linalg.eigvalsh((M + M.T) / 2)


def check_primal_ct(A, C, sol, a):
    P, Y, L = sol.P, sol.Y, sol.L
    tol = REL * max(1.0, np.linalg.norm(P, 2))
    assert sym_eigs(P)[0] >= 1.0 - tol                               # P >= I
    M = P @ A - Y @ C
    assert sym_eigs(M + M.T + 2 * a * P)[-1] <= -1.0 + tol             # He(PA - YC) + 2aP <= -I
    AL = A - L @ C
    assert sym_eigs(AL.T @ P + P @ AL + 2 * a * P)[-1] < 0.0           # strict, with L
    assert np.linalg.eigvals(AL).real.max() < -a


def check_primal_dt(A, C, sol, a):
    P, Y, L = sol.P, sol.Y, sol.L
    rho = 1.0 - a
    tol = REL * max(1.0, np.linalg.norm(P, 2))
    assert sym_eigs(P)[0] >= 1.0 - tol
    M = P @ A - Y @ C
    block = np.block([[rho**2 * P - np.eye(len(P)), M.T], [M, P]])
    assert sym_eigs(block)[0] >= -tol
    AL = A - L @ C
    assert sym_eigs(AL.T @ P @ AL - rho**2 * P)[-1] <= -1.0 + tol       # the guarantee
    assert np.abs(np.linalg.eigvals(AL)).max() < rho


def check_dual(A, C, W, a, discrete):
    assert W is not None and not W.flags.writeable
    assert np.trace(W) == pytest.approx(1.0, abs=1e-12)
    assert sym_eigs(W)[0] >= -DUAL_TOL
    assert np.linalg.norm(C @ W, 2) <= DUAL_TOL
    if discrete:
        G = A @ W @ A.T - (1.0 - a) ** 2 * W
    else:
        G = A @ W + W @ A.T + 2 * a * W
    assert sym_eigs(G)[0] >= -DUAL_TOL


CT_DETECTABLE = [[-0.5], [-1.0, -0.4], conj_pair(-0.3, 1.0)]
CT_NOT = [[0.3], [-1.0, 0.0], conj_pair(0.2, 1.0)]
DT_DETECTABLE = [[0.5], [-0.7, 0.2], conj_pair(0.6, 0.5)]
DT_NOT = [[1.2], [0.3, -1.0], conj_pair(0.9, 0.6)]


def unobs_eigs(eigs):
    return np.asarray(eigs, dtype=complex)


def max_unobs_re(eigs):
    return unobs_eigs(eigs).real.max()


def max_unobs_abs(eigs):
    return np.abs(unobs_eigs(eigs)).max()


# --------------------------------------------------------------------- continuous time
@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("eigs", CT_DETECTABLE)
def test_ct_detectable_primal_satisfies_lmi(seed, eigs):
    A, C = planted_pair(seed, 3, eigs)
    for a in (0.0, 0.5 * -max_unobs_re(eigs)):
        sol = detectability_lmi(A, C, decay_rate=a)
        assert sol.outcome.status.solved_like, sol.outcome.message
        assert sol.float_feasible and sol.dual_W is None
        assert not sol.P.flags.writeable and not sol.L.flags.writeable
        check_primal_ct(A, C, sol, a)
    assert detectability_dual(A, C).outcome.status.infeasible_like


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("eigs", CT_NOT)
def test_ct_not_detectable_primal_infeasible_dual_certifies(seed, eigs):
    A, C = planted_pair(seed, 3, eigs, p=2)
    sol = detectability_lmi(A, C)
    assert sol.outcome.status.infeasible_like and sol.P is None
    check_dual(A, C, sol.dual_W, 0.0, False)  # multiplier of the Lyapunov constraint
    dual = detectability_dual(A, C)
    assert dual.outcome.status.solved_like, dual.outcome.message
    check_dual(A, C, dual.W, 0.0, False)


def test_ct_rate_beyond_optimum_is_refuted():
    eigs = [-0.5, -2.0]
    A, C = planted_pair(7, 4, eigs)
    sol = detectability_lmi(A, C, decay_rate=0.7)
    assert sol.outcome.status.infeasible_like
    check_dual(A, C, sol.dual_W, 0.7, False)
    check_dual(A, C, detectability_dual(A, C, decay_rate=0.7).W, 0.7, False)


# --------------------------------------------------------------------- discrete time
@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("eigs", DT_DETECTABLE)
def test_dt_detectable_primal_satisfies_lmi(seed, eigs):
    A, C = planted_pair(10 + seed, 3, eigs)
    for a in (0.0, 0.5 * (1.0 - max_unobs_abs(eigs))):
        sol = detectability_lmi(A, C, decay_rate=a, discrete=True)
        assert sol.outcome.status.solved_like, sol.outcome.message
        check_primal_dt(A, C, sol, a)
    assert detectability_dual(A, C, discrete=True).outcome.status.infeasible_like


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("eigs", DT_NOT)
def test_dt_not_detectable_primal_infeasible_dual_certifies(seed, eigs):
    A, C = planted_pair(20 + seed, 3, eigs)
    sol = detectability_lmi(A, C, discrete=True)
    assert sol.outcome.status.infeasible_like and sol.P is None
    check_dual(A, C, sol.dual_W, 0.0, True)  # W = X' V^+ X from the block multiplier
    dual = detectability_dual(A, C, discrete=True)
    assert dual.outcome.status.solved_like, dual.outcome.message
    check_dual(A, C, dual.W, 0.0, True)


# --------------------------------------------------------------------- bisection
@pytest.mark.parametrize("eigs", [[-0.5, -1.5], conj_pair(-0.3, 0.8)])
def test_ct_bisection_brackets_known_optimum(eigs):
    A, C = planted_pair(3, 4, eigs)
    opt = -max_unobs_re(eigs)
    res = max_decay_rate_lmi(A, C, tol=1e-3)
    assert res.bounded and res.lower <= opt <= res.upper
    assert res.upper - res.lower <= 1e-3
    assert res.lower_solution.float_feasible
    check_primal_ct(A, C, res.lower_solution, res.lower)
    assert not res.upper_solution.float_feasible  # infeasible claim or failure


@pytest.mark.parametrize("eigs", [[0.5, -0.2], conj_pair(0.5, 0.6)])
def test_dt_bisection_brackets_known_optimum(eigs):
    A, C = planted_pair(4, 4, eigs)
    opt = 1.0 - max_unobs_abs(eigs)
    res = max_decay_rate_lmi(A, C, discrete=True, tol=1e-3)
    assert res.lower <= opt <= res.upper and res.upper - res.lower <= 1e-3
    check_primal_dt(A, C, res.lower_solution, res.lower)


def well_observable(A, C):
    """Precondition of the rate tests: sigma_min/sigma_max of the observability matrix."""
    n = len(A)
    sv = np.linalg.svd(np.vstack([C @ np.linalg.matrix_power(A, k) for k in range(n)]),
                       compute_uv=False)
    return sv[-1] / sv[0] > 0.05


@pytest.mark.parametrize("seed", range(2))
def test_observable_pair_feasible_at_every_rate_tried(seed):
    A, C = observable_pair(30 + seed, 4, p=2)
    assert well_observable(A, C)  # weakly observable pairs need huge P at moderate rates
    res = max_decay_rate_lmi(A, C, upper=2.0)
    assert not res.bounded and res.lower == 2.0
    assert all(step.feasible for step in res.steps) and len(res.steps) >= 3
    check_primal_ct(A, C, res.lower_solution, 2.0)


def test_observable_pair_default_cap_returns_consistent_bracket():
    A, C = observable_pair(5, 3)
    res = max_decay_rate_lmi(A, C)
    assert res.lower is not None and res.lower >= 1.0
    check_primal_ct(A, C, res.lower_solution, res.lower)
    if res.bounded:  # the solver gave up at a large rate: a failure or a claim, never a proof
        assert res.upper > res.lower
        assert not res.upper_solution.float_feasible


def test_dt_observable_pair_approaches_one():
    A, C = observable_pair(32, 4, p=2)
    assert well_observable(A, C)
    res = max_decay_rate_lmi(A, C, discrete=True, tol=1e-2)
    assert res.lower >= 0.9 and res.upper - res.lower <= 1e-2
    check_primal_dt(A, C, res.lower_solution, res.lower)
    if res.upper == 1.0:  # rho = 0 is infeasible a priori and never solved
        assert res.upper_solution is None
    else:  # near-deadbeat gains: the solver gave up or claimed infeasibility
        assert not res.upper_solution.float_feasible


def test_not_detectable_has_no_lower_end():
    A, C = planted_pair(8, 3, [0.4])
    res = max_decay_rate_lmi(A, C)
    assert res.lower is None and res.upper == 0.0 and len(res.steps) == 1
    check_dual(A, C, res.upper_solution.dual_W, 0.0, False)
    res = max_decay_rate_lmi(A, C, lower=-1.0, tol=1e-3)  # growth bound: optimum -0.4
    assert res.lower <= -0.4 <= res.upper


def test_bisection_compiles_once_and_is_dpp(monkeypatch):
    A, C = planted_pair(9, 3, [-0.5])
    for discrete in (False, True):
        assert _Primal(A, C, discrete).problem.is_dpp()
    calls = []
    original = cp.Problem._construct_chain

    def counting(self, *args, **kwargs):
        calls.append(1)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(cp.Problem, "_construct_chain", counting)
    res = max_decay_rate_lmi(A, C, tol=1e-2)
    assert len(res.steps) >= 6 and len(calls) == 1


# --------------------------------------------------------------------- plain baseline
def test_plain_sdp_is_the_naive_baseline():
    A, C = planted_pair(11, 4, [-0.5])
    sol = plain_detectability_sdp(A, C)
    assert sol.outcome.settings == ClarabelSettings.clarabel_defaults()
    assert len(sol.outcome.attempts) == 1
    assert sol.outcome.status is SolveStatus.SOLVED
    AL = A - sol.L @ C
    assert sym_eigs(AL.T @ sol.P + sol.P @ AL)[-1] < 0.0 and sym_eigs(sol.P)[0] > 0.0


# --------------------------------------------------------------------- bad input
def test_bad_input_raises_model_error():
    A, C = planted_pair(12, 2, [-0.5])
    with pytest.raises(ModelError, match="matrix A must be square"):
        detectability_lmi(A[:, :2], C)
    with pytest.raises(ModelError, match="matrix C"):
        detectability_lmi(A, C[:, :2])
    with pytest.raises(ModelError, match="matrix A must be finite"):
        detectability_dual(np.full_like(A, np.nan), C)
    with pytest.raises(ModelError, match="rho = 1 - a > 0"):
        detectability_lmi(A, C, decay_rate=1.0, discrete=True)
    with pytest.raises(ModelError, match="decay_rate must be finite"):
        detectability_lmi(A, C, decay_rate=float("inf"))
    with pytest.raises(ModelError, match="decay_rate must be a real number"):
        detectability_lmi(A, C, decay_rate="0.1")  # type: ignore[arg-type]
    with pytest.raises(ModelError, match="tol"):
        max_decay_rate_lmi(A, C, tol=0.0)
    with pytest.raises(ModelError, match="upper must exceed lower"):
        max_decay_rate_lmi(A, C, lower=1.0, upper=0.5)


@pytest.mark.parametrize("discrete", [False, True])
def test_size_based_cost_is_that_of_the_compiled_problem(discrete: bool) -> None:
    """The estimate from ``n`` and ``p`` alone counts the compiled problem's variables and
    PSD cones, which :func:`obscert.lmi.solver.solve` announces."""
    from obscert.lmi.detectability import detectability_lmi_cost
    from obscert.lmi.sdp_cost import sdp_cost_estimate

    rng = np.random.default_rng(3)
    for n, p in ((5, 2), (7, 3)):
        primal = _Primal(rng.standard_normal((n, n)), rng.standard_normal((p, n)), discrete)
        primal.rate.value = 0.5
        data, _, _ = primal.problem.get_problem_data(cp.CLARABEL)
        compiled = sdp_cost_estimate(int(data["c"].size), [int(k) for k in data["dims"].psd])
        assert detectability_lmi_cost(n, p, discrete=discrete) == compiled


def test_size_based_cost_rejects_bad_sizes() -> None:
    from obscert.lmi.detectability import detectability_lmi_cost

    for n, p in ((0, 1), (3, -1), (2.5, 1), (True, 1)):
        with pytest.raises(ModelError, match="n must be an integer"):
            detectability_lmi_cost(n, p)  # type: ignore[arg-type]
