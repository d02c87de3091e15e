"""Tests of obscert.distance.bracket: the bracket, its value type and its driver.

Distance bracket: lower <= upper always, tight on planted and INS models, marginal modes
at rounding level, JSON round trip, frozen results.

The robust route's passes: a weak certificate is sought only when the global bounds (level
sets in continuous time, the covering) do not decide, and the bracket stays proven (lower <=
upper) whichever evidence gives it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from obscert.bench.reliability_cases import make_case
from obscert.distance import bracket as robust_route
from obscert.distance.bracket import (
    CERT_FLOOR,
    LEVEL_SET_TARGET,
    BracketBudget,
    DistanceBracket,
    LowerBoundMethod,
    distance_to_non_detectability,
    measure_bracket,
    witness_after_covering,
)
from obscert.distance.evidence import check_robust_evidence
from obscert.distance.hinf_riccati import hinf_riccati
from obscert.distance.pair import scaled_pair
from obscert.errors import ModelError
from obscert.models import ned15, sins16
from obscert.system import LinearSystem
from obscert.testing import planted_system

__all__ = []


def _best_single_gain_radius(sys, upper):
    """1/gamma* relative to nu by bisection on the H-infinity Riccati equation: the
    largest stability radius r(L) any one gain attains (an upper limit for the lower bound)."""
    pair = scaled_pair(sys.A, sys.C, discrete=sys.discrete)
    A, C = np.asarray(pair.A), np.asarray(pair.C)
    nu = np.linalg.norm(np.vstack([A, C]), 2)
    lo = 0.5 / (upper * nu)
    hi = 2.0 * lo
    while hinf_riccati(A, C, hi, discrete=sys.discrete) is None:
        lo, hi = hi, 2.0 * hi
        assert hi < 1e15
    for _ in range(40):
        mid = math.sqrt(lo * hi)
        if hinf_riccati(A, C, mid, discrete=sys.discrete) is None:
            lo = mid
        else:
            hi = mid
    return 1.0 / hi / nu


@pytest.mark.slow
@pytest.mark.parametrize("dt,seed", [(None, 101), (0.1, 202)])
def test_planted_detectable_families_reach_the_best_single_gain_radius(dt, seed, family):
    ratios = []
    for sys in family(dt, seed, 8):
        fast = distance_to_non_detectability(sys, refine=False)
        assert 0.0 < fast.lower <= fast.upper < math.inf
        assert fast.lower == fast.certificate_lower and fast.covering_stopped == "not run"
        assert fast.lower_method.startswith("certificate")
        best = _best_single_gain_radius(sys, fast.upper)
        assert fast.lower <= best * (1 + 1e-6)  # r(L) <= 1/gamma* for every gain
        assert fast.lower >= 0.9 * best
        ratios.append(fast.ratio)
    if dt is not None:
        assert min(ratios) >= 0.9  # discrete time: one gain attains the distance


@pytest.mark.slow
@pytest.mark.parametrize("dt,seed", [(None, 101), (None, 303), (0.1, 202)])
def test_family_ratio_targets(dt, seed, family):
    """Targets on planted families: median lower/upper >= 0.5, worst >= 0.01; continuous
    time, where one gain's radius is often far below d, the level sets reach (a hair below)
    0.9 of the upper bound on every system."""
    ratios = []
    for sys in family(dt, seed, 12):
        b = distance_to_non_detectability(sys)
        assert 0.0 < b.lower <= b.upper < math.inf
        assert b.lower >= b.certificate_lower and b.lower >= b.covering_lower
        assert b.lower >= b.level_set_lower
        if dt is None and b.lower_kind is not LowerBoundMethod.BOUNDED_REAL:
            assert b.lower_kind is LowerBoundMethod.LEVEL_SET
        ratios.append(b.ratio)
    assert np.median(ratios) >= 0.5
    assert min(ratios) >= 0.01
    if dt is None:  # claimed at the target times the witness's bound, a hair below 0.9
        assert min(ratios) >= 0.899


@pytest.mark.parametrize("dt,eigs", [(None, [0.0, -0.4]), (None, [0.3]), (0.1, [1.0, 0.2]),
                                     (0.1, [1.2])])
def test_marginal_and_unstable_unobservable_modes(dt, eigs):
    sys = planted_system(14, eigs, p=3, spread=1e5, dt=dt, rng=np.random.default_rng(9)).system
    b = distance_to_non_detectability(sys)
    assert b.lower <= b.upper < 1e-13
    assert b.certificate_lower == 0.0 and "no robust certificate" in b.lower_method
    assert b.lower < 1e-13
    assert abs(b.minimiser - eigs[0]) < 1e-10


@pytest.mark.parametrize("name,sys,floor", [
    ("sins16", sins16(), 0.1),
    ("sins16-negative", sins16(alpha_gyro=[-0.001, -0.04, -0.025],
                               alpha_accel=[-0.001, -0.04, -0.025]), 0.5),
    ("ned15-finite-tau", ned15(math.pi / 4, tau_gyro=3600.0, tau_accel=1800.0), 0.5),
])
def test_ins_models(name, sys, floor):
    b = distance_to_non_detectability(sys)
    assert b.lower <= b.upper and b.ratio >= floor, (name, b.lower, b.upper)
    assert b.scaling.shape == (sys.n,)


def test_hand_derived_bracket_of_a_diagonal_pair():
    """A = diag(-2, -0.5), C = [1, 0]: d = 0.5 (the unobservable mode at distance 0.5 from
    the imaginary axis); one gain attains it, so the bracket closes up to the back-off."""
    sys = LinearSystem(np.diag([-2.0, -0.5]), [[1.0, 0.0]])
    b = distance_to_non_detectability(sys)
    assert b.upper * b.norm == pytest.approx(0.5, rel=1e-12)
    assert 0.9 * b.upper <= b.lower <= b.upper


def test_json_round_trip_and_immutability():
    sys = planted_system(6, [-0.5], p=2, rng=np.random.default_rng(1)).system
    b = distance_to_non_detectability(sys)
    text = json.dumps(b.to_dict(), allow_nan=False)
    back = DistanceBracket.from_dict(json.loads(text))
    assert (back.lower, back.upper, back.norm, back.minimiser) == (b.lower, b.upper, b.norm,
                                                                   b.minimiser)
    assert np.array_equal(back.scaling, b.scaling)
    assert back.lower_method == b.lower_method
    assert back.lower_kind is b.lower_kind and back.level_set_lower == b.level_set_lower
    # a bracket stored without the typed method reads it from its description
    old = {k: v for k, v in json.loads(text).items() if k != "lower_kind"}
    assert DistanceBracket.from_dict(old).lower_kind is b.lower_kind
    with pytest.raises(AttributeError):
        b.lower = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        b.scaling[0] = 2.0
    with pytest.raises(ModelError, match="missing key"):
        DistanceBracket.from_dict({"lower": 0.0})


def test_bad_arguments():
    with pytest.raises(ModelError, match="LinearSystem"):
        distance_to_non_detectability(np.eye(2))  # type: ignore[arg-type]
    with pytest.raises(ModelError, match="Tolerances"):
        distance_to_non_detectability(LinearSystem(np.eye(1), [[1.0]]), tolerances=1e-9)  # type: ignore[arg-type]


_PROBLEMS = Path(__file__).resolve().parents[2] / "problems"
_BUNDLED = sorted((_PROBLEMS / "paper").glob("*.toml")) + sorted((_PROBLEMS / "ned15").glob("*.toml"))


@pytest.mark.parametrize("path", _BUNDLED, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_bundled_problems_get_a_sharp_bracket(path):
    """The paper's models and ned15: every detectable verdict carries lower/upper >= 0.1;
    every refuted one a witness within the data's precision (its lower bound is 0: the
    witness decides, the distance is at rounding level)."""
    from obscert.problems import evaluate_problem, load_problem

    out = evaluate_problem(load_problem(path))
    cert = out.certificate
    d = cert.distance
    assert 0.0 <= d.lower <= d.upper
    if cert.verdict == "detectable":
        assert d.lower >= 0.1 * d.upper, (d.lower, d.upper)
    else:
        assert cert.verdict == "not_detectable" and d.upper <= cert.data_rtol


@pytest.mark.parametrize("params", [{}, {"alpha_gyro": (-0.001, -0.04, -0.025),
                                         "alpha_accel": (-0.002, -0.03, -0.05)}],
                         ids=["printed", "negative-rates"])
def test_sins16_models_get_a_sharp_bracket(params):
    import obscert as oc

    cert = oc.certify_detectability(sins16(**params))
    d = cert.distance
    assert cert.verdict == "detectable" and cert.verify()
    assert d.lower >= 0.1 * d.upper, (d.lower, d.upper)


def test_witness_after_covering_keeps_the_smaller_proven_witness():
    import dataclasses

    from obscert.distance.covering import covering_lower_bound
    from obscert.distance.witness_bound import witness_upper_bound

    pl = planted_system(8, [-0.2], p=1, spread=1e2, rng=np.random.default_rng(41))
    pair = scaled_pair(pl.system.A, pl.system.C, discrete=False)
    witness = witness_upper_bound(pair)
    covering = covering_lower_bound(pair, witness.upper_abs, target_ratio=0.5,
                                    max_evaluations=2000)
    assert covering.lower <= witness.upper
    kept = witness_after_covering(pair, witness, covering)
    assert kept.upper <= witness.upper and covering.lower <= kept.upper
    # no candidate centres, or none below the first search's estimate: the same object
    assert witness_after_covering(pair, witness, dataclasses.replace(covering, candidates=())) is witness
    assert witness_after_covering(
        pair, witness, dataclasses.replace(covering, best_value=witness.estimate)) is witness


# ------------------------------------------------------------------- the bracket's whole pair
def _sigma_min(A_b, C_b, lam):
    n = A_b.shape[0]
    return np.linalg.svd(np.vstack([A_b - lam * np.eye(n), C_b]), compute_uv=False)[-1]


@pytest.mark.parametrize("discrete,rate", [(False, None), (False, 0.05), (True, None), (True, 0.97)])
def test_the_pair_rebuilt_from_the_json_alone_has_the_bracket_norm_and_witness(discrete, rate):
    """The bracket's JSON names its pair: ``(D^-1 S D, E^-1 C D)`` rebuilt from ``scaling``,
    ``output_scale`` and ``rate`` has the stored ``norm``, and the stored ``minimiser`` is a
    point of the unstable region where ``sigma_min / norm`` is within the bracket's ``upper``.
    The state and the output scales of this pair differ widely, so ``E`` matters."""
    import obscert as oc

    rng = np.random.default_rng(11)
    base = planted_system(12, [0.9 if discrete else -0.3], p=2, spread=1e3, rng=rng,
                          dt=0.1 if discrete else None).system
    e = np.array([1e4, 1e-3])
    sys = LinearSystem(base.A, e[:, None] * np.asarray(base.C), dt=base.dt)
    cert = (oc.certify_detectability(sys) if rate is None else
            oc.certify_detectability(sys, decay_rate=rate))
    b = DistanceBracket.from_dict(json.loads(cert.to_json())["distance"])
    assert b.output_scale is not None and b.rate == (rate if rate is not None else b.rate)
    A_b, C_b = b.balanced_pair(sys)
    assert math.isclose(np.linalg.norm(np.vstack([A_b, C_b]), 2), b.norm, rel_tol=1e-12)
    lam = b.minimiser
    in_region = abs(lam) >= 1.0 - 1e-12 if discrete else lam.real >= -1e-12 * b.norm
    assert in_region
    assert _sigma_min(A_b, C_b, lam) / b.norm <= b.upper * (1 + 1e-9)
    # without E the pair is another one: its norm is not the bracket's
    C_wrong = (np.asarray(sys.C) * np.asarray(b.scaling)[None, :])
    assert not math.isclose(np.linalg.norm(np.vstack([A_b, C_wrong]), 2), b.norm, rel_tol=1e-3)


def test_balanced_pair_refuses_a_bracket_without_output_scale_or_of_other_sizes():
    sys = LinearSystem(np.diag([-1.0, 0.5]), [[1.0, 1.0]])
    b = distance_to_non_detectability(sys)
    with pytest.raises(ModelError, match="n = 2, p = 1"):
        b.balanced_pair(LinearSystem(np.diag([-1.0, 0.5, 2.0]), [[1.0, 1.0, 1.0]]))
    old = dict(b.to_dict())
    old.pop("output_scale")
    with pytest.raises(ModelError, match="output_scale"):
        DistanceBracket.from_dict(old).balanced_pair(sys)


def _single_output_case():
    # reliability run seed 2949191466, case 4993: n = 24, p = 1; the one-gain radius is
    # below 1e-3 of the distance
    return make_case(2949191466, 4993, 1e-9).system


def test_level_sets_decide_when_the_first_pass_finds_no_certificate():
    sys = _single_output_case()
    out = measure_bracket(sys, 0.0, 1e-9)
    assert out.evidence is not None and out.evidence.kind == "level-set"
    assert out.bracket.lower_kind is LowerBoundMethod.LEVEL_SET
    assert not any(a.startswith("covering") for a in out.attempts)  # the target was reached
    # claimed at the target times the verified upper bound (a hair below: 2^-20, six digits)
    assert 0.999 * LEVEL_SET_TARGET * out.bracket.upper <= out.bracket.lower <= out.bracket.upper
    ok, _, lower = check_robust_evidence(out.evidence, sys, 0.0)
    assert ok and lower >= out.evidence.lower  # re-proven from the stored lines alone
    assert any("none proven near the witness" in a for a in out.attempts)
    assert sum(a.startswith("robust-certificate") for a in out.attempts) == 1  # no deep pass
    # no bounded-real (P, L); the Kalman gain's Lyapunov pair is built on request
    assert out.P is None and out.L is None
    from obscert.certify.lyapunov_pair import kalman_candidate

    P, L = kalman_candidate(out.pair, out.rate)
    assert P is not None and L is not None
    assert P.shape == (sys.n, sys.n) and L.shape == (sys.n, sys.C.shape[0])
    assert np.linalg.eigvalsh(P)[0] > 0


def test_covering_decides_without_level_sets(monkeypatch):
    sys = _single_output_case()
    monkeypatch.setattr(robust_route, "LEVEL_SET_MAX_STATES", 0)
    out = measure_bracket(sys, 0.0, 1e-9)
    assert out.evidence is not None and out.evidence.kind == "covering"
    assert out.bracket.lower_kind is LowerBoundMethod.COVERING
    assert 0.1 * out.bracket.upper <= out.bracket.lower <= out.bracket.upper


def test_deep_certificate_pass_when_the_covering_is_cut_short(monkeypatch):
    sys = _single_output_case()
    monkeypatch.setattr(robust_route, "LEVEL_SET_MAX_STATES", 0)
    out = measure_bracket(sys, 0.0, 1e-9, BracketBudget(covering_evaluations=1))  # covering stops at once
    tries = [a for a in out.attempts if a.startswith("robust-certificate")]
    assert len(tries) == 2 and "radius" in tries[1]  # the full search (with the fallback)
    ev = out.evidence
    assert ev is not None and ev.kind == "bounded-real"
    assert 1e-9 < out.bracket.lower < CERT_FLOOR * out.bracket.upper <= out.bracket.upper
    ok, _, lower = check_robust_evidence(ev, sys, 0.0)
    assert ok and lower >= ev.lower


def test_undecided_covering_budget_is_counted_in_work(monkeypatch):
    """The undecided covering's centres are the budget converted at the pair's size (here the
    size at which the conversion starts is lowered to 2 states, so that a 24-state pair gets
    (2/24)^3 of the centres), never fewer than the refining budget nor more than its own."""
    from obscert.distance import covering as cover_module
    from obscert.entry import phase_listener

    sys = _single_output_case()
    monkeypatch.setattr(robust_route, "LEVEL_SET_MAX_STATES", 0)
    monkeypatch.setattr(robust_route, "CERT_FLOOR", 1.0)  # no first-pass certificate: undecided
    monkeypatch.setattr(cover_module, "COVERING_FULL_STATES", 2)
    for total, refine, expected in ((200_000, 10, 200_000 * 8 // 24**3), (200_000, 500, 500),
                                    (30, 500, 30)):
        seen: list[str] = []
        with phase_listener(seen.append):
            out = measure_bracket(sys, 0.0, 1e-9, BracketBudget(covering_evaluations=total,
                                                               refine_evaluations=refine))
        assert any(s.startswith(f"covering (lower end), budget {expected} centres")
                   for s in seen), seen
        assert any(a.startswith("covering") for a in out.attempts)


def test_phases_name_the_stages_and_count_the_work_done():
    from obscert.bench.systems import few_modes_bench_system
    from obscert.entry import phase_listener

    sys = few_modes_bench_system(60).system
    seen: list[str] = []
    with phase_listener(seen.append):
        out = measure_bracket(sys, 0.0, 1e-9)
    runs = [s for s in seen if s.startswith("witness search: local run")]
    solves = [s for s in seen if s.startswith("robust certificate: Riccati solve")]
    assert runs and solves
    assert len(solves) == out.riccati_solves  # one line per solve, numbered
    assert solves[-1].startswith(f"robust certificate: Riccati solve {out.riccati_solves} ")
    assert seen.index(runs[0]) < seen.index(solves[0])  # in the order the route runs them
    if any(a.startswith("covering") for a in out.attempts):
        assert any(s.startswith("covering (lower end), budget") for s in seen)
