"""cross_check: agreement of LMI, Lyapunov, decomposition, PBH, Riccati, exact and H2 results.

The Riccati item's boundary cases are tested in tests/test_crosscheck_items.py, the
unexplained cause in tests/test_crosscheck_causes.py, the result types in
tests/test_crosscheck_result.py.
"""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

import obscert as oc
from obscert.crosscheck import run as cc
from obscert.crosscheck.run import FLOAT_METHODS, CrossCheck, cross_check
from obscert.models import single_channel_augmented, sins16
from obscert.testing.planted import planted_system

# seed paper, 16-state model with the Markov rates read as decay rates (seed-notes.md)
NEGATIVE = dict(alpha_gyro=(-0.001, -0.04, -0.025), alpha_accel=(-0.001, -0.04, -0.025))
ZERO = dict(alpha_gyro=(0.0, 0.0, 0.0), alpha_accel=(0.0, 0.0, 0.0))


def _definite(chk: CrossCheck) -> dict[str, str]:
    return {k: v for k, v in chk.verdicts.items() if v in ("detectable", "not_detectable")}


def _serialisable(chk: CrossCheck) -> None:
    d = json.loads(json.dumps(chk.to_dict()))
    assert d["consistent"] == chk.consistent
    assert [i["name"] for i in d["items"]] == [i.name for i in chk.items]
    assert len(d["disagreements"]) == len(chk.disagreements)
    assert len(d["explained"]) == len(chk.explained)


# ----------------------------------------------------------------------------- seed paper
def test_sins16_negative_alphas_consistent_with_h2_matching_kalman():
    sys = sins16(**NEGATIVE)
    chk = cross_check(sys)
    assert chk.consistent, str(chk)
    assert chk.disagreements == ()
    for name in (*FLOAT_METHODS, "exact"):
        assert chk.item(name).verdict == "detectable", chk.item(name).detail
    assert chk.item("decomposition").value == 16 and chk.item("exact").value == 16
    # the H2-optimal observer and the Kalman filter solve the same problem
    for name in ("h2_gain", "h2_bound"):
        it = chk.item(name)
        assert it.verdict is None and it.value is not None and 0.0 <= it.value <= it.limit
    # the certified rates are independently consistent with the spectrum of A - L C
    kf = oc.kalman_filter(sys, np.eye(16), np.eye(6), G=np.eye(16))
    assert chk.item("riccati").value == pytest.approx(kf.stability_margin, rel=1e-9)
    assert 0 < chk.item("lmi").value and 0 < chk.item("lyapunov").value
    text = str(chk)
    assert "consistent" in text and "h2_bound" in text and "agrees" in text
    _serialisable(chk)


def test_sins16_printed_positive_alphas_consistent_with_h2_matching_kalman():
    # unstable Markov modes, observable pair: the default noise (G = Q = R = I) once made the
    # H2 LMI fail, which is solver trouble, not a property of the system
    chk = cross_check(sins16())
    assert chk.consistent and chk.disagreements == (), str(chk)
    assert set(_definite(chk).values()) == {"detectable"}
    for name in ("h2_gain", "h2_bound"):
        it = chk.item(name)
        assert it.value is not None and 0.0 <= it.value <= it.limit


def test_sins16_zero_alphas_not_detectable_everywhere_and_exact_agrees():
    sys = sins16(**ZERO)
    chk = cross_check(sys)
    definite = _definite(chk)
    assert set(definite.values()) == {"not_detectable"}
    assert {"lmi", "lyapunov", "exact"} <= set(definite)
    assert chk.consistent and chk.disagreements == () and chk.explained == ()
    ex = chk.item("exact")
    assert ex.value == chk.item("decomposition").value == 13  # seed note: literal reading
    assert "witness lambda = 0" in ex.detail
    # the computed zero modes lie within the stability margin: the Riccati equation has no
    # stabilising solution, but that is a boundary case, not a refutation
    ric = chk.item("riccati")
    assert ric.verdict == "inconclusive" and ric.detail.startswith("boundary")
    # the structural tests put the zero modes inside the stability margin: inconclusive,
    # with their reason listed as a note, not as a disagreement
    for name in ("decomposition", "pbh", "riccati"):
        assert chk.item(name).verdict == "inconclusive"
        assert any(n.startswith(f"{name}: inconclusive") and "stability margin" in n
                   for n in chk.notes)
    assert "h2_gain" not in [i.name for i in chk.items]  # not detectable: no H2 comparison


