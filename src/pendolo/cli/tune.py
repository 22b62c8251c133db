"""``pendolo tune``: find cascade gains that keep the thesis' promise on the uncertain rig."""

from __future__ import annotations

import argparse
from typing import Any

from pendolo.cli._common import add_json, load, outputs, print_json
from pendolo.errors import InputError

MAX_EVALS = 60   # pendolo.design.tuning.MAX_EVALS (not imported: the parser loads fast)

NAME = "tune"
HELP = ("autotune the double loop and its derivative filters on the nonlinear, quantised rig "
        "(+-20 %% R_a, b, V_max; late and jittered), against the duty's chatter too")
ORDER = 55


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--output", metavar="F.toml",
                        help="write the gains as a TOML gain file (for --gains FILE); "
                             "checked before the tuning starts")
    parser.add_argument("--max-evals", type=int, default=MAX_EVALS, metavar="N",
                        help="Nelder-Mead evaluations after the LQR seeds, 0 to 10000 "
                             f"(default {MAX_EVALS})")
    add_json(parser)


def run(args: argparse.Namespace) -> int:
    params = load(args)
    if not 0 <= args.max_evals <= 10_000:
        raise InputError(f"--max-evals must be between 0 and 10000, got {args.max_evals}")
    if params.motor.L_a != 0.0:      # the LQR seeds need the 4-state rig model
        raise InputError(f"--params: the tuner needs motor.L_a = 0 (its LQR seeds use the "
                         f"4-state rig model), got {params.motor.L_a!r} H")
    plan = outputs(args)
    output = plan.file("-o", args.output, suffixes=(".toml",))
    from pendolo.controllers.gains import to_toml
    from pendolo.design.tuning import DUTY_RMS_STEADY_MAX, PROMISE, tune

    result = tune(params, max_evals=args.max_evals, progress=None if not args.json else False)
    best = result.best
    if output is not None:
        title = (f"pendolo tune: cost {best.cost:.4f}, "
                 f"{'meets' if best.meets else 'does NOT meet'} the promise on every rig")
        plan.add(output, to_toml(best.gains, title=title))
        plan.commit()
    if args.json:
        doc = result.as_dict()
        doc["margins"] = _margins(params, best.gains)
        print_json(doc)
        return 0
    g = best.gains
    verdict = "keep" if best.meets else "do NOT keep"
    print(f"Tuned in {result.evaluations} evaluations (up to {len(best.cases)} runs each); the "
          f"gains {verdict} the promise (phi in {PROMISE['phi_settle_s']:g} s, x in "
          f"{PROMISE['x_settle_s']:g} s, no limit switch) on every rig, with steady duty RMS "
          f"<= {DUTY_RMS_STEADY_MAX:g}")
    print(f"  PID_Phi  kp {g.kp_phi:.4g}  ki {g.ki_phi:.4g}  kd {g.kd_phi:.4g}  "
          f"derivative filter {1e3 * g.tau_f_phi:.4g} ms")
    print(f"  PID_X    kp {g.kp_x:.4g}  ki {g.ki_x:.4g}  kd {g.kd_x:.4g}  "
          f"derivative filter {1e3 * g.tau_f_x:.4g} ms   (scaling {g.scaling})")
    width = max(len(c.case) for c in best.cases)
    print(f"  {'rig':<{width}} {'phi settles':>12} {'x settles':>10} {'RMS duty':>9} "
          f"{'steady RMS':>11} {'reversals':>10}  events")
    for c in best.cases:
        phi = "never" if c.phi_settle_s is None else f"{c.phi_settle_s:.3f} s"
        x = "never" if c.x_settle_s is None else f"{c.x_settle_s:.3f} s"
        print(f"  {c.case:<{width}} {phi:>12} {x:>10} {c.rms_duty:>9.3f} "
              f"{c.duty_rms_steady:>11.3f} {c.duty_reversals_per_s:>8.1f}/s  "
              f"{', '.join(c.events)}")
    print("  margins, discrete loops at T_s (pendolo loops --discrete for the Nyquist plots):")
    for loop, m in _margins(params, best.gains).items():
        gm, pm = m["gain_margin_db"], m["phase_margin_deg"]
        if m["stable"] is None:                    # the loop functions lack the filter
            print(f"    {loop:<5} {m['verdict']}")
            continue
        gm_text = "none" if gm is None else f"{gm:.1f} dB"
        pm_text = "none" if pm is None else f"{pm:.1f} deg"
        print(f"    {loop:<5} gain margin {gm_text:>9}, phase margin {pm_text:>9};  {m['verdict']}")
    if args.output:
        print(f"wrote {args.output}")
    return 0


def _margins(params: Any, gains: Any) -> dict[str, dict[str, Any]]:
    from pendolo.design.tuning import margins

    return margins(params, gains)
