"""The thesis reproduction report: one HTML file and its JSON.

``context``
    what a section is given and returns (:class:`Context`, :class:`Section`);
``sections``
    the sections, one function each; ``registry`` lists them in the report's order;
``builder``
    runs the sections of the registry and renders the page and its sidecar;
``results``
    the runs the sections share, computed once per report;
``html``, ``summary``, ``thesis``, ``fall``
    tables and the page; the terminal summary; the thesis' printed numbers; the
    mass-distribution sweep.

Examples
--------
>>> from pendolo.report import ReportOptions, build_report
>>> from pendolo.report.sections import errata_section
>>> report = build_report(options=ReportOptions.quick(), sections=[errata_section])
>>> report.titles
['Errata']
>>> report.data["format"], report.data["thesis_columns"]
('pendolo-report/1', True)
"""

from __future__ import annotations

from pendolo.report.builder import Report, build_report, write_report
from pendolo.report.context import Context, ReportOptions, Section, SectionFunction
from pendolo.report.html import Column, Plot, Table
from pendolo.report.registry import PENDING, SECTIONS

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
