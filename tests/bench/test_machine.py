"""Machine description and BLAS limits of the benchmark (obscert.bench.machine)."""

from __future__ import annotations

import numpy as np

from obscert.bench.machine import blas_limited, machine_info


def test_machine_info_names_versions_and_cpus():
    m = machine_info()
    assert m["versions"]["numpy"] == np.__version__
    assert m["cpu_count"] >= 1 and isinstance(m["blas"], list)


def test_blas_limited_notes_what_it_did():
    with blas_limited(None) as note:
        assert note.startswith("not limited")
    with blas_limited(1) as note:
        assert "1 thread" in note or "threadpoolctl not installed" in note


def test_single_threaded_blas_limits_the_process(monkeypatch):
    """A worker started with two BLAS threads runs one after the initializer."""
    import multiprocessing as mp
    import os

    import pytest

    from obscert.bench.machine import single_threaded_blas

    if (os.cpu_count() or 1) < 2:
        pytest.skip("one CPU: BLAS runs one thread anyway")
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        monkeypatch.setenv(var, "2")
    ctx = mp.get_context("spawn")          # a fresh process reads the environment
    with ctx.Pool(1) as pool:
        before = pool.apply(_blas_threads)
    with ctx.Pool(1, initializer=single_threaded_blas) as pool:
        after = pool.apply(_blas_threads)
    assert before and max(before) == 2
    assert after and all(t == 1 for t in after)


def _blas_threads():
    import numpy  # noqa: F401  (loads the BLAS)
    from threadpoolctl import threadpool_info

    return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]
