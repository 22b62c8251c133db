"""Section: the rig and its parameters (ch. 1, 5, 9, 11, 16)."""

from __future__ import annotations

from pendolo.params import fields_of
from pendolo.report import results
from pendolo.report.context import Context, Part, Section
from pendolo.report.html import Column, Table, paragraph
from pendolo.report.thesis import PARAMETER_SOURCES

__all__ = ["parameters_section"]


def _description(ctx: Context) -> str:
    cp, mo, sn = ctx.params.cartpole, ctx.params.motor, ctx.params.sensors
    return (
        f"A cart runs on a {sn.rail_length:g} m rail ({sn.rail_ticks} encoder ticks); a "
        f"uniform rod of length 2L = {2 * cp.L:g} m and mass {cp.m:g} kg is hinged on it. "
        f"The aim: keep the rod upright and the cart inside the rail, near its centre. A "
        f"DC motor (K = {mo.K:g} V s/rad) drives the cart through a {mo.tau_m:g}:1 gear "
        f"and a pulley of radius {mo.r:g} m; an H-bridge applies up to {mo.V_max:g} V with "
        "a PWM duty in [-1, 1]. Two relative quadrature encoders "
        f"({sn.ticks_per_rev} ticks/rev on the pivot) and two limit switches at the rail "
        f"ends are the only sensors; the controller runs every T_s = "
        f"{1e3 * ctx.params.timing.T_s:g} ms.")


def _parameter_table(ctx: Context) -> Table:
    rows, classes = [], []
    for f in fields_of(ctx.params):
        key = f"{f.section}.{f.name}"
        status, source = PARAMETER_SOURCES.get(key, ("", ""))
        rows.append([key, f.value, f.unit, f.doc, status, source])
        classes.append("inferred" if ctx.thesis and status in ("inferred", "neglected",
                                                               "assumed") else None)
    cols: list[Column | str] = [
        "parameter", Column("value", digits=6), Column("unit", "text"),
        Column("meaning", "text"), Column("status", "text", thesis=True),
        Column("source", "text", thesis=True)]
    caption = ("Every parameter; shaded rows are not printed in the thesis: inferred "
               "from its numbers, neglected by it, or assumed by pendolo (docs/thesis.md)"
               if ctx.thesis else "Every parameter, as given")
    return Table("parameters", cols, rows, caption, row_classes=classes)


def _derived_table(ctx: Context) -> Table:
    d = results.model(ctx)["derived"]
    cp = ctx.params.cartpole
    rows = [
        ["J = I + m L^2, rod inertia about the pivot", d["J"], "kg m^2"],
        ["q = (M + m) J - m^2 L^2", d["q"], "kg^2 m^2"],
        ["sqrt(m g L / J)", d["natural_frequency"], "rad/s"],
        ["rod length 2L", 2.0 * cp.L, "m"],
        ["cart encoder scale", d["ticks_per_m"], "ticks/m"],
        ["pendulum encoder scale", d["ticks_per_rad"], "ticks/rad"],
    ]
    cols = [Column("quantity", "text"), Column("value", digits=6), Column("unit", "text")]
    return Table("derived", cols, rows, "Derived values")


def parameters_section(ctx: Context) -> Section:
    """The rig in words, every parameter, the derived values."""
    parts: list[Part] = [paragraph(_description(ctx)), _parameter_table(ctx), _derived_table(ctx)]
    if ctx.thesis:
        parts.insert(1, paragraph(
            "The thesis does not give the armature resistance and inductance, the rotor's "
            "inertia and friction, the pivot friction, the sample time or the H-bridge's "
            "full scale. R_a = 24.9 Ohm is fixed by the three poles of the thesis' L_Phi "
            "and V_max = 24 V is the supply; L_a, J_m, beta and eta are neglected (0); "
            "T_s = 5 ms stands for 'a few milliseconds'."))
    return Section("The rig and its parameters", parts, chapter="ch. 1, 5, 9, 11, 16",
                   commands=[ctx.command("params"), ctx.command("params", "--json")],
                   key="rig")
