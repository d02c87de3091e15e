"""``obscert.sweep``: certify every point of an operating envelope; :class:`SweepResult`."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..entry import blas_threads_setting, entry_point
from ..system import LinearSystem
from .executors import dask_threads, default_workers, is_dask_client, run_chunks
from .rows import ChunkTask, rows_to_table
from .spec import SweepSpec, make_spec
from .store import ChunkStore

__all__ = ["sweep", "run_spec", "SweepResult", "default_chunk_size", "DASK_CHUNKS_PER_WORKER"]

MAX_CHUNK = 100
"""Largest default chunk: about 2 s of 16-state certifications, the work lost to a kill."""
DASK_CHUNKS_PER_WORKER = 4
"""Default chunks per worker thread on Dask (measured on a 2-worker ``LocalCluster``: 8 to
16 points per task cost about a fifth more wall time than the process pool, 60 about the
same; a quarter chunk idles per worker at the end)."""


@dataclass(frozen=True, eq=False)
class SweepResult:
    """The rows of a finished sweep.

    Attributes
    ----------
    spec : SweepSpec
        What was swept.
    table : pyarrow.Table
        One row per point, in point order (columns: :mod:`obscert.sweep.rows`).
    out : Path or None
        The output directory (``results.parquet`` there), if any.
    computed, reused : int
        Points computed by this run, and points taken from chunks of an earlier run.
    seconds : float
        Wall time of this run.
    """

    spec: SweepSpec
    table: Any
    out: Path | None
    computed: int
    reused: int
    seconds: float

    def __len__(self) -> int:
        return int(self.table.num_rows)

    @property
    def errors(self) -> Any:
        """The rows whose point raised (a :class:`pyarrow.Table`, possibly empty)."""
        import pyarrow.compute as pc

        return self.table.filter(pc.is_valid(self.table.column("error")))

    def verdicts(self) -> list[str | None]:
        """The verdict of each point, in point order (None where the point raised)."""
        return self.table.column("verdict").to_pylist()

    def counts(self) -> dict[str, int]:
        """Points per verdict, plus ``"error"`` for the points that raised."""
        out = {"detectable": 0, "not_detectable": 0, "inconclusive": 0, "error": 0}
        for v in self.verdicts():
            out["error" if v is None else v] += 1
        return out

    def to_pandas(self) -> Any:
        """The table as a :class:`pandas.DataFrame` (needs pandas)."""
        return self.table.to_pandas()


def default_chunk_size(n_points: int, workers: int, *, per_worker: int | None = None) -> int:
    """Points per chunk: at most :data:`MAX_CHUNK`; eight chunks for one worker, sixteen per
    worker for several (``per_worker`` overrides that).

    With ``w > 1`` workers the run ends when the last chunk does, so a worker idles for
    about half a chunk at the end: sixteen chunks per worker keep that below about 1/32 of
    the run, while each chunk (one Parquet file, one round trip) stays far above its own
    cost of a few milliseconds.  A Dask task costs more (a scheduler round trip, and on a
    local cluster CPU taken from the workers by the scheduler in the calling process):
    sweeps on Dask use :data:`DASK_CHUNKS_PER_WORKER` chunks per worker thread.
    """
    w = max(1, workers)
    k = per_worker if per_worker is not None else (8 if w == 1 else 16)
    return max(1, min(MAX_CHUNK, math.ceil(n_points / (max(1, k) * w))))


@entry_point(models=())
def sweep(builder: str | Callable[..., LinearSystem],
          grid: Mapping[str, Sequence[Any]] | Sequence[Mapping[str, Any]], *,
          fixed: Mapping[str, Any] | None = None, certify: Mapping[str, Any] | None = None,
          executor: Any = "process", workers: int | None = None, out: str | Path | None = None,
          resume: bool = True, chunk_size: int | None = None, progress: bool = False,
          callback: Callable[[int, int], None] | None = None,
          log: Callable[[str], None] | None = None,
          blas_threads: int | None = None) -> SweepResult:
    """Certify detectability at every point of a parameter grid.

    Point ``i`` is the ``i``-th element of ``itertools.product(*grid.values())`` (keys in
    the order given); its system is ``builder(**fixed, **point)`` and its row records
    :func:`obscert.certify_detectability` ``(system, **certify)``: rank, observability,
    verdict, certified decay rate, distance bracket, unobservable states, time, and the
    error if the point raised (columns: :mod:`obscert.sweep.rows`).

    Parameters
    ----------
    builder : str or callable
        A key of :data:`obscert.models.BUILDERS` or a picklable callable returning a
        :class:`~obscert.LinearSystem`.
    grid : mapping of lists, or sequence of mappings
        The cartesian grid, or explicit points (e.g.
        :func:`obscert.sweep.random_points`).
    fixed : mapping, optional
        Builder keywords shared by every point.
    certify : mapping, optional
        Keywords of :func:`obscert.certify_detectability`.
    executor : {"process", "serial"} or dask.distributed.Client
        Where chunks run (:mod:`obscert.sweep.executors`).
    workers : int, optional
        Processes of the local pool (default: the usable CPUs).
    out : path, optional
        Output directory: chunks are saved there as they finish and merged into
        ``results.parquet`` (:mod:`obscert.sweep.store`).  Without it nothing is saved.
    resume : bool
        Reuse the chunks of an interrupted run of the same sweep in ``out`` (default);
        ``False`` deletes them and starts fresh.
    chunk_size : int, optional
        Points per chunk (default :func:`default_chunk_size`).
    progress : bool
        Draw a progress bar on standard error (a terminal only).
    callback : callable, optional
        ``callback(points_done, total)`` after each saved chunk.
    log : callable, optional
        Receives informational lines (the Dask dashboard address).
    blas_threads : int, optional
        BLAS threads of this process and of every worker while it computes a chunk
        (default: ``OBSCERT_BLAS_THREADS`` of this process, else 1; :mod:`obscert.entry`).

    Returns
    -------
    SweepResult

    Raises
    ------
    ModelError
        For a bad argument.
    ProblemFileError
        When ``out`` holds chunks of a different sweep (resume) or no manifest.

    Examples
    --------
    >>> import obscert as oc
    >>> stable, zero = [-0.001, -0.04, -0.025], [0.0, 0.0, 0.0]
    >>> res = oc.sweep("sins16", {"alpha_gyro": [stable, zero]}, executor="serial")
    >>> res.verdicts()
    ['detectable', 'not_detectable']
    """
    spec = make_spec(builder, grid, fixed=fixed, certify=certify, chunk_size=chunk_size)
    return run_spec(spec, executor=executor, workers=workers, out=out, resume=resume,
                    progress=progress, callback=callback, log=log, blas_threads=blas_threads)


@entry_point(models=())
def run_spec(spec: SweepSpec, *, executor: Any = "process", workers: int | None = None,
             out: str | Path | None = None, resume: bool = True, csv: bool = False,
             progress: bool = False, callback: Callable[[int, int], None] | None = None,
             log: Callable[[str], None] | None = None,
             blas_threads: int | None = None) -> SweepResult:
    """Run a :class:`SweepSpec` (the engine behind :func:`sweep` and ``obscert sweep``).

    The keywords are those of :func:`sweep`; ``csv`` also writes ``results.csv``.
    """
    from .progress import progress_bar

    t0 = time.perf_counter()
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        from ..errors import ModelError

        raise ModelError(f"workers must be a positive integer, found {workers!r}")
    if not (executor in ("serial", "process") or is_dask_client(executor)):
        from ..errors import ModelError

        raise ModelError(f"executor must be 'serial', 'process' or a dask.distributed.Client, "
                         f"found {executor!r}")
    n = len(spec.points)
    store = None if out is None else ChunkStore(out, spec, resume=resume)
    done = store.done_points() if store is not None else set()
    todo = [i for i in range(n) if i not in done]
    if is_dask_client(executor):
        size = spec.chunk_size or default_chunk_size(n, dask_threads(executor),
                                                     per_worker=DASK_CHUNKS_PER_WORKER)
    else:
        parallel = 1 if executor == "serial" else (workers or default_workers())
        size = spec.chunk_size or default_chunk_size(n, parallel)
    threads = blas_threads_setting(blas_threads)
    tasks: list[ChunkTask] = [
        (spec.builder, dict(spec.fixed), dict(spec.certify),
         [(i, dict(spec.points[i])) for i in todo[s:s + size]], threads)
        for s in range(0, len(todo), size)]
    collected: list[dict[str, Any]] = []
    finished = len(done)
    bar = progress_bar(n, enabled=progress, unit="pt")
    bar.update(finished)
    try:
        for _, rows in run_chunks(tasks, executor, workers, log=log):
            if store is not None:
                store.write_chunk(rows_to_table(rows, spec.points, spec.parameters, spec.kinds))
            else:
                collected.extend(rows)
            finished += len(rows)
            bar.update(len(rows))
            if callback is not None:
                callback(finished, n)
    finally:
        bar.close()
    if store is not None:
        table = store.merge(csv=csv)
    else:
        collected.sort(key=lambda r: r["point"])
        table = rows_to_table(collected, spec.points, spec.parameters, spec.kinds)
    return SweepResult(spec=spec, table=table, out=None if out is None else Path(out),
                       computed=len(todo), reused=len(done), seconds=time.perf_counter() - t0)