def test_single_channel_equal_positive_alphas_refuted_by_every_test():
    # seed-notes.md, case C2 with the printed (positive) rate: unobservable mode at alpha
    chk = cross_check(single_channel_augmented(0.01, 0.01))
    assert chk.consistent
    assert set(chk.verdicts.values()) == {"not_detectable"}  # riccati too: 0.01 is unstable
    assert chk.item("lmi").value == pytest.approx(0.01, abs=1e-12)


def test_single_channel_equal_negative_alphas_exact_and_float_agree_without_a_note():
    # seed-notes.md, case C2 read as decay rates: exact zeros, so the binary64 data keep the
    # unobservable direction exactly and the exact rank is the tolerance-based rank 4
    sys = single_channel_augmented(-0.01, -0.01)
    chk = cross_check(sys)
    assert chk.consistent and chk.disagreements == () and chk.explained == ()
    assert chk.item("exact").value == chk.item("decomposition").value == 4
    assert set(chk.verdicts.values()) == {"detectable"}
    assert not any("rounding" in n for n in chk.notes)
    assert "explained differences" not in str(chk)


def test_exact_contradiction_without_rounding_stays_a_disagreement(monkeypatch):
    # same exact and tolerance-based rank: a differing exact verdict is not explained
    sys = single_channel_augmented(0.01, 0.01)
    fake = SimpleNamespace(rank=4, verdict="detectable")
    monkeypatch.setattr(cc, "_exact_item", lambda s: (
        cc.CheckItem("exact", "detectable", 4.0, "injected"), fake))
    chk = cross_check(sys)
    assert not chk.consistent and chk.explained == ()
    d = next(d for d in chk.disagreements if "exact" in d.what)
    assert d.values["exact"] == "detectable" and d.values["exact_rank"] == d.values["rank"] == 4


# ----------------------------------------------------------------------------- planted
@pytest.mark.parametrize("dt", [None, 0.1], ids=["continuous", "discrete"])
@pytest.mark.parametrize("seed", [1, 2])
def test_planted_detectable_consistent(dt, seed):
    rng = np.random.default_rng(seed)
    eigs = [0.3, -0.6] if dt else [-0.4, -1.5]
    pl = planted_system(7, eigs, p=2, dt=dt, spread=1e3, rng=rng)
    chk = cross_check(pl.system)
    assert chk.consistent, str(chk)
    assert set(chk.verdicts.values()) == {"detectable"}
    assert chk.item("decomposition").value == pl.rank
    # the rotated data lost their exact structure; the verdicts agree, so only a note
    assert chk.item("exact").value == 7 > pl.rank and chk.explained == ()
    assert any(n.startswith("rounding removed exact structure") for n in chk.notes)
    assert chk.item("h2_bound").value <= cc.H2_BOUND_RTOL
    assert chk.item("h2_gain").value <= cc.H2_GAIN_RTOL


@pytest.mark.parametrize("dt, eigs", [(None, [0.4]), (0.1, [1.3, -0.2])],
                         ids=["continuous", "discrete"])
def test_planted_not_detectable_exact_rank_names_rounding(dt, eigs):
    pl = planted_system(6, eigs, p=2, dt=dt, spread=10.0, rng=np.random.default_rng(7))
    chk = cross_check(pl.system)
    floats = {k: v for k, v in chk.verdicts.items() if k in FLOAT_METHODS}
    assert set(floats.values()) == {"not_detectable"}
    # rounding the planted data to binary64 destroys the exact unobservable subspace: the
    # exact verdict is about the stored numbers, so the difference is explained, not a
    # disagreement of the verdicts
    assert chk.item("exact").verdict == "detectable" and chk.item("exact").value == 6
    assert chk.consistent and chk.disagreements == () and len(chk.explained) == 1
    d = chk.explained[0]
    assert "exact" in d.what and d.likely_cause.startswith("rounding removed exact structure")
    assert d.values["exact_rank"] == 6 and d.values["rank"] == pl.rank
    assert 0.0 < d.values["largest_dropped"] <= d.values["rank_rtol"]
    note = next(n for n in chk.notes if n.startswith("rounding removed exact structure"))
    assert "exact rank 6" in note and f"tolerance-based rank is {pl.rank}" in note
    assert "explained, not an inconsistency" in note
    assert "explained differences" in str(chk)
    _serialisable(chk)


