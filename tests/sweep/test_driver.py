"""Chunk sizes of obscert.sweep.driver: what each executor gets by default."""

from __future__ import annotations

import math

import pytest

import obscert as oc
from obscert.sweep.driver import DASK_CHUNKS_PER_WORKER, MAX_CHUNK, default_chunk_size


@pytest.mark.parametrize("n, workers, expected", [
    (800, 1, 100), (2000, 1, 100), (400, 1, 50), (500, 2, 16), (7, 2, 1), (0, 3, 1)])
def test_default_chunk_size_keeps_several_chunks_per_worker(n, workers, expected) -> None:
    assert default_chunk_size(n, workers) == expected


def test_dask_chunks_are_larger_and_still_capped() -> None:
    assert default_chunk_size(500, 2, per_worker=DASK_CHUNKS_PER_WORKER) == math.ceil(500 / 8)
    assert default_chunk_size(10**6, 2, per_worker=DASK_CHUNKS_PER_WORKER) == MAX_CHUNK
    assert default_chunk_size(3, 4, per_worker=DASK_CHUNKS_PER_WORKER) == 1


def test_a_dask_sweep_gets_dask_sized_chunks(tmp_path) -> None:
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                       dashboard_address=None)
    client = distributed.Client(cluster, timeout="30s")
    try:
        grid = {"angles": [[0.0, 0.0, 0.1 * k] for k in range(16)]}
        oc.sweep("sins16", grid, fixed={"measure": ["velocity", "position"]},
                 certify={"robust": False}, executor=client, out=tmp_path / "d")
    finally:
        client.close()
        cluster.close()
    chunks = sorted((tmp_path / "d" / "chunks").glob("chunk-*.parquet"))
    assert len(chunks) == math.ceil(16 / default_chunk_size(16, 2, per_worker=DASK_CHUNKS_PER_WORKER))
