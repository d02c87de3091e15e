"""Sweep benchmark: ``python -m obscert.bench.sweep [--points N] [--rounds R] [-o DIR]``.

On the 16-state model (``sins16``, velocity and position aided) over a grid of ``N``
points (default 2,000: 10 attitudes x 10 specific forces x 4 gyro x 5 accelerometer
Markov-rate sets; a quarter of them, the zero gyro rates, are not detectable), split into
``R`` blocks.  Each round takes one block and runs (in this order, backwards in every second round
so that load drifting within a round cancels in the paired ratios) on the same points, with
``robust=False`` (the fast route) and with the default robust certificate:

* ``cert``: :func:`obscert.certify_detectability` alone on systems built beforehand (the
  cost bound: no sweep can certify faster);
* ``loop``: a plain Python loop ``certify_detectability(sins16(**point))``;
* ``serial``: :func:`obscert.sweep` with ``executor="serial"``, saving chunks to disk;

and, with ``robust=False`` only (the cheapest points, where overhead shows most):

* ``pool1`` / ``pool2``: the local process pool with 1 and 2 workers (pool start-up
  included, as a user pays it);
* ``halves2``: the plain loop split in two halves on two forked processes, so that
  ``loop / halves2`` is the speed-up two processes got at that moment (the ceiling of
  ``pool1 / pool2`` on a shared machine);
* ``dask2``: a Dask ``LocalCluster`` of 2 single-thread worker processes, started for
  this run alone (every worker importing and certifying one point before the clock
  starts; the start-up time is reported separately) and closed after it: an idle
  cluster's scheduler, which runs in the calling process, would otherwise take CPU from
  every other run.

Targets (issue 12): ``serial / loop <= 1.2``, ``pool1 / pool2 >= 1.6``, ``dask2 / pool2
<= 1.3`` (wall-time ratios, medians of the per-round ratios: paired, so robust to load
that changes between rounds), and points per second per core of the serial sweep
``>= 200`` with ``robust=False`` and ``>= 20`` with the robust certificate.  A rate per
core is points over the CPU seconds the run used (driver and worker processes), which a
shared machine disturbs far less than wall time; wall rates are recorded beside it.  The
load average is recorded before the run and after every round: a speed-up needs two idle
cores.  BLAS threads are the library's (one per obscert call by default, in the driver
and in every worker, :mod:`obscert.entry`): the benchmark pins nothing itself.

:func:`run_sweep_benchmarks` measures and returns a :class:`SweepBenchResult`;
:func:`write_sweep_benchmarks` writes ``sweep-benchmarks.md`` and ``sweep-benchmarks.json``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import resource
import statistics
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import Any

from ..errors import ModelError
from .sweep_report import TARGETS, SweepBenchResult, render_sweep_markdown

__all__ = ["benchmark_grid", "run_sweep_benchmarks", "write_sweep_benchmarks",
           "SweepBenchResult", "TARGETS", "main"]

FIXED: Mapping[str, Any] = {"measure": ["velocity", "position"]}
MODES = {"fast": {"robust": False}, "robust": {}}
"""Certify options of the two modes (``robust`` is the default certificate)."""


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


def warm_worker() -> str:
    """Import what a sweep point needs and certify one point (run on each Dask worker once,
    as part of the cluster's start-up, so that no timed round pays a worker's imports)."""
    from ..certify import certify_detectability
    from ..models import sins16

    return str(certify_detectability(sins16(**FIXED), robust=False).verdict)


def _timed_on_dask(fn: Callable[..., list[str]], starts: list[float]
                   ) -> tuple[list[str], float, list[float]]:
    """Time ``fn(executor=client)`` on a fresh 2-worker ``LocalCluster``.

    The cluster is started (every worker warmed by :func:`warm_worker`) before the clock
    starts and closed after it stops, so that no idle cluster -- its scheduler runs in this
    process -- shares the CPU with the other runs; the start-up time is appended to
    ``starts``.
    """
    from ..sweep.executors import local_dask_client

    t = time.perf_counter()
    client, cluster = local_dask_client(
        2, dashboard_address=None, env={"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"})
    try:
        client.run(warm_worker)
        started = time.perf_counter() - t
        verdicts, w_s, _ = _timed(partial(fn, executor=client), cpu=False)
    finally:
        client.close()
        cluster.close()
    return verdicts, w_s, [*starts, started]


def _cpu_now() -> float:
    """CPU seconds of this process and of its children that have finished."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _timed(fn: Callable[[], list[str]], cpu: bool = True) -> tuple[list[str], float, float | None]:
    c, t = _cpu_now(), time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t, (_cpu_now() - c) if cpu else None


def _cert(systems: Sequence[Any], opts: Mapping[str, Any]) -> list[str]:
    from ..certify import certify_detectability

    return [str(certify_detectability(x, **opts).verdict) for x in systems]