# ----------------------------------------------------------------------------- plumbing
def test_h2_difference_beyond_its_limit_is_a_disagreement(monkeypatch):
    # a limit no relative difference can meet exercises the comparison path
    monkeypatch.setattr(cc, "H2_BOUND_RTOL", -1.0)
    pl = planted_system(4, [-0.5], p=1, rng=np.random.default_rng(4))
    chk = cross_check(pl.system)
    it = chk.item("h2_bound")
    assert it.value >= 0.0 and it.limit == -1.0
    assert chk.item("h2_gain").value <= chk.item("h2_gain").limit
    assert not chk.consistent and len(chk.disagreements) == 1
    d = chk.disagreements[0]
    assert d.what.startswith("h2_bound") and d.values["h2_bound"] == it.value
    assert "DIFFERS" in str(chk)


@pytest.mark.slow
def test_exact_item_up_to_the_automatic_exact_size(monkeypatch):
    from obscert.certify.pipeline import EXACT_AUTO_MAX_N

    assert cc.EXACT_MAX_N == EXACT_AUTO_MAX_N == 100
    pl = planted_system(32, [-0.5] * 4, p=8, rng=np.random.default_rng(5))
    chk = cross_check(pl.system, h2=False)
    assert chk.item("exact").verdict == "detectable" and chk.consistent
    assert not any("exact structure skipped" in n for n in chk.notes)
    # above the limit the exact item is left out, with a note
    monkeypatch.setattr(cc, "EXACT_MAX_N", 16)
    chk = cross_check(pl.system, h2=False)
    assert "exact" not in [i.name for i in chk.items]
    assert any("exact structure skipped: n = 32 > 16" in n for n in chk.notes)
    assert chk.consistent


def test_bad_input_raises():
    with pytest.raises(oc.ModelError, match="LinearSystem"):
        cross_check(np.eye(2))  # type: ignore[arg-type]
    sys = oc.LinearSystem([[0.0, 1.0], [0.0, -1.0]], [[1.0, 0.0]])
    with pytest.raises(oc.ModelError, match="R"):
        cross_check(sys, R=np.eye(2))
    chk = cross_check(sys, h2=False)
    with pytest.raises(KeyError, match="h2_gain"):
        chk.item("h2_gain")


def test_result_and_cause_names_are_re_exported_from_crosscheck():
    import obscert.crosscheck.causes as causes
    import obscert.crosscheck.result as result

    for name in ("CheckItem", "Disagreement", "CrossCheck"):
        assert getattr(cc, name) is getattr(result, name)
    assert cc.BOUNDARY_FACTOR is causes.BOUNDARY_FACTOR


# ----------------------------------------------------------------------------- fragile rank, PBH
def test_rank_kept_on_a_hair_against_a_pbh_unobservable_mode_is_inconsistent():
    # x1 (unstable, 0.5) reaches y only through c = 1.5e-9: the staircase keeps it (1.5 x the
    # threshold 1e-9), PBH finds sigma_min(0.5) ~ 0.55 c below that threshold
    sys = oc.LinearSystem([[-1.0, 1.5e-9], [1.5e-9, 0.5]], [[1.0, 0.0]])
    chk = cross_check(sys, h2=False)
    _serialisable(chk)
    assert not chk.consistent
    assert chk.item("pbh").verdict == "not_detectable"
    assert chk.item("decomposition").verdict == "inconclusive"
    assert "fragile" in chk.item("decomposition").detail
    (dis,) = [d for d in chk.disagreements if d.what.startswith("structure vs PBH")]
    v = dis.values
    assert v["rank"] == 2 and v["alternative_rank"] == 1 and v["fragile"] is True
    assert v["threshold"] == oc.DEFAULT_TOLERANCES.rank_rtol
    assert v["pbh_unobservable_modes"] == [pytest.approx(0.5)]
    assert v["sigma_min"][0] <= v["threshold"] and v["stable"] == [False]
    assert v["deciding_ratio"] == pytest.approx(1.5, rel=1e-6)
    assert "fragile rank" in dis.likely_cause and "rank 1" in dis.likely_cause
    assert "structure vs PBH" in str(chk)


