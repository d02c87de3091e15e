"""The sweep benchmark's report: targets met / not met / not measured, three digits."""

from __future__ import annotations

from obscert.bench.sweep_report import TARGETS, SweepBenchResult, render_sweep_markdown


def _result(dask: float | None) -> SweepBenchResult:
    values = {"overhead": 1.0412345, "speedup": 1.8765432, "dask": dask,
              "rate_fast": 123.456789, "rate_robust": 31.234567}
    met = {k: None if v is None else (v <= TARGETS[k][2] if TARGETS[k][1] == "<=" else v >= TARGETS[k][2])
           for k, v in values.items()}
    wall = {"loop_fast": (1.23456, 2.34567), "serial_fast": (1.3, 2.4)}
    return SweepBenchResult(
        points=10, rounds=2, wall=wall, cpu={k: v for k, v in wall.items()}, values=values,
        met=met, extra={"cert_rate_fast": 150.123, "cert_rate_robust": None},
        verdicts_agree=True, dask_startup_seconds=None,
        loads=((0.5, 0.6, 0.7), (1.25, 0.7, 0.7), (1.5, 0.8, 0.7)),
        machine={"cpus_usable": 2}, seconds=12.3456)


def test_targets_rows_say_met_not_met_and_not_measured() -> None:
    text = render_sweep_markdown(_result(None))
    assert "| serial / loop (robust=False) | 1.04 | <= 1.2 | yes |" in text
    assert "| pool1 / pool2 (robust=False) | 1.88 | >= 1.6 | yes |" in text
    assert "| dask2 / pool2 (robust=False) | n/a | <= 1.3 | not measured |" in text
    assert "| points/s/core, serial, robust=False | 123 | >= 200 | NO |" in text
    assert "| points/s/core, serial, robust certificate | 31.2 | >= 20 | yes |" in text
    assert "150 points/s/core" in text and "(0.50, 0.60, 0.70)" in text and "1.25, 1.50" in text
    assert "| 1 | 1.23 | 1.3 |" in text and "| 2 | 2.35 | 2.4 |" in text
    assert "1.2345" not in text and "123.4" not in text  # no rounding-level digits


def test_result_document_and_all_met() -> None:
    res = _result(0.9)
    assert not res.all_targets_met  # the robust=False rate is below its target
    doc = res.to_dict()
    assert doc["values"]["dask"] == 0.9 and doc["met"]["rate_fast"] is False
    assert doc["loads"][0] == [0.5, 0.6, 0.7] and doc["wall"]["loop_fast"] == [1.23456, 2.34567]
