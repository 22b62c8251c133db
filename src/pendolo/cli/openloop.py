"""``pendolo openloop``: the thesis' open-loop tap experiment on the nonlinear rig (ch. 12)."""

from __future__ import annotations

import argparse
import math
from typing import Any

from pendolo.cli._common import PNG, add_json, load_info, outputs, print_json
from pendolo.errors import InputError

NAME = "openloop"
HELP = "open-loop response of the rig to a tap at the cart (thesis ch. 12): the rod falls"
ORDER = 40

MAX_DURATION = 3600.0
MAX_IMPULSE = 100.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--duration", type=float, default=60.0, metavar="S",
                        help=f"length of the run [s], > 0 and <= {MAX_DURATION:g} (default 60)")
    parser.add_argument("--impulse", type=float, default=1.0, metavar="NS",
                        help="impulse at the cart's force input at t = 0 [N s], within +-100 "
                             "(default 1)")
    parser.add_argument("--bridge", choices=("brake", "coast"), default="brake",
                        help="H-bridge at duty 0: brake (armature shorted, the thesis' "
                             "model; default) or coast (bridge disabled)")
    parser.add_argument("--no-end-stops", dest="end_stops", action="store_false",
                        help="let the cart run past the rail ends (the JSON says "
                             "end_stops: false)")
    parser.add_argument("--plot", metavar="F.png",
                        help="draw phi and x against time into a PNG file")
    add_json(parser)


def _check(args: argparse.Namespace) -> None:
    """Validate the options before the run; one line naming option, rule and value."""
    d = args.duration
    if not (math.isfinite(d) and 0.0 < d <= MAX_DURATION):
        raise InputError(f"--duration must be > 0 s and <= {MAX_DURATION:g} s, got {d!r}")
    j = args.impulse
    if not (math.isfinite(j) and abs(j) <= MAX_IMPULSE):
        raise InputError(f"--impulse must be >= {-MAX_IMPULSE:g} N s and <= "
                         f"{MAX_IMPULSE:g} N s, got {j!r}")


def _stops_text(summary: dict[str, Any], x_stop: float) -> str:
    """What the largest |x| means: the end stops reached or not, or off (``--no-end-stops``)."""
    ends = f"+-{100 * x_stop:g} cm"
    if summary["end_stops"]:
        return f"end stops at {ends}: {'reached' if summary['end_stop_hit'] else 'not reached'}"
    if summary["max_abs_x_m"] > x_stop:
        return f"end stops off: the cart ran past the rail's ends at {ends}"
    return f"end stops off; the rail's ends are at {ends}"


def format_text(summary: dict[str, Any], x_stop: float) -> str:
    """The summary (:meth:`pendolo.experiments.OpenLoopResult.summary`) as the text the
    command prints."""
    lines = [
        f"Open-loop tap (thesis ch. 12), {summary['params']}: {summary['impulse_Ns']:g} N s "
        f"at the cart, duty 0, {summary['bridge']} bridge, {summary['duration_s']:g} s",
        f"  cart speed after the tap  {summary['x_dot_after_tap_m_s']:.6g} m/s",
        f"  final rod angle phi       {summary['final_phi_deg']:.2f} deg from upright "
        "(hanging: +-180)",
        f"  residual swing            {summary['residual_swing_deg']:.2f} deg "
        "(half peak-to-peak, last 10 % of the run)",
        f"  cart displacement         {100 * summary['cart_displacement_m']:.3f} cm",
        f"  largest |x|               {100 * summary['max_abs_x_m']:.3f} cm "
        f"({_stops_text(summary, x_stop)})",
    ]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from pendolo.experiments import open_loop_tap

    _check(args)
    loaded = load_info(args)
    params = loaded.params
    plan = outputs(args)
    plot = plan.file("--plot", args.plot, suffixes=PNG)
    result = open_loop_tap(params, duration=args.duration, impulse=args.impulse,
                           bridge=args.bridge, end_stops=args.end_stops, label=loaded.label)
    summary = result.summary()
    if plot is not None:
        from pendolo.viz.plots import render_png

        plan.add(plot, render_png(result))
        plan.commit()
        summary["plot"] = str(plot)
    if args.json:
        print_json(summary)
        return 0
    print(format_text(summary, params.sensors.x_stop))
    if args.plot is not None:
        print(f"  plot written to {args.plot}")
    return 0
