"""``pendolo report``: the thesis reproduction report."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pendolo.cli._common import add_json, load, print_json
from pendolo.errors import InputError

NAME = "report"
HELP = "build the thesis reproduction report: one self-contained HTML file and its JSON"
ORDER = 90

DEFAULT_OUTPUT = Path("out") / "report.html"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--output", default=None, metavar="PATH",
                        help=f"the HTML file (default {DEFAULT_OUTPUT}); the JSON sidecar "
                             "with every table's numbers goes beside it (.json)")
    parser.add_argument("--figures", metavar="DIR",
                        help="also write every figure as a PNG into DIR (created if missing)")
    parser.add_argument("--quick", action="store_true",
                        help="short runs and coarse sweeps: a draft in a few seconds")
    add_json(parser)


def _output(args: argparse.Namespace) -> Path:
    """The report's path and figures directory, checked early."""
    path = Path(args.output) if args.output else DEFAULT_OUTPUT
    if path.suffix.lower() not in (".html", ".htm"):
        raise InputError(f"-o must name an .html file, got {str(path)!r}")
    if args.output is None:
        path.parent.mkdir(parents=True, exist_ok=True)
    elif not path.parent.exists():
        raise InputError(f"-o: output directory {str(path.parent)!r} does not exist")
    if args.figures is not None and Path(args.figures).exists() \
            and not Path(args.figures).is_dir():
        raise InputError(f"--figures must be a directory, got the file {args.figures!r}")
    return path


def _progress(i: int, n: int, title: str, seconds: float) -> None:
    print(f"[{i}/{n}] {title} ({seconds:.1f} s)", file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    params = load(args)
    path = _output(args)
    from pendolo.report import ReportOptions, build_report, write_report
    from pendolo.report.summary import summary_text

    show = sys.stderr.isatty() and not args.json
    options = ReportOptions.quick() if args.quick else ReportOptions()
    report = build_report(params, params_file=args.params, options=options,
                          progress=_progress if show else None)
    written = write_report(report, path, figures_dir=args.figures)
    doc = {**written, "sections": report.titles, "thesis_columns": report.data["thesis_columns"],
           "build_s": report.data["build_s"], "bytes": len(report.html.encode("utf-8"))}
    if args.json:
        print_json(doc)
        return 0
    print(f"wrote {written['html']} ({doc['bytes'] / 1e6:.2f} MB, {len(report.titles)} "
          f"sections, {len(report.figures)} figures, built in {doc['build_s']:.1f} s)")
    print(f"wrote {written['json']}")
    if written["figures"]:
        print(f"wrote {len(written['figures'])} figures into {args.figures}")
    print()
    print(summary_text(report.data, written["html"]))
    return 0
