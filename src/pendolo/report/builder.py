"""The report builder: sections in, HTML and a JSON sidecar out.

A section is a function ``section(ctx) -> Section`` (:mod:`pendolo.report.context`). The
builder calls each of :data:`pendolo.report.registry.SECTIONS` in order with one shared
:class:`~pendolo.report.context.Context` (the parameters, the options, a cache of
computed results so sections share simulations), renders its parts (HTML text,
:class:`~pendolo.report.html.Table`, :class:`~pendolo.report.html.Plot`) and records
every table's raw values, every figure and every command in the sidecar, so a test can
compare the report's numbers with what the commands print. The builder imports the
registry, never a section module.
"""

from __future__ import annotations

import html
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pendolo import __version__
from pendolo.params import RigParams, preset
from pendolo.report import registry
from pendolo.report.context import Context, ReportOptions, Section, SectionFunction
from pendolo.report.html import Plot, Table, page, render_plot, render_table
from pendolo.viz.canvas import figure_png

if TYPE_CHECKING:
    from pendolo.io import OutputPlan

__all__ = [
    "Progress",
    "Report",
    "build_report",
    "stage_report",
    "write_report",
]

Progress = Callable[[int, int, str, float], None]
"""Called after each section with (number, of how many, title, seconds it took)."""


@dataclass
class Report:
    """A built report: the HTML, the sidecar and the figures."""

    html: str
    data: dict[str, Any]
    figures: dict[str, bytes]

    @property
    def titles(self) -> list[str]:
        return [s["title"] for s in self.data["sections"]]


def _render(section: Section, number: int, ctx: Context, figures: dict[str, bytes]
            ) -> tuple[str, dict[str, Any]]:
    """A section as HTML, and its record for the sidecar."""
    from pendolo.io import to_jsonable

    out, tables, plots = [], {}, []
    for part in section.parts:
        if isinstance(part, Table):
            if part.key in tables:
                raise ValueError(f"section {section.key!r} has two tables {part.key!r}")
            out.append(render_table(part, thesis=ctx.thesis))
            tables[part.key] = to_jsonable(part.as_dict(ctx.thesis))
        elif isinstance(part, Plot):
            if part.name in figures:
                raise ValueError(f"two figures are named {part.name!r}")
            png = figures[part.name] = figure_png(part.fig, dpi=ctx.options.dpi)
            out.append(render_plot(part.name, png, part.caption))
            plots.append({"name": part.name, "caption": part.caption, "png_bytes": len(png)})
        else:
            out.append(part)
    if section.commands:
        cmds = "\n".join(html.escape(c) for c in section.commands)
        out.append(f'<p class="repro">Reproduce:</p><pre>{cmds}</pre>')
    chapter = f'<span class="ch">thesis {html.escape(section.chapter)}</span>' \
        if section.chapter else ""
    text = (f'<section id="{section.key}"><h2>{number}. {html.escape(section.title)}'
            f'{chapter}</h2>\n' + "\n".join(out) + "\n</section>")
    record = {"key": section.key, "title": section.title, "chapter": section.chapter,
              "commands": section.commands, "tables": tables, "figures": plots,
              "data": to_jsonable(section.data)}
    return text, record


def _header(ctx: Context, pending: Sequence[str]) -> str:
    thesis = ("Values printed in the thesis are shown beside ours (shaded columns) with "
              "the relative error." if ctx.thesis else
              "These parameters are not the thesis' preset, so the thesis' printed values "
              "and the relative errors are left out.")
    later = ""
    if pending:
        later = ("<p class=\"meta\">Not yet in this report: "
                 + "; ".join(html.escape(p) for p in pending) + ".</p>")
    return ("<h1>The inverted pendulum on a rail: the thesis reproduced</h1>"
            "<p class=\"meta\">From \"Il Pendolo Inverso — Modellizzazione, controllo e "
            "realizzazione di un pendolo inverso su rotaia lineare\" (2017). Built by "
            f"pendolo {__version__} from the {html.escape(ctx.source)}.</p>"
            f"<p>{html.escape(thesis)} Chapter numbers refer to the thesis; every "
            "section ends with the commands that regenerate its numbers and figures.</p>"
            + later)


