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

__all__ = [
    "CONTROLLER_METAVAR",
    "GAINS_METAVAR",
    "PNG",
    "Chosen",
    "Loaded",
    "add_controller",
    "add_gains",
    "add_json",
    "add_scenario",
    "check_number",
    "controller_option",
    "load",
    "load_gains_option",
    "load_info",
    "outputs",
    "params_lines",
    "print_json",
    "scenario_option",
    "thesis_gains_note",
    "to_jsonable",
    "write_atomic",
]

PNG = (".png",)
"""The suffix of every image output."""

GAINS_METAVAR = "theory|practical|tuned|FILE"

THESIS_GAINS = ("theory", "practical")


def add_json(parser: argparse.ArgumentParser | argparse._MutuallyExclusiveGroup) -> None:
    """Add the ``--json`` flag every reporting command has."""
    parser.add_argument("--json", action="store_true",
                        help="print one JSON document instead of text")


def add_gains(parser: argparse.ArgumentParser, *, default: str | None = "theory") -> None:
    """Add ``--gains``: a gain preset or a TOML gain file."""
    parser.add_argument("--gains", default=default, metavar=GAINS_METAVAR,
                        help="gain preset or TOML gain file of the cascade (default: theory, "
                             "the thesis' printed gains; tuned: the gains of `pendolo tune`, "
                             "which keep the rod up; docs/tuning.md)")


CONTROLLER_METAVAR = "cascade[:PRESET|:FILE]|lqg[:FILE]|swingup[:FILE]|policy:FILE"


def add_controller(parser: argparse.ArgumentParser) -> None:
    """Add ``--controller CTRL`` (a spec string) and ``--gains``, its short form."""
    parser.add_argument("--controller", default=None, metavar=CONTROLLER_METAVAR,
                        help="the controller, as a spec: cascade (the thesis' double PID "
                             "loop with its printed gains), cascade:theory|practical|tuned, "
                             "cascade:FILE.toml, lqg (the built-in LQG: a Kalman filter and "
                             "LQR, docs/control.md), lqg:FILE.toml (a design of `pendolo "
                             "lqr -o`), swingup[:FILE.toml] (from the rod hanging, with "
                             "--scenario hanging), policy:FILE.npz (of `pendolo learn`); "
                             "default cascade:theory")
    add_gains(parser, default=None)


@dataclass(frozen=True)
class Chosen:
    """The controller a command runs, as ``--controller`` / ``--gains`` named it."""

    controller: Any
    """A ready controller (a :class:`~pendolo.controllers.supervisor.Supervisor`)."""
    spec: str
    """Its spec string: ``cascade:tuned``, ``lqg``, ... (``--gains X`` is ``cascade:X``)."""
    gains: Any
    """The cascade's GainSet, or None for another law."""


def controller_option(args: argparse.Namespace, params: Any, *,
                      scaling: str | None = None) -> Chosen:
    """Build the controller of ``--controller`` or ``--gains``; errors name the option."""
    from dataclasses import replace

    from pendolo.controllers.build import build, cascade_gains, parse_spec
    from pendolo.controllers.gains import build_cascade

    if args.controller is not None and args.gains is not None:
        raise InputError(f"--gains and --controller: give one (--gains {args.gains} is "
                         f"--controller cascade:{args.gains}), got both")
    if args.controller is None:
        name = "theory" if args.gains is None else args.gains
        gains = load_gains_option(name)
        spec = f"cascade:{name}"
    else:
        spec = args.controller
        try:
            name, _ = parse_spec(spec)
            gains = cascade_gains(spec) if name == "cascade" else None
        except InputError as exc:
            raise InputError(f"--controller: {exc}") from None
    if scaling is not None:
        if gains is None:
            raise InputError(f"--scaling reads the cascade's gains; --controller {spec} has "
                             "none")
        gains = replace(gains, scaling=scaling)
    if gains is not None:
        return Chosen(build_cascade(gains, params), spec, gains)
    try:
        return Chosen(build(spec, params), spec, None)
    except InputError as exc:
        raise InputError(f"--controller: {exc}") from None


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
    parser.add_argument("--scenario", default="tap",
                        metavar="tap[:NS]|tilt:DEG[:RAD_S]|pulse:N:S|start|hanging[:DEG:RAD_S]",
                        help="what happens when the rod is let go (default: tap, 1 N s; "
                             "NS within +-100, DEG within +-180, RAD_S within +-50, N within "
                             "+-1000, S 0 to 1000; hanging: the rod rests hanging, for a "
                             "swing-up; docs/simulation.md)")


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
    """One line per parameter: key, value, unit, meaning (and where a changed value is from),
    in columns as wide as their longest entry (at least 22, 10, 10)."""
    fields = fields_of(params, base=base, source=source)
    keys = [f"{f.section}.{f.name}" for f in fields]
    values = [repr(f.value) for f in fields]
    wk = max(22, *map(len, keys))
    wv = max(10, *map(len, values))
    wu = max(10, *(len(f.unit) for f in fields))
    return [f"  {key:<{wk}} {value:>{wv}} {f.unit:<{wu}} {f.doc}"
            for key, value, f in zip(keys, values, fields, strict=True)]


def thesis_gains_note(spec: str, final_mode: str) -> str | None:
    """What to say when the thesis' printed gains lose the rod, as they do on this rig.

    ``spec`` is the controller's spec (``cascade``, ``cascade:theory``, ...) or, as
    ``--gains`` gives it, a preset name.
    """
    name = spec.removeprefix("cascade:") if spec.startswith("cascade:") else (
        "theory" if spec == "cascade" else spec)
    if name not in THESIS_GAINS or final_mode != "FAULT":
        return None
    return (f"the thesis' {name} gains as printed do not hold the simulated rig "
            "(docs/tuning.md explains why); --gains tuned keeps the rod up")


def print_json(obj: Any) -> None:
    """Print one JSON document (NaN and infinities become null)."""
    json.dump(to_jsonable(obj), sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")
