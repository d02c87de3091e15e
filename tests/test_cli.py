"""The command line: every exit code, golden error messages, check, JSON, progress, subprocess."""

from __future__ import annotations

import io
import json
import shutil
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

import obscert
import obscert.certify.detectability
from obscert.certify.certificate import DetectabilityCertificate
from obscert.cli import EXIT_CODES, run
from obscert.problems import load_problem

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data" / "problems"
VALID = DATA / "valid"
INVALID = sorted((DATA / "invalid").glob("*.toml"))
PAPER = ROOT / "problems" / "paper"


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = run(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_exit_code_table_matches_design() -> None:
    assert EXIT_CODES == {"ok": 0, "refuted": 1, "usage": 2, "inconclusive": 3, "invalid": 4,
                          "internal": 5}


# --------------------------------------------------------------------------- certify
def test_certify_detectable_exit_0_and_summary(capsys) -> None:
    code, out, _ = _run(capsys, "certify", str(VALID / "hand-written.toml"))
    assert code == 0
    assert "verdict:      detectable" in out
    assert "rank:         2 of 3 (not observable" in out
    assert "unobservable states: x3" in out
    assert "unobservable eigenvalues: -0.25" in out
    assert "certified decay rate a" in out and "margins:" in out
    assert "verified:     rigorous-float" in out


def test_certify_not_detectable_exit_1_names_the_unobservable_part(capsys) -> None:
    code, out, _ = _run(capsys, "certify", str(PAPER / "c2-equal-alphas-paper-sign.toml"))
    assert code == 1
    assert "verdict:      not_detectable" in out
    assert "unobservable states: alpha, d_omega, d_w" in out
    assert "alpha + 0.001*d_omega - 9.81*d_w" in out
    assert "witness:      eigenvalue 0.001" in out


def test_certify_inconclusive_exit_3_gives_reason(capsys) -> None:
    code, out, _ = _run(capsys, "certify", str(VALID / "inconclusive.toml"))
    assert code == 3
    assert "verdict:      inconclusive" in out
    assert "reason:       " in out and "stability margin" in out
    assert "unobservable eigenvalues: 0+1j, 0-1j" in out


def test_certify_exact_flag_and_quiet(capsys) -> None:
    code, out, _ = _run(capsys, "--quiet", "certify", str(VALID / "hand-written.toml"), "--exact")
    assert code == 0
    assert out == "hand-written-explicit: detectable\n"
    code, out, _ = _run(capsys, "certify", "--json", "--exact", str(VALID / "hand-written.toml"))
    # the Lyapunov part is checked exactly; the robust radius the verdict rests on is proven
    # in rigorous floating point, and the certificate says so
    cert = json.loads(out)["certificate"]
    assert code == 0 and cert["verification"] == "rigorous-float" and cert["robust"] is not None
    assert DetectabilityCertificate.from_dict(cert).verify(mode="exact")


def test_certify_json_is_a_checkable_certificate(capsys) -> None:
    path = VALID / "hand-written.toml"
    code, out, _ = _run(capsys, "certify", "--json", str(path))
    assert code == 0
    payload = json.loads(out)  # strict JSON: no Infinity/NaN literals
    assert payload["problem"] == "hand-written-explicit" and payload["file"] == str(path)
    obs = payload["observability"]
    assert obs["rank"] == 2 and obs["unobservable_states"] == ["x3"]
    cert = DetectabilityCertificate.from_dict(payload["certificate"])
    assert cert.verdict == "detectable" and cert.verify()
    # the certified system is the hand-written one, bit for bit
    A = np.array([[0.0, 1.0, 0.0], [-4.0, -0.4, 0.0], [0.0, 0.0, -0.25]])
    np.testing.assert_array_equal(cert.system.A, A)
    np.testing.assert_array_equal(cert.system.C, [[1.0, 0.0, 0.0]])
    # independent properties of the evidence: P > 0 and A - L C decays at the certified rate
    P, L = np.asarray(cert.P), np.asarray(cert.L)
    assert np.min(np.linalg.eigvalsh(0.5 * (P + P.T))) > 0
    F = A - L @ cert.system.C
    assert np.max(np.linalg.eigvals(F).real) <= -cert.decay_rate
    assert 0.2 <= cert.decay_rate < 0.25  # requested 0.2; the mode at -0.25 bounds every gain
    residual = F.T @ P + P @ F + 2 * cert.decay_rate * P
    assert np.max(np.linalg.eigvalsh(0.5 * (residual + residual.T))) < 0


# --------------------------------------------------------------------------- usage errors
@pytest.mark.parametrize(
    "argv",
    [[], ["frobnicate"], ["certify"], ["certify", "a.toml", "--fast"],
     ["synthesize", "a.toml", "--objective", "lqr"], ["synthesize", "a.toml", "--export", "xml"],
     ["report", "problems"]],
    ids=["no-command", "unknown-command", "missing-file-arg", "unknown-option", "bad-objective",
         "bad-export", "report-without-output"],
)
def test_usage_errors_return_2(capsys, argv: list[str]) -> None:
    code, out, err = _run(capsys, *argv)
    assert code == 2
    assert "usage: obscert" in err and out == ""


def test_version_and_help_return_0(capsys) -> None:
    code, out, _ = _run(capsys, "--version")
    assert code == 0 and out.strip() == f"obscert {obscert.__version__}"
    code, out, _ = _run(capsys, "--help")
    assert code == 0 and "exit codes" in out and "certify" in out


# --------------------------------------------------------------------------- invalid input
@pytest.mark.parametrize("path", INVALID, ids=lambda p: p.stem)
def test_invalid_files_exit_4_with_golden_message(capsys, path: Path) -> None:
    golden = path.with_suffix(".expected").read_text(encoding="utf-8").strip()
    code, out, err = _run(capsys, "certify", str(path))
    assert code == 4 and out == ""
    assert err == f"obscert: error: {golden.replace('{file}', str(path))}\n"


def test_missing_file_exit_4(capsys, tmp_path: Path) -> None:
    code, _, err = _run(capsys, "certify", str(tmp_path / "nope.toml"))
    assert code == 4 and "nope.toml" in err and "cannot read problem file" in err
    code, _, err = _run(capsys, "check", str(tmp_path / "nope"))
    assert code == 4 and "no such file or directory" in err


def test_check_empty_directory_exit_4(capsys, tmp_path: Path) -> None:
    code, _, err = _run(capsys, "check", str(tmp_path))
    assert code == 4 and "no problem files" in err


# --------------------------------------------------------------------------- internal error
def _boom(*args, **kwargs):
    raise RuntimeError("boom")


def test_internal_error_exit_5_traceback_only_with_verbose(capsys, monkeypatch) -> None:
    monkeypatch.setattr(obscert.certify, "certify_detectability", _boom)
    path = str(VALID / "hand-written.toml")
    code, out, err = _run(capsys, "certify", path)
    assert code == 5
    assert "obscert: internal error: RuntimeError: boom" in err
    assert "Traceback" not in err and "-v" in err
    code, out, err = _run(capsys, "certify", "-v", path)
    assert code == 5 and "Traceback (most recent call last)" in err and "RuntimeError: boom" in err


# --------------------------------------------------------------------------- check
def test_check_bundled_problems_exit_0(capsys, monkeypatch) -> None:
    monkeypatch.chdir(ROOT)
    code, out, _ = _run(capsys, "check")  # default: problems/
    lines = out.splitlines()
    assert code == 0, out
    count = len(sorted((ROOT / "problems").rglob("*.toml")))
    assert lines[-1] == (f"check: {count} problem file(s): {count} passed, 0 failed, 0 invalid, "
                         "0 internal error(s)")
    assert len(lines) == count + 1 and all(line.startswith("PASS") for line in lines[:-1])


def _copy_with(tmp_path: Path, source: Path, old: str, new: str) -> Path:
    text = source.read_text(encoding="utf-8")
    assert old in text
    target = tmp_path / source.name
    target.write_text(text.replace(old, new), encoding="utf-8")
    return target


def test_check_fails_when_an_expectation_is_changed(capsys, tmp_path: Path) -> None:
    src = PAPER / "c2-equal-alphas-paper-sign.toml"
    changed = _copy_with(tmp_path, src, "rank = 4", "rank = 5")
    code, out, _ = _run(capsys, "check", str(changed))
    assert code == 1
    assert "FAIL    c2-equal-alphas-paper-sign [not_detectable]" in out
    assert "rank: expected 5, found 4 (n = 5)" in out
    assert out.splitlines()[-1].startswith("check: 1 problem file(s): 0 passed, 1 failed")
    changed = _copy_with(tmp_path, src, 'verdict = "not_detectable"', 'verdict = "detectable"')
    code, out, _ = _run(capsys, "check", str(changed))
    assert code == 1 and "verdict: expected 'detectable', found 'not_detectable'" in out


def test_check_collects_every_failure_with_precedence(capsys, tmp_path: Path) -> None:
    failing = _copy_with(tmp_path, PAPER / "c1-single-channel.toml", "rank = 3", "rank = 2")
    invalid = tmp_path / "z-invalid.toml"
    shutil.copy(DATA / "invalid" / "unknown-key.toml", invalid)
    good = VALID / "not-detectable.toml"
    code, out, _ = _run(capsys, "check", str(tmp_path), str(good))
    assert code == 1  # an expectation failed beats an invalid file
    assert "FAIL    c1-single-channel" in out
    assert f"INVALID {invalid}:9, key 'certify.solver'" in out
    assert "PASS    valid-not-detectable" in out
    assert "3 problem file(s): 1 passed, 1 failed, 1 invalid, 0 internal error(s)" in out
    failing.unlink()
    code, out, _ = _run(capsys, "check", str(tmp_path), str(good))
    assert code == 4  # an invalid file, no failed expectation


def test_check_internal_error_exit_5_and_other_files_still_run(capsys, monkeypatch) -> None:
    real = obscert.certify.certify_detectability

    def flaky(sys_, *args, **kwargs):
        if sys_.n == 5:
            raise ZeroDivisionError("planted")
        return real(sys_, *args, **kwargs)

    monkeypatch.setattr(obscert.certify, "certify_detectability", flaky)
    code, out, _ = _run(capsys, "check", str(VALID / "not-detectable.toml"), str(VALID / "no-expect.toml"))
    assert code == 5
    assert "internal error ZeroDivisionError: planted" in out
    assert "PASS    valid-no-expect [detectable] (no expectations)" in out


def test_check_valid_folder_and_quiet(capsys) -> None:
    code, out, _ = _run(capsys, "check", str(VALID))
    assert code == 0 and out.count("PASS") == 4
    code, out, _ = _run(capsys, "check", str(VALID), "--quiet")
    assert code == 0 and out.count("\n") == 1 and out.startswith("check: 4 problem file(s): 4 passed")


class _FakeTTY(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_only_on_a_terminal_for_several_files(capsys, monkeypatch) -> None:
    tty = _FakeTTY()
    monkeypatch.setattr(sys, "stderr", tty)
    assert run(["check", str(VALID)]) == 0
    assert "\r[" in tty.getvalue() and "/4 " in tty.getvalue()
    tty = _FakeTTY()
    monkeypatch.setattr(sys, "stderr", tty)
    assert run(["check", str(VALID / "no-expect.toml")]) == 0  # one file: no bar
    assert tty.getvalue() == ""
    tty = _FakeTTY()
    monkeypatch.setattr(sys, "stderr", tty)
    assert run(["--quiet", "check", str(VALID)]) == 0
    assert tty.getvalue() == ""
    capsys.readouterr()
    assert run(["check", str(VALID)]) == 0  # captured stderr is not a terminal
    assert "\r[" not in capsys.readouterr().err


# --------------------------------------------------------------------------- synthesize, report, bench
EXAMPLES = ROOT / "problems" / "examples"


def test_synthesize_designs_verifies_and_exports(capsys, tmp_path: Path) -> None:
    pytest.importorskip("obscert.observer")
    from obscert.export.gain import load_exported_json

    example = EXAMPLES / "explicit-continuous.toml"
    code, out, _ = _run(capsys, "synthesize", str(example))
    assert code == 0
    assert "verdict:    designed" in out and "verified:   True (gain and certificate)" in out
    assert "bound:      0.4" in out
    target = tmp_path / "gain.h"
    code, out, _ = _run(capsys, "synthesize", str(example), "--export", "c", "-o", str(target))
    assert code == 0 and f"wrote the c export to {target}" in out
    header = target.read_text(encoding="utf-8")
    assert "#ifndef OBSCERT_OBSERVER_H" in header and "example-explicit-continuous" in header
    code, out, _ = _run(capsys, "synthesize", str(example), "--export", "json")
    assert code == 0
    exported = load_exported_json(out)  # stdout carries only the export
    L = np.asarray(exported["L"], dtype=float)
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, -0.5]])
    F = A - L @ np.array([[1.0, 0.0, 0.0]])
    assert np.max(np.linalg.eigvals(F).real) < -0.4  # the exported gain meets the design rate


