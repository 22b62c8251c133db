"""The command line: ``pendolo COMMAND [options]``; thin, it parses, calls the library, prints.

Each command is a module of this package that defines ``NAME``, ``HELP``, ``ORDER``,
``add_arguments(parser)`` and ``run(args) -> int``; :func:`main` discovers them, so adding
a command is adding a file. Command modules import heavy libraries inside ``run`` only, so
``pendolo --help`` stays fast.

Exit status: 0 on success (``pendolo`` alone prints the help, also 0); 2 with one line
on standard error for every user mistake: a bad option (argparse's usage is not
repeated), a bad or unreadable input file, an output that cannot be written
(:class:`~pendolo.errors.InputError`); 1 when a simulation fails numerically; 130 on
Ctrl-C. Anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys
from collections.abc import Sequence
from types import ModuleType
from typing import NoReturn

from pendolo import __version__
from pendolo.errors import InputError, SimulationError

__all__ = ["build_parser", "main"]


def _commands() -> list[ModuleType]:
    mods = [importlib.import_module(f"{__name__}.{info.name}")
            for info in pkgutil.iter_modules(__path__) if not info.name.startswith("_")]
    return sorted(mods, key=lambda mod: (mod.ORDER, mod.NAME))


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line: ``PROG: error: MESSAGE (PROG -h)``."""

    def error(self, message: str) -> NoReturn:
        text = " ".join(message.split())
        self.exit(2, f"{self.prog}: error: {text} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every command's sub-parser."""
    parser = _Parser(
        prog="pendolo",
        description="The linear inverted pendulum on a rail: model, analysis, control, "
                    "and the thesis it comes from.",
        epilog="`pendolo COMMAND --help` tells more. Exit status: 0 done, 2 a bad option, "
               "input file or output path (one line on stderr), 1 a simulation that failed.")
    parser.add_argument("--version", action="version", version=f"pendolo {__version__}")
    common = _Parser(add_help=False)
    common.add_argument("--params", metavar="FILE",
                        help="TOML parameter file; missing keys come from its preset "
                             "(default preset: thesis); `pendolo params --rules` lists every "
                             "key, its unit and allowed range")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for mod in _commands():
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP, parents=[common])
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``pendolo`` with ``argv`` (default: ``sys.argv[1:]``); return the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if not argv:
        parser.print_help()
        return 0
    args = parser.parse_args(argv)
    try:
        status: int = args._run(args)
    except InputError as exc:
        print(f"pendolo {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        print(f"pendolo {args.command}: simulation failed: {_one_line(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"pendolo {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `pendolo model | head`: the reader left
        _silence_stdout()
        return 0
    return status


def _silence_stdout() -> None:
    """Point standard output at the null device, so that the exit's flush stays quiet."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
