"""Envelope sweeps: certify a model over a grid or random samples of its parameters.

Public: sweep, SweepResult, SweepSpec, run_spec, make_spec, load_sweep, parse_sweep,
is_sweep_file, grid_points, random_points (serial, process-pool and Dask executors).
May import: the core up to problems; the only package that imports dask (lazily) and pyarrow.
"""

from __future__ import annotations

from .driver import SweepResult, run_spec, sweep
from .points import grid_points, random_points
from .spec import SweepSpec, make_spec
from .sweep_file import is_sweep_file, load_sweep, parse_sweep

__all__ = ["sweep", "SweepResult", "SweepSpec", "run_spec", "make_spec", "load_sweep",
           "parse_sweep", "is_sweep_file", "grid_points", "random_points"]
