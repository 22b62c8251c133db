"""``pendolo loops``: the cascade's loop functions, Nyquist verdicts and margins (ch. 14-15)."""

from __future__ import annotations

import argparse
from typing import Any

from pendolo.cli._common import (
    PNG,
    add_controller,
    add_json,
    check_number,
    load,
    load_gains_option,
    outputs,
    print_json,
)
from pendolo.errors import InputError
from pendolo.params import T_S_MAX, T_S_MIN

NAME = "loops"
HELP = "loop functions of the double PID loop: Nyquist counts, verdicts, margins, poles"
ORDER = 50

SCALINGS = ("continuous", "per-sample", "berk")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_controller(parser)
    parser.add_argument("--scaling", choices=SCALINGS, default=None,
                        help="override the gain set's reading of Ki and Kd (docs/tuning.md)")
    parser.add_argument("--discrete", action="store_true",
                        help="loops in z: the ZOH plant and the firmware's difference "
                             "equations at T_s")
    parser.add_argument("--ts", type=float, default=None, metavar="S",
                        help=f"sample period [s], {T_S_MIN:g} to {T_S_MAX:g} (default: the "
                             "parameters' T_s, 0.005); also what per-sample and berk gains "
                             "are read with")
    add_json(parser)
    parser.add_argument("--plot", metavar="F.png",
                        help="draw the Nyquist curves: P alone, the inner loop, the outer")


def _gains(args: argparse.Namespace) -> Any:
    """The cascade's gains of ``--controller cascade[:...]`` or ``--gains``."""
    from dataclasses import replace

    from pendolo.controllers.build import cascade_gains

    if args.controller is not None and args.gains is not None:
        raise InputError(f"--gains and --controller: give one (--gains {args.gains} is "
                         f"--controller cascade:{args.gains}), got both")
    if args.controller is None:
        gains = load_gains_option("theory" if args.gains is None else args.gains)
    else:
        try:
            gains = cascade_gains(args.controller)
        except InputError as exc:
            raise InputError(f"--controller: {exc}; the loops are the cascade's (an LQG "
                             f"design's margins: pendolo lqr)") from None
    return replace(gains, scaling=args.scaling) if args.scaling else gains


def _num(v: float) -> str:
    return f"{v:.4g}"


def _tidy(z: complex, scale: float) -> complex:
    """Round-off below 1e-9 of ``scale`` set to 0, for printing."""
    re = 0.0 if abs(z.real) < 1e-9 * scale else z.real
    im = 0.0 if abs(z.imag) < 1e-9 * scale else z.imag
    return complex(re, im)


def _factors(roots: Any, var: str) -> str:
    """The roots as real factors: ``s^2 (s - 5.496)(s^2 + ...)``."""
    scale = max([1.0, *(abs(complex(r)) for r in roots)])
    parts: list[str] = []
    for r in sorted((_tidy(complex(r), scale) for r in roots),
                    key=lambda z: (-z.real, -z.imag)):
        if r.imag < 0:
            continue
        if r.imag > 0:
            b, c = -2.0 * r.real, abs(r) ** 2
            parts.append(f"({var}^2 {'+' if b >= 0 else '-'} {_num(abs(b))} {var} + {_num(c)})")
        elif r.real == 0:
            parts.append(var)
        else:
            parts.append(f"({var} {'-' if r.real > 0 else '+'} {_num(abs(r.real))})")
    merged: list[str] = []
    counts: list[int] = []
    for p in parts:
        if merged and merged[-1] == p:
            counts[-1] += 1
        else:
            merged.append(p)
            counts.append(1)
    text = [p if n == 1 else f"{p}^{n}" for p, n in zip(merged, counts, strict=True)]
    return " ".join(t for t in text if t == var or t.startswith(f"{var}^")) + "".join(
        t for t in text if not (t == var or t.startswith(f"{var}^"))) or "1"


