"""``pendolo report``: the thesis reproduction report."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from pendolo.cli._common import add_json, load, outputs, print_json
from pendolo.errors import InputError

NAME = "report"
HELP = "build the thesis reproduction report: one self-contained HTML file and its JSON"
ORDER = 90

DEFAULT_OUTPUT = Path("out") / "report.html"
HTML = (".html", ".htm")


QUICK_HELP = ("a draft: shorter runs and coarser sweeps (open loop 8 s instead of 60, closed "
              "loop 2 s instead of 10, 8 rod lengths instead of 57, one sample period instead "
              "of 4 in the gain investigation, 60 instead of 100 dpi); much of the build "
              "is the same either way, so it is only somewhat faster than the full report")
"""The help of ``--quick``: :meth:`pendolo.report.ReportOptions.quick` in words (written out,
not imported, so that the parser loads fast; a test compares them)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--output", default=None, metavar="F.html",
                        help=f"the HTML file (default {DEFAULT_OUTPUT}: {DEFAULT_OUTPUT.parent}/ "
                             "is made if missing; a file you name must be in an existing "
                             "directory); the JSON sidecar with every table's numbers goes "
                             "beside it, the same name with .json")
    parser.add_argument("--figures", metavar="DIR",
                        help="also write every figure as NAME.png into DIR; DIR is made if "
                             "missing (with the report's files, at the end), the directory "
                             f"it is in must exist (or be {DEFAULT_OUTPUT.parent}/ of the "
                             "default -o), as for -o")
    parser.add_argument("--quick", action="store_true", help=QUICK_HELP)
    add_json(parser)


def _same(a: Path, b: Path) -> bool:
    key = os.path.normcase
    return key(os.path.realpath(a)) == key(os.path.realpath(b))


def _check_figures(figures: str, html: Path, sidecar: Path, *, default_output: bool) -> None:
    """``--figures DIR``: not one of the report's files (nor under one), in a directory
    that exists (or in ``out/``, made for the default ``-o``)."""
    from pendolo.io import check_output_directory

    if not figures:
        return                                 # the plan says: must name a directory
    folder = Path(figures)
    files = ((sidecar, f"the report's JSON sidecar (beside the HTML {str(html)!r})"),
             (html, "the report's HTML file (-o)"))
    for path, what in files:
        clash = next((d for d in (folder, *folder.parents) if _same(d, path)), None)
        if clash is None:
            continue
        where = "is" if clash == folder else f"would be inside {str(clash)!r},"
        raise InputError(f"--figures: {figures!r} {where} the name of {what}; a directory "
                         "and a file cannot share it: name another directory")
    if os.path.lexists(folder):
        return                                 # the plan checks what it is
    if default_output and _same(folder.parent, DEFAULT_OUTPUT.parent):
        return                                 # made for the default -o
    check_output_directory("--figures", folder.parent)     # exists, and files fit in it


def _progress(i: int, n: int, title: str, seconds: float) -> None:
    print(f"[{i}/{n}] {title} ({seconds:.1f} s)", file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    params = load(args)
    plan = outputs(args)
    path = plan.file("-o", args.output, suffixes=HTML, default=DEFAULT_OUTPUT)
    assert path is not None
    json_path = path.with_suffix(".json")
    sidecar = plan.file("-o", None if args.output is None else json_path, default=json_path)
    assert sidecar is not None
    if args.figures is not None:
        _check_figures(args.figures, path, sidecar, default_output=args.output is None)
    figures = plan.directory("--figures", args.figures)
    from pendolo.report import ReportOptions, build_report
    from pendolo.report.builder import stage_report
    from pendolo.report.summary import summary_text

    show = sys.stderr.isatty() and not args.json
    options = ReportOptions.quick() if args.quick else ReportOptions()
    report = build_report(params, params_file=args.params, options=options,
                          progress=_progress if show else None)
    stage_report(plan, report, path, sidecar, figures)
    written = [str(p) for p in plan.commit()]
    doc = {"html": str(path), "json": str(sidecar), "figures": written[:-2],
           "sections": report.titles, "thesis_columns": report.data["thesis_columns"],
           "build_s": report.data["build_s"], "bytes": len(report.html.encode("utf-8"))}
    if args.json:
        print_json(doc)
        return 0
    print(f"wrote {path} ({doc['bytes'] / 1e6:.2f} MB, {len(report.titles)} "
          f"sections, {len(report.figures)} figures, built in {doc['build_s']:.1f} s)")
    print(f"wrote {sidecar}")
    if doc["figures"]:
        print(f"wrote {len(doc['figures'])} figures into {figures}")
    print()
    print(summary_text(report.data, str(path)))
    return 0
