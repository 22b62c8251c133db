"""Sections: what the printed gains mean (ch. 15, 18), and the autotuner's gains."""

from __future__ import annotations

import html
from typing import TYPE_CHECKING, Any

from pendolo.report import results
from pendolo.report.context import Context, Part, Section
from pendolo.report.html import Column, Table, paragraph

if TYPE_CHECKING:
    from pendolo.design.investigate import ReadingRow, SimulationRow
    from pendolo.design.tuning import CaseResult

__all__ = ["investigation_section", "tuning_section"]

CONCLUSION = (
    "No reading of the firmware makes either printed gain set behave as the thesis says "
    "(docs/tuning.md). Under the continuous reading, the one the thesis' Simulink design "
    "implies, the angle loop is stable at a few ms but the cart loop is not, at any sample "
    "period: with the theoretical Kp_X the PD on this L_X is stable only for "
    "-2.4e-5 < Kd_X < 0, and the printed Kd_X = -0.00047 is twenty times that; the cart runs "
    "to the end of the rail within 0.4 s (theory) or 4-6 s (practical). The berk reading "
    "fails within 0.4 s. The per-sample reading makes the integral 1/T_s times larger, so "
    "the angle loop is linearly unstable; on the simulated rig at 1-2 ms the saturations "
    "turn that into a bounded oscillation of one to five degrees that never settles: the "
    "only reading in which the rig 'works' with the printed gains, and not the behaviour the "
    "thesis describes. In continuous time the printed gains are stable only with a derivative "
    "filtered far more than Simulink's default (N below about 10 rad/s for theory), a fourth "
    "tuner output the thesis does not print, and even then the linear tap settles in "
    "0.3-1.4 s, far from a cart back 'in about 10 s'. The printed gains cannot be taken at "
    "face value: they came from a month of tuning on the hardware (ch. 18). Gains that keep "
    "the promise on the simulated rig come from the autotuner (next section).")
"""The prose conclusion of docs/tuning.md, summarised (thesis preset only)."""


def _outcome(row: SimulationRow) -> str:
    text = row.outcome
    if row.fault_after_s is not None:
        text += f" after {row.fault_after_s:.2f} s"
    if row.residual_phi_deg is not None and row.outcome != "settled":
        text += f", phi within ±{row.residual_phi_deg:.1f}° at the end"
    return text


def _stable(flag: bool) -> str:
    return "stable" if flag else "unstable"


def _simulation_table(rows: list[SimulationRow]) -> Table:
    cols: list[Column | str] = [
        "gains", Column("scaling", "text"), Column("T_s [ms]", digits=3),
        Column("angle loop (z)", "text"), Column("cascade (z)", "text"),
        Column("max |z|", digits=5), Column("simulated tap", "text"), "phi settles [s]",
        "x settles [s]", Column("peak |x| [m]", digits=3), Column("as claimed", "text")]
    body = [[r.gains, r.scaling, 1e3 * r.T_s, _stable(r.inner_stable),
             _stable(r.cascade_stable), r.spectral_radius, _outcome(r), r.phi_settle_s,
             r.x_settle_s, r.peak_x_m, "yes" if r.as_claimed else "no"] for r in rows]
    return Table("simulations", cols, body,
                 "Firmware readings: linear in z, and the simulated rig after the tap")


def _reading_table(rows: list[ReadingRow]) -> Table:
    cols: list[Column | str] = [
        "gains", Column("form", "text"), Column("derivative", "text"),
        Column("angle loop (s)", "text"), Column("cascade (s)", "text"),
        Column("max Re(pole) [1/s]", digits=4), "linear tap: phi [s]", "x [s]", "peak duty",
        Column("as claimed", "text")]
    body = [[r.gains, r.form, "pure" if r.N is None else f"N = {r.N:g} rad/s",
             _stable(r.inner_stable), _stable(r.cascade_stable), r.slowest, r.phi_settle_s,
             r.x_settle_s, r.peak_duty, "yes" if r.as_claimed else "no"] for r in rows]
    return Table("readings", cols, body, "Simulink's readings: linear, continuous time")


def _bullets(lines: list[str]) -> str:
    return "<ul>" + "".join(f"<li>{html.escape(x)}</li>" for x in lines) + "</ul>"


