"""An independent rig simulator for identification tests, sharing no code with pendolo.

The equations are written out here from the thesis (ch. 6, 8-10) and docs/model.md, not
imported: the cart-pendulum's Newton form, the DC motor with ``L_a = 0`` (algebraic
current), the H-bridge with an optional dead band, the disabled bridge as freewheel diodes,
and the cart's dry friction in the smooth form the parameters document,
``F_c tanh(x_dot / v_c)``. scipy's ``solve_ivp`` (DOP853, tight tolerances) integrates each
segment of constant duty; the counts are whole ticks of the encoders' scales after Gaussian
noise, in the CSV format ``pendolo identify rig`` reads.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

# thesis ch. 11 and docs/model.md, written out (the parameter defaults must agree)
M, m, L, I, g = 0.564, 0.110, 0.25, 2.3e-3, 9.81          # kg, kg, m, kg m^2, m/s^2
K, TAU, R = 0.091, 3.0, 0.015                             # V s/rad, gear, pulley m
TICKS_PER_M = 39540 / 0.39                                 # cart encoder (ch. 11)
TICKS_PER_RAD = 2000 / (2 * math.pi)                       # rod encoder, 500 lines x4

# (rows of 10 ms, duty in units of the amplitude, bridge): rest, steps, coasts, doublet
SCHEDULE = ((20, 0.0, "brake"), (30, 1.0, "brake"), (40, 0.0, "coast"),
            (60, -1.0, "brake"), (40, 0.0, "coast"), (30, 1.0, "brake"),
            (30, 0.0, "brake"), (15, 2.0, "brake"), (15, -2.0, "brake"), (30, 0.0, "brake"))


@dataclass(frozen=True)
class Truth:
    """The rig a log is made with."""

    R_a: float = 18.0          # Ohm
    b: float = 0.25            # N s/m
    V_max: float = 22.0        # V
    F_c: float = 0.0           # N, dry friction
    v_c: float = 0.01          # m/s, its smoothing speed
    dead_band: float = 0.0     # duty below which the bridge gives 0 V


def _derivative(y, duty, coast, p):
    x_d, th, th_d = y[1], y[2], y[3]
    omega = x_d * TAU / R                                   # rotor speed
    if coast:                                               # terminals float on the diodes
        V = min(max(K * omega, -p.V_max), p.V_max)
    else:
        d = min(max(duty, -1.0), 1.0)
        V = p.V_max * math.copysign(max(abs(d) - p.dead_band, 0.0) / (1 - p.dead_band), d)
    i = (V - K * omega) / p.R_a                             # L_a = 0
    F = K * i * TAU / R - p.b * x_d - p.F_c * math.tanh(x_d / p.v_c)
    J = I + m * L**2
    # (M + m) x_dd + m L cos th_dd - m L th_d^2 sin = F;  m L cos x_dd + J th_dd = -m g L sin
    A = [[M + m, m * L * math.cos(th)], [m * L * math.cos(th), J]]
    rhs = [F + m * L * th_d**2 * math.sin(th), -m * g * L * math.sin(th)]
    x_dd, th_dd = np.linalg.solve(A, rhs)
    return [x_d, x_dd, th_d, th_dd]


@dataclass(frozen=True)
class Run:
    """A simulated open-loop run: the rows of a log before the encoders read it."""

    t: np.ndarray
    duty: np.ndarray
    coast: np.ndarray
    states: np.ndarray          # [x, x_dot, theta, theta_dot] at each t, theta 0 hanging


def run(truth: Truth | None = None, *, amplitude: float = 0.1, sample: float = 0.01,
        schedule=SCHEDULE) -> Run:
    """Simulate the schedule from rest, rod hanging, the duty held between rows."""
    truth = Truth() if truth is None else truth
    y = np.zeros(4)
    states, duty, coast = [y], [], []
    for rows, level, bridge in schedule:
        d = level * amplitude if bridge == "brake" else 0.0
        t_end = rows * sample
        sol = solve_ivp(lambda t, s, d=d, c=bridge == "coast": _derivative(s, d, c, truth),
                        (0.0, t_end), y, method="DOP853", rtol=1e-11, atol=1e-13,
                        t_eval=sample * np.arange(1, rows + 1))
        assert sol.success, sol.message
        states.extend(sol.y.T)
        y = sol.y[:, -1]
        duty += [d] * rows
        coast += [bridge == "coast"] * rows
    duty.append(0.0)                                        # the last reading
    coast.append(False)
    return Run(sample * np.arange(len(duty)), np.array(duty), np.array(coast),
               np.array(states))


def log_csv(r: Run, *, noise: float, seed: int, zero_x: float = 1234.4,
            zero_phi: float = -1000.3) -> str:
    """The run as a rig log: whole ticks of position + N(0, noise^2), any zero."""
    rng = np.random.default_rng(seed)
    x = np.floor(r.states[:, 0] * TICKS_PER_M + zero_x + noise * rng.standard_normal(len(r.t)))
    phi = np.floor(r.states[:, 2] * TICKS_PER_RAD + zero_phi
                   + noise * rng.standard_normal(len(r.t)))
    rows = [f"{t:.4f},{d:.6g},{'coast' if c else 'brake'},{int(a)},{int(b)}"
            for t, d, c, a, b in zip(r.t, r.duty, r.coast, x, phi, strict=True)]
    return "t,duty,bridge,x_ticks,phi_ticks\n" + "\n".join(rows) + "\n"
