"""Reports of problem files: the paper's claims, facts, findings, Markdown/JSON and plots.

Public: write_reports, build_report, ReportResult, ReportRow, REPORT_FORMAT.
May import: every package below it (core up to testing); matplotlib only in plots.
"""

from __future__ import annotations

from .writer import REPORT_FORMAT, ReportResult, ReportRow, build_report, write_reports

__all__ = ["write_reports", "build_report", "ReportResult", "ReportRow", "REPORT_FORMAT"]
