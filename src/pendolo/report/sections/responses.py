"""Sections: open loop, closed loop, filmstrip (ch. 12, 15, 18)."""

from __future__ import annotations

import html
from typing import TYPE_CHECKING, Any

from pendolo.errors import SimulationError
from pendolo.report import results
from pendolo.report.context import Context, Part, Section
from pendolo.report.html import Column, Plot, Table, paragraph, rel_error
from pendolo.report.thesis import CLOSED_LOOP_CLAIM, OPEN_LOOP

if TYPE_CHECKING:
    from pendolo.experiments import OpenLoopResult
    from pendolo.sim.trajectory import Trajectory

__all__ = ["closed_loop_section", "filmstrip_section", "open_loop_section"]


def _duration_args(value: float, default: float) -> list[str]:
    return [] if value == default else ["--duration", f"{value:g}"]


def _failed(title: str, key: str, chapter: str, exc: Exception, commands: list[str]
            ) -> Section:
    return Section(title, [paragraph(f"The simulation failed: {exc}")], chapter=chapter,
                   commands=commands, key=key)


def _momentum_prediction(ctx: Context) -> float:
    """Where the cart stops at duty 0: ``P / b_total``."""
    from pendolo.physics.motor import back_emf_damping, reflected_damping

    mo = ctx.params.motor
    b_total = ctx.params.cartpole.b + reflected_damping(mo) + back_emf_damping(mo)
    return 1.0 / b_total                                      # P = 1 N s


def _open_loop_rows(ctx: Context, res: OpenLoopResult) -> list[list[Any]]:
    rows: list[list[Any]] = [
        ["final rod angle |phi| from upright [deg]", OPEN_LOOP["final_phi_deg"].value,
         abs(res.final_phi_deg)],
        ["cart displacement [m]", OPEN_LOOP["cart_displacement_m"].value,
         res.cart_displacement_m],
        ["cart displacement predicted, P / b_total [m]", None, _momentum_prediction(ctx)],
        ["cart speed after the tap [m/s]", None, float(res.run.states[0, 1])],
        ["largest |x| [m]", None, res.max_abs_x_m],
        ["end stop reached", None, res.end_stop_hit],
        ["residual swing, last 10 % of the run [deg]", None, res.residual_swing_deg],
    ]
    return [[*r, rel_error(r[2], r[1]) if isinstance(r[2], float) else None] for r in rows]


def open_loop_section(ctx: Context) -> Section:
    """The tap at duty 0: the rod falls, the cart drifts and stops."""
    title, key, chapter = "The open-loop response to a tap", "open-loop", "ch. 12"
    dur = ctx.options.openloop_s
    commands = [ctx.command("openloop", *_duration_args(dur, 60.0), "--json",
                            "--plot", "openloop.png")]
    try:
        res = results.open_loop(ctx)
    except SimulationError as exc:
        return _failed(title, key, chapter, exc, commands)
    cols: list[Column | str] = [
        "quantity", Column("thesis (ch. 12)", thesis=True), Column("pendolo", digits=5),
        Column("rel. error", "pct", thesis=True)]
    fig, _ = res.plot()
    parts: list[Part] = [
        paragraph(f"The rig at rest upright, duty 0 (the H-bridge shorts the armature), hit "
                  f"at t = 0 by a 1 N s impulse at the cart's force input, {dur:g} s "
                  "integrated with scipy's DOP853 and exact end stops. With duty 0 the "
                  "cart's momentum balance d/dt[(M + m) x_dot + m L cos(theta) theta_dot] = "
                  "-b_total x_dot puts the cart P / b_total from its start when it stops, "
                  "b_total = b + beta (tau_m/r)^2 + K^2 tau_m^2 / (r^2 R_a), whatever the "
                  "rod does."),
        Table("open_loop", cols, _open_loop_rows(ctx, res), "After the tap, duty 0"),
        Plot("openloop", fig, f"Open loop: rod angle and cart position after a 1 N s tap "
                              f"({ctx.source})"),
    ]
    if ctx.thesis:
        parts.append(paragraph(
            "The thesis attributes the cart's stop to its friction b; in the model it is the "
            "shorted motor's back-EMF (13.3 N s/m against b = 0.1 N s/m) that stops it."))
    return Section(title, parts, chapter=chapter, commands=commands,
                   data={"open_loop": res.summary()}, key=key)


def _gains_table(names: list[str]) -> Table:
    from pendolo.controllers.gains import load_gains

    keys = ["kp_phi", "ki_phi", "kd_phi", "kp_x", "ki_x", "kd_x"]
    rows = []
    for name in names:
        g = load_gains(name).to_dict()
        rows.append([name, *(g[k] for k in keys), g["scaling"],
                     g["phi_setpoint_limit_ticks"]])
    cols: list[Column | str] = [
        "gain set", "Kp_Phi [1/tick]", "Ki_Phi [1/(tick s)]", "Kd_Phi [s/tick]", "Kp_X",
        "Ki_X [1/s]", "Kd_X [s]", Column("reading", "text"), "setpoint limit [ticks]"]
    return Table("gains", cols, rows, "The gain sets (thesis ch. 15, 18), PID_Phi: rod ticks "
                                      "to duty; PID_X: cart ticks to rod setpoint ticks")


def _metrics_row(name: str, doc: dict[str, Any]) -> list[Any]:
    m = doc["metrics"]
    return [name, m["phi_settle_s"], CLOSED_LOOP_CLAIM["phi_settle_s"].value,
            m["x_settle_s"], CLOSED_LOOP_CLAIM["x_settle_s"].value, m["peak_phi_deg"],
            m["peak_x_m"], m["peak_duty"], m["rms_duty"], m["time_saturated_s"],
            doc["final_mode"], doc["fault_reason"]]