def test_synthesize_infeasible_exit_1(capsys) -> None:
    pytest.importorskip("obscert.observer")
    code, out, err = _run(capsys, "synthesize", str(EXAMPLES / "explicit-not-detectable.toml"),
                          "--export", "json")
    assert code == 1 and out == ""  # standard output is reserved for the export
    assert "verdict:    infeasible" in err and "unobservable mode 0.2" in err
    assert "nothing exported" in err
    code, out, _ = _run(capsys, "synthesize", str(EXAMPLES / "explicit-not-detectable.toml"))
    assert code == 1 and "verified:   True (infeasibility witness)" in out


def test_synthesize_vertices_and_region_reach_the_design(capsys, tmp_path: Path) -> None:
    pytest.importorskip("obscert.observer")
    path = tmp_path / "multi.toml"
    path.write_text('[problem]\nname = "m"\n[model]\nbuilder = "single_channel_augmented"\n'
                    "params = { alpha_gyro = -0.01, alpha_accel = -0.02 }\n[synthesize]\n"
                    'objective = "region"\n[synthesize.region]\nhalf_plane = 0.001\ndisk = [-1.0, 2.0]\n'
                    "[[synthesize.vertices]]\ng = 9.78\n[[synthesize.vertices]]\ng = 9.83\n",
                    encoding="utf-8")
    code, out, _ = _run(capsys, "synthesize", str(path))
    assert code == 0 and "vertices:   3 (one gain, one common P)" in out
    rows = [line for line in out.splitlines() if line.startswith("closed-loop eigenvalues (vertex")]
    assert len(rows) == 3
    for row in rows:  # every vertex's spectrum in Re < -0.001 and |z + 1| < 2
        values = [complex(v.replace(" ", "")) for v in row.split(": ", 1)[1].split(", ")]
        assert all(z.real < -0.001 and abs(z + 1.0) < 2.0 for z in values)


