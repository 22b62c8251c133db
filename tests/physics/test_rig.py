"""The composed rig: bridge, motor, gearbox and cart-pendulum (thesis ch. 7-10)."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pendolo.params import preset
from pendolo.physics.cartpole import accelerations, accelerations_of, dynamics, energy, tap
from pendolo.physics.motor import back_emf_damping, effective_cartpole
from pendolo.physics.rig import (
    STATE_NAMES,
    coulomb_step,
    drive_force,
    dry_friction,
    rest_state,
    rig_current,
    rig_dynamics,
    rig_tap,
    state_size,
)

THESIS = preset()
ROTOR = replace(THESIS, motor=replace(THESIS.motor, J_m=1e-5, beta=2e-5))
INDUCTIVE = replace(ROTOR, motor=replace(ROTOR.motor, L_a=2e-3))

states4 = st.tuples(st.floats(-0.2, 0.2), st.floats(-3, 3), st.floats(-7, 7), st.floats(-20, 20))
duties = st.floats(-1.0, 1.0)


def test_one_state_layout_with_or_without_inductance():
    # [x, x_dot, theta, theta_dot, i_a] for every rig, so that rigs stack in one array
    assert STATE_NAMES == ("x", "x_dot", "theta", "theta_dot", "i_a")
    assert state_size(THESIS) == state_size(INDUCTIVE) == 5
    for p in (THESIS, ROTOR, INDUCTIVE):
        s0 = rest_state(p)
        assert s0.tolist() == [0.0, 0.0, np.pi, 0.0, 0.0]
        assert np.allclose(rig_dynamics(s0, 0.0, p), 0.0, atol=1e-12)   # upright equilibrium
    assert rest_state(THESIS, theta=0.0, x=0.1).tolist() == [0.1, 0.0, 0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 5\) \(or \(\.\.\., 4\) with "
                       r"L_a = 0\), got \(4,\) for L_a = 0\.002 H"):
        rig_dynamics([0, 0, 0, 0], 0.0, INDUCTIVE)
    with pytest.raises(ValueError, match=r"got \(3,\) for L_a = 0\.0 H"):
        rig_dynamics([0, 0, 0], 0.0, THESIS)
    with pytest.raises(TypeError, match="RigParams"):
        rig_dynamics([0, 0, 0, 0], 0.0, THESIS.cartpole)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown bridge"):
        rig_dynamics([0, 0, 0, 0], 0.0, THESIS, bridge="open")


@given(s=states4, i=st.floats(-2, 2), duty=duties, bridge=st.sampled_from(["brake", "coast"]))
def test_without_inductance_the_current_entry_is_a_placeholder(s, i, duty, bridge):
    # L_a = 0: the fifth entry is never read and does not move; the first four are the
    # cart-pendulum's 4-entry state's, bit for bit
    d5 = rig_dynamics([*s, i], duty, ROTOR, bridge=bridge)
    assert d5[4] == 0.0
    assert np.array_equal(d5[:4], rig_dynamics(s, duty, ROTOR, bridge=bridge))
    assert np.array_equal(rig_current([*s, i], duty, ROTOR, bridge=bridge),
                          rig_current(s, duty, ROTOR, bridge=bridge))
    assert np.array_equal(rig_tap([*s, i], 0.3, ROTOR), [*rig_tap(s, 0.3, ROTOR), i])


@given(s=states4, duty=duties, F_d=st.floats(-5, 5),
       bridge=st.sampled_from(["brake", "coast"]))
def test_rig_is_the_cartpole_under_the_motor_force(s, duty, F_d, bridge):
    # one motor law: the accelerations are the cart-pendulum's (rotor reflected) under
    # drive_force + F_d, to the last bit
    F = drive_force(s, duty, ROTOR, bridge=bridge) + F_d
    x_dd, th_dd = accelerations(s, F, effective_cartpole(ROTOR))
    d = rig_dynamics(s, duty, ROTOR, disturbance=F_d, bridge=bridge)
    assert d[1] == x_dd and d[3] == th_dd


@given(s=states4, duty=duties)
def test_thesis_rig_is_the_force_law(s, duty):
    # docs/model.md, L_a = J_m = beta = 0: F = (K tau_m / (r R_a)) (V_a - K tau_m x_d / r)
    mo = THESIS.motor
    F = mo.K * mo.tau_m / (mo.r * mo.R_a) * (mo.V_max * duty - mo.K * mo.tau_m * s[1] / mo.r)
    assert np.allclose(rig_dynamics(s, duty, THESIS), dynamics(s, F, THESIS.cartpole),
                       rtol=1e-12, atol=1e-9)
    assert float(drive_force(s, duty, THESIS)) == pytest.approx(F, rel=1e-12, abs=1e-12)


@given(s=states4, duty=duties)
def test_rotor_reflection_satisfies_the_rotor_equation(s, duty):
    # with the rotor's J_m and beta, the belt force F_b on the cart obeys the cart's own
    # Newton equation (physical M, b), and the rotor J_m w_d = K i - beta w - F_b r / tau_m
    p = ROTOR
    mo, cp = p.motor, p.cartpole
    _, x_d, th, th_d = s
    d = rig_dynamics(s, duty, p)
    x_dd, th_dd = d[1], d[3]
    F_b = ((cp.M + cp.m) * x_dd + cp.b * x_d - cp.m * cp.L * th_d**2 * np.sin(th)
           + cp.m * cp.L * th_dd * np.cos(th))                           # ch. 6 (5)
    G = mo.tau_m / mo.r
    w, w_d = G * x_d, G * x_dd
    i = float(rig_current(s, duty, p))
    assert mo.J_m * w_d == pytest.approx(mo.K * i - mo.beta * w - F_b / G, rel=1e-9, abs=1e-9)


@settings(max_examples=50)
@given(s=states4, i=st.floats(-2, 2), duty=duties, F_d=st.floats(-5, 5),
       bridge=st.sampled_from(["brake", "coast"]))
def test_power_balance(s, i, duty, F_d, bridge):
    # dE/dt = (F_motor + F_d) x_d - b_eff x_d^2 - eta th_d^2, E with the rotor's energy
    for p, state in ((ROTOR, np.array(s)), (INDUCTIVE, np.array([*s, i]))):
        cp = effective_cartpole(p)
        d = rig_dynamics(state, duty, p, disturbance=F_d, bridge=bridge)
        h = 1e-6
        E = [float(energy(state[:4] + sgn * h * d[:4], cp)) for sgn in (1, -1)]
        dE = (E[0] - E[1]) / (2 * h)
        F = float(drive_force(state, duty, p, bridge=bridge)) + F_d
        expected = F * s[1] - cp.b * s[1] ** 2 - cp.eta * s[3] ** 2
        assert dE == pytest.approx(expected, rel=1e-5, abs=1e-5)


def test_vectorised_like_dynamics():
    rng = np.random.default_rng(0)
    S = rng.uniform(-1, 1, (3, 2, 4)) * [0.1, 1, 4, 5]
    duty = rng.uniform(-1, 1, (2,))
    out = rig_dynamics(S, duty, ROTOR)
    assert out.shape == (3, 2, 4)
    for i in range(3):
        for j in range(2):
            assert np.allclose(out[i, j], rig_dynamics(S[i, j], duty[j], ROTOR))
    S5 = np.concatenate([S, rng.uniform(-1, 1, (3, 2, 1))], axis=-1)
    out5 = rig_dynamics(S5, duty, INDUCTIVE, bridge="coast")
    assert out5.shape == (3, 2, 5)
    assert np.allclose(out5[1, 0], rig_dynamics(S5[1, 0], duty[0], INDUCTIVE, bridge="coast"))
    assert rig_dynamics([0.0, 0.0, np.pi, 0.0], np.zeros(7), THESIS).shape == (7, 4)
    # rigs with and without inductance share one state array
    both = np.stack([rest_state(THESIS), rest_state(INDUCTIVE)])
    assert rig_dynamics(both, 0.0, THESIS).shape == rig_dynamics(both, 0.0, INDUCTIVE).shape


def test_duty_zero_brakes_and_coast_does_not():
    s = [0.0, 1.0, 0.0, 0.0]                              # hanging rod, cart at 1 m/s
    assert float(drive_force(s, 0.0, THESIS)) == pytest.approx(-back_emf_damping(THESIS.motor))
    assert float(drive_force(s, 0.0, THESIS, bridge="coast")) == 0.0
    assert float(rig_current(s, 0.9, THESIS, bridge="coast")) == 0.0


def test_current_state_drives_the_cart():
    s = np.array([0.0, 0.0, np.pi, 0.0, 0.5])
    d = rig_dynamics(s, 0.0, INDUCTIVE)
    mo = INDUCTIVE.motor
    assert d[4] == pytest.approx(-mo.R_a * 0.5 / mo.L_a)           # L di/dt = 0 - R i - 0
    assert float(drive_force(s, 0.0, INDUCTIVE)) == pytest.approx(mo.K * 0.5 * mo.tau_m / mo.r)


def test_rig_tap():
    s0 = rest_state(THESIS)
    assert np.allclose(rig_tap(s0, 1.0, THESIS)[:4], tap(s0[:4], 1.0, THESIS.cartpole))
    # x_dot jumps by J / q = 1.6904 m/s per N s (the B matrix, docs/model.md)
    assert rig_tap(s0, 1.0, THESIS)[1] == pytest.approx(1.69040, rel=1e-5)
    # the rotor turns with the cart: a heavier effective cart jumps less
    s = rig_tap(rest_state(INDUCTIVE), 1.0, INDUCTIVE)
    assert s[4] == 0.0 and 0 < s[1] < 1.69
    batch = rig_tap(np.tile(s0, (2, 1)), [1.0, -1.0], THESIS)
    assert batch[0, 1] == -batch[1, 1]


@pytest.mark.parametrize("bridge", ["brake", "coast"])
def test_inductance_to_zero_converges_to_algebraic_current(bridge):
    # L_a -> 0: the 5-state rig's trajectory approaches the 4-state one, error ~ L_a
    from pendolo.experiments import integrate_rig

    duty = 0.3
    y0 = rig_tap(rest_state(THESIS), 1.0, THESIS)
    ref = integrate_rig(THESIS, y0, 1.5, duty=duty, bridge=bridge, method="LSODA",
                        rtol=1e-10, atol=1e-12)
    errors = []
    # the smallest L_a the parameters allow is 1e-5 s of L_a / R_a, 0.249 mH with 24.9 Ohm
    for L_a in (1e-3, 2.5e-4):
        p = replace(THESIS, motor=replace(THESIS.motor, L_a=L_a))
        y5 = y0.copy()
        y5[4] = rig_current(y0, duty, THESIS, bridge=bridge)
        run = integrate_rig(p, y5, 1.5, duty=duty, bridge=bridge, method="LSODA",
                            rtol=1e-10, atol=1e-12)
        errors.append(np.max(np.abs(run.states[:, :4] - ref.states[:, :4])
                             / [1e-3, 1e-2, 1e-2, 1e-1]))
    assert errors[1] < 0.3 * errors[0]                   # first order in L_a: 0.25 (4x less)
    assert errors[1] < 5e-2                              # < 50 um, 0.5 mrad, ... (0.037)


DRY = replace(ROTOR, cartpole=replace(ROTOR.cartpole, F_c=0.1, v_c=0.01))


@given(s=states4, duty=duties, bridge=st.sampled_from(["brake", "coast"]))
def test_dry_friction_is_a_force_against_the_motion(s, duty, bridge):
    # the rig with F_c is the rig without it plus the force -F_c tanh(x_d / v_c) on the
    # cart: the same as a disturbance of that size (docs/model.md)
    F_dry = -0.1 * np.tanh(s[1] / 0.01)
    assert np.allclose(rig_dynamics(s, duty, DRY, bridge=bridge),
                       rig_dynamics(s, duty, ROTOR, bridge=bridge, disturbance=F_dry),
                       rtol=1e-12, atol=1e-12)
    assert float(dry_friction(s[1], DRY)) == pytest.approx(-F_dry, abs=1e-15)


def test_zero_dry_friction_changes_no_bit():
    # F_c = 0 (the default) subtracts an exact 0.0: the viscous model's numbers, bit for
    # bit, in the order the rig computed them before it had dry friction
    rng = np.random.default_rng(1)
    S = rng.uniform(-1, 1, (200, 4)) * [0.1, 2, 4, 10]
    duty = rng.uniform(-1.2, 1.2, 200)
    mo = THESIS.motor
    omega = S[:, 1] * mo.tau_m / mo.r
    i_a = (mo.V_max * np.clip(duty, -1, 1) - mo.K * omega) / mo.R_a
    F = mo.K * i_a * mo.tau_m / mo.r + 0.0
    x_dd, th_dd = accelerations_of(S[:, 1], S[:, 2], S[:, 3], F, *(
        getattr(THESIS.cartpole, k) for k in ("M", "m", "L", "J", "g", "b", "eta")))
    d = rig_dynamics(S, duty, THESIS)
    assert np.array_equal(d[:, 1], x_dd) and np.array_equal(d[:, 3], th_dd)


@settings(max_examples=50)
@given(s=states4, duty=duties, bridge=st.sampled_from(["brake", "coast"]))
def test_power_balance_with_dry_friction(s, duty, bridge):
    # dE/dt = F_motor x_d - b_eff x_d^2 - F_c tanh(x_d / v_c) x_d: dry friction only
    # takes energy out, at the rate its force times the speed
    cp = effective_cartpole(DRY)
    d = rig_dynamics(s, duty, DRY, bridge=bridge)
    h = 1e-6
    E = [float(energy(np.array(s) + sgn * h * d, cp)) for sgn in (1, -1)]
    dE = (E[0] - E[1]) / (2 * h)
    F = float(drive_force(s, duty, DRY, bridge=bridge))
    expected = F * s[1] - cp.b * s[1] ** 2 - float(dry_friction(s[1], DRY)) * s[1]
    assert dE == pytest.approx(expected, rel=1e-5, abs=1e-5)
    assert float(dry_friction(s[1], DRY)) * s[1] >= 0.0


def test_coulomb_step_resolves_the_tanh():
    assert coulomb_step(THESIS) == math.inf                          # no dry friction
    p = replace(THESIS, cartpole=replace(THESIS.cartpole, F_c=0.1))
    # stall force 17.54 N (+ 0.1 N) through J/q = 1.6904 1/kg: 29.8 m/s^2, and
    # 0.01 m/s of it takes 0.335 ms; the slope's rate 10 N s/m * 1.69 needs only 17.7 ms
    assert coulomb_step(p) == pytest.approx(0.01 / (17.64 * 1.6904), rel=2e-3)
    assert coulomb_step(p, duty_max=0.1) == pytest.approx(0.01 / (1.854 * 1.6904), rel=2e-3)
    stiff = replace(THESIS, cartpole=replace(THESIS.cartpole, F_c=5.0, v_c=1e-4))
    rate = 5.0 / 1e-4 * 1.6904
    assert coulomb_step(stiff, duty_max=0.0) == pytest.approx(0.3 / rate, rel=1e-4)
