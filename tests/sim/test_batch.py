"""The batch simulator: N rigs on one compiled kernel, sample for sample the single-run one."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from scipy.stats import binom

from pendolo.controllers import build
from pendolo.controllers.gains import build_cascade, gain_preset
from pendolo.errors import InputError
from pendolo.params import preset
from pendolo.physics.layout import RS
from pendolo.sim import simulate
from pendolo.sim.batch import (
    MODES,
    _binomial,
    rig_rows,
    simulate_batch,
    supports,
    switch_delay,
)
from pendolo.sim.batch import swept as _swept
from pendolo.sim.fastsensors import swept_range

DURATION = 50.0            # 10^4 samples at 5 ms after the release
COLUMNS = ("x", "x_dot", "theta", "theta_dot", "duty", "x_ticks", "phi_ticks")


def _cases() -> list[tuple[str, Any, Any, dict[str, Any]]]:
    """(name, rig, controller factory, options): laws, scalings, faults, sensing."""
    p = preset()
    dry = replace(p, cartpole=replace(p.cartpole, F_c=0.1))        # 15 sub-steps
    slow = replace(p, motor=replace(p.motor, R_a=1.2 * p.motor.R_a))
    berk = replace(gain_preset("tuned"), scaling="berk")
    per_sample = replace(gain_preset("practical"), scaling="per-sample")
    inductive = replace(p, motor=replace(p.motor, L_a=2e-3))       # the current a state
    return [
        ("tuned", p, lambda r: build("cascade:tuned", r), {}),
        ("tuned, late", slow, lambda r: build("cascade:tuned", r), {"delay": True}),
        ("tuned, inductive", inductive, lambda r: build("cascade:tuned", r), {}),
        ("tuned, jitter", p, lambda r: build("cascade:tuned", r), {"noise": 0.3, "seed": 3}),
        ("practical", p, lambda r: build("cascade:practical", r), {}),       # switches
        ("berk", p, lambda r: build_cascade(berk, r), {}),
        ("per-sample", p, lambda r: build_cascade(per_sample, r), {}),
        ("fall", p, lambda r: build("cascade:tuned", r, fall_limit_deg=2.0), {}),
        ("stall", p, lambda r: build("cascade:tuned", r, stall_duty=1e-3, stall_samples=2), {}),
        ("lqg", p, lambda r: build("lqg", r), {}),
        ("lqg, dry, jitter", dry, lambda r: build("lqg", r), {"noise": 0.5, "seed": 1}),
        ("lqg, late", p, lambda r: build("lqg", r), {"delay": True}),
    ]


@pytest.mark.parametrize("scenario", ["tap", "tilt:3", "pulse:4:0.3", "start"])
def test_batch_is_the_single_run_simulator_sample_by_sample(scenario: str) -> None:
    cases = _cases()
    batch = simulate_batch([r for _, r, _, _ in cases],
                           controller=[make(r) for _, r, make, _ in cases],
                           scenario=scenario, duration=DURATION,
                           delay=[o.get("delay", False) for *_, o in cases],
                           noise=[o.get("noise", 0.0) for *_, o in cases],
                           seed=[o.get("seed", 0) for *_, o in cases])
    faults = set()
    for i, (name, rig, make, options) in enumerate(cases):
        ref = simulate(rig, controller=make(rig), scenario=scenario, duration=DURATION,
                       **options)
        ours = batch.trajectory(i)
        assert ours.t.size == ref.t.size >= 10_000
        for column in COLUMNS:
            np.testing.assert_allclose(getattr(ours, column), getattr(ref, column), rtol=0,
                                       atol=1e-12, err_msg=f"{name}: {column}")
        for key, values in ref.telemetry.items():
            np.testing.assert_allclose(ours.telemetry[key], values, rtol=0, atol=1e-12,
                                       err_msg=f"{name}: {key}")
        assert (ours.i_a is None) == (ref.i_a is None) == (rig.motor.L_a == 0.0), name
        if ref.i_a is not None:
            np.testing.assert_allclose(ours.i_a, ref.i_a, rtol=0, atol=1e-12, err_msg=name)
        assert ours.mode == ref.mode, name
        assert ours.events == ref.events, name
        assert ours.disturbance_t == ref.disturbance_t
        assert (ours.meta["fault"], ours.meta["fault_reason"]) == (
            ref.meta["fault"], ref.meta["fault_reason"]), name
        assert ours.metrics() == ref.metrics(), name
        faults.add(ref.meta["fault"])
    assert faults == {None, "limit_switch", "fall", "stall"}      # every path was taken


def test_one_scenario_per_rig() -> None:
    # scenarios that start at different samples ('start' idles 0.2 s) share a batch
    p = preset()
    scenarios = ["tap", "start", "tilt:2", "pulse:3:0.2"]
    batch = simulate_batch([p] * 4, controller="lqg", scenario=scenarios, duration=3.0)
    assert list(batch.samples) == [602, 642, 602, 602]
    assert supports("lqg") and supports("cascade") and not supports("swingup")
    for i, scenario in enumerate(scenarios):
        ours = batch.trajectory(i)
        ref = simulate(p, controller="lqg", scenario=scenario, duration=3.0)
        for column in COLUMNS:
            np.testing.assert_array_equal(getattr(ours, column), getattr(ref, column))
        assert ours.events == ref.events and ours.disturbance_t == ref.disturbance_t
        bare = batch.trajectory(i, events=False)            # what a sweep's outcomes read
        assert bare.events == [] and bare.metrics() == ref.metrics()
        assert bare.mode == ref.mode and bare.disturbance_t == ref.disturbance_t


def test_ideal_sensing_and_the_coast_bridge_too() -> None:
    p = preset()
    batch = simulate_batch([p, p], controller="cascade:tuned", scenario="tilt:2",
                           duration=5.0, ideal_sensing=True, bridge="coast")
    ref = simulate(p, controller="cascade:tuned", scenario="tilt:2", duration=5.0,
                   ideal_sensing=True, bridge="coast")
    for i in range(2):
        ours = batch.trajectory(i)
        for column in COLUMNS:
            np.testing.assert_array_equal(getattr(ours, column), getattr(ref, column))
    assert not np.all(ref.x_ticks == np.round(ref.x_ticks))      # floats: not whole ticks


def test_the_compiled_loop_is_stable_across_batch_sizes() -> None:
    # a rig's run does not depend on its neighbours in the batch, nor on their number
    p = preset()
    rigs = [replace(p, cartpole=replace(p.cartpole, b=p.cartpole.b * f))
            for f in np.linspace(0.8, 1.2, 9)]
    many = simulate_batch(rigs, controller="lqg", duration=2.0, noise=0.3,
                          seed=list(range(9)))
    one = simulate_batch([rigs[4]], controller="lqg", duration=2.0, noise=0.3, seed=4)
    np.testing.assert_array_equal(many.state[4], one.state[0])
    np.testing.assert_array_equal(many.duty[4], one.duty[0])
    assert not np.array_equal(many.duty[3], many.duty[4])


def test_substeps_follow_the_stability_rules() -> None:
    p = preset()
    stiff = replace(p, motor=replace(p.motor, L_a=2e-3))               # R_a / L_a: 12450 1/s
    _, n, h = rig_rows([p, stiff], 0.005)
    assert n[0] == 5 and h[0] == pytest.approx(1e-3)                  # H_MAX
    assert h[1] * 24.9 / 2e-3 <= 0.3 + 1e-12                          # STIFF_STEP
    _, n, _ = rig_rows([p], 0.005, h_max=0.005)
    assert n[0] == 1                                                  # 0.3 / 22.6 > 5 ms


def test_swept_is_fastsensors_swept_range() -> None:
    # the kernels' swept is fastsensors' function, compiled: the same floats as in Python
    from numba import njit

    swept = njit(_swept)
    rng = np.random.default_rng(7)
    for x0, v0, x1, v1 in rng.normal(0.0, [0.1, 1.0, 0.1, 1.0], size=(2000, 4)):
        assert swept(x0, v0, x1, v1, 0.005) == swept_range(x0, v0, x1, v1, 0.005)
    assert swept(0.19, 1.0, 0.19, -1.0, 0.005) == swept_range(0.19, 1.0, 0.19, -1.0, 0.005)


@pytest.mark.parametrize("debounce, T", [(0.005, 0.005), (0.0, 0.005), (0.012, 0.005),
                                          (0.004, 0.001), (0.0049, 0.001)])
def test_switch_delay_is_the_latchs_debounce_on_the_sample_grid(debounce: float,
                                                                  T: float) -> None:
    # the single-run simulator's latch, touched at sample 3 only: read d samples later
    from pendolo.sim.fastsensors import _Switch

    switch = _Switch(0.19, True, debounce)
    read = [switch.sense(0.2 if k == 3 else 0.0, k * T, None) for k in range(40)]
    assert read.index(True) == 3 + switch_delay(debounce, T)
    assert sum(read) == 1


def test_missed_edges_follow_the_binomial_law() -> None:
    # the inversion gives scipy's quantile function (an independent computation)
    for n, p in ((1, 0.3), (5, 0.1), (40, 0.02), (200, 0.5)):
        for u in np.linspace(0.001, 0.999, 37):
            assert _binomial(n, p, float(u)) == int(binom.ppf(u, n, p)), (n, p, u)
    assert _binomial(0, 0.3, 0.9) == 0 and _binomial(7, 0.0, 0.9) == 0


def test_missed_edges_lose_counts_in_the_batch() -> None:
    # the cart swings back and forth; with misses its count drifts from its position
    p = preset()
    clean = simulate_batch([p], controller="cascade:tuned", duration=3.0)
    lossy = simulate_batch([p] * 4, controller="cascade:tuned", duration=3.0,
                           miss_probability=0.05, seed=[0, 1, 2, 3])
    exact = np.floor(clean.state[0, :, RS.x] * p.sensors.ticks_per_m + 0.5)
    np.testing.assert_array_equal(clean.ticks[0, :, 0], exact)
    for i in range(4):
        drift = lossy.ticks[i, :, 0] - np.floor(lossy.state[i, :, RS.x]
                                                * p.sensors.ticks_per_m + 0.5)
        assert np.any(drift != 0.0)
    assert not np.array_equal(lossy.duty[0], lossy.duty[1])          # each rig its draws


def test_bad_batches_are_refused_in_one_line() -> None:
    p = preset()
    with pytest.raises(InputError, match="noise must be one value or one per rig"):
        simulate_batch([p, p], noise=[0.1, 0.2, 0.3])
    with pytest.raises(InputError, match="controller must be a spec or one per rig"):
        simulate_batch([p, p], controller=[build("lqg", p)])
    with pytest.raises(InputError, match="params must hold at least one rig"):
        simulate_batch([])
    with pytest.raises(InputError, match="duration"):
        simulate_batch([p], duration=-1.0)
    short = replace(p, timing=replace(p.timing, T_s=0.002))
    with pytest.raises(InputError, match="T_s must equal"):
        simulate_batch([p], controller=[build("lqg", short)])


def test_modes_are_the_supervisors() -> None:
    from pendolo.controllers import base, supervisor
    from pendolo.sim.batch import FAULTS

    assert MODES == supervisor.MODES
    assert FAULTS[1:] == base.FAULT_KINDS
    run = simulate_batch(duration=0.5)
    assert [MODES[m] for m in run.mode[0, :3]] == ["CALIBRATE", "RUN", "RUN"]
    assert run.release_t[0] == pytest.approx(0.005)
    assert math.isclose(run.t[-1] - run.release_t[0], 0.5)


def test_the_sample_count_is_the_simulators_loop() -> None:
    # the count by division is the count of simulate()'s loop (the first k with k T at or
    # past the end, plus one), on ends that fall on, just before and just after a sample
    from pendolo.sim.batch import _samples

    def by_loop(release_t: float, duration: float, T: float) -> int:
        k = 0
        while k * T < release_t + duration - 1e-9:
            k += 1
        return k + 1

    rng = np.random.default_rng(4)
    cases = [(0.05, 10.0, 0.005), (0.0, 0.005, 0.005), (0.3, 2.0, 0.001), (0.0, 1e-4, 1e-4)]
    for _ in range(2000):
        T = float(rng.choice([1e-4, 0.001, 0.002, 0.005, 0.01, 0.0123]))
        k = int(rng.integers(0, 400))
        cases.append((k * T, float(rng.integers(1, 3000)) * T + float(rng.choice([-1e-9, 0.0,
                                                                                  1e-9])), T))
    for release_t, duration, T in cases:
        assert _samples(release_t, duration, T) == by_loop(release_t, duration, T)


def test_the_cached_kernels_hash_the_sensors_module_they_compile_from() -> None:
    # the kernels compile fastsensors' swept_range: numba's cache would not see an edit
    # of that file, so its source is part of the kernels' names
    from pendolo.gym import kernel as gym_kernel
    from pendolo.sim import batch, fastsensors
    from pendolo.sim.kernel import _cache_safe

    named = _cache_safe(batch._closed_loop, fastsensors).__name__
    assert batch.closed_loop.py_func.__name__ == named
    assert named != _cache_safe(batch._closed_loop).__name__
    assert gym_kernel.step.py_func.__name__ == _cache_safe(
        gym_kernel._step, *gym_kernel._SHARED, tag="_parallel").__name__
    assert fastsensors in gym_kernel._SHARED


def test_a_kernel_compiled_parallel_and_serial_is_cached_under_two_names() -> None:
    # numba's cache knows a kernel by name and argument types, not by its options: the
    # environments' parallel and serial kernels must not load each other's code
    from pendolo.gym import kernel as gym_kernel

    for parallel, serial in ((gym_kernel.step, gym_kernel.step_serial),
                             (gym_kernel.lanes, gym_kernel.lanes_serial)):
        assert parallel.py_func.__name__ != serial.py_func.__name__
        assert parallel.targetoptions.get("parallel") and not serial.targetoptions.get(
            "parallel")


def test_a_batch_without_telemetry_runs_the_same() -> None:
    # a sweep leaves the laws' telemetry out: the same runs, an empty telemetry
    p = preset()
    rigs = [p, replace(p, motor=replace(p.motor, R_a=1.2 * p.motor.R_a))]
    full = simulate_batch(rigs, controller="lqg", scenario="tilt:3", duration=3.0)
    lean = simulate_batch(rigs, controller="lqg", scenario="tilt:3", duration=3.0,
                          telemetry=False)
    assert full.telemetry.shape[1] == full.duty.shape[1] and lean.telemetry.shape[1] == 0
    for i in range(2):
        a, b = full.trajectory(i), lean.trajectory(i)
        assert a.telemetry and b.telemetry == {} and b.meta["telemetry"] == []
        for column in COLUMNS:
            np.testing.assert_array_equal(getattr(a, column), getattr(b, column))
        assert a.mode == b.mode and a.events == b.events and a.metrics() == b.metrics()


def test_a_batch_that_diverges_says_when_and_where_in_plain_numbers() -> None:
    # a rod of 10 kg on a 10 g cart, 1 cm long, all within the ranges: too stiff for RK4
    from pendolo.errors import SimulationError
    from pendolo.params import params_from_mapping

    light = params_from_mapping({"cartpole": {"M": 0.01, "m": 10.0, "L": 0.01, "I": 0.0}})
    with pytest.raises(SimulationError, match=r"rig 0: the state became non-finite") as caught:
        simulate_batch([light], controller="cascade:tuned", scenario="tilt:1", duration=2.0)
    assert "np.float64" not in str(caught.value) and "x = " in str(caught.value)


def test_the_compiled_stop_is_the_numpy_stop() -> None:
    # one law (physics.sensors.end_stop_of) for the simulator's arrays and the kernel's
    # scalars: the same state after the stop, to the bit, at, past and inside the stops
    import numba

    from pendolo.physics.layout import pack
    from pendolo.physics.sensors import apply_end_stops
    from pendolo.sim.batch import _end_stop

    p = preset()
    p = replace(p, motor=replace(p.motor, J_m=1e-5))        # the rotor stops with the cart
    c, x_stop = pack(p), p.sensors.x_stop
    one = numba.njit(lambda s, c, x_stop: _end_stop(s, c, x_stop))
    rng = np.random.default_rng(7)
    states = np.column_stack([rng.choice([-1, 1], 300) * rng.uniform(0.15, 0.25, 300),
                              rng.normal(0, 2, 300), rng.uniform(-7, 7, 300),
                              rng.normal(0, 10, 300), rng.normal(0, 1, 300)])
    states[:20, 0] = np.sign(states[:20, 0]) * x_stop              # exactly at a stop
    hits = 0
    for s in states:
        (after, hit), (want, want_hit) = one(tuple(s), c, x_stop), apply_end_stops(s, p)
        assert list(after) == want.tolist() and hit == bool(want_hit)
        hits += hit
    assert 50 < hits < 250
