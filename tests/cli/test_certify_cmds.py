"""``obscert certify`` and ``obscert synthesize``: verdicts, exit codes, [flight] problems, exports, JSON."""

from __future__ import annotations

import json
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from obscert.certify.certificate import DetectabilityCertificate
from obscert.problems import load_problem

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parents[1] / "data" / "problems"
VALID = DATA / "valid"
PAPER = ROOT / "problems" / "paper"


# --------------------------------------------------------------------------- certify
def test_certify_detectable_exit_0_and_summary(cli) -> None:
    code, out, _ = cli("certify", str(VALID / "hand-written.toml"))
    assert code == 0
    assert "verdict:      detectable" in out
    assert "rank:         2 of 3 (not observable" in out
    assert "unobservable states: x3" in out
    assert "unobservable eigenvalues: -0.25" in out
    assert "certified decay rate a" in out and "margins:" not in out  # specialist detail
    assert "verified:     rigorous-float" in out
    code, verbose, _ = cli("certify", str(VALID / "hand-written.toml"), "-v")
    assert code == 0 and "margins:" in verbose


def test_an_observable_system_shows_no_rank_noise_unless_verbose(cli) -> None:
    code, out, _ = cli("certify", str(PAPER / "c2-distinct-alphas.toml"))
    assert code == 0 and "rank:         5 of 5 (observable)\n" in out
    assert "dropped singular values" not in out
    _, verbose, _ = cli("certify", str(PAPER / "c2-distinct-alphas.toml"), "-v")
    # the evidence of the rank decision: every step kept all it saw, and by how much
    assert "observable; no singular value dropped, smallest kept " in verbose


def test_certify_not_detectable_exit_1_names_the_unobservable_part(cli) -> None:
    code, out, _ = cli("certify", str(PAPER / "c2-equal-alphas-paper-sign.toml"))
    assert code == 1
    assert "verdict:      not_detectable" in out
    assert "unobservable states: alpha, d_omega, d_w" in out
    assert "unobservable directions (vectors the state moves along unseen):" in out
    assert "    [alpha: 1, d_omega: 0.001, d_w: -9.81]\n" in out   # a vector, not a sum
    assert "witness:      eigenvalue 0.001" in out


def test_certify_inconclusive_exit_3_gives_reason(cli) -> None:
    code, out, _ = cli("certify", str(VALID / "inconclusive.toml"))
    assert code == 3
    assert "verdict:      inconclusive" in out
    assert "reason:       " in out and "stability margin" in out
    assert "unobservable eigenvalues: 0+1j, 0-1j" in out


def test_certify_exact_flag_and_quiet(cli) -> None:
    code, out, _ = cli("--quiet", "certify", str(VALID / "hand-written.toml"), "--exact")
    assert code == 0
    assert out == "hand-written-explicit: detectable\n"
    code, out, _ = cli("certify", "--json", "--exact", str(VALID / "hand-written.toml"))
    # the Lyapunov part is checked exactly (verification "exact"); the robust radius the
    # verdict rests on is proven in rigorous floating point (DetectabilityCertificate.proofs)
    cert = json.loads(out)["certificate"]
    assert code == 0 and cert["verification"] == "exact" and cert["robust"] is not None
    assert DetectabilityCertificate.from_dict(cert).verify(mode="exact")


def test_certify_json_is_a_checkable_certificate(cli) -> None:
    path = VALID / "hand-written.toml"
    code, out, _ = cli("certify", "--json", str(path))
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


# --------------------------------------------------------------------------- flights
FLIGHTS = ROOT / "problems" / "flights"


def test_certify_flight_exit_codes_text_and_quiet(cli) -> None:
    code, out, _ = cli("certify", str(FLIGHTS / "two-position.toml"))
    assert code == 0
    assert "verdict:      observable" in out and "rank:         15 of 15 over the interval" in out
    assert "rank growth:  3 by t = 0, 12 by t = 60, 15 by t = 70" in out
    assert "ba_x" in out and "ratio" in out  # the posterior / prior table
    code, out, _ = cli("certify", str(FLIGHTS / "stationary.toml"), "--quiet")
    assert code == 1 and out == "flight-stationary: not_observable\n"


def test_certify_flight_json(cli) -> None:
    code, out, _ = cli("certify", str(FLIGHTS / "stationary.toml"), "--json")
    doc = json.loads(out)
    assert code == 1 and doc["exit_code"] == 1 and doc["command"] == "certify"
    assert doc["verdict"] == "not_observable" and doc["kind"] == "flight"
    assert doc["interval_observability"]["rank"] == 12
    assert doc["rank_steps"] == [{"time": 0.0, "rank": 3}, {"time": 120.0, "rank": 12}]
    assert doc["passed"] is True and all(e["ok"] for e in doc["expectations"])