def test_fragile_rank_with_agreeing_verdicts_is_a_note_not_a_disagreement():
    sys = oc.LinearSystem([[-1.0, 1.5e-9], [1.5e-9, -0.5]], [[1.0, 0.0]])
    chk = cross_check(sys, h2=False)
    assert chk.item("decomposition").verdict == "detectable"
    assert not any(d.what.startswith("structure vs PBH") for d in chk.disagreements)
    assert any(n.startswith("decomposition: fragile rank") for n in chk.notes), chk.notes


def test_planted_n59_marginal_mode_structure_and_pbh_items():
    """Issue 8: the planted discrete n = 59 case (mode at 1, spread 1.7e4).

    The items and the structure/PBH comparison of :func:`cross_check`, built from the same
    report; the full cross_check also solves an n = 59 LMI (minutes), so its wiring is
    tested on the 2-state case above.
    """
    from obscert.crosscheck.causes import likely_causes
    from obscert.crosscheck.items import decomposition_item, pbh_item

    pl = planted_system(59, [1.0], p=3, spread=1.7e4, dt=0.1, rng=np.random.default_rng(0))
    rep = oc.observability(pl.system)
    tol = oc.DEFAULT_TOLERANCES
    dec, pbh = decomposition_item(rep), pbh_item(rep)
    assert dec.verdict == "inconclusive" and "fragile" in dec.detail
    assert pbh.verdict == "inconclusive" and "UNOBSERVABLE" in pbh.detail   # marginal mode at 1
    causes = likely_causes(pl.system, rep, None, (), None, tol)
    assert "fragile" in causes.found
    conflict = cc._pbh_conflict(rep, [dec, pbh], tol, causes.text("float"))
    if rep.rank == pl.rank + 1:   # the staircase kept the rounding-level coupling
        assert conflict is not None and conflict.values["rank"] == 59
        assert conflict.values["alternative_rank"] == 58
        assert conflict.values["sigma_min"][0] <= conflict.values["threshold"]
        assert conflict.values["stable"] == [None]
        assert "marginal" in conflict.what and "fragile rank" in conflict.likely_cause
    else:                         # the staircase found the planted rank itself
        assert rep.rank == pl.rank and conflict is None


# ------------------------------------------------------------------ the default verdict heads
def test_default_verdict_heads_the_table_and_the_exact_item_says_it_answers_another_question():
    """Discrete time, one unobservable mode at lambda = 1 after a rotation (spread 1.7e4):
    not detectable at data precision (a witness at rounding distance), inconclusive on the
    fast route and the tolerance tests, detectable as stored (exact).  The headline is the
    default verdict; the exact item says it answers another question; consistent."""
    sys = planted_system(20, [1.0], p=3, spread=1.7e4, rng=np.random.default_rng(5),
                         dt=0.1).system
    default = oc.certify_detectability(sys)
    chk = cross_check(sys)
    assert chk.items[0].name == "default"
    assert chk.verdict == default.verdict.value == "not_detectable"
    assert chk.item("default").relation is cc.Relation.HEADLINE
    assert chk.item("default").question is cc.Question.DATA_PRECISION
    ex = chk.item("exact")
    assert ex.verdict == "detectable" and ex.question is cc.Question.AS_STORED
    assert ex.relation is cc.Relation.OTHER_QUESTION
    assert chk.consistent
    text = str(chk)
    assert "not_detectable at data precision" in text.splitlines()[0]
    assert "detectable as stored; not at data_rtol" in text
    d = json.loads(json.dumps(chk.to_dict()))
    assert d["verdict"] == "not_detectable"
    assert d["items"][0]["relation"] == "the headline"
    _serialisable(chk)


