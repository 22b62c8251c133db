"""``pendolo simulate``: the board's controller in the loop with the simulated rig."""

from __future__ import annotations

import argparse
from dataclasses import replace

from pendolo.cli._common import (
    PNG,
    add_controller,
    add_json,
    add_scenario,
    controller_option,
    load,
    outputs,
    print_json,
    scenario_option,
    thesis_gains_note,
)
from pendolo.params import T_S_MAX, T_S_MIN, TimingParams

NAME = "simulate"
HELP = "run the controller in the loop with the rig (sampled data, quantised encoders)"
ORDER = 40

SCALINGS = ("continuous", "per-sample", "berk")
SIM_NAMES = {"T_s": "--ts", "duration": "--duration", "seed": "--seed", "noise": "--noise"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_controller(parser)
    parser.add_argument("--scaling", choices=SCALINGS, default=None,
                        help="override the cascade's reading of Ki and Kd "
                             "(docs/controllers.md)")
    add_scenario(parser)
    parser.add_argument("--duration", type=float, default=10.0, metavar="S",
                        help="simulated time after the release [s], >= T_s and at most 2e6 "
                             "samples (about 0.9 GB); the run ends at the last sample within "
                             "it (default 10)")
    parser.add_argument("--ts", type=float, default=None, metavar="S",
                        help=f"sample period [s], {T_S_MIN:g} to {T_S_MAX:g} (default: the "
                             "parameters' T_s, 0.005)")
    parser.add_argument("--noise", type=float, default=0.0, metavar="TICKS",
                        help="encoder edge jitter, standard deviation [ticks], 0 to 100 "
                             "(default 0)")
    parser.add_argument("--delay", action="store_true",
                        help="apply each duty one sample late (computation delay)")
    parser.add_argument("--ideal-sensing", action="store_true",
                        help="exact, unquantised ticks instead of whole counts")
    parser.add_argument("--seed", type=int, default=0, metavar="N",
                        help="seed of the encoder noise, 0 <= N < 2**32 (default 0)")
    add_json(parser)
    parser.add_argument("--csv", metavar="F.csv", help="write the time series as CSV")
    parser.add_argument("--plot", metavar="F.png", help="draw phi, x, setpoint and duty")


def run(args: argparse.Namespace) -> int:
    params = load(args)
    from pendolo.sim import simulate
    from pendolo.sim.limits import check_run

    check_run(T_s=params.timing.T_s if args.ts is None else args.ts, duration=args.duration,
              seed=args.seed, noise=args.noise, names=SIM_NAMES)
    scenario_option(args.scenario)
    if args.ts is not None:
        params = replace(params, timing=TimingParams(T_s=args.ts))
    chosen = controller_option(args, params, scaling=args.scaling)
    plan = outputs(args)
    csv = plan.file("--csv", args.csv, suffixes=(".csv",))
    png = plan.file("--plot", args.plot, suffixes=PNG)
    traj = simulate(params, controller=chosen.controller, scenario=args.scenario,
                    duration=args.duration, noise=args.noise, delay=args.delay,
                    ideal_sensing=args.ideal_sensing, seed=args.seed)
    label = chosen.spec + (f" ({args.scaling})" if args.scaling else "")
    traj.meta["controller"] = label
    if csv is not None:
        plan.add(csv, traj.to_csv())
    if png is not None:
        from pendolo.viz.plots import figure_png, plot_trajectory

        fig, _ = plot_trajectory(traj)
        plan.add(png, figure_png(fig))
    written = plan.commit()
    note = thesis_gains_note(chosen.spec, traj.meta["final_mode"])
    doc = {"metrics": traj.metrics().as_dict(),
           "events": [e.as_dict() for e in traj.events],
           "final_mode": traj.meta["final_mode"], "fault": traj.meta["fault"],
           "fault_reason": traj.meta["fault_reason"], "controller": label,
           "gains": None if chosen.gains is None else chosen.gains.to_dict(),
           "scenario": traj.meta["scenario"], "T_s": traj.meta["T_s"],
           "duration_s": traj.meta["duration"], "release_t": traj.disturbance_t}
    if note:
        doc["note"] = note
    if args.json:
        print_json(doc)
        return 0
    m = doc["metrics"]

    def sec(v: float | None) -> str:
        return "never" if v is None else f"{v:.3f} s"

    how = f" (scaling {chosen.gains.scaling})" if chosen.gains is not None else ""
    print(f"Scenario {doc['scenario']}, controller {chosen.spec}{how}, "
          f"T_s = {1e3 * doc['T_s']:g} ms, {doc['duration_s']:g} s")
    print(f"  phi settles into +-0.5 deg:  {sec(m['phi_settle_s'])}")
    print(f"  x settles into +-5 mm:       {sec(m['x_settle_s'])}")
    print(f"  peak |phi| {m['peak_phi_deg']:.2f} deg, peak |x| {100 * m['peak_x_m']:.2f} cm, "
          f"peak |duty| {m['peak_duty']:.3f}, RMS duty {m['rms_duty']:.3f}, "
          f"saturated {m['time_saturated_s']:.3f} s")
    if m["duty_rms_steady"] is not None:
        print(f"  from 3 s after the disturbance: RMS duty {m['duty_rms_steady']:.3f}, "
              f"{m['duty_reversals_per_s']:.1f} sign changes of the duty per second")
    print(f"  final mode {doc['final_mode']}"
          + (f": {doc['fault_reason']}" if doc["fault_reason"] else ""))
    notable = [e for e in traj.events if e.kind != "saturation"]
    for e in notable[:12]:
        print(f"  t = {e.t:8.3f} s  {e.kind:<12} {e.describe()}")
    if len(notable) > 12:
        print(f"  ... {len(notable) - 12} more events (--json lists them all)")
    if note:
        print(f"note: {note}")
    for path in written:
        print(f"wrote {path}")
    return 0
