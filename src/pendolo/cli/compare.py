"""``pendolo compare``: every controller on the same random rigs, under noise and delay."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

from pendolo.cli._common import PNG, add_json, load, outputs, print_json, scenario_option
from pendolo.errors import InputError

if TYPE_CHECKING:
    from pendolo.params import RigParams

NAME = "compare"
HELP = ("every controller, built for --params, on the same N random rigs (R_a, b, V_max, M, "
        "m, L, K within +-PCT %%): success rate, settling, rail, duty, energy; on a Dask "
        "cluster with --scheduler")
ORDER = 70

MAX_RIGS = 100_000


def add_scheduler(parser: argparse.ArgumentParser) -> None:
    """``--scheduler ADDRESS``: run the sweep's batches on a Dask cluster."""
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="a Dask distributed scheduler (tcp://HOST:PORT): each batch of "
                             "rigs is one task; the result is the local run's "
                             "(docs/robustness.md; the extra pendolo[dask])")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--controllers", metavar="CTRL,CTRL,...",
                        help="controller specs, comma-separated (default: cascade:theory, "
                             "cascade:tuned, lqg; swingup for --scenario hanging)")
    parser.add_argument("--rigs", type=int, default=100, metavar="N",
                        help=f"random rigs, 1 to {MAX_RIGS} (default 100)")
    parser.add_argument("--spread", type=float, default=20.0, metavar="PCT",
                        help="each parameter within +-PCT %% of the nominal, 0 to 50 "
                             "(default 20)")
    parser.add_argument("--scenario", default="tap", metavar="SCENARIO",
                        help="as for pendolo simulate (default tap)")
    parser.add_argument("--duration", type=float, default=10.0, metavar="S",
                        help="simulated time after the release [s], 2 to 600 (default 10); "
                             "a run succeeds when its last second is balanced")
    parser.add_argument("--noise", type=float, default=0.0, metavar="TICKS",
                        help="encoder edge jitter [ticks], 0 to 100 (default 0)")
    parser.add_argument("--delay", action="store_true", help="each duty one sample late")
    parser.add_argument("--seed", type=int, default=0, metavar="S",
                        help="seed of the rigs and of the noise, 0 <= S < 2**32 (default 0)")
    add_scheduler(parser)
    add_json(parser)
    parser.add_argument("--plot", metavar="F.png", help="box plots per quantity")


MIN_DURATION_S = 2.0
"""Shortest sweep run [s]: success is judged over the last second, which must come after
a second of recovery from the release."""


def check_sweep(args: argparse.Namespace) -> None:
    """The options compare and roa share, before any work."""
    from pendolo.cli._common import check_number
    from pendolo.robustness.sweep import check_scheduler

    check_number("--duration", args.duration, lo=MIN_DURATION_S, hi=600.0, unit="s")
    if getattr(args, "scheduler", None) is not None:
        check_scheduler(args.scheduler)


def check_specs(option: str, specs: Sequence[str], params: RigParams) -> None:
    """Every controller spec builds for the rig, before any sweep; an error names
    ``option`` (compare's and roa's)."""
    from pendolo.controllers.build import build

    for spec in specs:
        try:
            build(spec, params)
        except InputError as exc:
            raise InputError(f"{option}: {exc}") from None


def run(args: argparse.Namespace) -> int:
    params = load(args)
    from pendolo.cli._common import check_number
    from pendolo.robustness.compare import compare, default_controllers
    from pendolo.sim.limits import check_run

    if not 1 <= args.rigs <= MAX_RIGS:
        raise InputError(f"--rigs must be between 1 and {MAX_RIGS}, got {args.rigs}")
    check_number("--spread", args.spread, lo=0.0, hi=50.0, unit="%")
    check_sweep(args)
    check_run(T_s=params.timing.T_s, duration=args.duration, seed=args.seed, noise=args.noise,
              names={"duration": "--duration", "seed": "--seed", "noise": "--noise"})
    scenario_option(args.scenario)
    specs = (default_controllers(args.scenario) if args.controllers is None
             else [s.strip() for s in args.controllers.split(",")])
    if any(not s for s in specs):
        raise InputError(f"--controllers must be specs separated by commas, got "
                         f"{args.controllers!r}")
    plan = outputs(args)
    png = plan.file("--plot", args.plot, suffixes=PNG)
    check_specs("--controllers" if args.controllers is not None else
                f"the default controllers ({', '.join(specs)}; choose with --controllers)",
                specs, params)
    result = compare(params, specs, rigs=args.rigs, spread_pct=args.spread,
                     scenario=args.scenario, duration=args.duration, noise=args.noise,
                     delay=args.delay, seed=args.seed, scheduler=args.scheduler,
                     progress=not args.json and sys.stderr.isatty())
    doc = result.doc
    if png is not None:
        from pendolo.viz.canvas import figure_png
        from pendolo.viz.robustness import BOXES, plot_comparison

        values = {spec: {key: [getattr(o, key) for o in outs] for key, _ in BOXES}
                  for spec, outs in result.outcomes.items()}
        success = {c["controller"]: c["success_rate"] for c in doc["controllers"]}
        fig, _ = plot_comparison(values, success, title=(
            f"{doc['rigs']} rig{'s' if doc['rigs'] != 1 else ''} within "
            f"+-{doc['spread_pct']:g} %, scenario "
            f"{doc['scenario']}" + (f", noise {doc['noise']:g} ticks" if doc["noise"] else "")
            + (", one sample late" if doc["delay"] else "")))
        plan.add(png, figure_png(fig))
    plan.commit()
    if args.json:
        print_json(doc)
        return 0
    print(f"{doc['rigs']} random rig{'s' if doc['rigs'] != 1 else ''} (R_a, b, V_max, M, m, L, "
          f"K within +-{doc['spread_pct']:g}"
          f" %, seed {doc['seed']}), scenario {doc['scenario']}, {doc['duration_s']:g} s"
          + (f", noise {doc['noise']:g} ticks" if doc["noise"] else "")
          + (", each duty one sample late" if doc["delay"] else ""))
    width = max(len(c["controller"]) for c in doc["controllers"])
    print(f"  {'controller':<{width}}  success  faults   phi settles p50/p90 [s]   x settles "
          f"p50/p90 [s]   peak|x| p90 [m]   steady RMS p50   energy p50 [J]")

    def two(d: dict[str, float | None]) -> str:
        return "/".join("-" if d[k] is None else f"{d[k]:.2f}" for k in ("p50", "p90"))

    def one(v: float | None, digits: int) -> str:
        return "-" if v is None else f"{v:.{digits}f}"

    for c in doc["controllers"]:
        print(f"  {c['controller']:<{width}}  {100 * c['success_rate']:6.1f} %  {c['faults']:6d}"
              f"   {two(c['phi_settle_s']):>23}   {two(c['x_settle_s']):>21}   "
              f"{one(c['peak_x_m']['p90'], 3):>15}   {one(c['duty_rms_steady']['p50'], 3):>14}"
              f"   {one(c['energy_J']['p50'], 2):>14}")
    if args.plot:
        print(f"wrote {args.plot}")
    return 0
