"""Tests of the benchmark harness (obscert.bench, obscert.bench.cases).

No timing is asserted: the machines are shared and noisy.  What is checked is that a tiny
run writes both reports with every expected row and ratio column, that every certificate
it timed was "detectable", and that the baselines compute what they claim (residuals).
"""

from __future__ import annotations

import json
import math
import sys as _sys

import numpy as np
import pytest

from obscert.bench.brackets import BRACKET_TARGETS
from obscert.bench.cases import (
    CASES,
    FLIGHT_CASES,
    PARAMETRIC_CASES,
    SINS16_CASES,
    BenchSystem,
    Unavailable,
    bare_care,
    pbh_test,
    planted_bench_system,
    sins16_bench_system,
)
from obscert.bench.runner import BenchmarkError, main, run_benchmarks
from obscert.bench.timing_targets import TARGETS
from obscert.errors import ModelError
from obscert.testing.planted import planted_system

SIZES = (4, 20)
SYSTEMS = ("planted-n4", "planted-n20", "sins16", "sins16-printed", "ned15-flight600",
           "parametric-single-channel")
RATIO_KEYS = ("ratio_care", "ratio_sdp", "ratio_baseline")


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    lines: list[str] = []
    res = run_benchmarks(quick=True, out_dir=out, progress=lines.append, sizes=SIZES,
                         repeats=1, sdp_max_n=16)
    return res, out, lines


def _expected_cases(system: str) -> list[str]:
    if system.startswith("ned15-flight"):
        return [c.name for c in FLIGHT_CASES]
    if system.startswith("parametric-"):
        return [c.name for c in PARAMETRIC_CASES]
    names = [c.name for c in CASES]
    return names + [c.name for c in SINS16_CASES] if system == "sins16" else names


@pytest.mark.slow
def test_json_has_every_row_and_ratio_column(tiny):
    res, out, _ = tiny
    doc = json.loads((out / "benchmarks.json").read_text(encoding="utf-8"))
    assert doc["format"] == "obscert-benchmarks"
    rows = {(r["system"], r["case"]): r for r in doc["rows"]}
    expected = {(s, c) for s in SYSTEMS for c in _expected_cases(s)}
    assert set(rows) == expected
    for r in doc["rows"]:
        for key in RATIO_KEYS + ("median_seconds", "target", "met", "repeats", "times"):
            assert key in r
    assert len(doc["targets"]) == len(TARGETS)
    assert doc["config"]["sizes"] == list(SIZES)
    assert doc["machine"]["versions"]["numpy"] == np.__version__


@pytest.mark.slow
def test_rows_are_timed_and_ratios_consistent(tiny):
    res, _, lines = tiny
    for r in res.rows:
        if r.case.startswith("observer_") or r.outcome == "skipped":
            continue
        assert r.available, (r.system, r.case, r.error)
        assert r.repeats == 1 and len(r.times) == 1 and r.number >= 1
        assert r.median_seconds is not None and r.median_seconds > 0
        if r.case in ("flight", "parametric"):
            assert r.ratio_care is None  # no CARE baseline on a flight or a parametric family
            continue
        care = res.row("scipy_care", r.system).median_seconds
        assert math.isclose(r.ratio_care, r.median_seconds / care, rel_tol=1e-12)
    assert res.row("scipy_care", "sins16").ratio_care == pytest.approx(1.0)
    assert res.row("plain_sdp", "sins16").ratio_sdp == pytest.approx(1.0)
    exact, flt = res.row("verify_exact", "sins16"), res.row("verify_float", "sins16")
    assert exact.ratio_baseline == pytest.approx(exact.median_seconds / flt.median_seconds)
    timed = [ln for ln in lines if "paired against" not in ln and not ln.startswith("bracket")]
    assert len(timed) == len(res.rows) - sum(r.outcome == "skipped" for r in res.rows)
    # one paired line per fast ratio target against CARE measured in this run: robust and
    # robust=False on the two 16-state models, and the H2 design's radius certificate
    assert sum("paired against scipy_care" in ln for ln in lines) == 5


@pytest.mark.slow
def test_sdp_sized_cases_skipped_above_sdp_max_n(tiny):
    res, _, _ = tiny
    for case in ("plain_sdp", "certify_lmi"):
        row = res.row(case, "planted-n20")
        assert not row.available and row.outcome == "skipped" and "sdp_max_n" in row.error
    assert res.row("certify_auto", "planted-n20").ratio_sdp is None
    assert res.row("certify_auto", "planted-n4").ratio_sdp is not None


