"""Sections: the errata, and the commands behind the report."""

from __future__ import annotations

import html

from pendolo.report.context import Context, Part, Section
from pendolo.report.html import Column, Table, paragraph
from pendolo.report.thesis import ERRATA, OPEN_POINTS

__all__ = ["commands_section", "errata_section"]


def errata_section(ctx: Context) -> Section:
    """What the thesis prints wrong, and what it leaves open."""
    cols: list[Column | str] = ["chapter", Column("erratum", "text")]
    parts: list[Part] = [
        paragraph("Found while reproducing the thesis (docs/thesis.md, 'Errata'); "
                  "the code and its tests use the corrected forms."),
        Table("errata", cols, [list(e) for e in ERRATA], "Errata"),
        Table("open_points", [Column("chapter", "text"), Column("open point", "text")],
              [list(p) for p in OPEN_POINTS], "Open points"),
    ]
    return Section("Errata", parts, key="errata")


def commands_section(ctx: Context) -> Section:
    """Every command of the sections above, and the report's own.

    It must come last: it lists ``ctx.commands``, which the builder fills as it goes.
    """
    report = ctx.command("report", "-o", "out/report.html", "--figures", "out/figures")
    cmds = [*ctx.commands, *([] if report in ctx.commands else [report])]
    parts: list[Part] = [
        paragraph("Every number and figure above comes from one of these commands (the "
                  "figures are also written, one PNG each, by the last one). The report's "
                  "JSON sidecar, report.json beside report.html, holds every table's raw "
                  "values."),
        "<pre>" + "\n".join(html.escape(c) for c in cmds) + "</pre>",
    ]
    return Section("Reproducing this report", parts, key="reproduce",
                   data={"commands": cmds})