def _outcome(name: str, traj: Trajectory, doc: dict[str, Any]) -> str:
    m = doc["metrics"]
    if doc["final_mode"] == "FAULT":
        t_fault = next((e.t for e in traj.events if e.kind == "mode"
                        and e.detail.endswith("FAULT")), None)
        when = f" at t = {t_fault:.2f} s" if t_fault is not None else ""
        return f"{name}: the supervisor stopped the loop{when} ({doc['fault_reason']})."
    if m["phi_settle_s"] is None:
        return f"{name}: the rod is still off by more than 0.5 degree at the end of the run."
    x = "never" if m["x_settle_s"] is None else f"after {m['x_settle_s']:.2f} s"
    return (f"{name}: the rod settles within 0.5 degree after {m['phi_settle_s']:.2f} s, "
            f"the cart within 5 mm {x}.")


def closed_loop_section(ctx: Context) -> Section:
    """Every gain preset after the tap: metrics, claim, plots."""
    from pendolo.viz.plots import plot_trajectory

    names = results.gain_sets()
    dur = ctx.options.closedloop_s
    cols: list[Column | str] = [
        "gain set", "phi settles [s]", Column("thesis: phi [s]", thesis=True),
        "x settles [s]", Column("thesis: x [s]", thesis=True), "peak |phi| [deg]",
        "peak |x| [m]", "peak |duty|", "RMS duty", "saturated [s]",
        Column("final mode", "text"), Column("fault", "text")]
    rows, plots, outcomes, docs, commands = [], [], [], {}, []
    for name in names:
        commands.append(ctx.command("simulate", "--gains", name, "--scenario", "tap",
                                    "--duration", f"{dur:g}", "--json",
                                    "--plot", f"closed_loop_{name}.png"))
        try:
            traj = results.closed_loop(ctx, name)
        except SimulationError as exc:
            outcomes.append(f"{name}: the simulation failed: {exc}")
            continue
        doc = docs[name] = results.closed_loop_doc(traj)
        rows.append(_metrics_row(name, doc))
        outcomes.append(_outcome(name, traj, doc))
        fig, _ = plot_trajectory(traj, title=f"Closed loop after a 1 N s tap, gains {name} "
                                             f"(T_s = {1e3 * doc['T_s']:g} ms)")
        plots.append(Plot(f"closed_loop_{name}", fig,
                          f"Gains {name}: rod angle and setpoint, cart position, duty"))
    parts: list[Part] = [
        paragraph("The thesis' double loop (PID_Phi on the rod angle inside, PID_X on the "
                  "cart position outside) runs every T_s in the loop with the simulated rig: "
                  "quantised encoders, H-bridge, motor, end stops and limit switches, the "
                  "supervisor of the firmware. Each run starts with the rod held upright, "
                  f"is released with a 1 N s tap and lasts {dur:g} s. Each gain set says how "
                  "its integral and derivative gains are read (column 'reading'; the thesis' "
                  "sets as continuous-time gains). Settling: phi within 0.5 degree and x "
                  "within 5 mm to the end of the run, for at least its last 0.5 s."),
        _gains_table(names),
        Table("metrics", cols, rows, "After the tap (times from the release)"),
        "<ul>" + "".join(f"<li>{html.escape(o)}</li>" for o in outcomes) + "</ul>",
        *plots,
    ]
    if ctx.thesis:
        parts.insert(1, paragraph(
            "The thesis' claim (ch. 15, from its Simulink model): after the tap the pendulum "
            "settles in about 1 s and the cart returns to its start in about 10 s."))
    return Section("The closed loop after a tap", parts, chapter="ch. 15, 18",
                   commands=commands, data={"closed_loop": docs}, key="closed-loop")


def filmstrip_section(ctx: Context) -> Section:
    """Instants of the first gain set's run, the rig to scale."""
    from pendolo.viz.animation import filmstrip

    name = results.gain_sets()[0]
    dur = ctx.options.closedloop_s

    def animate(*extra: str) -> list[str]:
        return [ctx.command("animate", "--gains", name, "--scenario", "tap", "--duration",
                            f"{dur:g}", "-o", f"closed_loop_{name}.gif",
                            "--filmstrip", "filmstrip.png", *extra)]

    commands = animate()
    title, key = "The closed loop, frame by frame", "filmstrip"
    try:
        traj = results.closed_loop(ctx, name)
    except SimulationError as exc:
        return _failed(title, key, "ch. 15, 20", exc, commands)
    t0, t1 = traj.motion_span(max_s=ctx.options.filmstrip_s)
    commands = animate("--filmstrip-span", f"{t0:.6g}:{t1:.6g}")
    fig, _ = filmstrip(traj, ctx.options.filmstrip_frames, params=ctx.params,
                       t_range=(t0, t1), ncols=3,
                       title=f"Gains {name}, from t = {t0:.2f} s to {t1:.1f} s")
    parts: list[Part] = [
        paragraph("The rig to scale: the rail with its end stops and limit switches, the cart, "
                  f"the rod of length 2L = {2 * ctx.params.cartpole.L:g} m, and the angle "
                  "setpoint from PID_X as a translucent rod. The command pendolo animate makes "
                  "the same drawing an animation (GIF, or MP4 with ffmpeg) with phi(t) and "
                  "x(t) traced beside it."),
        Plot("filmstrip", fig, f"Gains {name}: {ctx.options.filmstrip_frames} instants from "
                               f"t = {t0:.2f} s to {t1:.1f} s, where the motion is"),
    ]
    return Section(title, parts, chapter="ch. 15, 20", commands=commands, key=key)
