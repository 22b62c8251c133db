"""Which controller, how robust: the controllers on random rigs, their regions of attraction."""

from __future__ import annotations

from pendolo.report.context import Context, Part, Section
from pendolo.report.html import Column, Plot, Table, paragraph

__all__ = ["COMPARED", "REGIONS", "SPREAD_PCT", "robustness_section"]

COMPARED = ("cascade:theory", "cascade:tuned", "lqg")
"""The controllers compared on the random rigs."""

REGIONS = ("cascade:tuned", "lqg")
"""The controllers whose regions of attraction are drawn."""

SPREAD_PCT = 20.0
"""Each parameter of the random rigs within +-this [%] (the thesis' uncertainty on R_a)."""


def robustness_section(ctx: Context) -> Section:
    """The comparison's table and box plots, and two regions of attraction."""
    from pendolo.robustness.compare import compare
    from pendolo.robustness.roa import roa, tilt_words
    from pendolo.viz.robustness import BOXES, plot_comparison, plot_region

    n, grid, dur = ctx.options.robustness_rigs, ctx.options.roa_grid, ctx.options.closedloop_s
    commands = [ctx.command("compare", "--controllers", ",".join(COMPARED), "--rigs", str(n),
                            "--spread", f"{SPREAD_PCT:g}", "--seed", "1", "--duration",
                            f"{dur:g}", "--json")]
    commands += [ctx.command("roa", "--controller", spec, "--grid", f"{grid[0]}x{grid[1]}",
                             "--duration", f"{dur:g}", "--json") for spec in REGIONS]
    result = compare(ctx.params, list(COMPARED), rigs=n, spread_pct=SPREAD_PCT, seed=1,
                     duration=dur)
    doc = result.doc
    cols: list[Column | str] = [Column("controller", "text"), "success [%]", "faults",
                                "phi settles p50 [s]", "phi settles p90 [s]",
                                "x settles p50 [s]", "peak |x| p90 [m]",
                                "steady RMS duty p50", "energy p50 [J]"]
    rows = [[c["controller"], 100 * c["success_rate"], c["faults"], c["phi_settle_s"]["p50"],
             c["phi_settle_s"]["p90"], c["x_settle_s"]["p50"], c["peak_x_m"]["p90"],
             c["duty_rms_steady"]["p50"], c["energy_J"]["p50"]] for c in doc["controllers"]]
    values = {spec: {key: [getattr(o, key) for o in outs] for key, _ in BOXES}
              for spec, outs in result.outcomes.items()}
    success = {c["controller"]: c["success_rate"] for c in doc["controllers"]}
    box, _ = plot_comparison(values, success, title=f"{n} random rigs within "
                                                    f"+-{SPREAD_PCT:g} %, after the 1 N s tap")
    regions, plots = {}, []
    for spec in REGIONS:
        region = roa(ctx.params, spec, grid=grid, duration=dur)
        regions[spec] = region.as_dict()
        fig, _ = plot_region(region.phi0_deg, region.phi_dot0, region.recovered,
                             title=f"Region of attraction, {spec} (cart at rest, centred)")
        plots.append(Plot(f"roa_{spec.replace(':', '_')}", fig,
                          f"{spec}: the initial states recovered; the largest tilt at rest "
                          f"{tilt_words(region.largest_tilt_deg)}"))
    parts: list[Part] = [
        paragraph("A builder knows the rig's masses, the motor's resistance and the friction "
                  f"to perhaps +-{SPREAD_PCT:g} % (the thesis' own R_a is inferred). Each "
                  f"controller, built for the nominal rig, is flashed unchanged onto the same {n} "
                  "random rigs (R_a, b, V_max, M, m, L and K each within the spread) and runs "
                  "after the thesis' tap; a run succeeds when it ends "
                  "without a fault with the rod within 2 degrees over its last second. Then "
                  "the region of attraction: the initial tilts and rates, the cart at rest in "
                  "the centre, that each controller brings back (docs/robustness.md)."),
        Table("compare", cols, rows, f"{n} rigs within +-{SPREAD_PCT:g} %, seed 1, {dur:g} s "
                                     "after the tap; percentiles over the runs that settle"),
        Plot("compare_boxes", box, "The same runs as box plots"),
        *plots,
    ]
    return Section("Which controller, how robust", parts, chapter="ch. 18", commands=commands,
                   data={"compare": doc, "regions": regions}, key="robustness")
