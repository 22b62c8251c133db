"""``pendolo params``: print a complete parameter set, as a table or as a TOML file."""

from __future__ import annotations

import argparse

from pendolo.cli._common import add_json, load_info, params_lines, print_json
from pendolo.params import (
    MIN_ELECTRICAL_TIME_CONSTANT,
    PRESETS,
    T_S_MAX,
    T_S_MIN,
    fields_of,
    to_toml,
)

NAME = "params"
HELP = "print a complete parameter set (a preset, or --params FILE over its preset)"
DESCRIPTION = (f"{HELP}. A file's keys override the preset: --preset P, else the file's "
               "own `preset = ...`, else thesis; a file whose preset differs from --preset "
               "is an error. --rules lists every key's allowed range (also in every error "
               f"message); the sample period T_s is {T_S_MIN:g} to {T_S_MAX:g} s.")
ORDER = 10


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = DESCRIPTION
    parser.add_argument("--preset", choices=sorted(PRESETS), default=None,
                        help="preset to print, or under --params FILE (default: the file's "
                             "preset, else thesis)")
    out = parser.add_mutually_exclusive_group()
    out.add_argument("--rules", action="store_true",
                     help="print every key with its unit and allowed range")
    out.add_argument("--toml", action="store_true",
                     help="print a TOML file that --params accepts")
    add_json(out)


def run(args: argparse.Namespace) -> int:
    loaded = load_info(args, preset_name=args.preset)
    params, base, source = loaded.params, loaded.preset, loaded.source
    name = f"{source} over preset {base}" if source else f"preset {base}"
    if args.rules:
        print("Allowed values (a --params file may set any of these keys)")
        for f in fields_of(params):
            print(f"  {f.section + '.' + f.name:<22} {f.rule}")
        print("  and across keys: sensors.switch_inset < sensors.rail_length / 2; motor.L_a = 0 "
              f"or motor.L_a / motor.R_a >= {MIN_ELECTRICAL_TIME_CONSTANT:g} s; "
              f"cartpole.M + motor.J_m (tau_m / r)^2 <= {_hi('M')}; cartpole.b + motor.beta "
              f"(tau_m / r)^2 <= {_hi('b')} (the rotor seen at the cart)")
        return 0
    if args.toml:
        print(to_toml(params, title=f"pendolo parameters ({name})", base=base, source=source),
              end="")
        return 0
    if args.json:
        print_json(params.to_dict())
        return 0
    print(f"Parameters ({name})")
    print("\n".join(params_lines(params, base=base, source=source)))
    cp, s = params.cartpole, params.sensors
    print("Derived")
    print(f"  J = I + m L^2      {cp.J:.6g} kg m^2")
    print(f"  q = (M+m)J - m²L²  {cp.q:.6g} kg^2 m^2")
    print(f"  ticks per metre    {s.ticks_per_m:.6g} ticks/m")
    print(f"  ticks per radian   {s.ticks_per_rad:.6g} ticks/rad")
    return 0


def _hi(name: str) -> str:
    """The upper bound of a cart-pendulum parameter, with its unit."""
    from pendolo.params import CartPoleParams, field_meta

    meta = field_meta(CartPoleParams, name)
    return f"{meta['hi']:g} {meta['unit']}"
