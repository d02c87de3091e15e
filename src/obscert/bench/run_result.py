"""What a benchmark run measured: one row per case and system, the targets, the whole run.

:class:`BenchRow` (one timed case on one system), :class:`BenchTarget` (a pass/fail target
from the same run) and :class:`BenchResult` (the run, as written to ``benchmarks.json`` and
rendered by :mod:`obscert.bench.run_markdown`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

__all__ = ["BenchRow", "BenchTarget", "BenchResult"]


@dataclass(frozen=True, eq=False)
class BenchRow:
    """One timed case on one system.

    ``times`` holds the per-call seconds of each repetition; ``median_seconds`` their
    median (``None`` when not available).  ``ratio_care`` / ``ratio_sdp``: median over the
    same system's bare CARE / plain SDP median (``None`` when that was not measured);
    ``baseline`` / ``ratio_baseline``: the case's own comparison, if any.  ``target`` and
    ``met`` are filled for the rows that carry a target (``met`` is ``None`` when the
    comparison could not be made).  ``error`` says why an unavailable row did not run.
    """

    case: str
    title: str
    system: str
    n: int
    p: int
    available: bool
    outcome: str = ""
    error: str = ""
    repeats: int = 0
    number: int = 0
    times: tuple[float, ...] = ()
    median_seconds: float | None = None
    ratio_care: float | None = None
    ratio_sdp: float | None = None
    baseline: str | None = None
    ratio_baseline: float | None = None
    target: str = ""
    met: bool | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        out = asdict(self)
        out["times"] = list(self.times)
        return out


@dataclass(frozen=True, eq=False)
class BenchTarget:
    """A target: what was compared, the measured value, its threshold and whether it was met.

    ``how`` says how ``measured`` was obtained: "paired" (median of back-to-back ratios,
    :func:`_paired_ratio`), "ratio of medians", or "median" (seconds).
    """

    description: str
    case: str
    system: str
    quantity: str
    threshold: float
    measured: float | None
    met: bool | None
    how: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        return asdict(self)


@dataclass(frozen=True, eq=False)
class BenchResult:
    """Everything one benchmark run measured and where it was written."""

    rows: tuple[BenchRow, ...]
    targets: tuple[BenchTarget, ...]
    machine: dict[str, Any]
    config: dict[str, Any]
    seconds: float
    markdown_path: Path
    json_path: Path

    @property
    def all_targets_met(self) -> bool:
        """Every target was measured and met."""
        return all(t.met is True for t in self.targets)

    def row(self, case: str, system: str) -> BenchRow:
        """The row of ``case`` on ``system`` (``KeyError`` when absent)."""
        for r in self.rows:
            if r.case == case and r.system == system:
                return r
        raise KeyError(f"no benchmark row {case!r} on {system!r}")

    def to_dict(self) -> dict[str, Any]:
        """The JSON document written to ``benchmarks.json``."""
        return {"format": "obscert-benchmarks", "version": 1, "config": self.config,
                "machine": self.machine, "seconds": self.seconds,
                "targets": [t.to_dict() for t in self.targets],
                "rows": [r.to_dict() for r in self.rows]}
