"""Section: the Nyquist criterion on the two loops (ch. 14-15)."""

from __future__ import annotations

import html
from typing import TYPE_CHECKING, Any

from pendolo.report import results
from pendolo.report.context import Context, Part, Section
from pendolo.report.html import Column, Plot, Table, paragraph

if TYPE_CHECKING:
    from pendolo.design.loops import CascadeLoops
    from pendolo.design.nyquist import NyquistResult

__all__ = ["PLOTTED", "nyquist_section"]

PLOTTED: tuple[tuple[str, str, float], ...] = (
    ("theory", "inner_p_only", 2.0), ("theory", "inner", 2.0), ("theory", "outer", 12.0),
    ("tuned", "outer", 2.0))
"""The (gain set, loop, zoom half-width around -1) of the Nyquist curves drawn
(continuous reading); the theory outer loop's two clockwise turns are about 10 wide."""

LOOP_NAMES = {"inner_p_only": "P alone: Kp_Phi L_Phi", "inner": "inner: C_Phi L_Phi ({kind})",
              "outer": "outer: C_X L_X"}
"""Row labels of the loops of :func:`pendolo.design.nyquist.loop_reports`."""


def _word(stable: bool) -> str:
    return "stable" if stable else "unstable"


def _cells(rep: NyquistResult) -> list[Any]:
    return [rep.encirclements, rep.open_loop_rhp_poles, rep.predicted_rhp_poles,
            _word(rep.stable), rep.gain_margin_db, rep.phase_margin_deg]


def _columns() -> list[Column | str]:
    cols: list[Column | str] = ["loop"]
    for z in ("", "z: "):
        cols += [Column(f"{z}N", digits=3), Column(f"{z}P", digits=3),
                 Column(f"{z}Z", digits=3), Column(f"{z}verdict", "text"),
                 Column(f"{z}GM [dB]", digits=3), Column(f"{z}PM [deg]", digits=3)]
    return cols


def _table(ctx: Context, name: str) -> Table:
    """N, P, Z, verdict and margins of every loop of one gain set, in s and in z."""
    cont, reps = results.loops(ctx, name)
    disc, zreps = results.loops(ctx, name, discrete=True)
    kind = _kind(cont)
    rows: list[list[Any]] = [
        [LOOP_NAMES.get(key, key).format(kind=kind), *_cells(reps[key]), *_cells(zreps[key])]
        for key in reps]
    none = [None, None, None]
    rows.append(["whole cascade", *none, _word(cont.cascade_stable), None, None, *none,
                 _word(disc.cascade_stable), None, None])
    return Table(f"nyquist_{name}", _columns(), rows,
                 f"Gains {name} (scaling {cont.gains.scaling}): N, P, Z = P - N, verdict, "
                 f"gain and phase margins, in s, then in z (ZOH plant, the firmware's PIDs, "
                 f"T_s = {1e3 * cont.T_s:g} ms)")


def _kind(loops: CascadeLoops) -> str:
    law = loops.inner_law
    return "PI" if law.ki and not law.kd else "PID" if law.ki else "PD" if law.kd else "P"


def _reading(ctx: Context, name: str) -> str:
    """One sentence per gain set, from its verdicts."""
    cont, reps = results.loops(ctx, name)
    disc, _ = results.loops(ctx, name, discrete=True)
    text = (f"{name}: P alone {reps['inner_p_only'].verdict}; inner loop ({_kind(cont)}) "
            f"{reps['inner'].verdict}; outer loop {reps['outer'].verdict}. The whole "
            f"cascade is {_word(cont.cascade_stable)} in continuous time and "
            f"{_word(disc.cascade_stable)} in z.")
    if not reps["inner"].stable and cont.cascade_stable:
        text += (" Its inner loop alone is unstable by design: L_Phi has a zero at s = 0, so "
                 "with P or PD alone the closed inner loop keeps an unstable pole whatever the "
                 "gains (ch. 15's reason for the PI); the outer loop, closed around it, "
                 "stabilises the cascade as a state feedback does (docs/tuning.md). The "
                 "supervisor's fall and limit-switch checks protect the rig if the outer loop "
                 "is cut.")
    return text


