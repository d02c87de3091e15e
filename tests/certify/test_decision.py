"""Tests of obscert.certify.decision: the bracket decision and the robust verdicts.

Tests of obscert.certify.decision: one decision of a bracket against data_rtol.

Robust verdicts of certify_detectability: decided by the proven distance bracket at
Tolerances.data_rtol (docs/guide/verdicts.md, the rules), with stored evidence that re-verifies.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import obscert as oc
from obscert.certify.certificate import DetectabilityCertificate, verify_certificate
from obscert.certify.decision import BracketDecision, decide_bracket
from obscert.distance.pair import pair_from_scales, shifted_matrix
from obscert.testing.planted import integer_block_system, planted_system

__all__ = []


@pytest.mark.parametrize(("lower", "upper", "expected"), [
    (1e-3, 2e-3, BracketDecision.PROVEN),
    (0.0, 1e-9, BracketDecision.REFUTED),       # upper == data_rtol refutes
    (1e-9, 1e-3, BracketDecision.STRADDLES),    # lower == data_rtol does not prove
    (0.0, math.inf, BracketDecision.STRADDLES),
    (2e-9, 1e-12, BracketDecision.REFUTED),     # a flawed bracket never becomes a proof
])
def test_decide_bracket(lower, upper, expected):
    assert decide_bracket(lower, upper, 1e-9) is expected


DATA_RTOL = oc.DEFAULT_TOLERANCES.data_rtol


def _perturbed_pair_is_not_detectable(cert: DetectabilityCertificate) -> None:
    """Independent check of a not_detectable verdict: apply the witness perturbation
    -r v^H / ||v||^2 to the scaled pair and find the unobservable mode in the region."""
    p = cert.witness.perturbation
    sys = cert.system
    pair = pair_from_scales(shifted_matrix(sys.A, cert.requested_rate, sys.discrete), sys.C,
                            p.state_scale, p.output_scale, p.time_scale, discrete=sys.discrete)
    A, C, n = np.asarray(pair.A), np.asarray(pair.C), sys.n
    lam, v = p.eigenvalue, np.asarray(p.vector)
    M = np.vstack([A - lam * np.eye(n), C])
    r = M @ v
    delta = -np.outer(r, v.conj()) / np.vdot(v, v).real
    Mp = M + delta
    assert np.linalg.norm(Mp @ v) <= 1e-12 * np.linalg.norm(M, 2)
    nu = np.linalg.norm(np.vstack([A, C]), 2)
    assert np.linalg.norm(delta, 2) / nu <= p.size * (1 + 1e-9) <= DATA_RTOL * (1 + 1e-9)
    assert (abs(lam) >= 1.0) if sys.discrete else (lam.real >= 0.0)


def _consistent(cert: DetectabilityCertificate, data_rtol: float = DATA_RTOL) -> None:
    b = cert.distance
    assert b is not None and 0.0 <= b.lower <= b.upper
    if cert.verdict == "detectable":
        assert b.lower > data_rtol and cert.robust is not None and cert.verify()
    elif cert.verdict == "not_detectable":
        assert cert.verify()
        if not cert.witness.exact:
            assert b.upper <= data_rtol and cert.witness.backward_error == b.upper
    else:
        assert b.lower <= data_rtol < b.upper
        assert "straddles" in cert.reason and "data_rtol" in cert.reason


# ----------------------------------------------------------------------------- planted families
@pytest.mark.parametrize("dt", [None, 0.1])
@pytest.mark.parametrize("kind", ["stable", "unstable", "marginal"])
def test_planted_modes(dt, kind):
    rng = np.random.default_rng(["stable", "unstable", "marginal"].index(kind) + (10 if dt else 0))
    for _ in range(3):
        n = int(rng.integers(4, 16))
        if dt is None:
            mode = {"stable": -0.3, "unstable": 0.4, "marginal": 0.0}[kind]
        else:
            mode = {"stable": 0.6, "unstable": 1.3, "marginal": 1.0}[kind]
        pl = planted_system(n, [mode, 0.5 if dt else -0.5], p=2, spread=10.0 ** rng.uniform(0, 6),
                            dt=dt, rng=rng)
        cert = oc.certify_detectability(pl.system)
        _consistent(cert)
        assert cert.verdict == ("detectable" if kind == "stable" else "not_detectable"), cert.reason
        if cert.verdict == "not_detectable" and not cert.witness.exact:
            _perturbed_pair_is_not_detectable(cert)


@pytest.mark.parametrize("dt", [None, 0.1])
@pytest.mark.parametrize("k", [-3, -2, -1, 0, 1, 2, 3])
def test_modes_at_distances_around_data_rtol(dt, k):
    """An unobservable mode at 10^k data_rtol inside the boundary: never a wrong verdict,
    inconclusive only where the bracket straddles, and decided 1000x away."""
    rng = np.random.default_rng(1000 + k + (0 if dt is None else 50))
    eps = 10.0**k * DATA_RTOL
    mode = 1.0 - eps if dt else -eps
    pl = planted_system(10, [mode, 0.3 if dt else -0.3], p=2, spread=1e3, dt=dt, rng=rng)
    cert = oc.certify_detectability(pl.system)
    _consistent(cert)
    if cert.verdict == "not_detectable":
        _perturbed_pair_is_not_detectable(cert)
    if k == 3:
        assert cert.verdict == "detectable"
    if k == -3:
        assert cert.verdict == "not_detectable"


# ----------------------------------------------------------------------------- data_rtol
def test_data_rtol_moves_the_verdict_as_the_rules_say():
    sys = oc.LinearSystem(np.diag([-2.0, -0.5]), [[1.0, 0.0]])
    b = oc.certify_detectability(sys).distance
    assert b.upper * b.norm == pytest.approx(0.5, rel=1e-9)
    lo = oc.certify_detectability(sys, tol=oc.Tolerances(data_rtol=b.lower / 2))
    assert lo.verdict == "detectable"
    _consistent(lo, b.lower / 2)
    hi = oc.certify_detectability(sys, tol=oc.Tolerances(data_rtol=min(0.9, 2 * b.upper)))
    assert hi.verdict == "not_detectable" and hi.witness.perturbation is not None
    _consistent(hi, min(0.9, 2 * b.upper))
    if b.lower < b.upper:
        mid = math.sqrt(b.lower * b.upper)
        inc = oc.certify_detectability(sys, tol=oc.Tolerances(data_rtol=mid))
        assert inc.verdict == "inconclusive"
        assert f"data_rtol < {oc.tolerances.fmt_lower(inc.distance.lower)}" in inc.reason


def test_tolerances_data_rtol_default_and_validation():
    assert oc.Tolerances().data_rtol == oc.Tolerances().rank_rtol
    assert oc.Tolerances(rank_rtol=1e-6).data_rtol == 1e-6
    assert oc.Tolerances().with_(rank_rtol=1e-7).data_rtol == 1e-7
    assert oc.Tolerances(data_rtol=1e-3).with_(rank_rtol=1e-7).data_rtol == 1e-3
    for bad in (-1.0, 1.0, float("nan"), "1e-3"):
        with pytest.raises(oc.ModelError, match="data_rtol"):
            oc.Tolerances(data_rtol=bad)


# ----------------------------------------------------------------------------- robust=False
def test_robust_false_keeps_the_fast_route():
    sys = oc.models.sins16()
    cert = oc.certify_detectability(sys, robust=False)
    assert cert.verdict == "detectable" and cert.verify() and cert.data_rtol is None
    assert cert.robust is None and any("binary64" in n for n in cert.notes)
    b = cert.distance
    assert 0.0 < b.lower <= b.upper == math.inf  # no witness search on the fast route
    rob = oc.certify_detectability(sys)
    assert rob.distance.lower > 1e3 * b.lower  # the robust radius, orders of magnitude above
    refuted = oc.certify_detectability(oc.models.single_channel_augmented(0.01, 0.01), robust=False)
    assert refuted.verdict == "not_detectable" and refuted.verify()
    assert 0.0 == refuted.distance.lower <= refuted.distance.upper < 1e-12  # witness at its mode


# ----------------------------------------------------------------------------- JSON, tampering
@pytest.fixture(scope="module")
def robust_pair():
    det = oc.certify_detectability(planted_system(8, [-0.4], p=2, spread=1e3,
                                                  rng=np.random.default_rng(4)).system)
    nod = oc.certify_detectability(planted_system(8, [0.0, -0.4], p=2, spread=1e3,
                                                  rng=np.random.default_rng(4)).system)
    assert det.verdict == "detectable" and nod.verdict == "not_detectable"
    assert det.robust is not None and nod.witness.perturbation is not None
    return det, nod


def test_json_round_trip_re_verifies(robust_pair):
    for cert in robust_pair:
        back = DetectabilityCertificate.from_json(cert.to_json())
        assert back.verdict == cert.verdict and back.data_rtol == cert.data_rtol
        assert (back.distance.lower, back.distance.upper) == (cert.distance.lower,
                                                              cert.distance.upper)
        assert back.verify() and verify_certificate(cert.to_json())
        json.loads(cert.to_json())


def _edit(cert, change):
    d = json.loads(cert.to_json())
    change(d)
    return json.dumps(d)


@pytest.fixture(scope="module")
def bounded_real_det():
    """A discrete-time certificate: one gain's radius attains the distance, so the evidence
    is the bounded-real certificate."""
    det = oc.certify_detectability(planted_system(8, [0.4], p=2, spread=1e3, dt=0.1,
                                                  rng=np.random.default_rng(4)).system)
    assert det.verdict == "detectable" and det.robust is not None
    assert det.robust.kind == "bounded-real"
    return det


def test_level_set_evidence_is_re_proven_and_tampering_fails(robust_pair):
    det, _ = robust_pair
    assert det.robust.kind == "level-set" and det.robust.lines is not None
    assert det.distance.lower_kind.value == "level-set"
    assert verify_certificate(det.to_json())

    def raised_level(d):
        q = d["robust"]["levels"]["hex"]
        q[0] = (float.fromhex(q[0]) * 16).hex()  # a crossed level does not verify

    def fewer_lines(d):
        for key in ("lines", "levels"):
            d["robust"][key]["hex"] = d["robust"][key]["hex"][::2]
            d["robust"][key]["shape"] = [len(d["robust"][key]["hex"])]

    def bigger_lower(d):
        d["robust"]["lower"] = (float.fromhex(d["robust"]["lower"]) * 1.5).hex()

    def unsorted_lines(d):
        x = d["robust"]["lines"]["hex"]
        x[0], x[1] = x[1], x[0]

    for change in (raised_level, fewer_lines, bigger_lower, unsorted_lines):
        chk = verify_certificate(_edit(det, change))
        assert not chk and chk.reason, change.__name__
    assert "malformed evidence" in verify_certificate(_edit(det, unsorted_lines)).reason


def test_level_set_evidence_re_checks_without_any_solver(robust_pair, monkeypatch):
    import scipy.linalg
    import scipy.optimize

    import obscert.distance.gamma_iteration as robust_mod
    import obscert.lmi.detectability as lmi_mod

    det, _ = robust_pair
    text = det.to_json()

    def refuse(*args, **kwargs):
        raise AssertionError("a solver or a search ran during the re-check")

    for mod, name in ((scipy.linalg, "solve_continuous_are"), (scipy.optimize, "minimize"),
                      (robust_mod, "robust_certificate"), (lmi_mod, "detectability_lmi")):
        monkeypatch.setattr(mod, name, refuse)
    chk = verify_certificate(text)
    assert chk.ok, chk.reason


def test_tampered_robust_certificate_fails(robust_pair, bounded_real_det):
    _, nod = robust_pair
    det = bounded_real_det

    def bigger_delta(d):
        d["robust"]["delta"] = (float.fromhex(d["robust"]["delta"]) * 4).hex()

    def y_entry(d):
        d["robust"]["Y"]["hex"][0] = (-1.0).hex()

    def no_robust(d):
        d["robust"] = None

    def coarse_data(d):
        d["data_rtol"] = (0.9).hex()  # claims a precision the radius does not cover

    def scale_not_power_of_two(d):
        d["robust"]["state_scale"]["hex"][0] = (3.0).hex()

    for change in (bigger_delta, y_entry, no_robust, coarse_data, scale_not_power_of_two):
        chk = verify_certificate(_edit(det, change))
        assert not chk and chk.reason, change.__name__
    chk = verify_certificate(_edit(det, scale_not_power_of_two))
    assert "malformed evidence" in chk.reason and "power" in chk.reason

    def smaller_size(d):
        d["witness"]["perturbation"]["size"] = (1e-30).hex()

    def fine_data(d):
        d["data_rtol"] = (1e-20).hex()

    def moved_eigenvalue(d):
        d["witness"]["perturbation"]["eigenvalue"][0] = (-0.5).hex()

    for change in (smaller_size, fine_data, moved_eigenvalue):
        assert not verify_certificate(_edit(nod, change)), change.__name__
    with pytest.raises(oc.VerificationError, match="kind"):
        verify_certificate(_edit(det, lambda d: d["robust"].update(kind="magic")))


# ----------------------------------------------------------------------------- decay rates
def test_requested_rates_pose_the_shifted_problem():
    sys = oc.models.single_channel_augmented(-0.1, -0.1)
    ok = oc.certify_detectability(sys, decay_rate=0.05)
    assert ok.verdict == "detectable" and ok.decay_rate >= 0.05 and ok.verify()
    bad = oc.certify_detectability(sys, decay_rate=0.2)
    assert bad.verdict == "not_detectable" and bad.verify()
    assert bad.witness.eigenvalue.real == pytest.approx(-0.1, abs=1e-9)
    dsys = oc.LinearSystem(np.diag([0.5, 0.9]), [[1.0, 0.0]], dt=1.0)
    assert oc.certify_detectability(dsys, decay_rate=0.95).verdict == "detectable"
    slow = oc.certify_detectability(dsys, decay_rate=0.8)
    assert slow.verdict == "not_detectable" and slow.verify()
    assert abs(slow.witness.eigenvalue) == pytest.approx(0.9, abs=1e-9)


# ----------------------------------------------------------------------------- a hard integer model
@pytest.mark.slow
def test_integer_model_n100_two_outputs_ends_with_a_bracket():
    sys = integer_block_system(100, 2, 3, 1)
    cert = oc.certify_detectability(sys)
    _consistent(cert)
    assert cert.verdict == "detectable"
    # no SDP ran (the former LMI fallback took minutes); its time is a benchmark's business
    assert not any(a.startswith("lmi") for a in cert.solver.attempts)
    d = cert.distance
    assert d.lower >= 0.1 * d.upper
    # the first certificate pass stops near the witness and skips the fixed-gain fallback;
    # the covering decides; the structural P is definite only on paper (its unobservable
    # block is at rounding level), so the structural gain with the closed loop's Lyapunov
    # matrix supplies (P, L), and the Kalman gain is not needed
    assert "fallback not tried" in d.lower_method
    assert cert.robust.kind == "covering"
    assert cert.P is not None and "P and L by structure-gain" in cert.solver.method
    assert any(a.startswith("lyapunov-structure+riccati: P > 0 not proven")
               for a in cert.solver.attempts)
    assert not any(a.startswith("lyapunov-kalman") for a in cert.solver.attempts)


# ----------------------------------------------------------------------------- loose brackets
@pytest.mark.parametrize("index", [4993, 5440, 3408, 5992, 6936, 3342, 6456])
def test_single_output_systems_get_a_sharp_bracket(index):
    """Planted single-output systems of the reliability run (seed 2949191466) whose one-gain
    radius was below 1 % of the distance: the level sets now sharpen the decided bracket
    to their target (0.9 of the upper bound)."""
    from obscert.bench.reliability_cases import make_case

    case = make_case(2949191466, index, 1e-9)
    cert = oc.certify_detectability(case.system)
    _consistent(cert)
    d = cert.distance
    assert cert.verdict == "detectable"
    assert d.lower >= 0.89 * d.upper  # was 0.0007 .. 0.008 with the certificate alone
    assert d.lower >= case.truth_lower  # never below what the construction guarantees
    assert d.level_set_lower >= d.lower and cert.robust.kind == "level-set"
    assert cert.P is not None and cert.L is not None  # a Lyapunov pair still verifies


# --------------------------------------------------------- the (P, L) the guarantee is about
def _sampled_stability_radius(A_b, C_b, L_b, discrete, points=4000):
    """``1 / max_w ||(zI - F)^-1 [I, -L]||_2`` over a grid of the boundary: an *upper*
    estimate of the complex stability radius of the gain (sampling misses peaks)."""
    n = A_b.shape[0]
    F = A_b - L_b @ C_b
    B = np.hstack([np.eye(n), -L_b])
    if discrete:
        zs = np.exp(1j * np.linspace(0.0, np.pi, points))
    else:
        scale = max(1.0, np.abs(np.linalg.eigvals(F)).max())
        zs = 1j * np.concatenate([[0.0], np.geomspace(1e-6, 1e3, points) * scale])
    worst = max(np.linalg.norm(np.linalg.solve(z * np.eye(n) - F, B), 2) for z in zs)
    return 1.0 / worst


@pytest.mark.parametrize("model", ["sins16", "planted-discrete"])
def test_bounded_real_lower_end_puts_its_gain_in_cert_L(model):
    """When the bounded-real certificate proves the lower end, ``cert.L`` is its gain in the
    original coordinates and ``cert.P`` its verified Lyapunov matrix; the gain's proven
    radius is in the margins, and an independent estimate of the gain's stability radius on
    the bracket's pair is never below it."""
    if model == "sins16":
        from obscert.models import sins16

        sys = sins16(alpha_gyro=(-0.001, -0.04, -0.025), alpha_accel=(-0.001, -0.04, -0.025))
    else:
        sys = planted_system(10, [0.5], p=2, spread=1e3, dt=0.1,
                             rng=np.random.default_rng(4)).system
    cert = oc.certify_detectability(sys)
    _consistent(cert)
    assert cert.robust.kind == "bounded-real"
    assert "P and L by robust" in cert.solver.method
    d, e = np.asarray(cert.robust.state_scale), np.asarray(cert.robust.output_scale)
    L_from_evidence = (d[:, None] * np.asarray(cert.robust.L)) / e[None, :]
    assert np.allclose(cert.L, L_from_evidence, rtol=1e-12, atol=0.0)
    assert cert.margins["gain_radius_relative"] == cert.distance.lower
    assert 0.0 < cert.margins["gain_radius"]
    A_b, C_b = cert.distance.balanced_pair(sys)
    L_b = (np.asarray(cert.L) / d[:, None]) * e[None, :]
    sampled = _sampled_stability_radius(A_b, C_b, L_b, sys.discrete) / cert.distance.norm
    assert cert.margins["gain_radius_relative"] <= sampled
    # the original-coordinate radius likewise, against the same estimate on (A, C, L) itself
    sampled_original = _sampled_stability_radius(np.asarray(sys.A), np.asarray(sys.C),
                                                 np.asarray(cert.L), sys.discrete)
    assert cert.margins["gain_radius"] <= sampled_original
    assert cert.alternative is None or cert.alternative.route == "structure+riccati"
    back = DetectabilityCertificate.from_json(cert.to_json())
    assert np.array_equal(back.L, cert.L) and verify_certificate(cert.to_json()).ok


