"""Sweep benchmark: ``python -m obscert.bench.sweep [--points N] [--rounds R] [-o DIR]``.

On the 16-state model (``sins16``, velocity and position aided, default certification)
over a grid of ``N`` points (default 2,000: 10 attitudes x 10 specific forces x 4 gyro x
5 accelerometer Markov-rate sets), split into ``R`` blocks.  Each round takes one block
and runs, back to back on the same points:

* ``loop``: a plain Python loop ``certify_detectability(sins16(**point))``;
* ``serial``: :func:`obscert.sweep` with ``executor="serial"``, saving chunks to disk;
* ``pool1`` / ``pool2``: the local process pool with 1 and 2 workers (pool start-up
  included, as a user pays it);
* ``dask2``: a Dask ``LocalCluster`` with 2 worker processes of one thread (started once
  before the rounds; its start-up time is reported separately).

The ratios are medians of the per-round ratios (paired, robust to load changing between
rounds on a shared machine); rates are points per second per core.  BLAS is limited to
one thread in the driver and in every worker.  Writes ``sweep-benchmarks.md`` and
``sweep-benchmarks.json``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import statistics
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["benchmark_grid", "run_sweep_benchmark", "main", "TARGETS"]

TARGETS = {"overhead": ("serial / loop", "<=", 1.2), "speedup": ("pool1 / pool2", ">=", 1.6),
           "dask": ("dask2 / pool2", "<=", 1.3), "rate": ("points/s/core (serial)", ">=", 200.0)}


def benchmark_grid(points: int = 2000) -> list[dict[str, Any]]:
    """The first ``points`` points of the 2,000-point (repeated if more) benchmark grid."""
    angles = [[0.1 * k, 0.05 * k - 0.2, 0.6 * k] for k in range(10)]
    forces = [[0.2 * k - 1.0, 9.8, 0.1 * k] for k in range(10)]
    gyro = [[-0.001, -0.04, -0.025], [-0.01, -0.01, -0.01], [0.0, 0.0, 0.0], [-0.05, -0.002, -0.03]]
    accel = [[-0.001, -0.04, -0.025], [-0.02, -0.02, -0.02], [-0.003, -0.006, -0.009],
             [-0.1, -0.05, -0.01], [-0.004, -0.04, -0.004]]
    base = [{"angles": a, "specific_force": f, "alpha_gyro": g, "alpha_accel": c}
            for a, f, g, c in itertools.product(angles, forces, gyro, accel)]
    return [base[i % len(base)] for i in range(points)]


def _loop(points: Sequence[dict[str, Any]]) -> list[str]:
    from ..certify import certify_detectability
    from ..models import sins16

    return [str(certify_detectability(sins16(measure=("velocity", "position"), **p)).verdict)
            for p in points]


def run_sweep_benchmark(points: int = 2000, rounds: int = 4, out_dir: str | Path = "reports",
                        progress: Any = print) -> dict[str, Any]:
    """Run the benchmark (module docstring); return the JSON document written."""
    from threadpoolctl import threadpool_limits

    from ..sweep.run import sweep
    from .cases import machine_info

    grid = benchmark_grid(points)
    size = -(-points // rounds)
    blocks = [grid[i:i + size] for i in range(0, points, size)]
    fixed = {"measure": ["velocity", "position"]}
    from ..sweep.executors import local_dask_client

    t0 = time.perf_counter()
    client, cluster = local_dask_client(2, dashboard_address=None,
                                        env={"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"})
    dask_start = time.perf_counter() - t0
    times: dict[str, list[float]] = {k: [] for k in ("loop", "serial", "pool1", "pool2", "dask2")}
    agree = True
    info_start = machine_info()
    try:
        with threadpool_limits(1), tempfile.TemporaryDirectory() as tmp:
            _loop(blocks[0][:5])
            sweep("sins16", blocks[0][:5], fixed=fixed, executor=client)  # warm the workers
            for r, block in enumerate(blocks):
                t = time.perf_counter()
                ref = _loop(block)
                times["loop"].append(time.perf_counter() - t)
                runs = {"serial": dict(executor="serial", out=Path(tmp) / f"s{r}"),
                        "pool1": dict(executor="process", workers=1),
                        "pool2": dict(executor="process", workers=2),
                        "dask2": dict(executor=client)}
                for name, kw in runs.items():
                    t = time.perf_counter()
                    res = sweep("sins16", block, fixed=fixed, **kw)
                    times[name].append(time.perf_counter() - t)
                    agree &= res.verdicts() == ref
                if progress is not None:
                    progress(f"round {r + 1}/{len(blocks)}: " + ", ".join(
                        f"{k} {v[-1]:.2f} s" for k, v in times.items()))
    finally:
        client.close()
        cluster.close()

    def paired(a: str, b: str) -> float:
        return statistics.median(x / y for x, y in zip(times[a], times[b]))

    values = {"overhead": paired("serial", "loop"), "speedup": paired("pool1", "pool2"),
              "dask": paired("dask2", "pool2"), "rate": points / sum(times["serial"])}
    met = {k: (values[k] <= t if op == "<=" else values[k] >= t) for k, (_, op, t) in TARGETS.items()}
    doc = {"points": points, "rounds": len(blocks), "times": times, "values": values, "met": met,
           "verdicts_agree": agree, "dask_startup_seconds": dask_start,
           "pool2_rate_per_core": points / sum(times["pool2"]) / 2,
           "machine": info_start, "load_end": os.getloadavg()}
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "sweep-benchmarks.json").write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    (out / "sweep-benchmarks.md").write_text(_markdown(doc), encoding="utf-8")
    return doc


def _markdown(doc: dict[str, Any]) -> str:
    m = doc["machine"]
    la = tuple(round(x, 2) for x in (m.get("load_average") or ()))
    lines = ["# obscert sweep benchmark", "",
             "Generated by `python -m obscert.bench.sweep`. The 16-state model (`sins16`, "
             "velocity and position aided, default certification) over "
             f"{doc['points']} grid points in {doc['rounds']} paired rounds; each ratio is the "
             "median of the per-round ratios, measured in this run on this machine. "
             "The machine is shared with other jobs and was loaded while this ran "
             f"(load average at start {la}, at end {tuple(round(x, 2) for x in doc['load_end'])}): "
             "compare ratios, not seconds.", "",
             "| target | measured | required | met |", "| --- | --- | --- | --- |"]
    for key, (what, op, t) in TARGETS.items():
        met = "yes" if doc["met"][key] else "NO"
        lines.append(f"| {what} | {doc['values'][key]:.3g} | {op} {t:g} | {met} |")
    lines += ["", f"- every executor gave the loop's verdicts on every point: {doc['verdicts_agree']}",
              f"- pool with 2 workers: {doc['pool2_rate_per_core']:.3g} points/s per core",
              f"- Dask LocalCluster(2) start-up, not in the ratios: {doc['dask_startup_seconds']:.2g} s",
              "- the robust certificate (`certify = { robust = true }`) is not measured: "
              "certify_detectability has no such option in this version", "",
              "| round | " + " | ".join(doc["times"]) + " |",
              "| --- |" + " --- |" * len(doc["times"])]
    for r in range(doc["rounds"]):
        lines.append(f"| {r + 1} | " + " | ".join(f"{v[r]:.3g} s" for v in doc["times"].values()) + " |")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m obscert.bench.sweep")
    p.add_argument("--points", type=int, default=2000)
    p.add_argument("--rounds", type=int, default=4)
    p.add_argument("-o", "--output", default="reports")
    a = p.parse_args(argv)
    doc = run_sweep_benchmark(a.points, a.rounds, a.output)
    print(json.dumps(doc["values"]), json.dumps(doc["met"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
