"""Robust evidence re-checked from JSON: the covering re-runs with its stored arguments and
proves the issued bound again; stored bounds are claimed a little below what was proven."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

import obscert as oc
from obscert.bench.reliability_cases import make_case
from obscert.distance import bracket as robust_route
from obscert.distance.bracket import measure_bracket
from obscert.distance.covering import covering_lower_bound
from obscert.distance.evidence import (
    CoveringRun,
    RobustEvidence,
    check_robust_evidence,
    claimed_lower,
    stored_pair,
)
from obscert.distance.pair import scaled_pair
from obscert.errors import ModelError


@pytest.fixture(scope="module")
def covered():
    """A planted single-output system whose lower bound the covering proves."""
    sys = make_case(2949191466, 4993, 1e-9).system
    with pytest.MonkeyPatch.context() as mp:  # without the level sets, which decide it first
        mp.setattr(robust_route, "LEVEL_SET_MAX_STATES", 0)
        out = measure_bracket(sys, 0.0, 1e-9)
    assert out.evidence is not None and out.evidence.kind == "covering"
    return sys, out


def test_covering_evidence_stores_its_arguments_and_re_runs_to_the_same_bound(covered):
    sys, out = covered
    ev = out.evidence
    assert ev.covering_run is not None and ev.covering_run.max_evaluations >= 1
    back = RobustEvidence.from_dict(json.loads(json.dumps(ev.to_dict())))
    assert back.covering_run is not None
    assert (back.covering_run.upper_abs, back.covering_run.target_ratio,
            back.covering_run.max_evaluations) == (ev.covering_run.upper_abs,
                                                   ev.covering_run.target_ratio,
                                                   ev.covering_run.max_evaluations)
    ok, why, lower = check_robust_evidence(back, sys, 0.0)
    assert ok, why
    assert lower >= back.lower
    # the covering itself is a function of the pair and the arguments: twice the same bits
    pair, _ = stored_pair(sys, 0.0, back.state_scale, back.output_scale, back.time_scale)
    run = back.covering_run
    one = covering_lower_bound(pair, run.upper_abs, target_ratio=run.target_ratio,
                               max_evaluations=run.max_evaluations)
    two = covering_lower_bound(pair, run.upper_abs, target_ratio=run.target_ratio,
                               max_evaluations=run.max_evaluations)
    assert (one.lower, one.evaluations, one.stopped) == (two.lower, two.evaluations, two.stopped)


def test_the_caller_s_pair_gives_the_same_re_check(covered):
    sys, out = covered
    ev = out.evidence
    alone = check_robust_evidence(ev, sys, 0.0)
    assert alone[0]
    # the pair of the evidence's own scales is used as it is; one of other scales is rebuilt
    pair, _ = stored_pair(sys, 0.0, ev.state_scale, ev.output_scale, ev.time_scale)
    assert check_robust_evidence(ev, sys, 0.0, pair) == alone
    other = scaled_pair(sys.A, sys.C, discrete=False, balance=False)
    assert not np.array_equal(other.state_scale, ev.state_scale)
    assert check_robust_evidence(ev, sys, 0.0, other) == alone


def test_a_stored_bound_above_what_the_covering_proves_fails(covered):
    sys, out = covered
    inflated = replace(out.evidence, lower=out.evidence.lower * 1.01)
    ok, why, _ = check_robust_evidence(inflated, sys, 0.0)
    assert not ok and "below the stored" in why


def test_evidence_without_stored_arguments_still_re_checks(covered):
    sys, out = covered
    d = out.evidence.to_dict()
    d.pop("covering_run")
    old = RobustEvidence.from_dict(d)
    assert old.covering_run is None
    ok, why, lower = check_robust_evidence(old, sys, 0.0)
    assert ok and lower > 1e-9, why


def test_the_certificate_json_re_checks_to_its_verdict(covered):
    sys, _ = covered
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(robust_route, "LEVEL_SET_MAX_STATES", 0)
        cert = oc.certify_detectability(sys)
    assert cert.robust is not None and cert.robust.kind == "covering"
    check = oc.verify_certificate(cert.to_json())
    assert check.ok, check.reason
    back = type(cert).from_json(cert.to_json())
    assert back.verdict == cert.verdict
    assert back.distance.lower == cert.distance.lower


@pytest.mark.parametrize("x", [1.0, 0.1, 2.0**-30, 3.14159265358979, 1e-300, 123456789.0])
def test_claimed_lower_rounds_down_to_six_digits(x):
    c = claimed_lower(x)
    assert c <= x and c >= x * (1.0 - 1e-5)
    assert float(f"{c:.6g}") == c or math.nextafter(float(f"{c:.6g}"), -math.inf) == c


def test_claimed_lower_keeps_zero_and_non_finite():
    assert claimed_lower(0.0) == 0.0 and claimed_lower(-1.0) == -1.0
    assert math.isinf(claimed_lower(math.inf))


def test_malformed_covering_run_is_named():
    for bad, name in (({"upper_abs": "0x1p0", "target_ratio": "0x1p-1", "max_evaluations": 0},
                       "max_evaluations"),
                      ({"upper_abs": "0x1p0", "target_ratio": "0x1p0", "max_evaluations": 5},
                       "target_ratio"),
                      ("x", "covering_run")):
        with pytest.raises(ModelError, match=name):
            CoveringRun.from_dict(bad)  # type: ignore[arg-type]
    assert np.isfinite(CoveringRun(1.0, 0.5, 3).to_dict()["max_evaluations"])


def test_the_evidence_kind_is_a_string_enum() -> None:
    from obscert.distance.evidence import EvidenceKind

    cert = oc.certify_detectability(oc.models.sins16())
    ev = cert.robust
    assert ev is not None and isinstance(ev.kind, EvidenceKind) and ev.kind in ("bounded-real",
                                                                                "covering", "level-set")
    assert ev.to_dict()["kind"] == str(ev.kind) and repr(ev.kind) == repr(str(ev.kind))
    assert RobustEvidence.from_dict(ev.to_dict()).kind is ev.kind
    with pytest.raises(ModelError, match="'kind' must be"):
        RobustEvidence("ellipsoid", None, None, ev.state_scale, ev.output_scale, 1.0, 0.0, 0.0)
