"""State feedback beside the cascades: the LQG the thesis names as the next step (ch. 19, 21)."""

from __future__ import annotations

import html

import numpy as np

from pendolo.errors import SimulationError
from pendolo.report import results
from pendolo.report.context import Context, Part, Section
from pendolo.report.html import Column, Plot, Table, paragraph

__all__ = ["CONTROLLERS", "state_feedback_section"]

CONTROLLERS = ("cascade:theory", "cascade:practical", "cascade:tuned", "lqg")
"""The controllers compared, as spec strings (docs/controllers.md)."""


def _design_table(ctx: Context) -> Table:
    from pendolo.controllers.lqg_file import builtin_matrices

    mats = builtin_matrices(ctx.params)
    poles = mats.closed_loop_poles()
    rows = [[name, value] for name, value in zip(
        ("K_x [duty/m]", "K_x_dot [duty s/m]", "K_phi [duty/rad]", "K_phi_dot [duty s/rad]"),
        mats.K[:4], strict=True)]
    slowest = float(np.max(np.abs(poles)))
    rows.append(["slowest closed-loop pole |z|", slowest])
    rows.append(["its time constant [s]", -mats.T_s / float(np.log(slowest))])
    return Table("lqg-design", ["quantity", "value"], rows,
                 f"The built-in LQG for these parameters (T_s = {1e3 * mats.T_s:g} ms): the "
                 "state feedback u = -K x_hat and the slowest pole of the sampled loop on the "
                 "linear model (separation principle)")


def state_feedback_section(ctx: Context) -> Section:
    """The LQG beside the three cascades after the tap: settling, peak x, the motor's duty."""
    from pendolo.viz.plots import plot_trajectory

    dur = ctx.options.closedloop_s
    cols: list[Column | str] = [
        Column("controller", "text"), "phi settles [s]", "x settles [s]", "peak |x| [m]",
        "RMS duty", "RMS duty from 3 s", "sign changes/s from 3 s",
        Column("final mode", "text")]
    rows, notes, data, plots = [], [], {}, []
    commands = [ctx.command("simulate", "--controller", spec, "--scenario", "tap",
                            "--duration", f"{dur:g}", "--json") for spec in CONTROLLERS]
    commands.append(ctx.command("lqr", "--discrete", "--json"))
    for spec in CONTROLLERS:
        try:
            traj = results.controller_run(ctx, spec)
        except SimulationError as exc:
            notes.append(f"{spec}: the simulation failed: {exc}")
            continue
        doc = data[spec] = results.closed_loop_doc(traj)
        m = doc["metrics"]
        rows.append([spec, m["phi_settle_s"], m["x_settle_s"], m["peak_x_m"], m["rms_duty"],
                     m["duty_rms_steady"], m["duty_reversals_per_s"], doc["final_mode"]])
        if spec == "lqg":
            fig, _ = plot_trajectory(traj, title="Closed loop after a 1 N s tap, the "
                                                 "built-in LQG (T_s = "
                                                 f"{1e3 * doc['T_s']:g} ms)")
            plots.append(Plot("closed_loop_lqg", fig, "The LQG: rod angle, cart position, "
                                                      "duty"))
    parts: list[Part] = [
        paragraph("The thesis closes with the next step (ch. 19, 21): a linear-quadratic "
                  "regulator, and a Kalman filter in front of it, the LQG. Here it runs as "
                  "the board would run it: every T_s the filter corrects its estimate of x, "
                  "x_dot, phi and phi_dot with the two encoder counts, predicts with the "
                  "duty it applied, and the duty is -K times the estimate, under the same "
                  "supervisor as the cascades (docs/control.md). The cascades differentiate "
                  "the quantised rod count (one tick is 0.18 degree) every 5 ms, so once "
                  "the rod is up their duty keeps flipping; the estimator does not. The "
                  "columns from 3 s are what the motor feels at rest: the RMS of the duty "
                  "and how often it changes sign."),
        Table("state-feedback", cols, rows,
              f"After the 1 N s tap, {dur:g} s (times from the release)"),
        _design_table(ctx),
        *plots,
    ]
    if notes:
        parts.append("<ul>" + "".join(f"<li>{html.escape(n)}</li>" for n in notes) + "</ul>")
    return Section("State feedback: the LQG beside the cascades", parts,
                   chapter="ch. 19, 21", commands=commands, data={"state_feedback": data},
                   key="state-feedback")