def test_synthesize_inconclusive_and_refused_export_exit_3(capsys, monkeypatch) -> None:
    observer = pytest.importorskip("obscert.observer")
    import obscert.export as export

    example = str(EXAMPLES / "explicit-continuous.toml")
    real = observer.synthesize_observer
    design = real(load_problem(example).system, objective="decay", decay_rate=0.4)

    def refuse(*args, **kwargs):
        raise export.ExportError("rounding L to float32 breaks the certificate")

    monkeypatch.setattr(export, "export_gain", refuse)
    code, _, err = _run(capsys, "synthesize", example, "--export", "c")
    assert code == 3 and "export refused: rounding L to float32" in err
    unproven = types.SimpleNamespace(verdict="inconclusive", reason="solver stalled", bound=None,
                                     closed_loop_eigenvalues=None, systems=design.systems,
                                     verify=lambda: False)
    monkeypatch.setattr(observer, "synthesize_observer", lambda *a, **k: unproven)
    code, out, _ = _run(capsys, "synthesize", example)
    assert code == 3 and "reason:     solver stalled" in out


def test_report_and_bench_call_their_modules(capsys, monkeypatch, tmp_path: Path) -> None:
    seen: dict = {}

    def write_reports(problems, out_dir, progress=None):
        seen["report"] = ([p.name for p in problems], out_dir)
        progress(1, len(problems), problems[0].name)
        return [out_dir / "index.md"]

    def run_benchmarks(*, quick=False, out_dir="reports", progress=None):
        seen["bench"] = (quick, out_dir, progress)
        return types.SimpleNamespace(markdown_path=Path(out_dir) / "benchmarks.md",
                                     json_path=Path(out_dir) / "benchmarks.json", all_targets_met=True)

    monkeypatch.setitem(sys.modules, "obscert.report", types.SimpleNamespace(write_reports=write_reports))
    monkeypatch.setitem(sys.modules, "obscert.bench", types.SimpleNamespace(run_benchmarks=run_benchmarks))
    code, out, _ = _run(capsys, "report", str(VALID), "-o", str(tmp_path))
    assert code == 0 and seen["report"][1] == tmp_path and len(seen["report"][0]) == 4
    assert f"wrote {tmp_path / 'index.md'}" in out
    code, out, _ = _run(capsys, "bench", "--quick", "-o", str(tmp_path))
    assert code == 0 and seen["bench"][:2] == (True, tmp_path) and callable(seen["bench"][2])
    assert f"wrote {tmp_path / 'benchmarks.md'}" in out and "performance targets: all met" in out
    code, out, _ = _run(capsys, "--quiet", "bench")
    assert code == 0 and seen["bench"] == (False, "reports", None) and out == ""


