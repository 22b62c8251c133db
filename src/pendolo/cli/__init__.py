"""The command line: ``pendolo COMMAND [options]``; thin, it parses, calls the library, prints.

Each command is a module of this package that defines ``NAME``, ``HELP``, ``ORDER``,
``add_arguments(parser)`` and ``run(args) -> int``; :func:`main` discovers them, so adding
a command is adding a file. Command modules import heavy libraries inside ``run`` only, so
``pendolo --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence
from types import ModuleType

from pendolo import __version__
from pendolo.errors import InputError, SimulationError

__all__ = ["build_parser", "main"]


def _commands() -> list[ModuleType]:
    mods = [importlib.import_module(f"{__name__}.{info.name}")
            for info in pkgutil.iter_modules(__path__) if not info.name.startswith("_")]
    return sorted(mods, key=lambda mod: (mod.ORDER, mod.NAME))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every command's sub-parser."""
    parser = argparse.ArgumentParser(
        prog="pendolo",
        description="The linear inverted pendulum on a rail: model, analysis, control, "
                    "and the thesis it comes from.")
    parser.add_argument("--version", action="version", version=f"pendolo {__version__}")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--params", metavar="FILE",
                        help="TOML parameter file; missing keys come from its preset "
                             "(default preset: thesis)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for mod in _commands():
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP, parents=[common])
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``pendolo`` with ``argv`` (default: ``sys.argv[1:]``); return the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status: int = args._run(args)
    except InputError as exc:
        print(f"pendolo {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        print(f"pendolo {args.command}: simulation failed: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # e.g. `pendolo model | head`
        return 0
    return status