def test_flight_refuses_exact_and_synthesize(cli) -> None:
    path = str(FLIGHTS / "stationary.toml")
    code, out, err = cli("certify", "--exact", path)
    assert code == 2 and out == "" and "--exact applies to time-invariant problems" in err
    code, out, err = cli("synthesize", path)
    assert code == 4 and out == ""
    assert err == (f"obscert: error: {path}, key 'flight': synthesize designs a gain for a "
                   "time-invariant [model] or [system]; a [flight] problem has none\n")


# --------------------------------------------------------------------------- synthesize, report, bench
EXAMPLES = ROOT / "problems" / "examples"


def test_synthesize_designs_verifies_and_exports(cli, tmp_path: Path) -> None:
    pytest.importorskip("obscert.observer")
    from obscert.export.json_document import load_exported_json

    example = EXAMPLES / "explicit-continuous.toml"
    code, out, _ = cli("synthesize", str(example))
    assert code == 0
    assert "verdict:    designed" in out and "verified:   True (gain and certificate)" in out
    assert "bound:      0.4" in out
    target = tmp_path / "gain.h"
    code, out, _ = cli("synthesize", str(example), "--export", "c", "-o", str(target))
    assert code == 0 and f"wrote the c export to {target}" in out
    header = target.read_text(encoding="utf-8")
    assert "#ifndef OBSCERT_OBSERVER_H" in header and "example-explicit-continuous" in header
    code, out, _ = cli("synthesize", str(example), "--export", "json")
    assert code == 0
    exported = load_exported_json(out)  # stdout carries only the export
    L = np.asarray(exported["L"], dtype=float)
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, -0.5]])
    F = A - L @ np.array([[1.0, 0.0, 0.0]])
    assert np.max(np.linalg.eigvals(F).real) < -0.4  # the exported gain meets the design rate


def test_synthesize_not_detectable_exit_1_with_the_witness_of_certify(cli) -> None:
    pytest.importorskip("obscert.observer")
    code, out, err = cli("synthesize", str(EXAMPLES / "explicit-not-detectable.toml"),
                          "--export", "json")
    assert code == 1 and out == ""  # standard output is reserved for the export
    assert "verdict:    not_detectable" in err and "witness:    eigenvalue 0.2" in err
    assert "nothing exported" in err
    code, out, _ = cli("synthesize", str(EXAMPLES / "explicit-not-detectable.toml"))
    assert code == 1 and "verified:   True (detectability certificate" in out
    c_code, c_out, _ = cli("certify", str(EXAMPLES / "explicit-not-detectable.toml"))
    assert c_code == code and "verdict:      not_detectable" in c_out
    assert "witness:      eigenvalue 0.2" in c_out


def test_synthesize_vertices_and_region_reach_the_design(cli, tmp_path: Path) -> None:
    pytest.importorskip("obscert.observer")
    path = tmp_path / "multi.toml"
    path.write_text('[problem]\nname = "m"\n[model]\nbuilder = "single_channel_augmented"\n'
                    "params = { alpha_gyro = -0.01, alpha_accel = -0.02 }\n[synthesize]\n"
                    'objective = "region"\n[synthesize.region]\nhalf_plane = 0.001\ndisk = [-1.0, 2.0]\n'
                    "[[synthesize.vertices]]\ng = 9.78\n[[synthesize.vertices]]\ng = 9.83\n",
                    encoding="utf-8")
    code, out, _ = cli("synthesize", str(path))
    assert code == 0 and "vertices:   3 (one gain, one common P)" in out
    rows = [line for line in out.splitlines() if line.startswith("closed-loop eigenvalues (vertex")]
    assert len(rows) == 3
    for row in rows:  # every vertex's spectrum in Re < -0.001 and |z + 1| < 2
        values = [complex(v.replace(" ", "")) for v in row.split(": ", 1)[1].split(", ")]
        assert all(z.real < -0.001 and abs(z + 1.0) < 2.0 for z in values)


