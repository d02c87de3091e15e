"""``obscert cross-check``: the table, the JSON document and ``--sdp``."""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
C1 = str(ROOT / "problems" / "paper" / "c1-single-channel.toml")
NOT_DETECTABLE = str(ROOT / "problems" / "examples" / "explicit-not-detectable.toml")


def test_the_table_of_a_consistent_problem_exits_0(cli) -> None:
    code, out, _ = cli("cross-check", C1)
    assert code == 0
    assert "consistent" in out and "lmi" in out and "skipped" not in out


def test_sdp_never_skips_the_lmi_item_in_the_json_document(cli) -> None:
    code, out, _ = cli("cross-check", C1, "--json", "--sdp", "never")
    doc = json.loads(out)
    assert code == 0 and doc["exit_code"] == 0 and doc["command"] == "cross-check"
    assert doc["skipped"] == ["lmi"] and doc["consistent"] is True
    lmi = next(i for i in doc["cross_check"]["items"] if i["name"] == "lmi")
    assert lmi["verdict"] is None and lmi["sdp"]["run"] is False and lmi["sdp"]["policy"] == "never"
    code, out, _ = cli("cross-check", C1, "--json")
    doc = json.loads(out)
    assert doc["skipped"] == []
    lmi = next(i for i in doc["cross_check"]["items"] if i["name"] == "lmi")
    assert lmi["verdict"] == "detectable" and lmi["sdp"]["run"] is True


def test_sdp_always_runs_the_item_the_size_would_skip(cli, monkeypatch) -> None:
    from obscert.crosscheck import sdp_plan

    monkeypatch.setattr(sdp_plan, "SDP_SKIP_FACTOR", 0.0)
    code, out, _ = cli("--quiet", "cross-check", C1)
    assert code == 0 and "lmi not run" in out
    code, out, _ = cli("cross-check", C1, "--json", "--sdp", "always")
    assert json.loads(out)["skipped"] == []


def test_a_not_detectable_problem_is_consistent_too(cli) -> None:
    code, out, _ = cli("cross-check", NOT_DETECTABLE, "--json")
    doc = json.loads(out)
    assert code == 0 and doc["verdict"] == "not_detectable" and doc["consistent"] is True


def test_a_bad_sdp_value_is_a_usage_error(cli) -> None:
    code, _, err = cli("cross-check", C1, "--sdp", "sometimes")
    assert code == 2 and "--sdp" in err


def test_large_models_name_each_phase_on_standard_error(cli, monkeypatch) -> None:
    from obscert.cli import console

    code, _, err = cli("cross-check", C1)
    assert code == 0 and "cross-check: PBH test" not in err   # a small model: silent
    monkeypatch.setattr(console, "PROGRESS_MIN_STATES", 1)
    code, _, err = cli("cross-check", C1)
    assert code == 0
    assert "obscert: cross-check: cross-check: the default certificate" in err
    assert "cross-check: PBH test at" in err and "s so far)" in err
    code, _, err = cli("--quiet", "cross-check", C1)
    assert code == 0 and "cross-check: PBH test" not in err
