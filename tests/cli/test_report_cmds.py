"""``obscert report`` and ``obscert bench``: wiring to their modules and the written files."""

from __future__ import annotations

import json
import sys
import types
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[1] / "data" / "problems"
VALID = DATA / "valid"


def test_report_and_bench_call_their_modules(cli, monkeypatch, tmp_path: Path) -> None:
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
    code, out, _ = cli("report", str(VALID), "-o", str(tmp_path))
    assert code == 0 and seen["report"][1] == tmp_path and len(seen["report"][0]) == 4
    assert f"wrote {tmp_path / 'index.md'}" in out
    code, out, _ = cli("bench", "--quick", "-o", str(tmp_path))
    assert code == 0 and seen["bench"][:2] == (True, tmp_path) and callable(seen["bench"][2])
    assert f"wrote {tmp_path / 'benchmarks.md'}" in out and "performance targets: all met" in out
    code, out, _ = cli("--quiet", "bench")
    assert code == 0 and seen["bench"] == (False, "reports", None) and out == ""


def test_bench_systems_are_passed_on_and_need_an_output_directory(cli, monkeypatch,
                                                                  tmp_path: Path) -> None:
    seen: dict = {}

    def run_benchmarks(*, quick=False, out_dir="reports", progress=None, only=None):
        seen["only"], seen["out"] = only, out_dir
        return types.SimpleNamespace(markdown_path=Path(out_dir) / "benchmarks.md",
                                     json_path=Path(out_dir) / "benchmarks.json", all_targets_met=False)

    monkeypatch.setitem(sys.modules, "obscert.bench", types.SimpleNamespace(run_benchmarks=run_benchmarks))
    code, out, _ = cli("bench", "--systems", "cdplayer, fewmodes-*", "-o", str(tmp_path))
    assert code == 0 and seen == {"only": ["cdplayer", "fewmodes-*"], "out": tmp_path}
    seen.clear()
    code, _, err = cli("bench", "--systems", "cdplayer")
    assert code == 2 and "-o" in err and seen == {}


@pytest.mark.slow
def test_report_writes_markdown_json_and_figures(cli, tmp_path: Path) -> None:
    pytest.importorskip("obscert.report")
    code, out, _ = cli("report", str(VALID), "-o", str(tmp_path))
    assert code == 0
    assert f"wrote {tmp_path / 'valid.md'}" in out and "wrote 4 figure(s)" in out
    rows = json.loads((tmp_path / "valid.json").read_text(encoding="utf-8"))
    text = (tmp_path / "valid.md").read_text(encoding="utf-8")
    assert "hand-written-explicit" in text and "valid-inconclusive" in text
    assert len(list((tmp_path / "figures").glob("*.png"))) == 4
    assert rows  # the JSON twin of the Markdown exists and is valid JSON
    code, _, err = cli("report", str(DATA / "invalid" / "unknown-key.toml"), "-o", str(tmp_path))
    assert code == 4 and "key 'certify.solver'" in err


def test_cli_keywords_match_the_real_report_and_bench_functions() -> None:
    import inspect

    bench = pytest.importorskip("obscert.bench")
    inspect.signature(bench.run_benchmarks).bind(quick=True, out_dir=Path("x"), progress=print)
    inspect.signature(bench.run_benchmarks).bind(quick=True, out_dir=Path("x"), progress=print,
                                                 only=["cdplayer"])
    report = pytest.importorskip("obscert.report")
    inspect.signature(report.write_reports).bind([], Path("x"), progress=print)


def test_bench_sweep_calls_the_sweep_benchmark(cli, monkeypatch, tmp_path: Path) -> None:
    seen: dict = {}

    def run_sweep_benchmarks(points, rounds, *, dask=True, progress=None):
        seen["run"] = (points, rounds, dask, progress)
        return types.SimpleNamespace(all_targets_met=False)

    def write_sweep_benchmarks(result, out_dir):
        seen["out"] = out_dir
        return Path(out_dir) / "sweep-benchmarks.md", Path(out_dir) / "sweep-benchmarks.json"

    monkeypatch.setitem(sys.modules, "obscert.bench.sweep", types.SimpleNamespace(
        run_sweep_benchmarks=run_sweep_benchmarks, write_sweep_benchmarks=write_sweep_benchmarks))
    code, out, _ = cli("bench", "sweep", "--quick", "--no-dask", "-o", str(tmp_path))
    assert code == 0 and seen["run"][:3] == (200, 2, False) and callable(seen["run"][3])
    assert seen["out"] == tmp_path and f"wrote {tmp_path / 'sweep-benchmarks.md'}" in out
    assert "sweep targets: NOT all met" in out
    code, out, _ = cli("--quiet", "bench", "sweep", "--points", "40", "--rounds", "4")
    assert code == 0 and seen["run"] == (40, 4, True, None) and seen["out"] == Path("reports")


def test_bench_sweep_refuses_fewer_points_than_rounds(cli) -> None:
    pytest.importorskip("obscert.bench.sweep")
    code, _, err = cli("bench", "sweep", "--points", "3", "--rounds", "4", "--no-dask")
    assert code == 4 and "at least one point per round" in err and "points=3" in err


def test_bench_sweep_keywords_match_the_real_functions() -> None:
    import inspect

    sweep_bench = pytest.importorskip("obscert.bench.sweep")
    inspect.signature(sweep_bench.run_sweep_benchmarks).bind(200, 2, dask=False, progress=print)
    inspect.signature(sweep_bench.write_sweep_benchmarks).bind(object(), Path("x"))
