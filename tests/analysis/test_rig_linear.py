"""The rig's linear model, PWM to ticks, against docs/thesis.md (thesis ch. 12, 15)."""

import json
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pendolo.analysis.linear import transfer_functions
from pendolo.analysis.rig_linear import (
    RIG_TF_KEYS,
    rig_jacobians,
    rig_linearize,
    rig_transfer_functions,
)
from pendolo.params import params_from_mapping, preset
from pendolo.physics.motor import back_emf_damping, force_per_volt
from pendolo.physics.rig import rig_dynamics

THESIS = preset()
ROTOR = replace(THESIS, motor=replace(THESIS.motor, J_m=1e-5, beta=2e-5, dead_band=0.05))
INDUCTIVE = replace(ROTOR, motor=replace(ROTOR.motor, L_a=2e-3))


def real_roots(pairs):
    z = np.array([complex(re, im) for re, im in pairs])
    assert np.allclose(z.imag, 0.0)
    return z.real


@pytest.fixture(scope="module")
def tfs():
    return rig_transfer_functions(THESIS)


def test_l_phi_reproduces_the_thesis(tfs):
    L = tfs["phi_ticks_over_pwm"]
    # thesis ch. 15: L_Phi = 27718 s / ((s + 22.85)(s + 5.308)(s - 5.498))
    assert real_roots(L["poles"]) == pytest.approx([5.498, -5.308, -22.85], rel=5e-3)
    assert L["gain"] == pytest.approx(27718, rel=0.03)
    # docs/thesis.md, R_a = 24.9 Ohm and V_max = 24 V: -22.846, +5.4957, -5.3057, gain 28291
    assert real_roots(L["poles"]) == pytest.approx([5.4957, -5.3057, -22.846], rel=1e-4)
    assert L["gain"] == pytest.approx(28291, rel=1e-4)
    assert real_roots(L["zeros"]) == pytest.approx([0.0], abs=1e-9)
    assert L["den"][0] == 1.0 and len(L["den"]) == 4                 # three poles, monic
    assert L["num"] == pytest.approx([L["gain"], 0.0], abs=1e-6)


def test_gain_27718_needs_about_23_5_volts():
    p = replace(THESIS, motor=replace(THESIS.motor, V_max=23.5))
    assert rig_transfer_functions(p)["phi_ticks_over_pwm"]["gain"] == pytest.approx(27718,
                                                                                    rel=1e-3)


def test_x_ticks_over_pwm(tfs):
    X = tfs["x_ticks_over_pwm"]
    # zeros +-sqrt(m g L / J) = +-5.4225 (thesis ch. 15, "+-5.42"); poles of L_Phi and 0
    assert real_roots(X["zeros"]) == pytest.approx([5.4225, -5.4225], rel=1e-4)
    assert real_roots(X["poles"]) == pytest.approx([5.4957, 0.0, -5.3057, -22.846],
                                                   rel=1e-4, abs=1e-9)
    assert X["den"][0] == 1.0


def test_matches_the_force_model_with_motor_damping(tfs):
    # L_Phi = ticks/rad * (K tau_m V_max / (r R_a)) * Phi/U with b + K^2 tau_m^2/(r^2 R_a)
    cp = replace(THESIS.cartpole, b=THESIS.cartpole.b + back_emf_damping(THESIS.motor))
    phi_u = transfer_functions(cp)["phi_over_force"]
    k = THESIS.sensors.ticks_per_rad * force_per_volt(THESIS.motor) * THESIS.motor.V_max
    w = 1j * np.array([0.3, 3.0, 30.0])
    assert np.allclose(tfs["phi_ticks_over_pwm"]["tf"](w), k * phi_u(w), rtol=1e-9)


def test_json_ready(tfs):
    assert set(tfs) == set(RIG_TF_KEYS)
    for entry in tfs.values():
        plain = {k: v for k, v in entry.items() if k != "tf"}
        assert json.loads(json.dumps(plain)) == plain
        assert entry["gain"] == entry["num"][0] / entry["den"][0]
        assert entry["tf"].ninputs == 1


def test_state_space_names_and_disturbance_input():
    sys = rig_linearize(THESIS, disturbance=True)
    assert sys.state_labels == ["x", "x_dot", "phi", "phi_dot"]
    assert sys.input_labels == ["duty", "F_d"] and sys.output_labels == ["x_ticks", "phi_ticks"]
    assert sys.C[0, 0] == pytest.approx(39540 / 0.39) and sys.C[1, 2] == pytest.approx(1000 / np.pi)
    # a duty is force_per_volt * V_max newtons at stall
    assert sys.B[:, 0] == pytest.approx(sys.B[:, 1] * force_per_volt(THESIS.motor) * 24.0)


