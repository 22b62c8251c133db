"""``pendolo roa``: the region of attraction of a controller over (phi0, phi_dot0)."""

from __future__ import annotations

import argparse
import sys

from pendolo.cli._common import (
    PNG,
    add_json,
    check_number,
    load,
    outputs,
    print_json,
)
from pendolo.cli.compare import add_scheduler, check_specs, check_sweep

NAME = "roa"
HELP = ("the initial states (phi0, phi_dot0), cart at rest in the centre, that a controller "
        "recovers; the largest tilt at rest")
ORDER = 71


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--controller", default="lqg", metavar="CTRL",
                        help="a controller spec as for pendolo simulate (default lqg)")
    parser.add_argument("--grid", default="21x21", metavar="NxM",
                        help="N tilts by M rates, both odd, 3 to 201 (default 21x21)")
    parser.add_argument("--phi-max", type=float, default=30.0, metavar="DEG",
                        help="tilts from -DEG to +DEG, 1 to 90 (default 30)")
    parser.add_argument("--rate-max", type=float, default=3.0, metavar="RAD_S",
                        help="rates from -RAD_S to +RAD_S, 0.1 to 20 (default 3)")
    parser.add_argument("--duration", type=float, default=10.0, metavar="S",
                        help="simulated time after the release [s], 2 to 600 (default 10); "
                             "a state is recovered when the run's last second is balanced")
    add_scheduler(parser)
    add_json(parser)
    parser.add_argument("--plot", metavar="F.png", help="the region, with its boundary")


def run(args: argparse.Namespace) -> int:
    params = load(args)
    from pendolo.robustness.roa import parse_grid, roa, tilt_words

    grid = parse_grid(args.grid)
    check_number("--phi-max", args.phi_max, lo=1.0, hi=90.0, unit="deg")
    check_number("--rate-max", args.rate_max, lo=0.1, hi=20.0, unit="rad/s")
    check_sweep(args)
    check_specs("--controller", [args.controller], params)
    plan = outputs(args)
    png = plan.file("--plot", args.plot, suffixes=PNG)
    region = roa(params, args.controller, grid=grid, phi_max_deg=args.phi_max,
                 rate_max=args.rate_max, duration=args.duration, scheduler=args.scheduler,
                 progress=not args.json and sys.stderr.isatty())
    doc = region.as_dict()
    if png is not None:
        from pendolo.viz.canvas import figure_png
        from pendolo.viz.robustness import plot_region

        fig, _ = plot_region(region.phi0_deg, region.phi_dot0, region.recovered,
                             title=f"Region of attraction, {args.controller}\n(cart at rest "
                                   f"in the centre, {args.duration:g} s)")
        plan.add(png, figure_png(fig))
    plan.commit()
    if args.json:
        print_json(doc)
        return 0
    print(f"Region of attraction of {args.controller}: {grid[0]} tilts within "
          f"+-{args.phi_max:g} deg by {grid[1]} rates within +-{args.rate_max:g} rad/s, the "
          f"cart at rest in the centre, {args.duration:g} s each")
    print(f"  recovered: {100 * doc['recovered_fraction']:.1f} % of the grid")
    print(f"  the largest tilt at rest recovered, with every smaller one either side: "
          f"{tilt_words(doc['largest_tilt_deg'])}")
    if args.plot:
        print(f"wrote {args.plot}")
    return 0