def test_synthesize_inconclusive_and_refused_export_exit_3(cli, monkeypatch) -> None:
    observer = pytest.importorskip("obscert.observer")
    import obscert.export as export

    example = str(EXAMPLES / "explicit-continuous.toml")
    real = observer.synthesize_observer
    design = real(load_problem(example).system, objective="decay", decay_rate=0.4)

    def refuse(*args, **kwargs):
        raise export.ExportError("rounding L to float32 breaks the certificate")

    monkeypatch.setattr(export, "export_gain", refuse)
    code, _, err = cli("synthesize", example, "--export", "c")
    assert code == 3 and "export refused: rounding L to float32" in err
    unproven = types.SimpleNamespace(verdict="inconclusive", reason="solver stalled", bound=None,
                                     closed_loop_eigenvalues=None, systems=design.systems,
                                     verify=lambda: False)
    monkeypatch.setattr(observer, "synthesize_observer", lambda *a, **k: unproven)
    code, out, _ = cli("synthesize", example)
    assert code == 3 and "reason:     solver stalled" in out


def test_objective_override_sets_aside_the_other_objectives_keys(cli, tmp_path: Path) -> None:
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
    code, out, _ = cli("synthesize", str(path))
    assert code == 0 and "objective:  h2" in out
    # --objective decay: the h2 keys are named as set aside, and the decay design runs
    code, out, _ = cli("synthesize", str(path), "--objective", "decay")
    assert code == 0, out
    assert "objective:  decay" in out and "verdict:    designed" in out
    assert "keys not used by decay: Q, R" in out
    # the same objective as the file: nothing is set aside
    code, out, _ = cli("synthesize", str(path), "--objective", "h2")
    assert code == 0 and "not used by" not in out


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
@pytest.mark.slow
def test_certify_json_top_level(path: Path, verdict: str, code: int) -> None:
    exit_code, doc = _json_run("certify", str(path), "--json")
    assert exit_code == doc["exit_code"] == code
    assert {"command", "verdict", "exit_code", "problem", "file", "certificate", "observability"} <= set(doc)
    assert doc["command"] == "certify" and doc["verdict"] == verdict
    assert doc["problem"] == load_problem(path).name and doc["file"] == str(path)
    assert doc["certificate"]["verdict"] == verdict  # the full certificate is kept
    assert DetectabilityCertificate.from_dict(doc["certificate"]).verify() is (verdict != "inconclusive")


@pytest.mark.slow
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
    assert exit_code == doc["exit_code"] == 1 and doc["verdict"] == "not_detectable"
    assert doc["verified"] is True


def test_synthesize_json_with_export_to_stdout_is_a_usage_error(cli) -> None:
    code, out, err = cli("synthesize", str(EXAMPLES / "explicit-continuous.toml"), "--json",
                          "--export", "json")
    assert code == 2 and out == "" and "give -o FILE" in err


def test_certify_json_has_the_distance_at_top_level(cli) -> None:
    code, out, _ = cli("certify", str(PAPER / "c4-spatial-manoeuvre.toml"), "--json")
    doc = json.loads(out)
    assert code == 0 and set(doc["distance"]) == {"lower", "upper", "data_rtol"}
    assert doc["distance"]["data_rtol"] == 1e-9
    assert 0 < doc["distance"]["lower"] <= doc["distance"]["upper"]
    cert = doc["certificate"]["distance"]
    assert (cert["lower"], cert["upper"]) == (doc["distance"]["lower"], doc["distance"]["upper"])


def test_synthesize_shows_the_radius_and_data_rtol_reaches_the_export(cli, tmp_path: Path) -> None:
    path = VALID / "hand-written.toml"
    code, out, _ = cli("synthesize", str(path))
    assert code == 0
    assert "robustness radius of this gain, and the distance to non-detectability: [" in out
    # at a data precision the pair's distance does not exceed, the design is refuted as
    # certify refutes the pair, and nothing is exported
    code, out, err = cli("synthesize", str(path), "--export", "json", "-o",
                          str(tmp_path / "g.json"), "--data-rtol", "0.9")
    c_code, c_out, _ = cli("certify", str(path), "--data-rtol", "0.9")
    assert code == c_code == 1 and "verdict:    not_detectable" in out
    assert "nothing exported" in err and not (tmp_path / "g.json").exists()



# ----------------------------------------------------------- synthesize --export --dt --form
def test_synthesize_exports_the_discrete_filter(cli, tmp_path: Path) -> None:
    from obscert.export import load_exported_filter

    example = EXAMPLES / "explicit-continuous.toml"
    target = tmp_path / "filter.h"
    code, out, _ = cli("synthesize", str(example), "--export", "c", "--dt", "0.01", "--form",
                       "filter", "-o", str(target))
    assert code == 0 and f"wrote the c export to {target}" in out
    header = target.read_text(encoding="utf-8")
    assert "static inline void obscert_filter_step(" in header
    assert "#define OBSCERT_FILTER_DT 0.01" in header
    code, out, _ = cli("synthesize", str(example), "--export", "json", "--dt", "0.01",
                       "--form", "predictor", "--dtype", "float64")
    assert code == 0
    doc = load_exported_filter(out)
    assert doc["form"] == "predictor" and doc["dtype"] == "float64" and doc["dt"] == 0.01
    F = doc["Phi"] - doc["K"] @ doc["H"]
    assert np.max(np.abs(np.linalg.eigvals(F))) < 1.0