def test_structural_pair_kept_as_the_alternative_only_when_faster():
    from obscert.models import sins16

    sys = sins16(alpha_gyro=(-0.001, -0.04, -0.025), alpha_accel=(-0.001, -0.04, -0.025))
    cert = oc.certify_detectability(sys)
    tried = [a for a in cert.solver.attempts if a.startswith("lyapunov-structure+riccati")]
    assert len(tried) == 1 and "verified" in tried[0]
    if cert.alternative is not None:
        assert "kept as the alternative" in tried[0]
        assert cert.alternative.decay_rate > cert.decay_rate
        assert oc.verify_lyapunov(sys.A, sys.C, cert.alternative.P, cert.alternative.L,
                                  decay_rate=cert.alternative.decay_rate).ok
    else:
        assert "not kept" in tried[0]


def test_covering_lower_end_says_no_single_gain_carries_it(monkeypatch):
    from obscert.bench.reliability_cases import make_case
    from obscert.distance import bracket as robust_route

    sys = make_case(2949191466, 4993, 1e-9).system
    with monkeypatch.context() as mp:  # without the level sets, which decide it first
        mp.setattr(robust_route, "LEVEL_SET_MAX_STATES", 0)
        cert = oc.certify_detectability(sys)
    assert cert.robust.kind == "covering"
    assert any("no single gain carries" in n for n in cert.notes)
    assert "gain_radius" not in cert.margins
    claims = dict(cert.proofs)
    assert claims["lower bound of the distance to non-detectability (covering of the unstable "
                  "region)"] == "rigorous-float"
    # the level sets, the default there, are named the same way
    cert = oc.certify_detectability(sys)
    assert cert.robust.kind == "level-set"
    assert any("no single gain carries" in n for n in cert.notes)
    claims = dict(cert.proofs)
    assert claims["lower bound of the distance to non-detectability (level sets over the "
                  "closed right half-plane)"] == "rigorous-float"