def _tf_text(fn: Any, var: str) -> str:
    return f"{fn.gain:.5g} {_factors(fn.zeros, var)} / [{_factors(fn.poles, var)}]"


def _poles_text(poles: Any) -> str:
    scale = max([1.0, *(abs(complex(p)) for p in poles)])
    out = []
    for p in (_tidy(complex(p), scale) for p in poles):
        if p.imag < 0:
            continue
        out.append(f"{p.real:.4g} +- {p.imag:.4g}j" if p.imag > 0 else f"{p.real:.4g}")
    return ", ".join(out)


def _margin_text(rep: Any) -> str:
    gm, pm = rep.gain_margin_db, rep.phase_margin_deg
    gm_t = "none" if gm is None else f"{gm:.2f} dB at {rep.phase_crossover:.4g} rad/s"
    pm_t = "none" if pm is None else f"{pm:.2f} deg at {rep.gain_crossover:.4g} rad/s"
    return f"gain margin {gm_t}; phase margin {pm_t}"


def format_text(loops: Any, reports: dict[str, Any]) -> str:
    """The loops and their verdicts as the text the command prints."""
    var = "z" if loops.discrete else "s"
    g, a, b = loops.gains, loops.inner_law, loops.outer_law
    where = (f"discrete, T_s = {1e3 * loops.T_s:g} ms" if loops.discrete
             else f"continuous (gains read at T_s = {1e3 * loops.T_s:g} ms)")
    out = [f"Loops of the double PID loop, scaling {g.scaling}, {where}",
           f"  PID_Phi (continuous-equivalent): Kp {_num(a.kp)}, Ki {_num(a.ki)} 1/s, "
           f"Kd {_num(a.kd)} s",
           f"  PID_X   (continuous-equivalent): Kp {_num(b.kp)}, Ki {_num(b.ki)} 1/s, "
           f"Kd {_num(b.kd)} s",
           f"  L_Phi = {_tf_text(loops.plant_phi, var)}   (duty -> rod ticks)",
           f"  L_X   = {_tf_text(loops.x_from_phi_setpoint, var)}   (rod setpoint -> cart"
           " ticks, inner loop closed)", ""]
    for rep in reports.values():
        mark = "" if rep.criterion_agrees else "  (CHECK: criterion and poles disagree)"
        out += [f"{rep.label}", f"  {rep.verdict}{mark}",
                f"  closed-loop poles: {_poles_text(rep.closed_loop_poles)}",
                f"  {_margin_text(rep)}"]
    state = "stable" if loops.cascade_stable else "unstable"
    out += ["", f"Whole cascade ({state}): closed-loop poles {_poles_text(loops.cascade_poles)}",
            f"Inner loop closed, PID_X open: all modes {_poles_text(loops.inner_all_poles)}"]
    return "\n".join(out)


def run(args: argparse.Namespace) -> int:
    params = load(args)
    check_number("--ts", args.ts, lo=T_S_MIN, hi=T_S_MAX, unit="s")
    gains = _gains(args)
    plan = outputs(args)
    plot = plan.file("--plot", args.plot, suffixes=PNG)
    from pendolo.design.loops import cascade_loops
    from pendolo.design.nyquist import loop_reports, loops_document

    loops = cascade_loops(params, gains, discrete=args.discrete, T_s=args.ts)
    reports = loop_reports(loops)
    if plot is not None:
        from pendolo.viz.nyquist import plot_loops
        from pendolo.viz.plots import figure_png

        kind = "discrete" if loops.discrete else "continuous"
        name = args.controller or f"cascade:{args.gains or 'theory'}"  # for the title
        fig, _ = plot_loops(reports, suptitle=f"Nyquist, {name}, scaling "
                                              f"{gains.scaling}, {kind}")
        plan.add(plot, figure_png(fig))
        plan.commit()
    if args.json:
        print_json(loops_document(loops, reports))
        return 0
    print(format_text(loops, reports))
    if args.plot:
        print(f"wrote {args.plot}")
    return 0
