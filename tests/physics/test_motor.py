"""The DC motor, the H-bridge and the gearbox (thesis ch. 7-9)."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pendolo.params import MotorParams, preset
from pendolo.physics.motor import (
    armature_current,
    armature_voltage,
    back_emf_damping,
    bridge_gain,
    bridge_voltage,
    effective_cartpole,
    force_per_volt,
    motor_dynamics,
    reflected_damping,
    reflected_mass,
    speed_over_voltage,
    steady_state,
    steady_state_speed,
    time_constants,
)

# a motor with every term of ch. 8 present (the thesis neglects L_a, J_m, beta)
FULL = MotorParams(L_a=2e-3, J_m=5e-6, beta=2e-5)

volts = st.floats(-30.0, 30.0)
torques = st.floats(-0.05, 0.05)
betas = st.floats(0.0, 1e-3)


def test_steady_state_speed_thesis():
    # ch. 9: Omega_0 = K V_a / (K^2 + R_a beta) ~ V_a / K; 23.7 V with K = 0.091 V s/rad
    m = MotorParams()
    assert steady_state_speed(23.7, m) == pytest.approx(23.7 / 0.091, rel=1e-12)
    # the thesis' 259.201 rad/s gives K_e = 23.7 / 259.201 = 0.0914, printed 0.091
    K_e = 23.7 / 259.201
    assert K_e == pytest.approx(m.K, rel=5e-3)


@given(V=volts, beta=betas)
def test_steady_state_speed_closed_form(V, beta):
    m = replace(FULL, beta=beta)
    expected = m.K * V / (m.K**2 + m.R_a * beta)
    assert float(steady_state_speed(V, m)) == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert steady_state(V, m).omega == pytest.approx(expected, rel=1e-12, abs=1e-12)


@given(V=volts, beta=betas, C_r=torques)
def test_steady_state_power_balance(V, beta, C_r):
    # electrical in V i = mechanical out C_m omega + copper losses R i^2 (L di/dt = 0)
    m = replace(FULL, beta=beta)
    ss = steady_state(V, m, load_torque=C_r)
    P_in = V * ss.i_a
    assert P_in == pytest.approx(ss.torque * ss.omega + m.R_a * ss.i_a**2, rel=1e-9, abs=1e-9)
    # and the shaft power goes to friction and load: C_m omega = beta omega^2 + C_r omega
    assert ss.torque * ss.omega == pytest.approx(beta * ss.omega**2 + C_r * ss.omega,
                                                 rel=1e-9, abs=1e-9)
    # a steady state is a zero of the dynamics
    d = motor_dynamics([ss.omega, ss.i_a], V, m, load_torque=C_r)
    assert np.allclose(d, 0.0, atol=1e-9)


@given(w=st.floats(-400, 400), i=st.floats(-2, 2), V=volts, C_r=torques)
def test_instantaneous_power_balance(w, i, V, C_r):
    # V i = R i^2 + L i di/dt + K i omega   and   K i omega = J omega w_d + beta w^2 + C_r w
    m = FULL
    w_d, i_d = motor_dynamics([w, i], V, m, load_torque=C_r)
    assert V * i == pytest.approx(m.R_a * i**2 + m.L_a * i * i_d + m.K * i * w,
                                  rel=1e-9, abs=1e-9)
    assert m.K * i * w == pytest.approx(m.J_m * w * w_d + m.beta * w**2 + C_r * w,
                                        rel=1e-9, abs=1e-9)


def test_motor_settles_to_steady_state():
    from scipy.integrate import solve_ivp

    m, V, C_r = FULL, 12.0, 0.01
    sol = solve_ivp(lambda t, y: motor_dynamics(y, V, m, load_torque=C_r), (0, 1.0),
                    [0.0, 0.0], method="LSODA", rtol=1e-10, atol=1e-12)
    ss = steady_state(V, m, load_torque=C_r)
    assert sol.y[:, -1] == pytest.approx([ss.omega, ss.i_a], rel=1e-6)


def test_algebraic_current_motor():
    m = replace(FULL, L_a=0.0)
    w = np.array([[0.0], [100.0]])
    d = motor_dynamics(w, 10.0, m)
    i = armature_current(10.0, w[:, 0], m)
    assert d.shape == (2, 1)
    assert np.allclose(d[:, 0], (m.K * i - m.beta * w[:, 0]) / m.J_m)
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 1\)"):
        motor_dynamics([0.0, 0.0], 1.0, m)
    with pytest.raises(ValueError, match="J_m > 0"):
        motor_dynamics([0.0], 1.0, MotorParams())


def test_speed_over_voltage():
    tf = speed_over_voltage(FULL)
    # DC gain is the steady-state speed per volt (final-value theorem, ch. 9)
    assert float(np.real(tf.dcgain())) == pytest.approx(float(steady_state_speed(1.0, FULL)))
    den = np.asarray(tf.den[0][0], dtype=float)
    m = FULL
    expected = [m.L_a * m.J_m, m.R_a * m.J_m + m.L_a * m.beta, m.K**2 + m.R_a * m.beta]
    assert np.allclose(den, expected, rtol=1e-12)
    # the thesis' motor (L_a = J_m = beta = 0) is a constant 1/K
    thesis = speed_over_voltage(MotorParams())
    assert float(np.real(thesis.dcgain())) == pytest.approx(1.0 / 0.091)
    assert len(thesis.poles()) == 0


def test_time_constants():
    m = FULL
    tc = time_constants(m)
    assert tc.electrical == pytest.approx(m.L_a / m.R_a)   # ch. 8 erratum: L_a/R_a, not R_a/L_a
    assert tc.mechanical == pytest.approx(m.R_a * m.J_m / (m.K**2 + m.R_a * m.beta))
    # well separated, the two poles sit near -1/tau_e and -1/tau_mech
    poles = np.sort(np.real(speed_over_voltage(m).poles()))
    assert poles[0] == pytest.approx(-1 / tc.electrical, rel=0.05)
    assert poles[1] == pytest.approx(-1 / tc.mechanical, rel=0.05)
    # the thesis' cart as the load: (M + m)(r/tau_m)^2 at the rotor, about 50 ms
    p = preset()
    G = p.motor.r / p.motor.tau_m
    loaded = time_constants(p.motor, J_load=(p.cartpole.M + p.cartpole.m) * G**2,
                            beta_load=p.cartpole.b * G**2)
    assert loaded.electrical == 0.0
    assert loaded.mechanical == pytest.approx(
        (p.cartpole.M + p.cartpole.m) / (p.cartpole.b + back_emf_damping(p.motor)))


def test_cart_coupling_thesis_numbers():
    m = MotorParams()
    # docs/model.md: damping K^2 tau_m^2 / (r^2 R_a) and F = (K tau_m / (r R_a)) V at stall
    assert back_emf_damping(m) == pytest.approx(0.091**2 * 9 / (0.015**2 * 24.9))
    assert back_emf_damping(m) == pytest.approx(13.3028, rel=1e-5)
    assert force_per_volt(m) * m.V_max == pytest.approx(17.5422, rel=1e-5)
    assert reflected_mass(m) == 0.0 and reflected_damping(m) == 0.0


def test_effective_cartpole():
    p = preset()
    p = replace(p, motor=replace(p.motor, J_m=1e-5, beta=2e-5))
    G2 = (p.motor.tau_m / p.motor.r) ** 2
    eff = effective_cartpole(p)
    assert np.isclose(eff.M, p.cartpole.M + 1e-5 * G2)            # J_m (tau_m/r)^2
    assert eff.b == pytest.approx(p.cartpole.b + 2e-5 * G2)       # beta (tau_m/r)^2
    assert (eff.m, eff.L, eff.I, eff.g, eff.eta) == (
        p.cartpole.m, p.cartpole.L, p.cartpole.I, p.cartpole.g, p.cartpole.eta)
    assert effective_cartpole(p) is eff                            # cached
    assert effective_cartpole(preset()) == preset().cartpole       # thesis: nothing added
    with pytest.raises(TypeError, match="RigParams"):
        effective_cartpole(p.cartpole)  # type: ignore[arg-type]


def test_bridge_voltage_saturation_and_dead_band():
    m = MotorParams()
    assert bridge_voltage([-3.0, -1.0, 0.0, 0.25, 1.0, 7.0], m).tolist() == [
        -24.0, -24.0, 0.0, 6.0, 24.0, 24.0]
    db = replace(m, dead_band=0.1)
    V = bridge_voltage([0.0, 0.05, -0.1, 0.55, 1.0, -1.0], db)
    assert V.tolist() == pytest.approx([0.0, 0.0, 0.0, 12.0, 24.0, -24.0])


@given(d=st.floats(-2.0, 2.0), d0=st.floats(0.0, 0.5))
def test_bridge_voltage_invariants(d, d0):
    m = MotorParams(dead_band=d0)
    V = float(bridge_voltage(d, m))
    assert abs(V) <= m.V_max
    assert float(bridge_voltage(-d, m)) == -V                      # odd
    assert V * d >= 0.0                                            # same sign as the duty
    if abs(d) <= d0:
        assert V == 0.0
    assert float(bridge_voltage(min(d + 1e-3, 2.0), m)) >= V       # monotone


@given(d=st.floats(-1.2, 1.2), d0=st.sampled_from([0.0, 0.1]))
def test_bridge_gain_is_the_slope(d, d0):
    m = MotorParams(dead_band=d0)
    h = 1e-7
    if min(abs(abs(d) - 1.0), abs(abs(d) - d0)) < 10 * h:          # away from the kinks
        return
    fd = (bridge_voltage(d + h, m) - bridge_voltage(d - h, m)) / (2 * h)
    assert float(bridge_gain(d, m)) == pytest.approx(float(fd), rel=1e-6, abs=1e-6)


def test_armature_voltage_modes():
    m = MotorParams()
    # brake: duty 0 is 0 V across a shorted armature, so back-EMF drives a braking current
    w = 200.0
    V = armature_voltage(0.0, w, m, bridge="brake")
    assert float(V) == 0.0
    assert float(armature_current(V, w, m)) == pytest.approx(-m.K * w / m.R_a)
    # coast: no current while the back-EMF stays below the supply ...
    V = armature_voltage(0.7, w, m, bridge="coast")
    assert float(armature_current(V, w, m)) == 0.0
    # ... and the freewheel diodes return current to the supply above it
    w_fast = 2 * m.V_max / m.K
    i = float(armature_current(armature_voltage(0.0, w_fast, m, bridge="coast"), w_fast, m))
    assert i == pytest.approx((m.V_max - m.K * w_fast) / m.R_a)
    assert i < 0
    assert armature_voltage([0.0, 0.5], 0.0, m, bridge="coast").shape == (2,)
    with pytest.raises(ValueError, match="unknown bridge 'off'; expected one of"):
        armature_voltage(0.0, 0.0, m, bridge="off")
