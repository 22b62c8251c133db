"""Helpers shared by the commands: parameters, JSON output, safe file writing."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from pendolo.errors import InputError
from pendolo.io import to_jsonable, write_atomic
from pendolo.params import RigParams, fields_of, load_params, preset

__all__ = ["add_json", "check_png", "load", "params_lines", "print_json", "to_jsonable",
           "write_atomic"]


def add_json(parser: argparse.ArgumentParser | argparse._MutuallyExclusiveGroup) -> None:
    """Add the ``--json`` flag every reporting command has."""
    parser.add_argument("--json", action="store_true",
                        help="print one JSON document instead of text")


def load(args: argparse.Namespace, *, preset_name: str | None = None) -> RigParams:
    """The parameters a command works on: ``--params FILE`` over its preset, or the preset."""
    if getattr(args, "params", None):
        return load_params(args.params)
    return preset(preset_name or "thesis")


def check_png(option: str, value: str | None) -> None:
    """Reject an output option that is not a ``.png`` in an existing directory, up front."""
    if value is None:
        return
    from pathlib import Path

    path = Path(value)
    if path.suffix.lower() != ".png":
        raise InputError(f"{option} must name a .png file, got {value!r}")
    if not path.parent.exists():
        raise InputError(f"{option}: output directory {str(path.parent)!r} does not exist")


def params_lines(params: RigParams) -> list[str]:
    """One line per parameter: key, value, unit, meaning."""
    return [f"  {f.section + '.' + f.name:<22} {f.value!r:>10} {f.unit:<10} {f.doc}"
            for f in fields_of(params)]


def print_json(obj: Any) -> None:
    """Print one JSON document (NaN and infinities become null)."""
    json.dump(to_jsonable(obj), sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")
