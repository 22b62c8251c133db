"""``pendolo report``: the thesis reproduction report."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pendolo.cli._common import add_json, load, outputs, print_json

NAME = "report"
HELP = "build the thesis reproduction report: one self-contained HTML file and its JSON"
ORDER = 90

DEFAULT_OUTPUT = Path("out") / "report.html"
HTML = (".html", ".htm")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--output", default=None, metavar="F.html",
                        help=f"the HTML file (default {DEFAULT_OUTPUT}, its directory made if "
                             "missing); the JSON sidecar with every table's numbers goes "
                             "beside it (.json)")
    parser.add_argument("--figures", metavar="DIR",
                        help="also write every figure as a PNG into DIR (created, once the "
                             "report is built, if missing)")
    parser.add_argument("--quick", action="store_true",
                        help="short runs and coarse sweeps: a draft in a few seconds")
    add_json(parser)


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