def investigation_section(ctx: Context) -> Section:
    """Every reading of the printed gains: stability, the simulated tap, findings."""
    inv = results.investigation(ctx)
    times = ", ".join(f"{1e3 * t:g}" for t in ctx.options.investigation_sample_times)
    parts: list[Part] = [
        paragraph("The thesis never says how its integral and derivative gains are scaled by "
                  "the sample period, nor the sample period ('a few milliseconds', ch. 16). "
                  "The theory and practical sets are read under each firmware scaling "
                  "(continuous: Ki, Kd as printed; per-sample: Ki / T_s, Kd T_s; berk: "
                  f"Kd / T_s) at T_s = {times} ms: the discrete linear loops, and the "
                  "simulated rig after the 1 N s tap for 21 s; then, in continuous time, "
                  "Simulink's other readings (a filtered derivative Kd N s / (s + N), the "
                  "ideal form). A row is 'as claimed' when the rod is up at the end and phi "
                  "and x settled within a factor 2 of the claimed 1 s and 10 s."),
        _simulation_table(inv.simulations),
        _reading_table(inv.readings),
        "<h3>Findings</h3>" + _bullets(inv.findings()),
    ]
    if ctx.thesis:
        parts.append("<h3>Conclusion</h3>" + paragraph(CONCLUSION))
    if len(ctx.options.investigation_sample_times) < 4:
        parts.append(paragraph("This draft reads the gains at fewer sample periods than "
                               "pendolo gains --investigate (1, 2, 5 and 10 ms)."))
    return Section("What the printed gains mean: the investigation", parts,
                   chapter="ch. 15, 17-18", key="investigation",
                   commands=[ctx.command("gains", "--investigate", "--json")],
                   data={"investigation": inv.as_dict()})


def _gains_row(gains: Any) -> list[Any]:
    return [gains.kp_phi, gains.ki_phi, gains.kd_phi, gains.kp_x, gains.ki_x, gains.kd_x,
            gains.scaling]


def _case_row(case: CaseResult, promise: dict[str, float]) -> list[Any]:
    return [case.case, case.phi_settle_s, promise["phi_settle_s"], case.x_settle_s,
            promise["x_settle_s"], case.rms_duty, case.duty_rms_steady, case.peak_x_m,
            ", ".join(case.events) or "none", "yes" if case.meets else "no"]


def _margins(ctx: Context) -> dict[str, dict[str, Any]]:
    """``tuning.margins(params, tuned)``, from the shared discrete loops."""
    reports = results.loops(ctx, results.TUNED, discrete=True)[1]
    return {key: {"gain_margin_db": reports[key].gain_margin_db,
                  "phase_margin_deg": reports[key].phase_margin_deg,
                  "stable": reports[key].stable, "verdict": reports[key].verdict}
            for key in ("inner", "outer")}


def _tuning_tables(ctx: Context, margins: dict[str, dict[str, Any]]) -> list[Table]:
    from pendolo.design.tuning import PROMISE

    ev = results.tuned_evaluation(ctx)
    gains = Table("tuned_gains", ["gain set", "Kp_Phi [1/tick]", "Ki_Phi [1/(tick s)]",
                                  "Kd_Phi [s/tick]", "Kp_X", "Ki_X [1/s]", "Kd_X [s]",
                                  Column("reading", "text"), "tau_f Phi [s]", "tau_f X [s]"],
                  [[results.TUNED, *_gains_row(ev.gains), ev.gains.tau_f_phi,
                    ev.gains.tau_f_x]],
                  "The tuned gains (PD-PD), with the derivative filters' time constants")
    cases = Table("rigs", ["rig", "phi settles [s]", "promise: phi [s]", "x settles [s]",
                           "promise: x [s]", "RMS duty", "RMS duty from 3 s", "peak |x| [m]",
                           Column("events", "text"), Column("keeps the promise", "text")],
                  [_case_row(c, PROMISE) for c in ev.cases],
                  "After the 1 N s tap, 11 s, on the nominal rig and R_a, b, V_max +-20 %, "
                  "each also with the duty one sample late and with 0.3 tick of jitter")
    t_ms = f"{1e3 * ctx.params.timing.T_s:g} ms"
    marg = Table("margins", ["loop", "gain margin [dB]", "phase margin [deg]",
                             Column("Nyquist verdict", "text")],
                 [[key, m["gain_margin_db"], m["phase_margin_deg"], m["verdict"]]
                  for key, m in margins.items()],
                 f"Margins of the discrete loops (z, T_s = {t_ms})")
    return [gains, cases, marg]


