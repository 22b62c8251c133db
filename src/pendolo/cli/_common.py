"""Helpers shared by the commands: parameters, JSON output, safe file writing."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

from pendolo.errors import InputError
from pendolo.params import RigParams, fields_of, load_params, preset

__all__ = ["add_json", "load", "params_lines", "print_json", "to_jsonable", "write_atomic"]


def add_json(parser: argparse.ArgumentParser | argparse._MutuallyExclusiveGroup) -> None:
    """Add the ``--json`` flag every reporting command has."""
    parser.add_argument("--json", action="store_true",
                        help="print one JSON document instead of text")


def load(args: argparse.Namespace, *, preset_name: str | None = None) -> RigParams:
    """The parameters a command works on: ``--params FILE`` over its preset, or the preset."""
    if getattr(args, "params", None):
        return load_params(args.params)
    return preset(preset_name or "thesis")


def params_lines(params: RigParams) -> list[str]:
    """One line per parameter: key, value, unit, meaning."""
    return [f"  {f.section + '.' + f.name:<22} {f.value!r:>10} {f.unit:<10} {f.doc}"
            for f in fields_of(params)]


def to_jsonable(obj: Any) -> Any:
    """Convert numpy values and complex numbers (as ``[re, im]``) to plain JSON types."""
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, complex | np.complexfloating):
        return [to_jsonable(float(obj.real)), to_jsonable(float(obj.imag))]
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        value = float(obj)
        return value if math.isfinite(value) else None
    return obj


def print_json(obj: Any) -> None:
    """Print one JSON document (NaN and infinities become null)."""
    json.dump(to_jsonable(obj), sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def write_atomic(path: str | Path, data: bytes | str) -> Path:
    """Write a file all at once: a temporary file beside it, then a rename.

    A failure leaves any earlier file untouched and no partial file behind.
    """
    path = Path(path)
    if not path.parent.exists():
        raise InputError(f"output directory {str(path.parent)!r} does not exist")
    raw = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
