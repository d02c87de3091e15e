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
