"""The thesis reproduction report: one HTML file and its JSON.

>>> from pendolo.report import ReportOptions, build_report  # doctest: +SKIP
>>> report = build_report(options=ReportOptions.quick())     # doctest: +SKIP
"""

from __future__ import annotations

from pendolo.report.builder import (
    Context,
    Report,
    ReportOptions,
    Section,
    SectionFunction,
    build_report,
    write_report,
)
from pendolo.report.html import Column, Plot, Table
from pendolo.report.sections import PENDING, SECTIONS

__all__ = [
    "PENDING",
    "SECTIONS",
    "Column",
    "Context",
    "Plot",
    "Report",
    "ReportOptions",
    "Section",
    "SectionFunction",
    "Table",
    "build_report",
    "write_report",
]
