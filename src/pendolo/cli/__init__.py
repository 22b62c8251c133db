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
import re
import sys
from collections.abc import Sequence
from types import ModuleType
from typing import Any, NoReturn

from pendolo import __version__
from pendolo.errors import InputError, SimulationError

__all__ = ["NEGATIVE_NUMBER", "build_parser", "main", "parse"]


def _commands() -> list[ModuleType]:
    mods = [importlib.import_module(f"{__name__}.{info.name}")
            for info in pkgutil.iter_modules(__path__) if not info.name.startswith("_")]
    return sorted(mods, key=lambda mod: (mod.ORDER, mod.NAME))


NEGATIVE_NUMBER = re.compile(r"^-(?:(?:\d+\.?\d*|\.\d+)(?:e[+-]?\d+)?|inf|infinity|nan)$",
                             re.IGNORECASE)
"""What an option's value may look like although it starts with ``-``: a number as
``float()`` reads it (``-1``, ``-.5``, ``-2e-3``, ``-inf``, ``-nan``). argparse's own
pattern knows only digits, and takes ``--stop -inf`` for two options."""

_EXPECTED_VALUE = re.compile(r"argument (?:\S+/)?(\S+): expected one argument")

UNKNOWN_BY = "_unknown_arguments_of"
"""The attribute of a parsed namespace that names the command with unknown arguments."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line: ``PROG: error: MESSAGE (PROG -h)``;
    negative numbers, ``-inf`` and ``-nan`` are values, not options."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER

    def parse_known_args(self, args: Sequence[str] | None = None,  # type: ignore[override]
                         namespace: argparse.Namespace | None = None
                         ) -> tuple[argparse.Namespace, list[str]]:
        """Parse, and note which command met the first unknown arguments (the innermost:
        a sub-command's parser finishes before the one that called it)."""
        parsed, unknown = super().parse_known_args(args, namespace)
        if unknown and not hasattr(parsed, UNKNOWN_BY):
            setattr(parsed, UNKNOWN_BY, self.prog)
        return parsed, unknown

    def error(self, message: str) -> NoReturn:
        _usage_error(self.prog, message)


def _usage_error(prog: str, message: str) -> NoReturn:
    """Exit 2 with one line: ``PROG: error: MESSAGE (see PROG --help)``."""
    text = " ".join(message.split())
    missing = _EXPECTED_VALUE.fullmatch(text)
    if missing:                      # e.g. --csv -x.csv: the value looks like an option
        text += f"; write {missing.group(1)}=VALUE for a value that starts with '-'"
    sys.stderr.write(f"{prog}: error: {text} (see {prog} --help)\n")
    sys.exit(2)


def parse(parser: argparse.ArgumentParser, argv: Sequence[str]) -> argparse.Namespace:
    """``parser.parse_args(argv)``, but unknown arguments are reported by the command they
    were given to (``pendolo simulate: error: unrecognized arguments: extra (see pendolo
    simulate --help)``), not by the top-level parser that collects them."""
    args, unknown = parser.parse_known_args(argv)
    if unknown:
        prog = getattr(args, UNKNOWN_BY, parser.prog)
        _usage_error(prog, f"unrecognized arguments: {' '.join(unknown)}")
    return args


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
        # argparse %-formats a help (``%%`` is ``%``), not a description
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP.replace("%%", "%"),
                           parents=[common])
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
    args = parse(parser, argv)
    try:
        status: int = args._run(args)
        sys.stdout.flush()                   # a short text fails here, not at the exit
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
    except OSError as exc:
        # files are written through an OutputPlan and read through pendolo.io, which turn
        # their OSErrors into InputErrors: what is left is the standard output (a full disk)
        _silence_stdout()
        print(f"pendolo {args.command}: error: the standard output could not be written "
              f"({exc.strerror or exc})", file=sys.stderr)
        return 2
    return status


def _silence_stdout() -> None:
    """Point standard output at the null device, so that the exit's flush stays quiet."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