def test_synthesize_takes_the_filter_export_from_the_problem_file(cli, tmp_path: Path) -> None:
    from obscert.export import load_exported_filter

    text = (EXAMPLES / "explicit-continuous.toml").read_text(encoding="utf-8")
    target = tmp_path / "from-file.json"
    problem = tmp_path / "with-export.toml"
    problem.write_text(text + f'\n[export]\nformat = "json"\ndt = 0.02\nform = "predictor"\n'
                       f'dtype = "float64"\noutput = "{target.as_posix()}"\n', encoding="utf-8")
    code, _, _ = cli("synthesize", str(problem))
    assert code == 0
    doc = load_exported_filter(target.read_text(encoding="utf-8"))
    assert (doc["form"], doc["dtype"], doc["dt"]) == ("predictor", "float64", 0.02)
    code, _, _ = cli("synthesize", str(problem), "--form", "filter", "-o",
                     str(tmp_path / "override.json"))
    assert code == 0
    assert load_exported_filter((tmp_path / "override.json").read_text())["form"] == "filter"


def test_synthesize_filter_options_need_a_format_and_a_positive_dt(cli) -> None:
    example = str(EXAMPLES / "explicit-continuous.toml")
    code, _, err = cli("synthesize", example, "--dt", "0.01")
    assert code == 2 and "--export" in err
    code, _, err = cli("synthesize", example, "--export", "c", "--dt", "-1")
    assert code == 2 and "--dt" in err


def test_synthesize_refused_filter_export_exit_3(cli) -> None:
    example = str(EXAMPLES / "explicit-continuous.toml")
    # data_rtol 0.1: below the design's own radius (so it is designed), above the sampled
    # filter's (so its export is refused); at 0.5 the pair itself is not detectable
    code, _, err = cli("synthesize", example, "--export", "c", "--dt", "0.01", "--data-rtol",
                       "0.1")
    assert code == 3 and "export refused" in err and "force=True" in err


def test_a_bad_export_table_names_its_key(cli, tmp_path: Path) -> None:
    text = (EXAMPLES / "explicit-continuous.toml").read_text(encoding="utf-8")
    problem = tmp_path / "bad.toml"
    problem.write_text(text + '\n[export]\nform = "smoother"\n', encoding="utf-8")
    code, _, err = cli("synthesize", str(problem))
    assert code == 4 and "export.form" in err

# --------------------------------------------------------------------------- large models
def _sized_problem(tmp_path, n: int, robust: bool = True):
    import numpy as np

    from obscert import LinearSystem
    from obscert.problems import parse_problem

    sys_ = LinearSystem(-np.eye(n), np.eye(1, n))
    text = sys_.to_toml("big").replace("[system]", f"[certify]\nrobust = {str(robust).lower()}\n\n"
                                       "[system]", 1)
    return parse_problem(text, tmp_path / "big.toml")


@pytest.mark.slow
@pytest.mark.parametrize(("n", "robust", "warned", "phases"), [
    (700, True, True, True), (220, True, False, True), (220, False, False, True),
    (50, True, False, False)])
def test_large_models_show_phases_and_warn_before_minutes(tmp_path, capsys, n, robust, warned,
                                                          phases):
    from obscert.cli.certify_cmds import _large_model_notes
    from obscert.cli.console import Console
    from obscert.entry import announce_phase

    problem = _sized_problem(tmp_path, n, robust)
    with _large_model_notes(problem, Console(quiet=False, verbose=False)):
        announce_phase("observability structure")
    err = capsys.readouterr().err
    assert ("estimated (by size) to take" in err) is warned
    assert ("certify: observability structure" in err) is phases
    with _large_model_notes(problem, Console(quiet=True, verbose=False)):
        announce_phase("observability structure")
    assert capsys.readouterr().err == ""


def test_the_size_estimate_passes_through_its_measurements():
    from obscert.cli.certify_cmds import estimated_seconds

    assert estimated_seconds(100, True) == pytest.approx(0.23)
    assert estimated_seconds(1000, True) == pytest.approx(329, rel=0.1)
    assert estimated_seconds(2000, True) > estimated_seconds(1000, True) > 60
    assert estimated_seconds(2000, False) < estimated_seconds(2000, True)