def _plots(ctx: Context, names: list[str]) -> list[Plot]:
    from pendolo.viz.nyquist import plot_nyquist

    out = []
    for name, key, zoom in PLOTTED:
        if name not in names:
            continue
        rep = results.loops(ctx, name)[1][key]
        fig, _ = plot_nyquist(rep, zoom=zoom, title=f"Gains {name}: {rep.label}\n{rep.verdict}")
        out.append(Plot(f"nyquist_{name}_{key}", fig,
                        f"Nyquist curve, gains {name}, {rep.label} (continuous): "
                        f"{rep.verdict}"))
    return out


def _thesis_text(ctx: Context) -> str:
    if not ctx.thesis:
        return ""
    return paragraph(
        "The thesis (ch. 15): with P alone the angle loop is unstable (N = 0 for P = 1); its "
        "PI makes the curve encircle -1 once counter-clockwise (N = P = 1, Z = 0), as found "
        "here. For the outer loop it says the curve 'closing clockwise does not encircle the "
        "critical point': with the printed theory gains it encircles -1 twice clockwise "
        "(N = -2, Z = 2), under every reading of the gains (docs/tuning.md); the thesis' "
        "plot must come from another model or other gains. The practical gains are stable in "
        "the inner loop in continuous time but not at T_s = 5 ms, where the zero-order hold "
        "eats their 3-degree phase margin.")


def _commands(ctx: Context, names: list[str]) -> list[str]:
    out = []
    for name in names:
        out += [ctx.command("loops", "--gains", name, "--json", "--plot", f"nyquist_{name}.png"),
                ctx.command("loops", "--gains", name, "--discrete", "--json")]
    return out


def nyquist_section(ctx: Context) -> Section:
    """N, P, Z, verdicts and margins of the loops of every gain set, with plots."""
    names = results.gain_sets()
    T_s = ctx.params.timing.T_s
    parts: list[Part] = [
        paragraph("The generalised Nyquist criterion (ch. 14): the closed loop L / (1 + L) is "
                  "stable if and only if the curve of L encircles -1 counter-clockwise as many "
                  "times as L has poles in the right half-plane. N: net encirclements of -1, "
                  "counter-clockwise positive; P: open-loop poles in the right half-plane "
                  "(outside the unit circle in z; poles on the axis, the integrators, are "
                  "passed on the right and count as stable); Z = P - N: the unstable "
                  "closed-loop poles predicted, checked against the poles themselves. The "
                  "loops: the inner loop with P alone (Kp_Phi L_Phi), with its PID "
                  "(C_Phi L_Phi), and the outer loop C_X L_X with the inner loop closed. "
                  "Continuous time, each gain set read as its preset says; the z columns use "
                  f"the zero-order-hold plant and the firmware's difference equations at "
                  f"T_s = {1e3 * T_s:g} ms. A negative gain margin (a loop with an unstable "
                  "open-loop pole) is how far the gain can be lowered."),
        *(_table(ctx, name) for name in names),
        "<ul>" + "".join(f"<li>{html.escape(_reading(ctx, n))}</li>" for n in names) + "</ul>",
    ]
    thesis = _thesis_text(ctx)
    if thesis:
        parts.append(thesis)
    parts += _plots(ctx, names)
    parts.append(paragraph("Each curve: solid for omega > 0, dashed for omega < 0, arrows "
                           "along the contour, parts with |L| > 200 dotted on that circle "
                           "with their phase (outside -1, so N is unchanged); right, the "
                           "zoom around -1 with the unit circle."))
    data = {"loops": {name: {"continuous": results.loops_doc(ctx, name),
                             "discrete": results.loops_doc(ctx, name, discrete=True)}
                      for name in names}}
    return Section("Loop functions and the Nyquist criterion", parts, chapter="ch. 13-15",
                   commands=_commands(ctx, names), data=data, key="nyquist")
