"""Envelope sweeps: certify a model over a grid or random samples of its parameters.

``obscert.sweep(builder, grid, ...)`` certifies every point (:mod:`obscert.sweep.run`),
serially, in a local process pool or on a Dask cluster (:mod:`obscert.sweep.executors`),
saving chunks as they finish so an interrupted sweep resumes where it stopped
(:mod:`obscert.sweep.store`).  Points: :mod:`obscert.sweep.points`; sweep files:
:mod:`obscert.sweep.spec`; rows: :mod:`obscert.sweep.rows`; the command line and the
envelope report: :mod:`obscert.sweep.command`, :mod:`obscert.sweep.report`.

Only this package imports :mod:`dask` (inside the Dask executor), and :mod:`pyarrow` only
when results are tabulated, so ``import obscert`` needs neither (``pip install
"obscert[sweep]"`` brings both).
"""

from __future__ import annotations

from .points import grid_points, random_points
from .run import SweepResult, run_spec, sweep
from .spec import SweepSpec, is_sweep_file, load_sweep, make_spec, parse_sweep

__all__ = ["sweep", "SweepResult", "SweepSpec", "run_spec", "make_spec", "load_sweep",
           "parse_sweep", "is_sweep_file", "grid_points", "random_points"]
