"""Executors of obscert.sweep.executors: the local Dask cluster the CLI starts."""

from __future__ import annotations

import pytest

from obscert.sweep.executors import is_dask_client, local_dask_client

KEY = "distributed.worker.profile.enabled"


def test_local_dask_cluster_runs_its_workers_without_the_statistical_profiler() -> None:
    pytest.importorskip("distributed")
    import dask

    client, cluster = local_dask_client(1, dashboard_address=None,
                                        env={"OMP_NUM_THREADS": "1"})
    try:
        assert is_dask_client(client)
        assert sum(client.nthreads().values()) == 1
        assert list(client.run(dask.config.get, KEY).values()) == [False]
        assert dask.config.get(KEY) is True  # this process keeps the default
    finally:
        client.close()
        cluster.close()


def test_dask_availability_is_found_without_importing_it(monkeypatch) -> None:
    import importlib.util
    import sys

    from obscert.sweep import executors

    expected = importlib.util.find_spec("distributed") is not None
    monkeypatch.delitem(sys.modules, "distributed", raising=False)
    assert executors.dask_available() is expected
    assert "distributed" not in sys.modules
    monkeypatch.setattr(importlib.util, "find_spec", lambda name: None)
    assert executors.dask_available() is False
