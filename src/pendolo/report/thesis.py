"""What the thesis printed: values with their chapter, errata.

Every number here is copied from the thesis ("Il Pendolo Inverso", 2017) as printed
(docs/thesis.md lists them beside pendolo's); the chapter is given beside each. The report
compares its own results with these and shows the comparison only for the ``thesis``
parameter preset.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = [
    "CLOSED_LOOP_CLAIM",
    "ERRATA",
    "LINEAR",
    "L_PHI_GAIN",
    "L_PHI_POLES",
    "L_X",
    "OPEN_LOOP",
    "OPEN_POINTS",
    "PARAMETER_SOURCES",
    "UNSTABLE_POLE_ABOUT",
    "X_TICKS_ZEROS",
    "Printed",
]


@dataclass(frozen=True)
class Printed:
    """One value as the thesis prints it."""

    label: str
    value: float
    source: str


# ch. 12, "Verifica delle funzioni di trasferimento" : Phi/U raw and monic, X/U
LINEAR = {
    "q": Printed("q = (M + m) J - m^2 L^2 [kg^2 m^2]", 5.4277e-3, "ch. 12"),
    "bJ": Printed("b J, raw s^2 coefficient of Phi/U's denominator", 9.175e-4, "ch. 12"),
    "raw_num": Printed("Phi/U raw numerator m L [kg m]", 0.0275, "ch. 12"),
    "raw_den1": Printed("Phi/U raw denominator, s coefficient", -0.182, "ch. 12"),
    "raw_den0": Printed("Phi/U raw denominator, s^0 coefficient", -0.027, "ch. 12"),
    "num": Printed("Phi/U monic numerator", 5.07, "ch. 12"),
    "den2": Printed("Phi/U monic denominator, s^2 coefficient", 0.17, "ch. 12"),
    "den1": Printed("Phi/U monic denominator, s coefficient", -33.53, "ch. 12"),
    "den0": Printed("Phi/U monic denominator, s^0 coefficient", -4.97, "ch. 12"),
    "x_num2": Printed("X/U numerator, s^2 coefficient", 1.69, "ch. 12"),
    "x_num0": Printed("X/U numerator, s^0 coefficient", -49.7, "ch. 12"),
}

# ch. 15: L_Phi(s) = 27718 s / ((s + 22.85)(s + 5.308)(s - 5.498))
L_PHI_GAIN = Printed("L_Phi gain [ticks per unit duty]", 27718.0, "ch. 15")
L_PHI_POLES = (Printed("L_Phi unstable pole [1/s]", 5.498, "ch. 15"),
               Printed("L_Phi stable pole [1/s]", -5.308, "ch. 15"),
               Printed("L_Phi fast pole [1/s]", -22.85, "ch. 15"))
"""By decreasing real part, as ``pendolo model`` lists poles."""
# ch. 12: "un polo positivo in circa 5,5 rad/s" (of the complete plant)
UNSTABLE_POLE_ABOUT = Printed("unstable pole of the complete plant, 'circa 5,5 rad/s' [1/s]",
                              5.5, "ch. 12")

# ch. 15, in L_X: the zeros of X_ticks/PWM, +-5.42
X_TICKS_ZEROS = Printed("X_ticks/PWM zeros, +-", 5.42, "ch. 15")

# ch. 15: L_X(s) = 4.9062e5 (s - 5.425)(s + 5.425)(s + 10.36)
#                             / (s^2 (s + 10.59)(s^2 + 12.08 s + 4460))
# For the loop-design section (pendolo.design.loops), not yet in the report.
L_X: dict[str, Any] = {
    "gain": Printed("L_X gain", 4.9062e5, "ch. 15"),
    "zeros": (5.425, -5.425, -10.36),
    "den_factors": ((1.0, 0.0, 0.0), (1.0, 10.59), (1.0, 12.08, 4460.0)),
}

# ch. 12: the open-loop response to the tap
OPEN_LOOP = {
    "final_phi_deg": Printed("final rod angle, hanging: pi from the start [deg]", 180.0,
                             "ch. 12"),
    "cart_displacement_m": Printed("cart displacement, 'circa 7,5 cm' [m]", 0.075, "ch. 12"),
}

# ch. 15: the simulated closed loop after the tap, "misure coi cursori"
CLOSED_LOOP_CLAIM = {
    "phi_settle_s": Printed("the pendulum settles in about 1 s", 1.0, "ch. 15"),
    "x_settle_s": Printed("the cart returns to its start in about 10 s", 10.0, "ch. 15"),
}

# where each parameter of the thesis preset comes from: (status, source); docs/thesis.md
PARAMETER_SOURCES: dict[str, tuple[str, str]] = {
    "cartpole.M": ("thesis", "ch. 11: 0.212 + 0.277 + 0.075 (printed 0.75, an erratum)"),
    "cartpole.m": ("thesis", "ch. 11"),
    "cartpole.L": ("thesis", "ch. 11"),
    "cartpole.I": ("thesis", "ch. 11: m l^2 / 3 with l = 0.25 m, rounded"),
    "cartpole.g": ("thesis", "ch. 11 (unit misprinted, an erratum)"),
    "cartpole.b": ("thesis", "ch. 11"),
    "cartpole.eta": ("neglected", "not in the model of the thesis (ch. 6 discusses it)"),
    "cartpole.F_c": ("neglected", "not in the thesis, whose cart friction is viscous only "
                                  "(ch. 6, 11); pendolo's default: none"),
    "cartpole.v_c": ("assumed", "pendolo's smoothing speed of the dry friction (used only "
                                "when F_c > 0)"),
    "motor.K": ("thesis", "ch. 9, measured: 23.7 V at 259.2 rad/s"),
    "motor.R_a": ("inferred", "fixed by the three poles of L_Phi (docs/thesis.md)"),
    "motor.L_a": ("neglected", "L_Phi has three poles, not four (docs/thesis.md)"),
    "motor.J_m": ("neglected", "neglected by the thesis (ch. 9)"),
    "motor.beta": ("neglected", "neglected by the thesis (ch. 9)"),
    "motor.tau_m": ("thesis", "ch. 9, 11"),
    "motor.r": ("thesis", "ch. 9, 11"),
    "motor.V_max": ("inferred", "the 24 V supply (ch. 16); 23.5 V fits the gain (docs/thesis.md)"),
    "motor.dead_band": ("assumed", "not in the thesis; pendolo's default: none"),
    "sensors.ticks_per_rev": ("thesis", "ch. 9, 11: 500 lines x4"),
    "sensors.rail_length": ("thesis", "ch. 11"),
    "sensors.rail_ticks": ("thesis", "ch. 11"),
    "sensors.switch_inset": ("assumed", "not in the thesis; pendolo's default: at the stops"),
    "sensors.switch_debounce": ("assumed", "not in the thesis (RC filter, ch. 16)"),
    "timing.T_s": ("inferred", "ch. 16 says 'a few milliseconds'; pendolo assumes 5 ms"),
}

# docs/thesis.md, "Errata": (chapter, what is printed and what it should be)
ERRATA: tuple[tuple[str, str], ...] = (
    ("ch. 6", "In the compact model's state form, 'm L x4 cos x3' should be "
              "'m L x4_dot cos x3'; one intermediate line of the torque balance keeps a "
              "'- m L^2 theta_d^2' term that in fact cancels."),
    ("ch. 6, 11", "I = m l^2 / 3 is used as the inertia about the centre of mass with "
                  "L = 0.25 m the pivot-to-centre distance: consistent for a uniform rod "
                  "of length 2L = 0.5 m (I_cm = m (2L)^2 / 12), the convention of "
                  "Gymnasium's CartPole, where 'length' is half the pole."),
    ("ch. 8", "The electrical time constant is printed R_a / L_a; it is L_a / R_a."),
    ("ch. 9", "K = V_a / Omega_0 = 23.7 / 259.201 = 0.0914 V s/rad is used rounded, as "
              "0.091 (0.5 %)."),
    ("ch. 11", "M_perno is printed 0.75 kg; the sum 0.564 kg needs 0.075 kg."),
    ("ch. 11", "g is given in N m^2/kg^2 (the unit of G); it is 9.81 m/s^2."),
    ("ch. 12", "The monic Phi/U denominator prints -33.53 s, normalised from the rounded "
               "-0.182; unrounded it is -33.50 s (0.1 %)."),
    ("ch. 12", "The cart stops about 7.5 cm away after the open-loop tap 'because of the "
               "friction coefficient b'; in the model it is the shorted motor's back-EMF "
               "(13.3 N s/m) that stops it: b = 0.1 N s/m alone would let it run 10 m."),
    ("ch. 15", "The phase of L_Phi is written with atan(w/5.508) and atan(w/5.598), and with "
               "the PI with atan(w/5.508): the poles are 5.308 and 5.498."),
    ("ch. 15", "The static gain of the loop with the PI is printed K_B = 27718 Ki / "
               "(22.85 * 3.308 * (-5.498)) = -66.7 Ki; with the pole 5.308 it is -41.6 Ki."),
    ("ch. 15", "The mass-distribution argument mixes a point mass at the tip (torque "
               "m g d sin(alpha)) with a uniform rod's inertia about its end (m d^2 / 3), "
               "giving alpha_dd = 3 (g/d) sin(alpha). A tip mass gives (g/d) sin(alpha), "
               "a uniform rod (3 g / (2 d)) sin(alpha); the conclusion (longer, "
               "tip-heavy rods are easier to balance) holds."),
    ("ch. 19", "LQG is described as an 'optimal filter (LQR)' plus an 'optimal regulator "
               "(Kalman filter)': the names are swapped; LQR is the optimal regulator, the "
               "Kalman filter the optimal estimator."),
)

# docs/model.md, "Open points": inconsistencies the thesis leaves open
OPEN_POINTS: tuple[tuple[str, str], ...] = (
    ("ch. 9, 11", "The cart encoder's scale, 39540 ticks / 0.39 m = 101385 ticks/m, does not "
                  "match a 2000-tick encoder on the motor through tau_m = 3 and r = 0.015 m "
                  "(63662 ticks/m, ratio 1.59): the motor encoder is not 2000 ticks/rev "
                  "(3185 would fit), or r or tau_m differ. pendolo uses the measured 39540."),
    ("ch. 16", "Where the limit switches trip and how far the end stops are beyond them is "
               "not given; pendolo puts both at the rail ends."),
    ("ch. 18", "Whether the printed integral and derivative gains are scaled by the sample "
               "period is not stated (docs/thesis.md); the report's closed loop reads them as "
               "continuous-time gains."),
)
