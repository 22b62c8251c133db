"""``pendolo params``: print a complete parameter set, as a table or as a TOML file."""

from __future__ import annotations

import argparse

from pendolo.cli._common import add_json, load, params_lines, print_json
from pendolo.params import PRESETS, to_toml

NAME = "params"
HELP = "print a complete parameter set (a preset, or --params FILE over its preset)"
ORDER = 10


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", choices=sorted(PRESETS), default=None,
                        help="preset to print (default: thesis)")
    out = parser.add_mutually_exclusive_group()
    out.add_argument("--toml", action="store_true",
                     help="print a TOML file that --params accepts")
    add_json(out)


def run(args: argparse.Namespace) -> int:
    params = load(args, preset_name=args.preset)
    name = args.params or f"preset {args.preset or 'thesis'}"
    if args.toml:
        print(to_toml(params, title=f"pendolo parameters ({name})"), end="")
        return 0
    if args.json:
        print_json(params.to_dict())
        return 0
    print(f"Parameters ({name})")
    print("\n".join(params_lines(params)))
    cp, s = params.cartpole, params.sensors
    print("Derived")
    print(f"  J = I + m L^2      {cp.J:.6g} kg m^2")
    print(f"  q = (M+m)J - m²L²  {cp.q:.6g} kg^2 m^2")
    print(f"  ticks per metre    {s.ticks_per_m:.6g} ticks/m")
    print(f"  ticks per radian   {s.ticks_per_rad:.6g} ticks/rad")
    return 0
