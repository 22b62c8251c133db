"""``pendolo lqr``: the LQR of the rig, and the LQG design file the board runs (ch. 19, 21)."""

from __future__ import annotations

import argparse
import math
from typing import Any

from pendolo.cli._common import add_json, load, outputs, print_json
from pendolo.errors import InputError

NAME = "lqr"
HELP = "LQR state feedback (force, voltage or duty input) and the LQG design file"
ORDER = 56

INPUTS = ("force", "voltage", "duty")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--input", choices=INPUTS, default="duty",
                        help="what the gain acts on: force on the cart [N], armature "
                             "voltage [V] or PWM duty (default)")
    weights = parser.add_mutually_exclusive_group()
    weights.add_argument("--q", metavar="q1,q2,q3,q4",
                         help="diagonal of Q for x, x_dot, phi, phi_dot (SI units)")
    weights.add_argument("--bryson", metavar="x,v,phi,phidot,u",
                         help="Bryson's rule: largest acceptable x [m], x_dot [m/s], phi "
                              "[rad], phi_dot [rad/s] and input; inf leaves a state free "
                              "(default: the built-in lqg's 0.02,1,0.1,5,1 duty)")
    parser.add_argument("--r", type=float, default=None, metavar="R",
                        help="R, the weight on the input (with --q; default 1)")
    parser.add_argument("--integral", type=float, default=0.0, metavar="W",
                        help="weight on the integral of x [1/(m s)^2]: integral action "
                             "on the cart's position (default 0: none)")
    parser.add_argument("--discrete", action="store_true",
                        help="design on the ZOH model at T_s (dlqr) instead of in s")
    parser.add_argument("--ts", type=float, default=None, metavar="S",
                        help="sample period [s] of the discrete design and the estimator "
                             "(default: the parameters' T_s, 0.005)")
    parser.add_argument("--estimator", action="store_true",
                        help="add the steady-state Kalman filter and the LQG's margins "
                             "(implied by -o)")
    parser.add_argument("--sigma-u", type=float, default=None, metavar="S",
                        help="process noise on the duty of the Kalman filter (std, default "
                             "0.01)")
    parser.add_argument("--sigma-zero", type=float, default=None, metavar="S",
                        help="random walk of the rod's calibration zero error in the filter "
                             "[rad per sample] (default 5e-6; 0: no such state)")
    add_json(parser)
    parser.add_argument("-o", "--output", metavar="design.toml",
                        help="write the LQG design file (for --controller lqg:FILE)")


def _numbers(option: str, text: str, count: int) -> list[float]:
    parts = text.split(",")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != count or any(math.isnan(v) for v in values):
        raise InputError(f"{option} must be {count} comma-separated numbers, got {text!r}")
    return values


def _check(args: argparse.Namespace) -> None:
    if args.ts is not None and not (math.isfinite(args.ts) and 0.0 < args.ts <= 1.0):
        raise InputError(f"--ts must be > 0 s and <= 1 s, got {args.ts!r}")
    if args.ts is not None and not (args.discrete or args.estimator or args.output):
        raise InputError("--ts is the sample period of --discrete, --estimator or -o; "
                         "give one of them")
    if args.r is not None and args.q is None:
        raise InputError("--r weights the input together with --q; with --bryson the "
                         "input's limit sets R")
    if args.r is not None and not (math.isfinite(args.r) and args.r > 0):
        raise InputError(f"--r must be a finite number > 0, got {args.r!r}")
    if not (math.isfinite(args.integral) and args.integral >= 0):
        raise InputError(f"--integral must be a finite weight >= 0, got {args.integral!r}")
    if args.sigma_u is not None and not (math.isfinite(args.sigma_u) and args.sigma_u > 0):
        raise InputError(f"--sigma-u must be a finite number > 0, got {args.sigma_u!r}")
    if args.sigma_zero is not None and not (math.isfinite(args.sigma_zero)
                                            and args.sigma_zero >= 0):
        raise InputError(f"--sigma-zero must be a finite number >= 0, got {args.sigma_zero!r}")
    for option, value in (("--sigma-u", args.sigma_u), ("--sigma-zero", args.sigma_zero)):
        if value is not None and not (args.estimator or args.output):
            raise InputError(f"{option} sets the Kalman filter: give --estimator or -o")