@pytest.mark.slow
def test_every_certificate_detectable(tiny):
    res, _, _ = tiny
    certs = [r for r in res.rows if r.case.startswith("certify_") and r.available]
    # auto and robust=False on 4 systems, lmi on planted-n4, sins16, sins16-printed
    assert len(certs) == 11
    for r in certs:
        assert r.outcome.startswith("detectable, ")
    assert "exact" in res.row("verify_exact", "sins16").outcome


@pytest.mark.slow
def test_targets_computed_from_the_same_run(tiny):
    res, _, _ = tiny
    by_system = {(t.case, t.system): t for t in res.targets if t.quantity != "ratio_baseline"}
    threshold = {(c, k, q): t for c, k, q, t, _d in TARGETS}
    for case, key in (("certify_auto", "sins16"), ("certify_auto", "sins16-printed"),
                      ("certify_fast", "sins16"), ("certify_fast", "sins16-printed")):
        t16 = by_system[(case, key)]
        # measured back to back against the CARE solve, not as a ratio of two medians
        assert t16.how == "paired" and t16.measured is not None and t16.measured > 0
        assert res.row(case, key).met == t16.met
        rigorous = "rigorous-float" in res.row(case, key).outcome
        assert t16.met == (t16.measured <= threshold[(case, key, "ratio_care")] and rigorous)
    assert threshold[("certify_auto", "sins16", "ratio_care")] == 50.0
    assert threshold[("certify_fast", "sins16", "ratio_care")] == 3.0
    assert res.row("certify_auto", "sins16").target == "<= 50x CARE"
    assert res.row("certify_fast", "sins16").target == "<= 3x CARE"
    t100 = by_system[("certify_auto", "planted-n100")]
    assert t100.measured is None and t100.met is None  # n = 100 not in this run
    assert threshold[("certify_auto", "planted-n100", "ratio_sdp")] == 0.02
    tex = by_system[("verify_exact", "sins16")]
    assert tex.met == (tex.measured < 0.05) and tex.how == "median"
    assert res.row("verify_exact", "sins16").target == "< 50 ms"
    # exact against rigorous-float verification: paired, back to back
    tpair = next(t for t in res.targets if t.quantity == "ratio_baseline" and t.case == "verify_exact")
    assert tpair.how == "paired" and tpair.measured is not None and tpair.measured > 0
    assert tpair.met == (tpair.measured <= 2.0)
    tblock = next(t for t in res.targets if t.case == "certify_exact")
    assert tblock.measured is None and tblock.met is None  # no block model in a quick run
    assert threshold[("certify_exact", "exact-block-n100", "ratio_baseline")] == 10.0
    assert res.all_targets_met is False  # one target was not measured


@pytest.mark.slow
def test_grid_target_is_the_largest_ratio_over_the_matching_systems(tiny):
    res, _, _ = tiny
    t = next(t for t in res.targets if t.system == "planted-*")
    assert t.case == "certify_auto" and t.quantity == "ratio_sdp" and t.threshold == 1.0
    # planted-n20 is above sdp_max_n (no plain SDP): only planted-n4 has a ratio
    assert res.row("certify_auto", "planted-n20").ratio_sdp is None
    assert "largest over 1 systems (planted-n4" in t.how and "paired" in t.how
    assert t.measured is not None and t.met == (t.measured <= 1.0)


@pytest.mark.slow
def test_only_runs_the_named_systems_without_brackets_or_contention(tmp_path):
    res = run_benchmarks(quick=True, out_dir=tmp_path, sizes=(4, 6), repeats=1,
                         include_sins16=False, include_flight=False, include_parametric=False,
                         only=["planted-n6"])
    assert {r.system for r in res.rows} == {"planted-n6"}
    assert res.config["only"] == ["planted-n6"] and res.config["bracket_ratios"] is None
    assert res.config["contention"] == []
    fast = res.row("certify_fast", "planted-n6")
    assert fast.outcome.endswith("the robust route: detectable")
    with pytest.raises(ModelError, match="no benchmark system matches"):
        run_benchmarks(quick=True, out_dir=tmp_path, sizes=(4,), repeats=1, only=["nothing-*"])


@pytest.mark.slow
def test_flight_target_is_the_median_of_the_600_s_flight(tiny):
    res, _, _ = tiny
    row = res.row("flight", "ned15-flight600")
    t = next(t for t in res.targets if t.case == "flight")
    assert t.system == "ned15-flight600" and t.quantity == "median_seconds" and t.threshold == 2.0
    assert t.how == "median" and t.measured == row.median_seconds
    assert t.met == (row.median_seconds < 2.0) and row.met == t.met and row.target == "< 2 s"
    # the acceleration and the turn make ned15 observable over the interval (15 of 15)
    assert row.outcome.startswith("interval rank 15 of 15")
    assert res.config["systems"]["ned15-flight600"].startswith("ned15 flight of 600 s")


