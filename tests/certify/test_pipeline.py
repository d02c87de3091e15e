"""certify_detectability: verdicts on known cases, planted families, tampering, solver outcomes."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import obscert as oc
from obscert.certify.certificate import DetectabilityCertificate, Verdict, verify_certificate
from obscert.lmi.solver import SolveOutcome, SolveStatus
from obscert.models import single_channel_augmented, sins16
from obscert.testing.planted import planted_system

NEGATIVE = dict(alpha_gyro=(-0.001, -0.04, -0.025), alpha_accel=(-0.001, -0.04, -0.025))


def _closed_loop_ok(cert: DetectabilityCertificate) -> None:
    """Independent consequence of a detectable certificate: the spectrum of A - L C."""
    s = cert.system
    eig = np.linalg.eigvals(s.A - cert.L @ s.C)
    if s.discrete:
        assert np.max(np.abs(eig)) < cert.decay_rate
    else:
        assert np.max(eig.real) < -cert.decay_rate


# ----------------------------------------------------------------------------- seed paper
@pytest.mark.parametrize("params", [{}, {"angles": (0.0, 0.0, 0.0)}, NEGATIVE],
                         ids=["manoeuvre-C4", "stationary-C5", "negative-alphas"])
def test_sins16_detectable_cases(params):
    cert = oc.certify_detectability(sins16(**params))
    assert cert.verdict == "detectable" and cert.reason == ""
    assert cert.verification == "rigorous-float"
    assert cert.verify() and cert.verify(mode="exact")
    _closed_loop_ok(cert)
    assert cert.margins["robustness_radius"] > 0


def test_sins16_zero_markov_parameters_not_detectable_with_exact_witness_at_zero():
    sys = sins16(alpha_gyro=(0.0, 0.0, 0.0), alpha_accel=(0.0, 0.0, 0.0))
    cert = oc.certify_detectability(sys)
    assert cert.verdict == "not_detectable"
    w = cert.witness
    assert w.exact and w.rational is not None and Fraction(w.rational[0]) == 0
    assert cert.verification == "exact"
    # the witness, independently: A v = 0 and C v = 0 exactly in rationals
    v = [Fraction(x) for x in w.rational[1]]
    A = [[Fraction(float(a)) for a in row] for row in sys.A]
    C = [[Fraction(float(c)) for c in row] for row in sys.C]
    assert any(x != 0 for x in v)
    assert all(sum(a * x for a, x in zip(row, v)) == 0 for row in A)
    assert all(sum(c * x for c, x in zip(row, v)) == 0 for row in C)
    assert cert.verify()


@pytest.mark.parametrize("a, verdict", [(-0.01, "detectable"), (-0.5, "detectable"),
                                        (0.0, "not_detectable"), (0.01, "not_detectable"),
                                        (0.04, "not_detectable")])
def test_single_channel_equal_alphas(a, verdict):
    cert = oc.certify_detectability(single_channel_augmented(a, a))
    assert cert.verdict == verdict
    assert cert.verify()
    if verdict == "detectable":
        # the unobservable eigenvalue is a itself: no certificate can beat -a; the
        # bounded-real gain is certified at the requested rate, a faster structural pair is
        # the alternative
        assert 0 <= cert.decay_rate <= cert.best_decay_rate and 0 < cert.best_decay_rate < -a
        _closed_loop_ok(cert)
    else:
        assert cert.witness.eigenvalue.real == pytest.approx(a, abs=1e-12)


def test_decay_rate_beyond_the_unobservable_mode_is_refuted():
    sys = single_channel_augmented(-0.01, -0.01)
    ok = oc.certify_detectability(sys, decay_rate=0.005)
    assert ok.verdict == "detectable" and ok.decay_rate >= 0.005
    bad = oc.certify_detectability(sys, decay_rate=0.02)
    assert bad.verdict == "not_detectable"
    assert bad.witness.eigenvalue.real == pytest.approx(-0.01)
    assert verify_certificate(bad.to_json())


# ----------------------------------------------------------------------------- planted
def _planted(n, k, stable, discrete, log_spread, rng):
    if discrete:
        mags = rng.uniform(0.2, 0.8, k) if stable else rng.uniform(1.2, 2.0, k)
        eigs = mags * rng.choice([-1.0, 1.0], k)
    else:
        eigs = -rng.uniform(0.1, 1.0, k) if stable else rng.uniform(0.1, 1.0, k)
    return planted_system(n, eigs, spread=10.0**log_spread, dt=0.1 if discrete else None, rng=rng)


@pytest.mark.slow
@settings(max_examples=30, deadline=None)
@given(n=st.integers(2, 40), k_frac=st.floats(0.0, 0.6), log_spread=st.floats(0.0, 8.0),
       seed=st.integers(0, 2**32 - 1), stable=st.booleans(), discrete=st.booleans())
def test_planted_verdicts_match_truth(n, k_frac, log_spread, seed, stable, discrete):
    rng = np.random.default_rng(seed)
    k = int(round(k_frac * n))
    pl = _planted(n, k, stable, discrete, log_spread, rng)
    cert = oc.certify_detectability(pl.system)
    expected = "detectable" if (stable or k == 0) else "not_detectable"
    assert cert.verdict == expected, cert.reason
    assert cert.verify()
    if expected == "detectable":
        _closed_loop_ok(cert)


@pytest.mark.parametrize("discrete", [False, True])
def test_planted_n60_ill_scaled(discrete):
    rng = np.random.default_rng(61)
    pl = _planted(60, 15, True, discrete, 8.0, rng)
    cert = oc.certify_detectability(pl.system)
    assert cert.verdict == "detectable" and cert.verify()
    pl = _planted(60, 15, False, discrete, 8.0, rng)
    cert = oc.certify_detectability(pl.system)
    assert cert.verdict == "not_detectable" and cert.verify()


@pytest.mark.parametrize("offset", [-1e-6, -1e-9, -1e-12, 0.0, 1e-12, 1e-9, 1e-6])
def test_near_boundary_never_wrong(offset):
    """An unobservable eigenvalue at `offset`.  About the binary64 numbers (robust=False):
    right or inconclusive.  Robust: the verdict follows the bracket at data_rtol."""
    rng = np.random.default_rng(7)
    pl = planted_system(8, [offset, -0.5], rng=rng)
    cert = oc.certify_detectability(pl.system, robust=False)
    truth = "detectable" if offset < 0 else "not_detectable"
    assert cert.verdict in (truth, "inconclusive")
    if cert.verdict == "inconclusive":
        assert cert.reason
    else:
        assert cert.verify()
    rob = oc.certify_detectability(pl.system)
    b, tol = rob.distance, oc.DEFAULT_TOLERANCES.data_rtol
    assert 0.0 <= b.lower <= b.upper
    if offset >= 0:
        assert rob.verdict == "not_detectable"  # unstable or marginal: at rounding level
    if rob.verdict == "detectable":
        assert offset < 0 and b.lower > tol
    elif rob.verdict == "not_detectable":
        assert b.upper <= tol or rob.witness.exact
    else:
        assert b.lower <= tol < b.upper and "straddles" in rob.reason
    assert rob.verdict == "inconclusive" or rob.verify()
    if offset <= -1e-6:
        assert rob.verdict == "detectable"  # |offset| / ||[A_b; C_b]|| far above data_rtol
    if -1e-12 <= offset:
        assert rob.verdict == "not_detectable"  # far below data_rtol


def test_method_lmi_and_lyapunov_agree_on_planted():
    rng = np.random.default_rng(5)
    pl = planted_system(12, [-0.3, -0.7], spread=1e4, rng=rng)
    for method in ("lyapunov", "lmi", "auto"):
        for robust in (True, False):
            cert = oc.certify_detectability(pl.system, method=method, robust=robust)
            assert cert.verdict == "detectable" and cert.verify(), method
    assert oc.certify_detectability(pl.system, method="lmi", robust=False).solver.method == "lmi"
    rob = oc.certify_detectability(pl.system, method="lmi")
    assert any(a.startswith("lyapunov-lmi: verified") for a in rob.solver.attempts)


def test_exact_mode_verifies_in_rationals():
    cert = oc.certify_detectability(sins16(**NEGATIVE), exact=True, robust=False)
    assert cert.verdict == "detectable" and cert.verification == "exact"
    assert any("exact-structure" in a for a in cert.solver.attempts)
    # robust: the Lyapunov part is exact, the radius rigorous-float, and it says so
    rob = oc.certify_detectability(sins16(**NEGATIVE), exact=True)
    assert rob.verdict == "detectable" and rob.verification == "exact"
    modes = {how for claim, how in rob.proofs if claim.startswith("lower bound of the distance")}
    assert modes == {"rigorous-float"}
    assert rob.exact is not None and rob.exact.verdict == "detectable"
    assert any(n.startswith("exact procedure") for n in rob.notes) and rob.verify(mode="exact")


# test_tampered_certificates_fail, test_tampered_witness_fails and the certificate JSON
# round trip moved to tests/test_verify_certificate.py and tests/test_certificate.py


# ----------------------------------------------------------------------------- solver outcomes
def _fake_lmi(status: SolveStatus, raw: str, P=None, L=None, exc: Exception | None = None):
    from obscert.lmi import detectability as det

    def fake(A, C, **kw):
        if exc is not None:
            raise exc
        outcome = SolveOutcome(status=status, raw_status=raw, solver="CLARABEL", settings=None,
                               wall_time=0.0, solve_time=0.0, iterations=3, attempts=(),
                               message=status.value, versions={})
        return det.LmiSolution(outcome, P, None, L, 0.0, False)
    return fake


@pytest.mark.parametrize("status, raw", [
    (SolveStatus.INACCURATE, "AlmostSolved"),
    (SolveStatus.INFEASIBLE, "PrimalInfeasible"),
    (SolveStatus.INFEASIBLE_INACCURATE, "AlmostPrimalInfeasible"),
    (SolveStatus.ITERATION_LIMIT, "MaxIterations"),
    (SolveStatus.TIME_LIMIT, "MaxTime"),
    (SolveStatus.NUMERICAL_FAILURE, "NumericalError"),
    (SolveStatus.INSUFFICIENT_PROGRESS, "InsufficientProgress"),
    (SolveStatus.SOLVER_ERROR, "exception"),
])
def test_solver_outcomes_without_a_verified_point_are_inconclusive(monkeypatch, status, raw):
    from obscert.lmi import detectability as det

    monkeypatch.setattr(det, "detectability_lmi", _fake_lmi(status, raw))
    rng = np.random.default_rng(1)
    pl = planted_system(6, [-0.2], rng=rng)
    cert = oc.certify_detectability(pl.system, method="lmi", robust=False)
    assert cert.verdict == "inconclusive"
    assert status.name in cert.reason and cert.solver.raw_status == raw
    # robust: the bracket decides, whatever the LMI did; the LMI supplied no (P, L)
    rob = oc.certify_detectability(pl.system, method="lmi")
    assert rob.verdict == "detectable" and rob.P is None and rob.verify()


def test_solver_optimal_with_a_bad_point_is_rejected(monkeypatch):
    from obscert.lmi import detectability as det

    # unstable but observable: L = 0, P = I cannot certify anything
    sys = oc.LinearSystem([[1.0, 0.0], [1.0, -1.0]], [[0.0, 1.0]])
    monkeypatch.setattr(det, "detectability_lmi",
                        _fake_lmi(SolveStatus.SOLVED, "Solved", np.eye(2), np.zeros((2, 1))))
    cert = oc.certify_detectability(sys, method="lmi", robust=False)
    assert cert.verdict == "inconclusive"
    assert "not proven" in cert.reason and cert.solver.raw_status == "Solved"


def test_inaccurate_status_with_a_valid_point_is_accepted(monkeypatch):
    from obscert.lmi import detectability as det

    rng = np.random.default_rng(3)
    pl = planted_system(6, [-0.2], rng=rng)
    good = oc.certify_detectability(pl.system)
    bal = good.structure.balancing
    # hand the certify step a valid (P, L) in balanced, time-scaled coordinates
    t = float(2.0 ** round(np.log2(np.linalg.norm(bal.A, 2))))
    P_s = np.diag(bal.state_scale) @ good.P @ np.diag(bal.state_scale)
    L_s = (np.diag(1 / bal.state_scale) @ good.L @ np.diag(bal.output_scale)) / t
    monkeypatch.setattr(det, "detectability_lmi", _fake_lmi(SolveStatus.INACCURATE, "AlmostSolved", P_s, L_s))
    cert = oc.certify_detectability(pl.system, method="lmi", robust=False)
    assert cert.verdict == "detectable" and cert.solver.raw_status == "AlmostSolved"


# ----------------------------------------------------------------------------- inputs / max rate
@pytest.mark.parametrize("kwargs, match", [
    ({"method": "magic"}, "method"),
    ({"decay_rate": -1.0}, "decay_rate"),
    ({"decay_rate": float("nan")}, "decay_rate"),
    ({"decay_rate": "fast"}, "decay_rate"),
])
def test_bad_arguments(kwargs, match):
    with pytest.raises(oc.ModelError, match=match):
        oc.certify_detectability(single_channel_augmented(-0.1, -0.1), **kwargs)


def test_bad_discrete_rate():
    sys = oc.LinearSystem(np.diag([0.5, 0.2]), [[1.0, 0.0]], dt=1.0)
    with pytest.raises(oc.ModelError, match="rho"):
        oc.certify_detectability(sys, decay_rate=1.5)
    with pytest.raises(TypeError):
        oc.certify_detectability(np.eye(2))


# ----------------------------------------------------------------------------- fragile rank
def test_certificate_on_a_fragile_rank_says_so_and_keeps_its_verified_verdict():
    # x1 reaches y only through c = 1.5e-9, 1.5 x the rank threshold: a fragile rank 2
    sys = oc.LinearSystem([[-1.0, 1.5e-9], [1.5e-9, -0.5]], [[1.0, 0.0]])
    cert = oc.certify_detectability(sys)
    assert cert.structure.rank_evidence.fragile
    assert any(n.startswith("fragile rank") and "rank 1" in n for n in cert.notes)
    # the same certificate without the warning: same verdict, same certified rate
    calm = oc.certify_detectability(sys, tol=oc.Tolerances(gap_warn=1.2))
    assert not calm.structure.rank_evidence.fragile and calm.notes == ()
    assert cert.verdict == calm.verdict == Verdict.DETECTABLE and cert.verify()
    assert cert.decay_rate == calm.decay_rate and cert.reason == calm.reason == ""
    assert cert.to_dict()["notes"] == list(cert.notes)


def test_inconclusive_certificate_on_a_fragile_rank_names_it_in_the_reason():
    # issue 8: discrete n = 59, one mode planted at 1, spread 1.7e4 (structure route only:
    # the LMI at n = 59 takes minutes)
    pl = planted_system(59, [1.0], p=3, spread=1.7e4, dt=0.1, rng=np.random.default_rng(0))
    cert = oc.certify_detectability(pl.system, method="lyapunov", robust=False)
    assert cert.verdict == Verdict.INCONCLUSIVE
    assert "fragile rank" in cert.reason and any(n.startswith("fragile rank") for n in cert.notes)


# --------------------------------------------------------------------------- fast route
def _reference_fast(sys: oc.LinearSystem) -> dict:
    """The fast route's verdict, rate, margins and bracket rebuilt step by step through the
    public, fully validating entry points (every matrix checked again, nothing reused
    between steps): a slow reference for what ``certify_detectability(robust=False)``
    shares and skips."""
    import math

    from obscert.certify.lyapunov_pair import lyapunov_candidate, rate_estimate
    from obscert.distance.bracket import point_perturbation
    from obscert.distance.pair import scaled_pair
    from obscert.structure.exact import exact_observability
    from obscert.structure.observability import observability
    from obscert.verify import robustness_radius, verify_lyapunov, verify_witness_exact
    from obscert.verify.floating import down
    from obscert.verify.norms import norm2_upper

    rep = observability(sys)
    if rep.unobservable_eigenvalues.size and max(rep.unobservable_eigenvalues.real) > -1e-9:
        ex = exact_observability(sys.A, sys.C)
        assert ex.verdict == "not_detectable" and ex.witness is not None
        assert verify_witness_exact(sys.A, sys.C, *ex.witness).ok
        pair = scaled_pair(sys.A, sys.C, discrete=False)          # balanced afresh
        pert, _ = point_perturbation(sys, 0.0, pair=pair)
        assert pert is not None
        return dict(verdict="not_detectable", upper=pert.size, lower=0.0, norm=pair.norm)
    cand = lyapunov_candidate(rep, 0.0)
    rate = rate_estimate(sys, cand.P, cand.L, 0.0)
    chk = verify_lyapunov(sys.A, sys.C, cand.P, cand.L, decay_rate=rate, dt=sys.dt)
    assert chk.ok
    radius = robustness_radius(sys.A, sys.C, cand.P, cand.L, decay_rate=rate, dt=sys.dt)
    w = np.linalg.eigvalsh(cand.P)
    margins = {"p_lower_bound": chk.p_lower_bound,
               "residual_lower_bound": chk.residual_lower_bound,
               "evaluation_bound": chk.evaluation_bound, "margin": chk.margin,
               "cond_P": float(w[-1] / w[0]), "gain_norm": float(np.linalg.norm(cand.L, 2)),
               "robustness_radius": radius}
    bal = rep.balancing
    stacked = np.vstack([np.asarray(bal.A), np.asarray(bal.C)])
    d, e = np.asarray(bal.state_scale), np.asarray(bal.output_scale)
    big = max(float(np.max(d)), float(np.max(e)))
    lower = float(down(down(down(radius * float(np.min(d))) / big) / norm2_upper(stacked)))
    return dict(verdict="detectable", P=cand.P, L=cand.L, rate=rate, margins=margins,
                lower=lower, upper=math.inf, norm=float(np.linalg.norm(stacked, 2)))


@pytest.mark.slow
def test_fast_route_matches_its_slow_reference_on_the_benchmark_grid(same_bits) -> None:
    """The 400 sweep-benchmark points (three quarters detectable): verdicts, certificates,
    certified rates, margins and brackets of the fast route are those of the step-by-step
    reference, bit for bit."""
    from obscert.bench.sweep import FIXED, benchmark_grid

    verdicts = {"detectable": 0, "not_detectable": 0}
    for point in benchmark_grid(400):
        sys = sins16(**point, **FIXED)
        cert = oc.certify_detectability(sys, robust=False)
        ref = _reference_fast(sys)
        assert cert.verdict.value == ref["verdict"]
        verdicts[ref["verdict"]] += 1
        assert cert.distance.lower == ref["lower"] and cert.distance.upper == ref["upper"]
        assert cert.distance.norm == ref["norm"]
        if ref["verdict"] == "detectable":
            assert same_bits(cert.P, ref["P"]) and same_bits(cert.L, ref["L"])
            assert cert.decay_rate == ref["rate"]
            assert cert.margins == ref["margins"]
        else:
            assert cert.witness is not None and cert.witness.exact
    assert verdicts == {"detectable": 300, "not_detectable": 100}


# ---- the fast route does not start a large SDP on its own

def test_large_lmi_fallback_is_decided_by_size():
    from obscert.certify.pipeline import large_lmi_fallback
    from obscert.lmi.detectability import detectability_lmi_cost
    from obscert.lmi.sdp_cost import LARGE_SDP_FLOPS

    def sized(n: int, p: int) -> oc.LinearSystem:
        return oc.LinearSystem(-np.eye(n), np.ones((p, n)))

    for n, p in ((3, 2), (16, 6), (50, 5)):
        assert detectability_lmi_cost(n, p).flops < LARGE_SDP_FLOPS
        assert large_lmi_fallback(sized(n, p)) is None
    for n, p in ((64, 21), (120, 2), (1000, 2)):
        got = large_lmi_fallback(sized(n, p))
        assert got is not None and str(got).startswith("lmi: not run: a large SDP (")
        assert detectability_lmi_cost(n, p).describe() in str(got) and "method='lmi'" in str(got)