def test_a_stored_refutation_contradicts_a_default_detectable(monkeypatch):
    """The default ``detectable`` covers the stored pair, so a stored ``not_detectable`` is a
    contradiction: a disagreement naming the item."""
    sys = sins16(**NEGATIVE)
    real = cc._certificate_item

    def refuting(name, sys_, method, tol):
        item, cert = real(name, sys_, method, tol)
        return (cc.CheckItem(name, "not_detectable", 0.0, "refuted (simulated)") if name == "lmi"
                else item), cert

    monkeypatch.setattr(cc, "_certificate_item", refuting)
    chk = cross_check(sys, h2=False)
    assert chk.verdict == "detectable"
    assert chk.item("lmi").relation is cc.Relation.CONTRADICTS
    assert not chk.consistent
    assert any("contradicted on the stored numbers by lmi" in d.what for d in chk.disagreements)


def test_relations_of_agreeing_and_inconclusive_items():
    sys = sins16(**NEGATIVE)
    chk = cross_check(sys, h2=False)
    assert chk.verdict == "detectable"
    for it in chk.items[1:]:
        expected = (cc.Relation.AGREES if it.verdict == "detectable" else cc.Relation.NO_VERDICT)
        assert it.relation is expected, it.name


# ----------------------------------------------------------------------------- the SDP item
def test_a_small_system_runs_the_sdp_item_and_states_its_estimate():
    chk = cross_check(single_channel_augmented(-0.01, -0.01))
    lmi = chk.item("lmi")
    assert lmi.verdict == "detectable" and not lmi.skipped
    assert lmi.sdp is not None and lmi.sdp.run and lmi.sdp.policy is oc.crosscheck.SdpPolicy.AUTO
    assert chk.to_dict()["items"][1]["sdp"]["run"] is True


def test_a_skipped_sdp_item_has_no_verdict_and_says_so_everywhere():
    chk = cross_check(single_channel_augmented(-0.01, -0.01), sdp="never")
    lmi = chk.item("lmi")
    assert lmi.skipped and lmi.verdict is None and lmi.value is None
    assert lmi.relation is oc.crosscheck.Relation.NOT_RUN
    assert lmi.question is oc.crosscheck.Question.AS_STORED
    assert "lmi" not in chk.verdicts
    assert chk.consistent and chk.verdict == "detectable"
    d = json.loads(json.dumps(chk.to_dict()))
    item = next(i for i in d["items"] if i["name"] == "lmi")
    assert item["verdict"] is None and item["relation"] == "not run"
    assert item["sdp"]["run"] is False and item["sdp"]["policy"] == "never"
    assert item["sdp"]["estimate"]["flops"] > 0
    assert any(n.startswith("lmi: not run") for n in chk.notes)
    row = next(line for line in str(chk).splitlines() if line.strip().startswith("lmi"))
    assert "skipped" in row and "not run" in row


def test_the_keyword_runs_an_sdp_item_the_size_would_skip(monkeypatch):
    from obscert.crosscheck import sdp_plan

    monkeypatch.setattr(sdp_plan, "SDP_SKIP_FACTOR", 0.0)   # every SDP is "too large"
    sys = single_channel_augmented(-0.01, -0.01)
    assert cross_check(sys).item("lmi").skipped
    forced = cross_check(sys, sdp="always").item("lmi")
    assert not forced.skipped and forced.verdict == "detectable"
    assert forced.sdp is not None and forced.sdp.factor > forced.sdp.limit


def test_an_unknown_sdp_policy_is_refused():
    with pytest.raises(oc.ModelError, match="sdp must be one of"):
        cross_check(single_channel_augmented(-0.01, -0.01), sdp="maybe")


def test_each_item_announces_its_phase_in_the_order_it_runs():
    from obscert.entry import phase_listener

    seen: list[str] = []
    with phase_listener(seen.append):
        chk = cross_check(sins16())
    assert chk.consistent
    assert [p for p in seen if p.startswith("cross-check")] == [
        "cross-check: the default certificate", "cross-check: lmi item",
        "cross-check: Lyapunov certificate", "cross-check: Riccati filter",
        "cross-check: Kalman decomposition", "cross-check: PBH test at 16 eigenvalues",
        "cross-check: exact structure", "cross-check: H2 observer against the Kalman filter"]
    # the default certificate's own phases come after its announcement
    first = seen.index("cross-check: the default certificate")
    assert any(p.startswith("distance bracket") for p in seen[first:])
