"""Swing-up from hanging and the catch: what the thesis' rig needed a hand for (ch. 17, 19)."""

from __future__ import annotations

from pendolo.errors import SimulationError
from pendolo.report import results
from pendolo.report.context import Context, Part, Section
from pendolo.report.html import Column, Plot, Table, paragraph

__all__ = ["SWINGUP_S", "swingup_section"]

SWINGUP_S = 15.0
"""Simulated time after the release [s] (the swing-up's acceptance run)."""


def swingup_section(ctx: Context) -> Section:
    """The ``swingup`` controller from the rod hanging at rest: when each mode begins, the
    settling, the rail used, the duty once balanced; its plot and filmstrip."""
    from pendolo.sim import simulate
    from pendolo.viz.animation import filmstrip
    from pendolo.viz.plots import plot_trajectory

    title, key, chapter = "Swing-up from hanging, and the catch", "swingup", "ch. 17, 19"
    commands = [ctx.command("simulate", "--controller", "swingup", "--scenario", "hanging",
                            "--duration", f"{SWINGUP_S:g}", "--json"),
                ctx.command("animate", "--controller", "swingup", "--scenario", "hanging",
                            "--duration", f"{SWINGUP_S:g}", "-o", "swingup.gif")]
    try:
        traj = ctx.cached("swingup", lambda: simulate(
            ctx.params, controller="swingup", scenario="hanging", duration=SWINGUP_S))
    except SimulationError as exc:
        return Section(title, [paragraph(f"The simulation failed: {exc}")], chapter=chapter,
                       commands=commands, key=key)
    doc = results.closed_loop_doc(traj)
    m = doc["metrics"]
    starts: dict[str, float] = {}
    for k, mode in enumerate(traj.mode):
        starts.setdefault(mode, float(traj.t[k]) - traj.disturbance_t)
    rows = [[mode, starts.get(mode)] for mode in ("SWING_UP", "CATCH", "BALANCE")]
    cols: list[Column | str] = [Column("quantity", "text"), "value"]
    table = Table("swingup", cols, [
        *[[f"{mode} begins [s]", t] for mode, t in rows],
        ["phi settles within 0.5 deg [s]", m["phi_settle_s"]],
        ["x settles within 5 mm [s]", m["x_settle_s"]],
        ["peak |x| [m]", m["peak_x_m"]],
        ["RMS duty from 3 s", m["duty_rms_steady"]],
        ["duty sign changes/s from 3 s", m["duty_reversals_per_s"]]],
        f"The built-in swing-up on these parameters, {SWINGUP_S:g} s from the release "
        f"(times from the release); final mode {doc['final_mode']}")
    fig, _ = plot_trajectory(traj, title="Swing-up from hanging at rest, then the LQG")
    t0, t1 = traj.motion_span(max_s=SWINGUP_S)
    strip, _ = filmstrip(traj, 2 * ctx.options.filmstrip_frames, params=ctx.params,
                         t_range=(t0, t1), ncols=4,
                         title=f"Swing-up, from t = {t0:.2f} s to {t1:.1f} s")
    parts: list[Part] = [
        paragraph("On the thesis' rig the rod is lifted by hand and held upright while the "
                  "board calibrates (ch. 17). This controller starts from the other rest: "
                  "it calibrates on the rod hanging still, pumps energy into it through the "
                  "cart's acceleration (Astrom and Furuta's energy control) while keeping the "
                  "cart inside a margin of the end stops, catches it near upright with a "
                  "soft state feedback, and hands it to the built-in LQG. Raising the rod "
                  "takes 2 m g L; the drive gives at most its stall force and its no-load "
                  "speed, and the rail is short: docs/control.md works out the budget."),
        table, Plot("swingup", fig, "Swing-up: rod angle, cart position, duty"),
        Plot("swingup_filmstrip", strip, "Swing-up, frame by frame"),
    ]
    return Section(title, parts, chapter=chapter, commands=commands,
                   data={"swingup": doc}, key=key)
