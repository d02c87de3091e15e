"""Benchmarks: cases on planted and seed-paper systems, the runner, the Markdown table.

Public: run_benchmarks, BenchResult, BenchRow, BenchTarget, BenchmarkError, main.
May import: every package below it (core up to testing).
"""

from __future__ import annotations

from .runner import BenchmarkError, BenchResult, BenchRow, BenchTarget, main, run_benchmarks

__all__ = ["run_benchmarks", "BenchResult", "BenchRow", "BenchTarget", "BenchmarkError", "main"]