def build_report(params: RigParams | None = None, *, params_file: str | None = None,
                 options: ReportOptions | None = None,
                 sections: Sequence[SectionFunction] | None = None,
                 progress: Progress | None = None) -> Report:
    """Build the thesis reproduction report.

    Parameters
    ----------
    params : RigParams, optional
        The rig (default: the thesis preset). With any other parameters the thesis'
        columns are left out.
    params_file : str, optional
        The file ``params`` came from, named in the commands the report prints.
    options : ReportOptions, optional
        Run lengths; ``ReportOptions.quick()`` for a fast draft.
    sections : sequence of callables, optional
        ``section(ctx) -> Section`` in order; default
        :data:`pendolo.report.registry.SECTIONS`.
    progress : callable, optional
        Called after each section (see :data:`Progress`).

    Returns
    -------
    Report
    """
    start = time.perf_counter()
    ctx = Context(params if params is not None else preset(), options or ReportOptions(),
                  params_file)
    from pendolo.physics.rig import check_simulable

    # a rig the integrators cannot take is refused now, not after minutes of sections
    check_simulable(ctx.params, T_s=ctx.params.timing.T_s, duration=ctx.options.openloop_s)
    funcs = list(registry.SECTIONS if sections is None else sections)
    figures: dict[str, bytes] = {}
    bodies, records, toc = [], [], []
    for i, func in enumerate(funcs, 1):
        t0 = time.perf_counter()
        section = func(ctx)
        ctx.commands.extend(c for c in section.commands if c not in ctx.commands)
        text, record = _render(section, i, ctx, figures)
        bodies.append(text)
        records.append(record)
        toc.append(f'<li><a href="#{section.key}">{html.escape(section.title)}</a></li>')
        if progress is not None:
            progress(i, len(funcs), section.title, time.perf_counter() - t0)
    from pendolo.io import to_jsonable

    data = {"format": "pendolo-report/1", "pendolo_version": __version__,
            "params_source": ctx.source, "thesis_columns": ctx.thesis,
            "params": ctx.params.to_dict(), "options": asdict(ctx.options),
            "sections": records, "commands": list(ctx.commands),
            "build_s": time.perf_counter() - start}
    doc = page("pendolo: the thesis reproduced", _header(ctx, registry.PENDING),
               "<h2>Contents</h2><ol>" + "".join(toc) + "</ol>", "\n".join(bodies),
               f"pendolo {__version__} · {html.escape(ctx.source)}")
    return Report(doc, to_jsonable(data), figures)


def stage_report(plan: OutputPlan, report: Report, html: Path, sidecar: Path,
                 figures_dir: Path | None = None) -> None:
    """Hand a report's files to an output plan: the figures, the sidecar, the HTML.

    The paths must have been declared in ``plan`` (``figures_dir`` as a directory);
    :meth:`~pendolo.io.OutputPlan.commit` then writes them all or none.
    """
    if figures_dir is not None:
        for name, png in report.figures.items():
            plan.add(figures_dir / f"{name}.png", png)
    plan.add(sidecar, json.dumps(report.data, indent=1, allow_nan=False) + "\n")
    plan.add(html, report.html)


def write_report(report: Report, path: str | Path, *,
                 figures_dir: str | Path | None = None) -> dict[str, Any]:
    """Write the HTML, its JSON sidecar and optionally the figures, all or none.

    Every path is checked before anything is written; the files are written to
    temporary files beside their targets, then renamed (:class:`~pendolo.io.OutputPlan`).

    Parameters
    ----------
    report : Report
    path : str or Path
        The HTML file (``.html`` or ``.htm``); the sidecar is the same path with ``.json``.
    figures_dir : str or Path, optional
        A directory (created if missing) for ``NAME.png``, one per figure.

    Returns
    -------
    dict
        ``html``, ``json`` (paths) and ``figures`` (the PNG paths written).
    """
    from pendolo.io import OutputPlan

    plan = OutputPlan()
    html = plan.file("path", path, suffixes=(".html", ".htm"))
    assert html is not None
    sidecar = plan.file("path", html.with_suffix(".json"))
    assert sidecar is not None
    folder = plan.directory("figures_dir", figures_dir)
    stage_report(plan, report, html, sidecar, folder)
    written = [str(p) for p in plan.commit()]
    return {"html": str(html), "json": str(sidecar), "figures": written[:-2]}
