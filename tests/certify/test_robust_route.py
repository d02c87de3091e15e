"""The robust route's passes: a weak certificate is sought only when the global bounds (level
sets in continuous time, the covering) do not decide, and the bracket stays proven (lower <=
upper) whichever evidence gives it."""

from __future__ import annotations

import numpy as np

from obscert.bench.reliability_cases import make_case
from obscert.certify import robust_route
from obscert.certify.evidence import check_robust_evidence
from obscert.certify.lower_method import LowerBoundMethod
from obscert.certify.robust_route import CERT_FLOOR, LEVEL_SET_TARGET, robust_outcome


def _single_output_case():
    # reliability run seed 2949191466, case 4993: n = 24, p = 1; the one-gain radius is
    # below 1e-3 of the distance
    return make_case(2949191466, 4993, 1e-9).system


def test_level_sets_decide_when_the_first_pass_finds_no_certificate():
    sys = _single_output_case()
    out = robust_outcome(sys, 0.0, 1e-9)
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
    P, L = out.kalman_candidate()
    assert P is not None and L is not None
    assert P.shape == (sys.n, sys.n) and L.shape == (sys.n, sys.C.shape[0])
    assert np.linalg.eigvalsh(P)[0] > 0


def test_covering_decides_without_level_sets(monkeypatch):
    sys = _single_output_case()
    monkeypatch.setattr(robust_route, "LEVEL_SET_MAX_STATES", 0)
    out = robust_outcome(sys, 0.0, 1e-9)
    assert out.evidence is not None and out.evidence.kind == "covering"
    assert out.bracket.lower_kind is LowerBoundMethod.COVERING
    assert 0.1 * out.bracket.upper <= out.bracket.lower <= out.bracket.upper


def test_deep_certificate_pass_when_the_covering_is_cut_short(monkeypatch):
    sys = _single_output_case()
    monkeypatch.setattr(robust_route, "LEVEL_SET_MAX_STATES", 0)
    out = robust_outcome(sys, 0.0, 1e-9, covering_evaluations=1)  # covering stops at once
    tries = [a for a in out.attempts if a.startswith("robust-certificate")]
    assert len(tries) == 2 and "radius" in tries[1]  # the full search (with the fallback)
    ev = out.evidence
    assert ev is not None and ev.kind == "bounded-real"
    assert 1e-9 < out.bracket.lower < CERT_FLOOR * out.bracket.upper <= out.bracket.upper
    ok, _, lower = check_robust_evidence(ev, sys, 0.0)
    assert ok and lower >= ev.lower


def test_phases_name_the_stages_and_count_the_work_done():
    from obscert.bench.systems import few_modes_bench_system
    from obscert.entry import phase_listener

    sys = few_modes_bench_system(60).system
    seen: list[str] = []
    with phase_listener(seen.append):
        out = robust_outcome(sys, 0.0, 1e-9)
    runs = [s for s in seen if s.startswith("witness search: local run")]
    solves = [s for s in seen if s.startswith("robust certificate: Riccati solve")]
    assert runs and solves
    assert len(solves) == out.riccati_solves  # one line per solve, numbered
    assert solves[-1].startswith(f"robust certificate: Riccati solve {out.riccati_solves} ")
    assert seen.index(runs[0]) < seen.index(solves[0])  # in the order the route runs them
    if any(a.startswith("covering") for a in out.attempts):
        assert any(s.startswith("covering (lower end), budget") for s in seen)