@pytest.mark.slow
def test_bracket_ratios_recorded_and_shown(tiny):
    res, out, _ = tiny
    br = res.config["bracket_ratios"]
    for key in ("continuous", "discrete", "all"):
        b = br[key]
        assert 0.0 <= b["worst"] <= b["median"] <= 1.0
        assert b["met"] == (b["median"] >= BRACKET_TARGETS[key]["median"]
                            and b["worst"] >= BRACKET_TARGETS[key]["worst"] and b["wrong"] == 0)
    assert br["all"]["count"] == br["continuous"]["count"] + br["discrete"]["count"]
    text = (out / "benchmarks.md").read_text(encoding="utf-8")
    assert "## Distance bracket: lower / upper over planted families" in text


@pytest.mark.slow
def test_observer_rows_designed_or_not_available(tiny):
    res, _, _ = tiny
    for case in ("observer_h2", "observer_decay"):
        row = res.row(case, "sins16")
        if row.available:
            assert row.outcome.startswith("designed") and row.ratio_baseline is not None
        else:
            assert row.outcome == "not available" and row.error


@pytest.mark.slow
def test_markdown_has_tables_machine_and_every_row(tiny):
    res, out, _ = tiny
    text = (out / "benchmarks.md").read_text(encoding="utf-8")
    assert res.markdown_path == out / "benchmarks.md"
    for header in ("| case | system | n | median [s] |", "x CARE", "x plain SDP", "x baseline",
                   "| target | measured | how | threshold | met |", "median", "paired", "## Machine"):
        assert header in text
    for word in ("numpy " + np.__version__, "CPUs:", "BLAS"):
        assert word in text
    table = [ln for ln in text.splitlines() if ln.startswith("| ") and " | planted-n" in ln
             or ln.startswith("| ") and (" | sins16 | " in ln or " | sins16-printed | " in ln
                                         or " | ned15-flight600 | " in ln
                                         or " | parametric-single-channel | " in ln)]
    assert len(table) == len(res.rows)
    assert all(ln.count(" | ") == 10 for ln in table)  # 11 columns, pipes escaped


@pytest.mark.slow
def test_main_writes_reports(tmp_path, capsys):
    code = main(["--quick", "--sizes", "4", "--repeats", "1", "--no-sins16", "--no-flight",
                 "--no-brackets", "-o", str(tmp_path)])
    assert code in (0, 1)
    assert (tmp_path / "benchmarks.md").is_file() and (tmp_path / "benchmarks.json").is_file()
    assert "not measured" in capsys.readouterr().out  # sins16 targets not run


def test_bad_configuration_raises():
    with pytest.raises(ModelError, match="repeats"):
        run_benchmarks(sizes=(4,), repeats=0, out_dir="unused")


def test_non_detectable_certification_fails_loudly():
    planted = planted_system(6, [0.5], p=2, rng=np.random.default_rng(3))
    bs = BenchSystem("bad", planted.system, "unstable unobservable mode 0.5")
    case = next(c for c in CASES if c.name == "certify_auto")
    with pytest.raises(BenchmarkError, match="expected 'detectable'"):
        case.prepare(bs)()


def test_missing_observer_module_is_unavailable(monkeypatch):
    monkeypatch.setitem(_sys.modules, "obscert.observer", None)
    case = next(c for c in SINS16_CASES if c.name == "observer_decay")
    with pytest.raises(Unavailable, match="ImportError|ModuleNotFoundError"):
        case.prepare(sins16_bench_system())


def test_bare_care_residual():
    # X of A X + X A' - X C'C X + I = 0 (the filter CARE with identity weights)
    bs = planted_bench_system(8, seed=11)
    A, C = np.asarray(bs.system.A), np.asarray(bs.system.C)
    X = bare_care(A, C)
    res = A @ X + X @ A.T - X @ C.T @ C @ X + np.eye(8)
    assert np.linalg.norm(res) <= 1e-9 * max(1.0, np.linalg.norm(X) ** 2)
    assert np.max(np.linalg.eigvals(A - X @ C.T @ C).real) < 0  # stabilising


def test_pbh_test_separates_detectable_from_not():
    # Hautus: (A, C) not detectable iff sigma_min([A - lam I; C]) = 0 for some Re lam >= 0
    rng = np.random.default_rng(7)
    bad = planted_system(8, [0.3], p=2, rng=rng).system
    good = planted_system(8, [-0.3], p=2, rng=rng).system
    assert pbh_test(np.asarray(bad.A), np.asarray(bad.C)) < 1e-10
    assert pbh_test(np.asarray(good.A), np.asarray(good.C)) > 1e-3
    assert sins16_bench_system().n == 16

