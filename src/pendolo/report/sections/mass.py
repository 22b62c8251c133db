"""Section: the mass distribution and the fall (ch. 15)."""

from __future__ import annotations

from typing import Any

import numpy as np

from pendolo.report.context import Context, Part, Section
from pendolo.report.fall import MODELS, fall_times
from pendolo.report.html import Column, Plot, Table, paragraph

__all__ = ["LENGTHS_M", "TABLE_LENGTHS_M", "mass_section"]

LENGTHS_M = (0.1, 1.5)
"""The swept rod lengths [m]."""

TABLE_LENGTHS_M = (0.25, 0.5, 1.0, 1.5)
"""Lengths printed in the table [m] (besides the rig's own rod)."""

ALPHA0_DEG, ALPHA_END_DEG = 1.0, 30.0


def mass_section(ctx: Context) -> Section:
    """Fall time against rod length, and the ch. 15 erratum."""
    g = ctx.params.cartpole.g
    rod = 2.0 * ctx.params.cartpole.L
    sweep = fall_times(np.linspace(*LENGTHS_M, ctx.options.fall_lengths), g=g,
                       alpha0_deg=ALPHA0_DEG, alpha_end_deg=ALPHA_END_DEG)
    lengths = sorted({*TABLE_LENGTHS_M, rod})
    table_times = fall_times(lengths, g=g, alpha0_deg=ALPHA0_DEG, alpha_end_deg=ALPHA_END_DEG)
    rows: list[list[Any]] = [
        [f"{d:g}" + (" (this rig's rod)" if d == rod else ""),
         *(float(table_times.times[k][i]) for k in ("uniform", "tip", "thesis"))]
        for i, d in enumerate(lengths)]
    cols: list[Column | str] = [
        "rod length d [m]", Column("uniform rod [s]", digits=4),
        Column("tip mass [s]", digits=4), Column("thesis' formula [s]", digits=4, thesis=True)]
    fig, _ = sweep.plot(mark_length=rod)
    parts: list[Part] = [
        paragraph("The thesis (ch. 15) argues that a longer rod with its mass at the tip is "
                  "easier to balance: it falls more slowly, so the controller (or the juggler) "
                  "has more time to react. Recomputed with the pivot held still: a rod of "
                  f"length d let go at rest {ALPHA0_DEG:g} degree from upright, timed until it "
                  f"is {ALPHA_END_DEG:g} degrees from upright, integrated with scipy's "
                  "solve_ivp and a terminal event."),
        paragraph("Models: " + "; ".join(MODELS[k][1] for k in ("uniform", "tip")) + "."),
        Plot("mass_distribution", fig, "Fall time against rod length: a uniform rod and a "
                                       "rod with its mass at the tip"),
        Table("fall_times", cols, rows, f"Fall time from {ALPHA0_DEG:g} to {ALPHA_END_DEG:g} "
                                        "degrees"),
        paragraph("Erratum (ch. 15): the thesis equates the torque of a point mass at the tip, "
                  "m g d sin(alpha), with the inertia of a uniform rod about its end, m d^2/3, "
                  "and gets alpha_dd = 3 (g/d) sin(alpha). A tip mass gives (g/d) sin(alpha) "
                  "(inertia m d^2), a uniform rod (3 g / (2 d)) sin(alpha) (torque at d/2). "
                  "The conclusion holds: the fall time grows as sqrt(d), and a tip mass falls "
                  "sqrt(3/2) = 1.22 times more slowly than a uniform rod of the same length."),
    ]
    return Section("The mass distribution and the fall", parts, chapter="ch. 15",
                   commands=[ctx.command("report", "-o", "out/report.html", "--figures",
                                         "out/figures")],
                   data={"lengths_m": sweep.lengths,
                         "fall_time_s": {k: v for k, v in sweep.times.items()}},
                   key="mass")