def run(args: argparse.Namespace) -> int:
    _check(args)
    q = _numbers("--q", args.q, 4) if args.q else None
    if q is not None and any(v < 0 or math.isinf(v) for v in q):
        raise InputError(f"--q must be finite numbers >= 0, got {args.q!r}")
    limits = _numbers("--bryson", args.bryson, 5) if args.bryson else None
    params = load(args)
    plan = outputs(args)
    output = plan.file("-o", args.output, suffixes=(".toml",))
    from pendolo.controllers.lqg_file import BUILTIN_SIGMA_U, BUILTIN_SIGMA_ZERO
    from pendolo.design.kalman import design_kalman, design_lqg
    from pendolo.design.lqr import design_lqr

    design = design_lqr(params, input=args.input, q=q, r=args.r, bryson=limits,
                        discrete=args.discrete, T_s=args.ts if args.discrete else None,
                        integral=args.integral)
    T = args.ts if args.ts is not None else params.timing.T_s
    lqg = None
    if args.estimator or args.output:
        kalman = design_kalman(
            params, T_s=T, sigma_u=BUILTIN_SIGMA_U if args.sigma_u is None else args.sigma_u,
            sigma_zero=BUILTIN_SIGMA_ZERO if args.sigma_zero is None else args.sigma_zero)
        lqg = design_lqg(params, design, kalman)
    if output is not None and lqg is not None:
        how = "discrete" if design.discrete else "continuous"
        title = (f"pendolo lqr: {how} LQR on the {design.input} input, steady-state Kalman "
                 f"filter (sigma_u {lqg.kalman.sigma_u:g}, sigma_zero "
                 f"{lqg.kalman.sigma_zero:g}) at T_s = {T:g} s")
        plan.add(output, lqg.matrices.to_toml(title=title))
        plan.commit()
    doc = design.as_dict()
    doc["T_s"] = T if (design.discrete or lqg is not None) else None
    if lqg is not None:
        doc.update(lqg.as_dict())
    if args.output:
        doc["output"] = args.output
    if args.json:
        print_json(doc)
        return 0
    _print(doc)
    return 0


def _fmt(v: float | None, unit: str = "", digits: str = ".4g") -> str:
    return "none" if v is None else f"{v:{digits}}{unit}"


def _poles(poles: list[list[float]]) -> str:
    return ", ".join(f"{re:.4g}{im:+.4g}j" if im else f"{re:.4g}" for re, im in poles)


def _margin_line(m: dict[str, Any]) -> str:
    """The margins in words: a gain that may go to 0 or grow without bound is said so,
    a loop gain that never crosses 1 has no phase or delay margin."""
    low, high = m["gain_margin_low"], m["gain_margin_high"]
    gain = (f"gain x{'0' if low is None else _fmt(low)}..x"
            f"{'unbounded' if high is None else _fmt(high)} "
            f"({'-inf dB' if low is None else _fmt(m['gain_margin_low_db'], ' dB', '.1f')} / "
            f"{'+inf dB' if high is None else _fmt(m['gain_margin_high_db'], ' dB', '.1f')})")
    if m["phase_margin_deg"] is None:
        phase = "no gain crossover (no phase or delay margin)"
    else:
        phase = (f"phase {_fmt(m['phase_margin_deg'], ' deg', '.1f')} at "
                 f"{_fmt(m['crossover_rad_s'], ' rad/s', '.3g')}, delay "
                 f"{_fmt(m['delay_margin_s'] and m['delay_margin_s'] * 1e3, ' ms', '.3g')}")
    return f"{gain}, {phase}{'' if m['stable'] else '  (UNSTABLE)'}"


def _print(doc: dict[str, Any]) -> None:
    where = f"discrete at T_s = {doc['T_s']:g} s" if doc["discrete"] else "continuous"
    print(f"LQR, {doc['input']} input [{doc['unit']}], {where}; u = -K x, x = (x, x_dot, phi, "
          f"phi_dot) [m, m/s, rad, rad/s]")
    print(f"  Q diag  {', '.join(f'{v:.4g}' for v in doc['Q'])}   R {doc['R']:.4g}")
    print(f"  K       {', '.join(f'{v:.6g}' for v in doc['K'])}"
          + ("" if doc["K_i"] is None else f"   K_i {doc['K_i']:.6g} (integral of x)"))
    if doc["input"] != "duty":
        print(f"  K_duty  {', '.join(f'{v:.6g}' for v in doc['K_duty'])}"
              + ("" if doc["K_i_duty"] is None else f"   K_i {doc['K_i_duty']:.6g}")
              + "   (the same law as a duty)")
    print(f"  closed-loop poles  {_poles(doc['closed_loop_poles'])}")
    print(f"  margins at the plant input: {_margin_line(doc['margins'])}")
    if "L" in doc:
        est = doc["estimator"]
        print(f"Kalman filter at T_s = {doc['T_s']:g} s, current-estimate gain L (x, phi "
              f"innovations), sigma_u {est['sigma_u']:g}, sigma_zero {est['sigma_zero']:g}:")
        names = ("x", "x_dot", "phi", "phi_dot", "phi_zero")
        for name, row in zip(names, doc["L"], strict=False):
            print(f"  {name:<8} {row[0]:>12.6g} {row[1]:>12.6g}")
        print(f"  estimator poles  {_poles(est['poles'])}")
        print(f"  with the estimator, margins at the plant input: "
              f"{_margin_line(doc['margins_with_estimator'])}")
    if "output" in doc:
        print(f"wrote {doc['output']}")
