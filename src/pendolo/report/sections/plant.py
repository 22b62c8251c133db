"""Section: the motor and the complete rig (ch. 7-10, 12-13)."""

from __future__ import annotations

from typing import Any

from pendolo.report import results
from pendolo.report.builder import Context, Part, Section
from pendolo.report.html import Column, Table, code, fmt_poly, paragraph, rel_error
from pendolo.report.thesis import L_PHI_GAIN, L_PHI_POLES, UNSTABLE_POLE_ABOUT, X_TICKS_ZEROS

__all__ = ["rig_section"]


def _real_parts(pairs: list[list[float]]) -> list[float]:
    return [re for re, _ in pairs]


def _comparison_rows(ctx: Context) -> list[list[Any]]:
    rig = results.model(ctx)["rig_tf"]
    L, X = rig["phi_ticks_over_pwm"], rig["x_ticks_over_pwm"]
    rows: list[list[Any]] = [[L_PHI_GAIN.label, L_PHI_GAIN.value, L["gain"]]]
    poles = _real_parts(L["poles"])                    # decreasing real part
    for printed, ours in zip(L_PHI_POLES, poles, strict=False):
        rows.append([printed.label, printed.value, ours])
    rows.append([UNSTABLE_POLE_ABOUT.label, UNSTABLE_POLE_ABOUT.value, poles[0]])
    zeros = sorted(_real_parts(X["zeros"]), reverse=True)
    rows.append([X_TICKS_ZEROS.label, X_TICKS_ZEROS.value, zeros[0] if zeros else None])
    return [[*r, rel_error(r[2], r[1])] for r in rows]


def _motor_rows(ctx: Context) -> list[list[Any]]:
    from pendolo.physics.motor import (
        back_emf_damping,
        force_per_volt,
        steady_state_speed,
        time_constants,
    )

    p = ctx.params
    mo, cp = p.motor, p.cartpole
    G = mo.tau_m / mo.r                                        # rotor rad per cart m
    tc = time_constants(mo, J_load=(cp.M + cp.m) / G**2, beta_load=cp.b / G**2)
    return [
        ["back-EMF damping at the cart, K^2 tau_m^2 / (r^2 R_a)", back_emf_damping(mo),
         "N s/m"],
        ["cart's own friction b", cp.b, "N s/m"],
        ["stall force at full duty, K tau_m V_max / (r R_a)", force_per_volt(mo) * mo.V_max,
         "N"],
        ["stall current V_max / R_a", mo.V_max / mo.R_a, "A"],
        ["no-load speed at V_max", float(steady_state_speed(mo.V_max, mo)), "rad/s"],
        ["mechanical time constant with the cart as load", tc.mechanical, "s"],
        ["electrical time constant L_a / R_a", tc.electrical, "s"],
    ]


def _tf_text(ctx: Context) -> str:
    rig = results.model(ctx)["rig_tf"]
    lines = []
    for key, label in (("phi_ticks_over_pwm", "L_Phi = Phi_ticks/PWM"),
                       ("x_ticks_over_pwm", "X_ticks/PWM")):
        t = rig[key]
        lines.append(f"{label} = ({fmt_poly(t['num'])}) / ({fmt_poly(t['den'])})")
    return "\n".join(lines)


def rig_section(ctx: Context) -> Section:
    """The motor and the complete plant L_Phi against ch. 13."""
    gain = results.model(ctx)["rig_tf"]["phi_ticks_over_pwm"]["gain"]
    cols: list[Column | str] = [
        "quantity", Column("thesis", thesis=True), Column("pendolo", digits=6),
        Column("rel. error", "pct", thesis=True)]
    parts: list[Part] = [
        paragraph("The motor (ch. 7-8) drives the cart through the gearbox and pulley "
                  "(ch. 9): omega = x_dot tau_m / r, F = K i_a tau_m / r. With L_a = 0 the "
                  "current is algebraic and F = (K tau_m / (r R_a)) (V_a - K tau_m x_dot / r); "
                  "the H-bridge gives V_a = V_max duty. The complete plant, linearised about "
                  "upright, goes from the PWM duty to the encoders' ticks."),
        Table("motor", [Column("quantity", "text"), Column("value", digits=5),
                        Column("unit", "text")],
              _motor_rows(ctx), "The motor seen from the cart"),
        code(_tf_text(ctx)),
        Table("complete_plant", cols, _comparison_rows(ctx),
              "L_Phi(s) = Phi_ticks / PWM and the zeros of X_ticks / PWM"),
    ]
    if ctx.thesis:
        v_fit = ctx.params.motor.V_max * L_PHI_GAIN.value / gain
        parts.append(paragraph(
            "The poles fix R_a = 24.9 Ohm (SPEC §6). The thesis' gain 27718 then needs a "
            f"full-scale voltage of {v_fit:.2f} V; the 24 V supply gives {gain:.0f} (+2 %). "
            "The motor keeps the structure of Phi/U and X/U (ch. 12, 'la stessa "
            "struttura'): its back-EMF acts as a damping about 133 times the cart's b."))
    return Section("The motor and the complete rig", parts, chapter="ch. 7-10, 12-13",
                   commands=[ctx.command("model", "--rig", "--json")], key="plant")
