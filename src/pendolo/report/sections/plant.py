"""Section: the motor and the complete rig (ch. 7-10, 12-13)."""

from __future__ import annotations

from typing import Any

from pendolo.report import results
from pendolo.report.context import Context, Part, Section
from pendolo.report.html import Column, Table, code, fmt_poly, fmt_roots, paragraph, rel_error
from pendolo.report.thesis import (
    L_PHI_GAIN,
    L_PHI_POLES,
    L_X,
    UNSTABLE_POLE_ABOUT,
    X_TICKS_ZEROS,
)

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


L_X_GAINS = "theory"
"""The gain set whose PI the thesis' L_X contains (ch. 15)."""
ORIGIN_TOL = 1e-9
"""Poles this close to 0 [1/s] are the double integrator at the origin."""


def _quadratic(pole: complex) -> tuple[float, float]:
    """``(b, c)`` of the factor ``s^2 + b s + c`` of a complex pair."""
    return -2.0 * pole.real, abs(pole) ** 2


def _l_x_parts(poles: list[complex]) -> tuple[int, list[float], list[tuple[float, float]]]:
    """Poles at the origin, the other real poles, the complex pairs' factors."""
    origin = sum(abs(p) < ORIGIN_TOL for p in poles)
    real = sorted((p.real for p in poles if abs(p) >= ORIGIN_TOL and p.imag == 0.0),
                  reverse=True)
    pairs = [_quadratic(p) for p in poles if p.imag > 0.0]
    return origin, real, pairs


def _thesis_l_x() -> tuple[list[float], list[float], list[tuple[float, float]]]:
    """The thesis' L_X zeros, real poles off the origin, quadratic factors (ch. 15)."""
    factors = L_X["den_factors"]
    real = [-f[1] for f in factors if len(f) == 2]
    pairs = [(f[1], f[2]) for f in factors if len(f) == 3 and f[2] != 0.0]
    return sorted(L_X["zeros"], reverse=True), real, pairs


def _nth(values: list[Any], i: int) -> Any:
    return values[i] if i < len(values) else None


def _l_x_rows(ctx: Context) -> list[list[Any]]:
    """L_X printed (ch. 15) against ours: gain, zeros, poles, quadratic factors."""
    ours = results.loops(ctx, L_X_GAINS)[0].x_from_phi_setpoint
    zeros = sorted((complex(z).real for z in ours.zeros), reverse=True)
    origin, real, pairs = _l_x_parts([complex(p) for p in ours.poles])
    t_zeros, t_real, t_pairs = _thesis_l_x()
    gain = L_X["gain"]
    rows: list[list[Any]] = [[f"{gain.label} (zeros-poles-gain form)", gain.value,
                              float(ours.gain)]]
    rows += [[f"L_X zero {i + 1} [1/s]", _nth(t_zeros, i), z] for i, z in enumerate(zeros)]
    rows.append(["L_X poles at s = 0 (count)", 2.0, float(origin)])
    rows += [[f"L_X real pole {i + 1} [1/s]", _nth(t_real, i), p] for i, p in enumerate(real)]
    for i, (b, c) in enumerate(pairs):
        t_b, t_c = _nth(t_pairs, i) or (None, None)
        rows += [[f"L_X complex pair {i + 1}: s coefficient of s^2 + b s + c", t_b, b],
                 [f"L_X complex pair {i + 1}: c = |pole|^2 [1/s^2]", t_c, c]]
    return [[*r, rel_error(r[2], r[1])] for r in rows]


def _l_x_text(ctx: Context) -> str:
    ours = results.loops(ctx, L_X_GAINS)[0].x_from_phi_setpoint
    zeros = sorted((complex(z) for z in ours.zeros), key=lambda z: -z.real)
    poles = sorted((complex(p) for p in ours.poles), key=lambda p: (-p.real, -p.imag))
    text = (f"L_X (pendolo) gain {ours.gain:.5g}, zeros {fmt_roots(zeros)}, "
            f"poles {fmt_roots(poles)}")
    if ctx.thesis:
        text += ("\nL_X (ch. 15)  = 4.9062e5 (s - 5.425)(s + 5.425)(s + 10.36) / "
                 "(s^2 (s + 10.59)(s^2 + 12.08 s + 4460))")
    return text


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


def _thesis_notes(ctx: Context, gain: float) -> list[str]:
    """What the comparison with ch. 15 says (thesis preset only)."""
    if not ctx.thesis:
        return []
    v_fit = ctx.params.motor.V_max * L_PHI_GAIN.value / gain
    return [paragraph(
        "The poles fix R_a = 24.9 Ohm (docs/thesis.md). The thesis' gain 27718 then needs a "
        f"full-scale voltage of {v_fit:.2f} V; the 24 V supply gives {gain:.0f} (+2 %). "
        "The motor keeps the structure of Phi/U and X/U (ch. 12, 'la stessa "
        "struttura'): its back-EMF acts as a damping about 133 times the cart's b.")]


def _l_x_note(ctx: Context) -> list[str]:
    if not ctx.thesis:
        return []
    return [paragraph("L_X's gain is Kp_Phi times that of X/PWM: 2.3 % above the thesis', "
                      "as L_Phi's is 2 %; its complex pair (the inner loop's closed-loop "
                      "poles) is 2 % off (|pole|^2 4563 against 4460).")]


def rig_section(ctx: Context) -> Section:
    """The motor, the complete plant L_Phi and L_X against ch. 15."""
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
        *_thesis_notes(ctx, gain),
        paragraph("L_X (ch. 15) is the plant seen by PID_X: cart ticks from the rod's "
                  "setpoint with the inner loop closed, C_Phi X/PWM / (1 + C_Phi L_Phi), "
                  f"here with the {L_X_GAINS} gains' PI (continuous); it does not contain "
                  "PID_X. Its zeros are those of X/PWM, +-sqrt(mgL/J), and the PI's -Ki/Kp; "
                  "its poles the double integrator of the cart and the inner loop's "
                  "closed-loop poles."),
        code(_l_x_text(ctx)),
        Table("l_x", cols, _l_x_rows(ctx),
              f"L_X(s) = X_ticks / Phi_setpoint, inner loop closed ({L_X_GAINS} gains)"),
        *_l_x_note(ctx),
    ]
    l_x = results.loops_doc(ctx, L_X_GAINS)["L_X"]
    return Section("The motor and the complete rig", parts, chapter="ch. 7-10, 12-13, 15",
                   commands=[ctx.command("model", "--rig", "--json"),
                             ctx.command("loops", "--gains", L_X_GAINS, "--json")],
                   data={"L_X": l_x}, key="plant")