def test_exact_true_names_the_exact_verification():
    from obscert.models import sins16

    sys = sins16(alpha_gyro=(-0.001, -0.04, -0.025), alpha_accel=(-0.001, -0.04, -0.025))
    cert = oc.certify_detectability(sys, exact=True)
    assert cert.verdict == "detectable" and cert.verification == "exact"
    claims = dict(cert.proofs)
    assert claims["Lyapunov pair (P, L) at the certified decay rate"] == "exact"
    assert claims["rank and stability of the exact structure of the binary64 data"] == "exact"
    assert verify_certificate(cert.to_json()).mode == "exact"


# ----------------------------------------------------------------- the pure decision
def _facts(exact_witness=None):
    from obscert.certify.decision import Facts

    return Facts(None, None, False, False, "", exact_witness, (), None, ())


def _bracket(lower: float, upper: float):
    from obscert.distance.bracket import DistanceBracket

    return DistanceBracket(lower, upper, 1.0, np.ones(2), 0j, "test", "test")


@pytest.mark.parametrize(("lower", "upper", "verdict"), [
    (1e-3, 2e-3, "detectable"),
    (0.0, 1e-9, "not_detectable"),
    (1e-12, 1e-3, "inconclusive"),
    (2e-9, 1e-12, "not_detectable"),   # a flawed bracket never becomes a proof
])
def test_decide_is_the_bracket_rule(lower: float, upper: float, verdict: str) -> None:
    from obscert.certify.decision import decide

    assert decide(_facts(), _bracket(lower, upper), 1e-9) == verdict


