"""Where a benchmark ran: platform, CPUs, library versions, BLAS, load; BLAS thread limits.

:func:`machine_info` records where the figures were measured, and :func:`blas_limited`
pins the BLAS thread count while measuring (``threadpoolctl``, a dependency): OpenBLAS
threads spinning on a busy 2-core machine swamp every small-n figure.
"""

from __future__ import annotations

import contextlib
import importlib.metadata
import os
import platform
from collections.abc import Iterator
from typing import Any

import numpy as np

__all__ = ["machine_info", "blas_limited", "single_threaded_blas"]


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def _blas_info() -> list[dict[str, Any]]:
    try:
        import threadpoolctl
    except ImportError:
        cfg = np.show_config(mode="dicts").get("Build Dependencies", {})
        blas = cfg.get("blas", {})
        return [{"source": "numpy.show_config", "name": blas.get("name"),
                 "version": blas.get("version"), "num_threads": "unknown"}]
    return [{"source": "threadpoolctl", **{k: v for k, v in info.items() if k != "filepath"}}
            for info in threadpoolctl.threadpool_info()]


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine_info() -> dict[str, Any]:
    """Platform, CPU count, library versions, BLAS (and its threads), load average."""
    try:
        affinity: int | None = len(os.sched_getaffinity(0))
    except AttributeError:
        affinity = None
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {
        "platform": platform.platform(), "machine": platform.machine(),
        "processor": _cpu_model(), "python": platform.python_version(),
        "cpu_count": os.cpu_count(), "cpus_usable": affinity,
        "load_average": list(load) if load else None,
        "versions": {d: _version(d) for d in ("obscert", "numpy", "scipy", "cvxpy", "clarabel",
                                              "control", "threadpoolctl")},
        "blas": _blas_info(),
        "env": {k: os.environ[k] for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                           "MKL_NUM_THREADS") if k in os.environ},
    }


@contextlib.contextmanager
def blas_limited(threads: int | None) -> Iterator[str]:
    """Limit BLAS to ``threads`` threads inside the block (threadpoolctl); yields a note."""
    if threads is None:
        yield "not limited (blas_threads=None)"
        return
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        yield "not limited (threadpoolctl not installed)"
        return
    with threadpool_limits(limits=threads, user_api="blas"):
        yield f"limited to {threads} thread(s) with threadpoolctl"


def single_threaded_blas() -> None:
    """Limit BLAS to one thread for the rest of the process (a pool worker's initializer).

    Worker processes that each run a multi-threaded BLAS on the same cores oversubscribe
    them: OpenBLAS threads that wait for each other can make a 0.5 s certificate take tens
    of seconds, and wall-time budgets then end searches early.
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return
    threadpool_limits(limits=1, user_api="blas")