def _loop(block: Sequence[Mapping[str, Any]], opts: Mapping[str, Any]) -> list[str]:
    from ..certify import certify_detectability
    from ..models import sins16

    return [str(certify_detectability(sins16(**FIXED, **p), **opts).verdict) for p in block]


def _sweep(block: Sequence[Mapping[str, Any]], opts: Mapping[str, Any], **kw: Any) -> list[str]:
    from ..sweep.driver import sweep

    return [str(v) for v in sweep("sins16", block, fixed=FIXED, certify=opts, **kw).verdicts()]


def _halves(block: Sequence[Mapping[str, Any]], opts: Mapping[str, Any]) -> list[str]:
    """The plain loop split in two halves on two forked processes: the speed-up that two
    processes get on this machine at this moment, whatever runs in them."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    half = (len(block) + 1) // 2
    with ProcessPoolExecutor(2, mp_context=mp.get_context("fork")) as pool:
        parts = pool.map(partial(_loop, opts=opts), [block[:half], block[half:]])
        return [v for part in parts for v in part]


def _runs(block: Sequence[Mapping[str, Any]], opts: Mapping[str, Any], *, fast: bool, out: Path,
          dask: bool) -> dict[str, Callable[..., list[str]]]:
    """The runs of one round and mode, in the order they are timed (module docstring)."""
    from ..models import sins16

    systems = [sins16(**FIXED, **p) for p in block]
    runs: dict[str, Callable[[], list[str]]] = {
        "cert": partial(_cert, systems, opts), "loop": partial(_loop, block, opts),
        "serial": partial(_sweep, block, opts, executor="serial", out=out)}
    if fast:
        runs["pool1"] = partial(_sweep, block, opts, executor="process", workers=1)
        runs["pool2"] = partial(_sweep, block, opts, executor="process", workers=2)
        runs["halves2"] = partial(_halves, block, opts)
        if dask:
            runs["dask2"] = partial(_sweep, block, opts)  # the executor: the run's own cluster
    return runs


def _load() -> tuple[float, ...]:
    return tuple(os.getloadavg()) if hasattr(os, "getloadavg") else ()


def run_sweep_benchmarks(points: int = 2000, rounds: int = 4, *, dask: bool = True,
                         progress: Callable[[str], None] | None = None) -> SweepBenchResult:
    """Run the sweep benchmark (module docstring); nothing is written.

    Parameters
    ----------
    points : int
        Grid points (:func:`benchmark_grid`); at least ``rounds``.
    rounds : int
        Paired rounds, each on its own block of ``points / rounds`` points.
    dask : bool
        Also run the Dask ``LocalCluster`` (skipped, ``None`` values, when
        ``dask.distributed`` is not installed).
    progress : callable, optional
        Called with one line per finished round.

    Returns
    -------
    SweepBenchResult

    Raises
    ------
    ModelError
        If ``rounds < 1`` or ``points < rounds``.
    """
    from ..sweep.driver import sweep
    from ..sweep.executors import dask_available
    from .cases import machine_info

    if not (isinstance(points, int) and isinstance(rounds, int)) or rounds < 1 or points < rounds:
        raise ModelError(f"the sweep benchmark needs integers rounds >= 1 and points >= rounds "
                         f"(at least one point per round), found points={points!r}, "
                         f"rounds={rounds!r}")
    t_start = time.perf_counter()
    grid = benchmark_grid(points)
    size = -(-points // rounds)
    blocks = [grid[i:i + size] for i in range(0, points, size)]
    machine, loads = machine_info(), [_load()]
    dask_ok = dask and dask_available()
    starts: list[float] = []
    names = [f"{run}_{mode}" for mode in MODES for run in ("cert", "loop", "serial")]
    names += ["pool1_fast", "pool2_fast", "halves2_fast"]
    names += ["dask2_fast"] if dask_ok else []
    wall: dict[str, list[float]] = {k: [] for k in names}
    cpu: dict[str, list[float | None]] = {k: [] for k in names}
    agree = True
    with tempfile.TemporaryDirectory() as tmp:
        warm = blocks[0][:4]
        for opts in MODES.values():
            sweep("sins16", warm, fixed=FIXED, certify=opts, executor="serial")
        for r, block in enumerate(blocks):
            for mode, opts in MODES.items():
                runs = _runs(block, opts, fast=mode == "fast", out=Path(tmp) / f"{mode}{r}",
                             dask=dask_ok)
                order = list(runs.items())
                if r % 2:
                    order.reverse()  # odd rounds backwards: drift within a round cancels
                ref: list[str] | None = None
                for run, fn in order:
                    if run == "dask2":
                        verdicts, w_s, starts = _timed_on_dask(fn, starts)
                        c_s = None
                    else:
                        verdicts, w_s, c_s = _timed(fn)
                    wall[f"{run}_{mode}"].append(w_s)
                    cpu[f"{run}_{mode}"].append(c_s)
                    ref = verdicts if ref is None else ref
                    agree &= verdicts == ref
            loads.append(_load())
            if progress is not None:
                progress(f"round {r + 1}/{len(blocks)} ({len(block)} points): " + ", ".join(
                    f"{k} {v[-1]:.2f} s" for k, v in wall.items()) + f"; load {loads[-1][0]:.2f}")
    dask_start = statistics.median(starts) if starts else None
    values, extra = _summarise(wall, cpu, points)
    met = {k: None if values[k] is None else
           (values[k] <= t if op == "<=" else values[k] >= t)  # type: ignore[operator]
           for k, (_, op, t) in TARGETS.items()}
    return SweepBenchResult(
        points=points, rounds=len(blocks), wall={k: tuple(v) for k, v in wall.items()},
        cpu={k: tuple(v) for k, v in cpu.items()}, values=values, met=met, extra=extra,
        verdicts_agree=agree, dask_startup_seconds=dask_start, loads=tuple(loads),
        machine=machine, seconds=time.perf_counter() - t_start)


def _summarise(wall: Mapping[str, Sequence[float]], cpu: Mapping[str, Sequence[float | None]],
               points: int) -> tuple[dict[str, float | None], dict[str, float | None]]:
    def paired(a: str, b: str) -> float | None:
        if a not in wall or b not in wall:
            return None
        return statistics.median(x / y for x, y in zip(wall[a], wall[b]))

    def per_core(name: str) -> float:
        return points / sum(c for c in cpu[name] if c is not None)

    def best_round(name: str) -> float | None:
        # the least disturbed round (informational: the targets use the whole run)
        rates = [len_r / c for len_r, c in zip(round_sizes, cpu[name]) if c]
        return max(rates) if rates else None

    rounds = len(next(iter(wall.values()), []))
    size = -(-points // max(1, rounds))              # the blocks of run_sweep_benchmarks
    round_sizes = [min(size, points - i) for i in range(0, points, size)]

    values = {"overhead": paired("serial_fast", "loop_fast"),
              "speedup": paired("pool1_fast", "pool2_fast"),
              "dask": paired("dask2_fast", "pool2_fast"),
              "rate_fast": per_core("serial_fast"), "rate_robust": per_core("serial_robust")}
    extra = {"cert_rate_fast": per_core("cert_fast"), "cert_rate_robust": per_core("cert_robust"),
             "serial_wall_rate_fast": points / sum(wall["serial_fast"]),
             "serial_wall_rate_robust": points / sum(wall["serial_robust"]),
             "overhead_robust": paired("serial_robust", "loop_robust"),
             "overhead_cpu_fast": per_core("loop_fast") / per_core("serial_fast"),
             "overhead_cpu_robust": per_core("loop_robust") / per_core("serial_robust"),
             "serial_over_cert_fast": paired("serial_fast", "cert_fast"),
             "serial_over_cert_robust": paired("serial_robust", "cert_robust"),
             "pool1_over_serial": paired("pool1_fast", "serial_fast"),
             "machine_speedup": paired("loop_fast", "halves2_fast"),
             "pool2_rate_per_core": per_core("pool2_fast"),
             "pool2_wall_rate_per_worker": points / sum(wall["pool2_fast"]) / 2,
             "best_round_rate_fast": best_round("serial_fast"),
             "best_round_cert_rate_fast": best_round("cert_fast")}
    speedup, ceiling = values["speedup"], extra["machine_speedup"]
    extra["speedup_over_machine"] = None if speedup is None or not ceiling else speedup / ceiling
    return values, extra


def write_sweep_benchmarks(result: SweepBenchResult, out_dir: str | Path = "reports") -> tuple[Path, Path]:
    """Write ``sweep-benchmarks.md`` and ``sweep-benchmarks.json`` to ``out_dir``; return them."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    md, js = out / "sweep-benchmarks.md", out / "sweep-benchmarks.json"
    js.write_text(json.dumps(result.to_dict(), indent=1) + "\n", encoding="utf-8")
    md.write_text(render_sweep_markdown(result), encoding="utf-8")
    return md, js


def main(argv: Sequence[str] | None = None) -> int:
    """Command line of ``python -m obscert.bench.sweep``."""
    p = argparse.ArgumentParser(prog="python -m obscert.bench.sweep")
    p.add_argument("--points", type=int, default=2000)
    p.add_argument("--rounds", type=int, default=4)
    p.add_argument("--no-dask", action="store_true", help="skip the Dask LocalCluster runs")
    p.add_argument("-o", "--output", default="reports")
    a = p.parse_args(argv)
    result = run_sweep_benchmarks(a.points, a.rounds, dask=not a.no_dask, progress=print)
    for path in write_sweep_benchmarks(result, a.output):
        print(f"wrote {path}")
    print(json.dumps(result.values), json.dumps(result.met))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