def test_report_writes_markdown_json_and_figures(capsys, tmp_path: Path) -> None:
    pytest.importorskip("obscert.report")
    code, out, _ = _run(capsys, "report", str(VALID), "-o", str(tmp_path))
    assert code == 0
    assert f"wrote {tmp_path / 'valid.md'}" in out and "wrote 4 figure(s)" in out
    rows = json.loads((tmp_path / "valid.json").read_text(encoding="utf-8"))
    text = (tmp_path / "valid.md").read_text(encoding="utf-8")
    assert "hand-written-explicit" in text and "valid-inconclusive" in text
    assert len(list((tmp_path / "figures").glob("*.png"))) == 4
    assert rows  # the JSON twin of the Markdown exists and is valid JSON
    code, _, err = _run(capsys, "report", str(DATA / "invalid" / "unknown-key.toml"), "-o", str(tmp_path))
    assert code == 4 and "key 'certify.solver'" in err


def test_cli_keywords_match_the_real_report_and_bench_functions() -> None:
    import inspect

    bench = pytest.importorskip("obscert.bench")
    inspect.signature(bench.run_benchmarks).bind(quick=True, out_dir=Path("x"), progress=print)
    report = pytest.importorskip("obscert.report")
    inspect.signature(report.write_reports).bind([], Path("x"), progress=print)


