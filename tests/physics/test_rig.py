"""The composed rig: bridge, motor, gearbox and cart-pendulum (SPEC §4, thesis ch. 9-10)."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pendolo.params import preset
from pendolo.physics.cartpole import dynamics, energy, tap
from pendolo.physics.motor import back_emf_damping, effective_cartpole
from pendolo.physics.rig import (
    drive_force,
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


def test_state_size_and_rest():
    assert state_size(THESIS) == 4 and state_size(INDUCTIVE) == 5
    for p in (THESIS, ROTOR, INDUCTIVE):
        s0 = rest_state(p)
        assert s0.tolist()[:4] == [0.0, 0.0, np.pi, 0.0]
        assert np.allclose(rig_dynamics(s0, 0.0, p), 0.0, atol=1e-12)   # upright equilibrium
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 5\) for L_a = 0\.002 H"):
        rig_dynamics([0, 0, 0, 0], 0.0, INDUCTIVE)
    with pytest.raises(TypeError, match="RigParams"):
        rig_dynamics([0, 0, 0, 0], 0.0, THESIS.cartpole)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown bridge"):
        rig_dynamics([0, 0, 0, 0], 0.0, THESIS, bridge="open")


@given(s=states4, duty=duties)
def test_thesis_rig_is_the_spec_force_law(s, duty):
    # SPEC §4, L_a = J_m = beta = 0: F = (K tau_m / (r R_a)) (V_a - K tau_m x_d / r)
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
           + cp.m * cp.L * th_dd * np.cos(th))                           # SPEC §3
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
    assert np.allclose(rig_tap(s0, 1.0, THESIS), tap(s0, 1.0, THESIS.cartpole))
    # x_dot jumps by J / q = 1.6904 m/s per N s (SPEC §3, the B matrix)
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
    for L_a in (1e-4, 1e-5):
        p = replace(THESIS, motor=replace(THESIS.motor, L_a=L_a))
        y5 = np.append(y0, rig_current(y0, duty, THESIS, bridge=bridge))
        run = integrate_rig(p, y5, 1.5, duty=duty, bridge=bridge, method="LSODA",
                            rtol=1e-10, atol=1e-12)
        errors.append(np.max(np.abs(run.states[:, :4] - ref.states) / [1e-3, 1e-2, 1e-2, 1e-1]))
    assert errors[1] < 0.2 * errors[0]                              # first order in L_a
    assert errors[1] < 1e-2                                         # < 10 um, 0.1 mrad, ...
