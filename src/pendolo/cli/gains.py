"""``pendolo gains``: the gain presets, and which reading of them the thesis meant."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from pendolo.cli._common import add_json, load, print_json

NAME = "gains"
HELP = ("the gain presets (theory, practical: the thesis'; tuned: pendolo tune's, for "
        "--gains tuned); --investigate: which PID reading and sample period make the "
        "thesis' gains behave as claimed")
ORDER = 55


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--investigate", action="store_true",
                        help="read the theory and practical gains under every PID scaling at "
                             "T_s = 1, 2, 5, 10 ms: linear stability and the simulated tap "
                             "(about 10-20 s)")
    add_json(parser)


def _presets() -> dict[str, Any]:
    from pendolo.controllers.gains import GAIN_PRESETS

    return {name: g.to_dict() for name, g in GAIN_PRESETS.items()}


def _presets_text(presets: dict[str, Any]) -> str:
    keys = ["kp_phi", "ki_phi", "kd_phi", "kp_x", "ki_x", "kd_x", "scaling",
            "phi_setpoint_limit_ticks", "duty_limit"]
    width = max(len(n) for n in [*presets, "preset"])
    out = ["Gain presets (PID_Phi: rod ticks -> duty; PID_X: cart ticks -> rod setpoint ticks)",
           f"  {'preset':<{width}}" + "".join(f"{k:>12}" for k in keys[:6])]
    for name, g in presets.items():
        out.append(f"  {name:<{width}}" + "".join(f"{g[k]:>12.6g}" for k in keys[:6]))
    out.append("")
    for name, g in presets.items():
        out.append(f"  {name}: scaling {g['scaling']}, PID_X output clamp "
                   f"+-{g['phi_setpoint_limit_ticks']:g} ticks, duty clamp +-{g['duty_limit']:g}")
    out.append("(--gains PRESET in simulate, animate and loops; `pendolo gains --investigate` "
               "reads theory and practical under every scaling)")
    return "\n".join(out)


def investigation_text(inv: Any) -> str:
    """The investigation as printed: tables and findings."""
    lines = inv.markdown().splitlines()
    return "\n".join(line for line in lines if not line.startswith("<!--")).strip()


def run(args: argparse.Namespace) -> int:
    params = load(args)
    if not args.investigate:
        presets = _presets()
        if args.json:
            print_json({"presets": presets})
        else:
            print(_presets_text(presets))
        return 0
    from pendolo.design.investigate import investigate

    inv = investigate(params, progress=None if not args.json else False)
    if args.json:
        print_json(inv.as_dict())
    else:
        print(investigation_text(inv))
    sys.stdout.flush()
    return 0
