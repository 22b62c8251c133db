"""The fixed-step RK4 against scipy's DOP853, and the compiled kernel against numpy."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from pendolo.controllers.gains import gain_preset
from pendolo.params import MotorParams, params_from_mapping, preset
from pendolo.physics.rig import rig_dynamics
from pendolo.sim import simulate
from pendolo.sim.integrate import CompiledRigStepper, RigStepper
from pendolo.sim.kernel import COMPILED


def test_numba_kernel_is_compiled():
    assert COMPILED


@pytest.mark.parametrize("bridge", ["brake", "coast"])
@pytest.mark.parametrize(("L_a", "F_c"), [(0.0, 0.0), (2e-3, 0.0), (0.0, 0.2)])
def test_compiled_kernel_equals_numpy_stepper(bridge, L_a, F_c):
    p = replace(preset(), motor=replace(MotorParams(), L_a=L_a, dead_band=0.05),
                cartpole=replace(preset().cartpole, F_c=F_c, v_c=0.005))
    rng = np.random.default_rng(4)
    n = 5 if L_a else 4
    fast = CompiledRigStepper(p, 0.005, bridge=bridge)
    slow = RigStepper(p, 0.005, bridge=bridge)
    assert fast.substeps == slow.substeps
    for _ in range(20):
        y = rng.normal(size=n) * [0.1, 1.0, 3.0, 3.0, 0.5][:n]
        duty, force = rng.uniform(-1.2, 1.2), rng.normal()
        assert np.allclose(fast.advance(y, duty, force), slow.advance(y, duty, force),
                           rtol=1e-12, atol=1e-13)


def test_stiff_current_gets_small_substeps():
    p = replace(preset(), motor=replace(MotorParams(), L_a=1e-3))
    stepper = CompiledRigStepper(p, 0.005)
    assert stepper.h <= 1e-3 / 24.9   # below L_a / R_a


def test_dry_friction_gets_substeps_that_resolve_its_tanh():
    # 0.1 N over 0.01 m/s: at the drive's 29.8 m/s^2 the tanh is crossed in 0.67 ms, so
    # h <= 0.335 ms (coulomb_step): 15 sub-steps of 5 ms instead of 5; none without it
    dry = replace(preset(), cartpole=replace(preset().cartpole, F_c=0.1))
    assert CompiledRigStepper(preset(), 0.005).substeps == 5
    assert CompiledRigStepper(dry, 0.005).substeps == 15


@pytest.mark.parametrize("F_c", [0.1, 0.3])
def test_rk4_matches_dop853_with_dry_friction(F_c):
    # the same bound, 1e-6 in every state, over 5 s of closed loop with the cart's dry
    # friction: the rod is balanced, so the cart reverses, crossing the tanh, many times.
    # With the 1 ms step alone the error was 5e-5 rad/s (0.1 N) and 1.6e-4 (0.3 N); with
    # the sub-steps of coulomb_step, 7e-8 and 2e-7: the rule matters
    dry = params_from_mapping({"cartpole": {"F_c": F_c, "v_c": 0.005}})
    g = replace(gain_preset("theory"), kp_x=0.0, kd_x=0.0)
    ours, ref = (simulate(dry, gains=g, scenario="tilt:1", duration=5.0, ideal_sensing=True,
                          integrator=name) for name in ("rk4", "scipy"))
    assert ours.mode[-1] == ref.mode[-1] == "RUN"
    assert np.count_nonzero(np.diff(np.sign(ours.x_dot))) > 5          # it reverses
    for name in ("x", "x_dot", "theta", "theta_dot"):
        err = np.max(np.abs(getattr(ours, name) - getattr(ref, name)))
        assert err < 1e-6, (name, err)


def test_rk4_matches_dop853_over_15_s_of_closed_loop():
    # below 1e-6 in every state over 15 s. The same controller runs in the loop
    # with each integrator; ideal sensing keeps a tick boundary from amplifying a
    # 1e-12 difference into a different count. The inner loop alone balances the rod.
    g = replace(gain_preset("theory"), kp_x=0.0, kd_x=0.0)
    runs = [simulate(gains=g, scenario="tilt:1", duration=15.0, ideal_sensing=True,
                     integrator=name) for name in ("rk4", "scipy")]
    ours, ref = runs
    assert ours.mode[-1] == ref.mode[-1] == "RUN"
    assert ours.t[-1] - ours.disturbance_t == pytest.approx(15.0)
    assert np.ptp(ours.theta) > 0.01   # something happened
    for name in ("x", "x_dot", "theta", "theta_dot"):
        err = np.max(np.abs(getattr(ours, name) - getattr(ref, name)))
        assert err < 1e-6, (name, err)


finite = st.floats(-2, 2, allow_nan=False, allow_subnormal=False)


@settings(max_examples=30, deadline=None)
# |duty| > 1e-6: at rest with a vanishing duty DOP853's error norm divides 0 by 0 (scipy)
@given(st.tuples(finite, finite, st.floats(0, 6.3), finite),
       st.floats(-1, 1).filter(lambda d: abs(d) > 1e-6))
def test_one_sample_of_rk4_is_accurate(state, duty):
    p = params_from_mapping({"cartpole": {"eta": 0.001}})
    y = np.array(state)
    ref = solve_ivp(lambda t, s: rig_dynamics(s, duty, p), (0, 0.005), y, method="DOP853",
                    rtol=1e-12, atol=1e-13).y[:, -1]
    assert np.allclose(CompiledRigStepper(p, 0.005).advance(y, duty), ref, atol=1e-9)
