"""``obscert check``: the regression gate, its exit-code precedence, JSON records, ``--data-rtol``."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import obscert
import obscert.certify.pipeline

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parents[1] / "data" / "problems"
VALID = DATA / "valid"
PAPER = ROOT / "problems" / "paper"


def test_check_empty_directory_exit_4(cli, tmp_path: Path) -> None:
    code, _, err = cli("check", str(tmp_path))
    assert code == 4 and "no problem files" in err


# --------------------------------------------------------------------------- check
@pytest.mark.slow
def test_check_bundled_problems_exit_0(cli, monkeypatch) -> None:
    monkeypatch.chdir(ROOT)
    code, out, _ = cli("check")  # default: problems/
    lines = out.splitlines()
    assert code == 0, out
    from obscert.problems import is_sweep_file

    files = sorted((ROOT / "problems").rglob("*.toml"))
    sweeps = [f for f in files if is_sweep_file(f)]  # sweep files are skipped by check
    assert [f.parent.name for f in sweeps] == ["sweeps"]
    count = len(files) - len(sweeps)
    assert lines[-1] == (f"check: {count} problem file(s): {count} passed, 0 failed, 0 invalid, "
                         "0 internal error(s)")
    assert len(lines) == count + 1 and all(line.startswith("PASS") for line in lines[:-1])


def _copy_with(tmp_path: Path, source: Path, old: str, new: str) -> Path:
    text = source.read_text(encoding="utf-8")
    assert old in text
    target = tmp_path / source.name
    target.write_text(text.replace(old, new), encoding="utf-8")
    return target


def test_check_fails_when_an_expectation_is_changed(cli, tmp_path: Path) -> None:
    src = PAPER / "c2-equal-alphas-paper-sign.toml"
    changed = _copy_with(tmp_path, src, "rank = 4", "rank = 5")
    code, out, _ = cli("check", str(changed))
    assert code == 1
    assert "FAIL    c2-equal-alphas-paper-sign [not_detectable]" in out
    assert "rank: expected 5, found 4 (n = 5)" in out
    assert out.splitlines()[-1].startswith("check: 1 problem file(s): 0 passed, 1 failed")
    changed = _copy_with(tmp_path, src, 'verdict = "not_detectable"', 'verdict = "detectable"')
    code, out, _ = cli("check", str(changed))
    assert code == 1 and "verdict: expected 'detectable', found 'not_detectable'" in out


def test_check_collects_every_failure_with_precedence(cli, tmp_path: Path) -> None:
    failing = _copy_with(tmp_path, PAPER / "c1-single-channel.toml", "rank = 3", "rank = 2")
    invalid = tmp_path / "z-invalid.toml"
    shutil.copy(DATA / "invalid" / "unknown-key.toml", invalid)
    good = VALID / "not-detectable.toml"
    code, out, _ = cli("check", str(tmp_path), str(good))
    assert code == 1  # an expectation failed beats an invalid file
    assert "FAIL    c1-single-channel" in out
    assert f"INVALID {invalid}:9, key 'certify.solver'" in out
    assert "PASS    valid-not-detectable" in out
    assert "3 problem file(s): 1 passed, 1 failed, 1 invalid, 0 internal error(s)" in out
    failing.unlink()
    code, out, _ = cli("check", str(tmp_path), str(good))
    assert code == 4  # an invalid file, no failed expectation


def test_check_internal_error_exit_5_and_other_files_still_run(cli, monkeypatch) -> None:
    real = obscert.certify.certify_detectability

    def flaky(sys_, *args, **kwargs):
        if sys_.n == 5:
            raise ZeroDivisionError("planted")
        return real(sys_, *args, **kwargs)

    monkeypatch.setattr(obscert.certify, "certify_detectability", flaky)
    code, out, _ = cli("check", str(VALID / "not-detectable.toml"), str(VALID / "no-expect.toml"))
    assert code == 5
    assert "internal error ZeroDivisionError: planted" in out
    assert "PASS    valid-no-expect [detectable] (no expectations)" in out


def test_check_valid_folder_and_quiet(cli) -> None:
    code, out, _ = cli("check", str(VALID))
    assert code == 0 and out.count("PASS") == 4
    code, out, _ = cli("check", str(VALID), "--quiet")
    assert code == 0 and out.count("\n") == 1 and out.startswith("check: 4 problem file(s): 4 passed")


# --------------------------------------------------------------------------- flights
FLIGHTS = ROOT / "problems" / "flights"


def test_check_flights_pass_and_a_changed_ratio_fails(cli, tmp_path: Path) -> None:
    code, out, _ = cli("check", str(FLIGHTS))
    count = len(list(FLIGHTS.glob("*.toml")))
    assert code == 0 and out.count("PASS") == count
    assert "PASS    flight-two-position-90deg [observable] (interval_rank," in out
    changed = _copy_with(tmp_path, FLIGHTS / "two-position.toml", "ba_x = 0.3", "ba_x = 0.01")
    code, out, _ = cli("check", str(changed))
    assert code == 1
    assert "FAIL    flight-two-position-90deg [observable]" in out
    assert "ratio_max.ba_x: expected at most 0.01, found 0." in out
    changed = _copy_with(tmp_path, FLIGHTS / "stationary.toml", "interval_rank = 12", "interval_rank = 13")
    code, out, _ = cli("check", str(changed))
    assert code == 1 and "interval_rank: expected 13, found 12 (n = 15, over [0, 120])" in out


# --------------------------------------------------------------------------- --json at the top level
def _json_run(*argv: str) -> tuple[int, dict]:
    """Run the real command in a subprocess: the process exit code and its parsed stdout."""
    proc = subprocess.run([sys.executable, "-m", "obscert", *argv], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)
    return proc.returncode, json.loads(proc.stdout)  # exactly one strict JSON document


@pytest.mark.slow
def test_check_json_one_record_per_file(tmp_path: Path) -> None:
    failing = _copy_with(tmp_path, PAPER / "c1-single-channel.toml", "rank = 3", "rank = 2")
    invalid = tmp_path / "z-invalid.toml"
    shutil.copy(DATA / "invalid" / "unknown-key.toml", invalid)
    good = VALID / "not-detectable.toml"
    exit_code, doc = _json_run("check", str(tmp_path), str(good), "--json")
    assert exit_code == doc["exit_code"] == 1
    assert doc["command"] == "check" and doc["counts"] == {"pass": 1, "fail": 1, "invalid": 1, "error": 0}
    records = {Path(r["file"]).name: r for r in doc["files"]}
    assert [r["file"] for r in doc["files"]] == [str(failing), str(invalid), str(good)]
    fail, bad, ok = records[failing.name], records[invalid.name], records[good.name]
    assert (fail["status"], fail["exit_code"], fail["problem"]) == ("fail", 1, "c1-single-channel")
    assert [f["key"] for f in fail["failed"]] == ["rank"]
    assert fail["failed"][0]["expected"] == 2 and fail["failed"][0]["found"] == 3
    assert "observable" in [p["key"] for p in fail["passed"]]
    assert (bad["status"], bad["exit_code"], bad["problem"]) == ("invalid", 4, None)
    assert bad["error"]["key"] == "certify.solver" and bad["error"]["line"] == 9
    assert (ok["status"], ok["exit_code"], ok["verdict"], ok["failed"]) == ("pass", 0, "not_detectable", [])
    failing.unlink()
    exit_code, doc = _json_run("check", str(tmp_path), "--json")
    assert exit_code == doc["exit_code"] == 4 and doc["counts"]["invalid"] == 1
    exit_code, doc = _json_run("check", str(VALID), "--json")
    assert exit_code == doc["exit_code"] == 0 and doc["counts"]["pass"] == len(doc["files"]) == 4


@pytest.mark.slow
def test_check_json_with_no_files_is_still_json(tmp_path: Path) -> None:
    exit_code, doc = _json_run("check", str(tmp_path), "--json")
    assert exit_code == doc["exit_code"] == 4 and doc["files"] == []
    assert "no problem files" in doc["error"]["message"]


def test_check_data_rtol_override_reaches_every_file(cli, tmp_path: Path) -> None:
    shutil.copy(PAPER / "c4-spatial-manoeuvre.toml", tmp_path / "c4.toml")
    code, out, _ = cli("check", str(tmp_path), "--json")
    assert code == 0 and json.loads(out)["files"][0]["distance"]["data_rtol"] == 1e-9
    code, out, _ = cli("check", str(tmp_path), "--data-rtol", "1e-3", "--json")
    rec = json.loads(out)["files"][0]
    assert code == 1 and rec["verdict"] == "not_detectable"
    assert rec["distance"]["data_rtol"] == 1e-3


# --------------------------------------------------------------------------- [parametric]
PARAMETRIC = ROOT / "problems" / "parametric"


def test_check_runs_the_parametric_expectations(cli, tmp_path: Path) -> None:
    code, out, _ = cli("check", str(PARAMETRIC / "single-channel.toml"))
    assert code == 0 and "parametric.generic_rank" in out and "parametric.conditions" in out
    changed = _copy_with(tmp_path, PARAMETRIC / "single-channel.toml", '"g = 0"]', '"g = 1"]')
    code, out, _ = cli("check", str(changed))
    assert code == 1 and out.startswith("FAIL") and "parametric.conditions: expected" in out
    changed = _copy_with(tmp_path, PARAMETRIC / "sins16-markov-rates.toml", "generic_rank = 16",
                         "generic_rank = 15")
    code, out, _ = cli("check", str(changed), "--json")
    record = json.loads(out)["files"][0]
    assert code == 1 and [f["key"] for f in record["failed"]] == ["parametric.generic_rank"]
    assert record["failed"][0]["found"] == 16