def _verdict(ctx: Context) -> str:
    ev = results.tuned_evaluation(ctx)
    worst_phi, worst_x = ev.worst("phi_settle_s"), ev.worst("x_settle_s")
    keeps = "keep" if ev.meets else "do NOT keep"
    robust = {True: "stays stable", False: "does NOT stay stable",
              None: "was not checked"}[ev.gain_robust]
    worst = ("" if worst_phi is None or worst_x is None else
             f" Worst of the 21 runs: phi settles in {worst_phi:.3f} s, x in "
             f"{worst_x:.2f} s.")
    return (f"On this rig the tuned gains {keeps} the promise (phi within 0.5 degree in 1 s, "
            f"x within 5 mm in 10 s, no limit switch) on every rig.{worst} With either "
            f"loop's gains x1.4 or /1.4 (3 dB) the discrete double loop {robust}.")


def _remarks(ctx: Context) -> str:
    """The inner loop alone, and the derivative's chatter, with this rig's numbers."""
    ev = results.tuned_evaluation(ctx)
    inner = results.loops(ctx, results.TUNED)[1]["inner"]
    tick_deg = 360.0 / ctx.params.sensors.ticks_per_rev
    T_s, tau = ctx.params.timing.T_s, ev.gains.tau_f_phi
    chatter = ev.gains.kd_phi / T_s * T_s / (tau + T_s)    # first sample of the filter
    steady = max(c.duty_rms_steady for c in ev.cases)
    alone = ("unstable by design" if not inner.stable else "stable")
    return (f"The loops are PD-PD: no integral, so no windup after the tap. The inner loop "
            f"alone is {alone} ({inner.verdict}, continuous); the outer loop stabilises the "
            f"cascade. One rod tick is {tick_deg:.2f} degree; with the derivative filtered "
            f"({1e3 * tau:.3g} ms) a one-tick step moves the duty by {chatter:.2f} in its "
            f"first sample, and once the rod is up the duty's RMS is at most {steady:.3f} "
            "(docs/tuning.md: 0.42 with the unfiltered gains of the first tuner).")


def tuning_section(ctx: Context) -> Section:
    """The autotuner's gains on the seven rigs (plain, delayed, with jitter), their margins."""
    margins = _margins(ctx)
    parts: list[Part] = [
        paragraph("pendolo tune plays the role of Simulink's PID Tuner (ch. 15) but judges "
                  "candidates on the nonlinear, quantised, sampled-data rig, on seven rigs at "
                  "once (the nominal one and R_a, b or V_max moved by -20 % and +20 %), each "
                  "as it is, with the duty one sample late and with 0.3 tick of encoder "
                  "jitter. Seeds "
                  "from a discrete LQR (with PD terms only the cascade is a state feedback), "
                  "then Nelder-Mead on the logarithms of the four gains and the two derivative "
                  "filters' time constants, with the duty's chatter in the cost; "
                  "deterministic. It takes about 30 s, so the report does not re-run it: the "
                  "gain preset "
                  f"'{results.TUNED}' is its result for the thesis preset, evaluated here."),
        *_tuning_tables(ctx, margins),
        paragraph(_verdict(ctx)),
        paragraph(_remarks(ctx)),
    ]
    if not ctx.thesis:
        parts.insert(1, paragraph("The tuned gains were found for the thesis preset; run "
                                  "the tuner command below for gains of this rig."))
    ev = results.tuned_evaluation(ctx)
    return Section("The autotuned gains", parts, chapter="ch. 15, 18", key="tuning",
                   commands=[ctx.command("tune", "--json"),
                             ctx.command("simulate", "--gains", results.TUNED, "--scenario",
                                         "tap", "--duration", "11", "--json")],
                   data={"evaluation": ev.as_dict(), "margins": margins})
