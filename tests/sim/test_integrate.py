"""The fixed-step RK4 against scipy's DOP853, and the compiled kernel against numpy."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from pendolo.controllers.gains import gain_preset
from pendolo.params import MotorParams, params_from_mapping, preset
from pendolo.physics.layout import STATE_SIZE, pack_many
from pendolo.physics.rig import rest_state, rig_dynamics, rig_tap
from pendolo.sim import kernel, simulate
from pendolo.sim.integrate import CompiledRigStepper, RigStepper, ScipyRigStepper
from pendolo.sim.kernel import COMPILED


def test_numba_kernel_is_compiled():
    assert COMPILED


@pytest.mark.parametrize("bridge", ["brake", "coast"])
@pytest.mark.parametrize(("L_a", "F_c"), [(0.0, 0.0), (2e-3, 0.0), (0.0, 0.2)])
def test_compiled_kernel_equals_numpy_stepper(bridge, L_a, F_c):
    p = replace(preset(), motor=replace(MotorParams(), L_a=L_a, dead_band=0.05),
                cartpole=replace(preset().cartpole, F_c=F_c, v_c=0.005))
    rng = np.random.default_rng(4)
    fast = CompiledRigStepper(p, 0.005, bridge=bridge)
    slow = RigStepper(p, 0.005, bridge=bridge)
    assert fast.substeps == slow.substeps
    for _ in range(20):
        y = rng.normal(size=STATE_SIZE) * [0.1, 1.0, 3.0, 3.0, 0.5]
        duty, force = rng.uniform(-1.2, 1.2), rng.normal()
        y1 = fast.advance(y, duty, force)
        assert np.allclose(y1, slow.advance(y, duty, force), rtol=1e-12, atol=1e-13)
        if L_a == 0.0:
            # the current's entry is a placeholder: carried, and the 4-entry state the same
            assert y1[4] == y[4]
            assert np.array_equal(fast.advance(y[:4], duty, force), y1[:4])


def test_kernel_refuses_a_state_without_the_current_it_needs():
    p = replace(preset(), motor=replace(MotorParams(), L_a=2e-3))
    with pytest.raises(ValueError, match=r"5 entries \(or 4 with L_a = 0\)"):
        CompiledRigStepper(p, 0.005).advance(np.zeros(4), 0.0)
    with pytest.raises(ValueError, match="5 entries"):
        CompiledRigStepper(preset(), 0.005).advance(np.zeros(3), 0.0)


def test_scipy_peer_integrates_only_what_evolves():
    # with L_a = 0 the placeholder stays out of DOP853's error control: the 5-entry run
    # is the 4-entry one to the last bit
    y = rig_tap(rest_state(preset()), 0.5, preset())
    peer = ScipyRigStepper(preset(), 0.005)
    y1 = peer.advance(y, 0.3)
    assert y1.shape == (5,) and y1[4] == 0.0
    assert np.array_equal(y1[:4], peer.advance(y[:4], 0.3))


def test_many_rigs_step_as_one_array():
    # rigs with and without inductance and dry friction in one (N, 5) state array and one
    # (N, n) array of packed constants: a loop over the rows with the kernel's rk4_step is
    # each rig's own stepper, bit for bit
    base = preset()
    rigs = [base, replace(base, motor=replace(base.motor, L_a=2e-3)),
            replace(base, cartpole=replace(base.cartpole, F_c=0.1))]
    bridges = ["brake", "coast", "brake"]
    C = pack_many(rigs, bridge=bridges)
    Y = np.stack([rig_tap(rest_state(p), 0.2 * (i + 1), p) for i, p in enumerate(rigs)])
    steppers = [CompiledRigStepper(p, 0.005, bridge=b)
                for p, b in zip(rigs, bridges, strict=True)]
    h = np.array([one.h for one in steppers])
    n = np.array([one.substeps for one in steppers])
    duty = np.array([0.3, -0.2, 0.5])

    def batch(Y, duty, h, n, C):
        out = np.empty_like(Y)
        for i in range(Y.shape[0]):
            s = (Y[i, 0], Y[i, 1], Y[i, 2], Y[i, 3], Y[i, 4])
            for _ in range(n[i]):
                s = kernel.rk4_step(s, duty[i], 0.0, h[i], C[i])
            for j in range(5):
                out[i, j] = s[j]
        return out

    if COMPILED:
        import numba

        batch = numba.njit(batch)
    out = batch(Y, duty, h, n, C)
    for i, one in enumerate(steppers):
        assert np.array_equal(out[i], one.advance(Y[i], duty[i]))


def test_kernel_cache_hashes_every_source_it_depends_on():
    # numba's cache only sees the kernel's own file: every module defining a core or the
    # layout must be in the hashed sources
    hashed = {m.__name__ for m in kernel._SOURCES}
    assert {core.__module__ for core in kernel.CORES} <= hashed
    assert "pendolo.physics.layout" in hashed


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