def test_an_exact_witness_refutes_whatever_the_bracket_says() -> None:
    from obscert.certify.decision import decide

    sys = oc.LinearSystem([[0.0, 0.0], [0.0, -1.0]], [[0.0, 1.0]])  # lambda = 0 unobservable
    cert = oc.certify_detectability(sys, exact=True)
    assert cert.verdict == "not_detectable" and cert.witness is not None and cert.witness.exact
    assert decide(_facts(cert.witness), _bracket(1e-3, 2e-3), 1e-9) == "not_detectable"


@pytest.mark.parametrize("robust", [True, False])
def test_one_bracket_driver_call_per_certificate_with_the_stated_budget(monkeypatch, robust):
    import obscert.certify.pipeline as pipeline
    from obscert.distance.bracket import BracketBudget

    calls = []
    original = pipeline.measure_bracket

    def spy(sys, rate, data_rtol, budget):
        calls.append((rate, data_rtol, budget))
        return original(sys, rate, data_rtol, budget)

    monkeypatch.setattr(pipeline, "measure_bracket", spy)
    tol = oc.Tolerances(covering_evaluations=1234, refine_evaluations=56,
                        level_set_evaluations=78, level_set_refine_evaluations=9)
    oc.certify_detectability(oc.models.sins16(), tol=tol, robust=robust)
    if not robust:
        assert calls == []   # the fast route measures its cheap bracket only
        return
    assert calls == [(0.0, tol.data_rtol, BracketBudget(1234, 56, 78, 9))]


def test_both_routes_use_the_one_candidate_finder(monkeypatch):
    import obscert.certify.decision as decision
    import obscert.certify.pipeline as pipeline
    from obscert.certify.certificate import Step

    steps = []
    for module in (decision, pipeline):
        original = module.find_verified_pair

        def spy(*args, _original=original, **kwargs):
            steps.append(kwargs.get("step", Step.CANDIDATE))
            return _original(*args, **kwargs)

        monkeypatch.setattr(module, "find_verified_pair", spy)
    sys = oc.models.sins16()
    oc.certify_detectability(sys, robust=False)
    oc.certify_detectability(sys)
    assert steps == [Step.CANDIDATE, Step.LYAPUNOV]