def test_five_state_model():
    sys = rig_linearize(INDUCTIVE)
    assert sys.nstates == 5 and sys.state_labels[-1] == "i_a"
    L = rig_transfer_functions(INDUCTIVE)["phi_ticks_over_pwm"]
    poles = real_roots(L["poles"])
    # a fast electrical pole near -R_a/L_a; the other three near the algebraic model's
    assert poles[-1] == pytest.approx(-INDUCTIVE.motor.R_a / INDUCTIVE.motor.L_a, rel=0.01)
    slow = real_roots(rig_transfer_functions(replace(
        ROTOR, motor=replace(ROTOR.motor, L_a=0.0)))["phi_ticks_over_pwm"]["poles"])
    assert poles[:3] == pytest.approx(slow, rel=0.05)


def test_dead_band_left_out_of_the_linear_model():
    with_band = replace(THESIS, motor=replace(THESIS.motor, dead_band=0.1))
    assert rig_transfer_functions(with_band)["phi_ticks_over_pwm"]["gain"] == pytest.approx(
        28291, rel=1e-4)


states = st.tuples(st.floats(-0.2, 0.2), st.floats(-2, 2), st.floats(-7, 7), st.floats(-10, 10),
                   st.floats(-1, 1))


@given(s=states, duty=st.floats(-0.95, 0.95), bridge=st.sampled_from(["brake", "coast"]))
def test_linear_model_without_inductance_has_four_states(s, duty, bridge):
    # the rig's state always has the current's entry; its linear model only when L_a > 0
    A5, B5 = rig_jacobians(np.array(s), duty, ROTOR, bridge=bridge)
    A4, B4 = rig_jacobians(np.array(s[:4]), duty, ROTOR, bridge=bridge)
    assert A5.shape == (4, 4) and B5.shape == (4, 1)
    assert np.array_equal(A5, A4) and np.array_equal(B5, B4)
    assert rig_linearize(ROTOR).nstates == 4 and rig_linearize(INDUCTIVE).nstates == 5


@settings(max_examples=60)
@given(s=states, duty=st.floats(-0.95, 0.95), F_d=st.floats(-3, 3),
       params=st.sampled_from([THESIS, ROTOR, INDUCTIVE]),
       bridge=st.sampled_from(["brake", "coast"]))
def test_jacobian_matches_finite_differences(s, duty, F_d, params, bridge):
    n = 5 if params.motor.L_a > 0 else 4
    x = np.array(s[:n])
    mo = params.motor
    if abs(abs(duty) - mo.dead_band) < 1e-3:                          # the band's kink
        return
    omega = x[1] * mo.tau_m / mo.r
    if bridge == "coast" and abs(abs(mo.K * omega) - mo.V_max) < 0.05:   # the diodes' kink
        return
    A, B = rig_jacobians(x, duty, params, disturbance=F_d, bridge=bridge)
    h = 1e-6
    f = lambda z, u: rig_dynamics(z, u, params, disturbance=F_d, bridge=bridge)  # noqa: E731
    A_fd = np.column_stack([(f(x + h * e, duty) - f(x - h * e, duty)) / (2 * h)
                            for e in np.eye(n)])
    B_fd = (f(x, duty + h) - f(x, duty - h)) / (2 * h)
    scale = 1.0 + np.abs(A_fd)
    assert np.all(np.abs(A - A_fd) <= 1e-5 * scale)
    assert np.allclose(B[:, 0], B_fd, rtol=1e-6, atol=1e-6)


def test_jacobians_vectorised():
    X = np.array([[0.0, 0.1, 3.0, 0.2], [0.1, -0.5, 1.0, -2.0]])
    A, B = rig_jacobians(X, [0.2, -0.3], ROTOR)
    assert A.shape == (2, 4, 4) and B.shape == (2, 4, 1)
    A1, B1 = rig_jacobians(X[1], -0.3, ROTOR)
    assert np.allclose(A[1], A1) and np.allclose(B[1], B1)


def test_round_off_is_not_a_numerator_term_of_a_weak_motor():
    # a motor 91 times weaker in K, 40 times in R_a and 24000 times in V_max, on a heavy slow
    # rig (all within the ranges): its true L_Phi numerator is tiny, ss2tf's round-off in
    # the s^2 term (the size of the characteristic polynomial's own coefficient times 1e-16)
    # must not stand beside it as a term, nor its zero at the origin become two
    import warnings

    weak = params_from_mapping({"cartpole": {"M": 50, "m": 0.001, "L": 5, "I": 100,
                                             "g": 0.001, "b": 100, "eta": 10},
                                "motor": {"K": 0.001, "R_a": 1000, "V_max": 0.001}})
    with warnings.catch_warnings():
        warnings.simplefilter("error")                 # and scipy's warning is not shown
        L = rig_transfer_functions(weak)["phi_ticks_over_pwm"]
    assert len(L["num"]) == 2 and L["num"][-1] == 0.0 and 0.0 < L["gain"] < 1e-9
    assert L["zeros"] == [[0.0, 0.0]]