# --------------------------------------------------------------------------- subprocess
def test_python_dash_m_and_entry_point(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "obscert", "check", str(VALID)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1].startswith("check: 4 problem file(s): 4 passed")
    exe = shutil.which("obscert")
    if exe is None:
        pytest.skip("the obscert console script is not on PATH (package not installed)")
    proc = subprocess.run([exe, "certify", str(PAPER / "c2-equal-alphas-paper-sign.toml")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1 and "not_detectable" in proc.stdout
    proc = subprocess.run([exe, "certify"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "usage: obscert" in proc.stderr


def test_objective_override_sets_aside_the_other_objectives_keys(capsys, tmp_path: Path) -> None:
    text = """
[problem]
name = "h2-file"
[system]
A = [[0.0, 1.0], [0.0, -1.0]]
C = [[1.0, 0.0]]
B = [[0.0], [1.0]]
[synthesize]
objective = "h2"
Q = [[1.0]]
R = [[0.1]]
"""
    path = tmp_path / "h2.toml"
    path.write_text(text, encoding="utf-8")
    code, out, _ = _run(capsys, "synthesize", str(path))
    assert code == 0 and "objective:  h2" in out
    # --objective decay: the h2 keys are named as set aside, and the decay design runs
    code, out, _ = _run(capsys, "synthesize", str(path), "--objective", "decay")
    assert code == 0, out
    assert "objective:  decay" in out and "verdict:    designed" in out
    assert "keys not used by decay: Q, R" in out
    # the same objective as the file: nothing is set aside
    code, out, _ = _run(capsys, "synthesize", str(path), "--objective", "h2")
    assert code == 0 and "not used by" not in out


FRAGILE = """
[problem]
name = "fragile-rank"
source = "tests: hand-built, a coupling 1.5 x the rank threshold"
[system]
A = [[-1.0, 1.5e-9], [1.5e-9, -0.5]]
C = [[1.0, 0.0]]
"""


def test_certify_text_names_a_fragile_rank_on_one_line(capsys, tmp_path: Path) -> None:
    path = tmp_path / "fragile.toml"
    path.write_text(FRAGILE, encoding="utf-8")
    code, out, _ = _run(capsys, "certify", str(path))
    assert code == 0
    lines = [ln for ln in out.splitlines() if ln.startswith("fragile rank:")]
    assert len(lines) == 1 and "neighbouring decision gives rank 1" in lines[0]
    calm = tmp_path / "calm.toml"
    calm.write_text(FRAGILE.replace("1.5e-9", "1e-3"), encoding="utf-8")
    code, out, _ = _run(capsys, "certify", str(calm))
    assert code == 0 and "neighbouring decision" not in out


# --------------------------------------------------------------------------- --json at the top level
def _json_run(*argv: str) -> tuple[int, dict]:
    """Run the real command in a subprocess: the process exit code and its parsed stdout."""
    proc = subprocess.run([sys.executable, "-m", "obscert", *argv], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)
    return proc.returncode, json.loads(proc.stdout)  # exactly one strict JSON document


@pytest.mark.parametrize("path, verdict, code", [
    (VALID / "hand-written.toml", "detectable", 0),
    (PAPER / "c2-equal-alphas-paper-sign.toml", "not_detectable", 1),
    (VALID / "inconclusive.toml", "inconclusive", 3),
], ids=["detectable", "not-detectable", "inconclusive"])
def test_certify_json_top_level(path: Path, verdict: str, code: int) -> None:
    exit_code, doc = _json_run("certify", str(path), "--json")
    assert exit_code == doc["exit_code"] == code
    assert {"command", "verdict", "exit_code", "problem", "file", "certificate", "observability"} <= set(doc)
    assert doc["command"] == "certify" and doc["verdict"] == verdict
    assert doc["problem"] == load_problem(path).name and doc["file"] == str(path)
    assert doc["certificate"]["verdict"] == verdict  # the full certificate is kept
    assert DetectabilityCertificate.from_dict(doc["certificate"]).verify() is (verdict != "inconclusive")


def test_certify_and_synthesize_json_on_invalid_input_exit_4() -> None:
    bad = DATA / "invalid" / "unknown-key.toml"
    for command in ("certify", "synthesize"):
        exit_code, doc = _json_run(command, str(bad), "--json")
        assert exit_code == doc["exit_code"] == 4
        assert doc["command"] == command and doc["verdict"] is None and doc["file"] == str(bad)
        assert doc["error"]["type"] == "ProblemFileError" and doc["error"]["key"] == "certify.solver"
        assert doc["error"]["line"] == 9


def test_synthesize_json_top_level(tmp_path: Path) -> None:
    example = EXAMPLES / "explicit-continuous.toml"
    exit_code, doc = _json_run("synthesize", str(example), "--json")
    assert exit_code == doc["exit_code"] == 0
    assert doc["verdict"] == "designed" and doc["verified"] is True and doc["objective"] == "decay"
    assert doc["problem"] == "example-explicit-continuous" and doc["file"] == str(example)
    L = np.array([float.fromhex(h) for h in doc["design"]["L"]["hex"]]).reshape(doc["design"]["L"]["shape"])
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, -0.5]])
    assert np.max(np.linalg.eigvals(A - L @ np.array([[1.0, 0.0, 0.0]])).real) < -0.4
    target = tmp_path / "gain.h"
    exit_code, doc = _json_run("synthesize", str(example), "--json", "--export", "c", "-o", str(target))
    assert exit_code == doc["exit_code"] == 0 and doc["export"] == {"format": "c", "path": str(target),
                                                                    "written": True}
    assert target.read_text(encoding="utf-8").startswith("/* obscert_observer")
    exit_code, doc = _json_run("synthesize", str(EXAMPLES / "explicit-not-detectable.toml"), "--json")
    assert exit_code == doc["exit_code"] == 1 and doc["verdict"] == "infeasible" and doc["verified"] is True


def test_synthesize_json_with_export_to_stdout_is_a_usage_error(capsys) -> None:
    code, out, err = _run(capsys, "synthesize", str(EXAMPLES / "explicit-continuous.toml"), "--json",
                          "--export", "json")
    assert code == 2 and out == "" and "give -o FILE" in err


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


def test_check_json_with_no_files_is_still_json(tmp_path: Path) -> None:
    exit_code, doc = _json_run("check", str(tmp_path), "--json")
    assert exit_code == doc["exit_code"] == 4 and doc["files"] == [] and "no problem files" in doc["error"]["message"]
