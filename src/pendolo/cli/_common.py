"""Helpers shared by the commands: options, parameters, checks, output plans, JSON.

Every command follows the same order, so that a mistake costs nothing: check the options
(:func:`check_number`), load the parameters and gains (:func:`load`), declare every
output file (:func:`outputs`, an :class:`~pendolo.io.OutputPlan` that checks the paths at
once), then do the work, render the outputs in memory and write them all or none
(``plan.commit()``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from typing import Any

from pendolo.errors import InputError
from pendolo.io import OutputPlan, to_jsonable, write_atomic
from pendolo.params import RigParams, fields_of, load_params_file, preset

__all__ = ["GAINS_METAVAR", "PNG", "Loaded", "add_gains", "add_json", "add_scenario",
           "check_number", "load", "load_gains_option", "load_info", "outputs", "params_lines",
           "print_json", "scenario_option", "thesis_gains_note", "to_jsonable", "write_atomic"]

PNG = (".png",)
"""The suffix of every image output."""

GAINS_METAVAR = "theory|practical|tuned|FILE"

THESIS_GAINS = ("theory", "practical")


def add_json(parser: argparse.ArgumentParser | argparse._MutuallyExclusiveGroup) -> None:
    """Add the ``--json`` flag every reporting command has."""
    parser.add_argument("--json", action="store_true",
                        help="print one JSON document instead of text")


def add_gains(parser: argparse.ArgumentParser) -> None:
    """Add ``--gains``: a gain preset or a TOML gain file."""
    parser.add_argument("--gains", default="theory", metavar=GAINS_METAVAR,
                        help="gain preset or TOML gain file (default: theory, the thesis' "
                             "printed gains; tuned: the gains of `pendolo tune`, which keep "
                             "the rod up; docs/tuning.md)")


def check_number(option: str, value: float | None, *, lo: float, hi: float, unit: str = "",
                 lo_open: bool = False) -> None:
    """Reject a numeric option outside ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``)."""
    if value is None:
        return
    u = f" {unit}" if unit else ""
    left = f"> {lo:g}{u}" if lo_open else f">= {lo:g}{u}"
    below = value <= lo if lo_open else value < lo
    if not math.isfinite(value) or below or value > hi:
        raise InputError(f"{option} must be {left} and <= {hi:g}{u}, got {value!r}")


@dataclass(frozen=True)
class Loaded:
    """The parameters of a command and where they come from."""

    params: RigParams
    preset: str
    source: str | None

    @property
    def label(self) -> str:
        """``parameters FILE`` or ``preset NAME``, for titles."""
        return f"parameters {self.source}" if self.source else f"preset {self.preset}"


def load_info(args: argparse.Namespace, *, preset_name: str | None = None) -> Loaded:
    """``--params FILE`` over its preset (``preset_name``, else the file's, else thesis)."""
    path = getattr(args, "params", None)
    if path == "":
        raise InputError("--params must name a TOML file, got ''")
    if path:
        params, name = load_params_file(path, preset_name=preset_name, asked_by="--preset")
        return Loaded(params, name, str(path))
    name = preset_name or "thesis"
    return Loaded(preset(name), name, None)


def load(args: argparse.Namespace, *, preset_name: str | None = None) -> RigParams:
    """The parameters a command works on: ``--params FILE`` over its preset, or the preset."""
    return load_info(args, preset_name=preset_name).params


def load_gains_option(value: str) -> Any:
    """The gain set of ``--gains``: a preset or a file; errors name the option."""
    from pendolo.controllers.gains import load_gains

    try:
        return load_gains(value)
    except InputError as exc:
        text = str(exc)                 # a file's errors start with its path
        raise InputError("--" + text if text.startswith("gains must") else text) from None


def add_scenario(parser: argparse.ArgumentParser) -> None:
    """Add ``--scenario``: what happens when the rod is let go."""
    parser.add_argument("--scenario", default="tap", metavar="tap[:NS]|tilt:DEG|pulse:N:S|start",
                        help="what happens when the rod is let go (default: tap, 1 N s; "
                             "NS within +-100, DEG within +-180, N within +-1000, S 0 to "
                             "1000; docs/simulation.md)")


def scenario_option(value: str) -> Any:
    """The parsed ``--scenario``; errors name the option."""
    from pendolo.sim.scenarios import parse_scenario

    try:
        return parse_scenario(value)
    except InputError as exc:
        raise InputError(f"--{exc}") from None


def outputs(args: argparse.Namespace | None = None,
            inputs: tuple[str, ...] = ("params", "gains")) -> OutputPlan:
    """A new plan of the files a command writes (:class:`pendolo.io.OutputPlan`); the
    input files among ``args``' ``inputs`` options may not be overwritten by it."""
    plan = OutputPlan()
    for dest in inputs if args is not None else ():
        plan.reads(f"--{dest}", getattr(args, dest, None))
    return plan


def params_lines(params: RigParams, *, base: str = "thesis",
                 source: str | None = None) -> list[str]:
    """One line per parameter: key, value, unit, meaning (and where a changed value is from)."""
    return [f"  {f.section + '.' + f.name:<22} {f.value!r:>10} {f.unit:<10} {f.doc}"
            for f in fields_of(params, base=base, source=source)]


def thesis_gains_note(gains: str, final_mode: str) -> str | None:
    """What to say when the thesis' printed gains lose the rod, as they do on this rig."""
    if gains not in THESIS_GAINS or final_mode != "FAULT":
        return None
    return (f"the thesis' {gains} gains as printed do not hold the simulated rig "
            "(docs/tuning.md explains why); --gains tuned keeps the rod up")


def print_json(obj: Any) -> None:
    """Print one JSON document (NaN and infinities become null)."""
    json.dump(to_jsonable(obj), sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")
