"""The rig one sample at a time: a loop written by hand reproduces simulate()."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pendolo
from pendolo.controllers import Supervisor, build
from pendolo.errors import InputError
from pendolo.sim import SampledRig, simulate


def hand_loop(spec, samples, **rig_options):
    """The loop of docs/simulation.md, recording what simulate() records."""
    p = pendolo.preset("thesis")
    ctl = build(spec, p)
    rig = SampledRig(p, **rig_options)
    m = rig.reset(rig_options.pop("scenario", "tap"))
    t, x, theta, duty, ticks, modes = [], [], [], [], [], []
    for _ in range(samples):
        u = ctl.step(m)
        t.append(rig.t)
        x.append(float(rig.state[0]))
        theta.append(float(rig.state[2]))
        duty.append(u)
        ticks.append((m.x_ticks, m.phi_ticks))
        modes.append(ctl.status.mode)
        m, _ = rig.step(u)
    return ctl, np.array(t), np.array(x), np.array(theta), np.array(duty), ticks, modes


@pytest.mark.parametrize(("spec", "options"), [
    ("cascade:tuned", {"seed": 0}),
    ("cascade:theory", {"seed": 0}),                      # runs into the stop and faults
    ("cascade:tuned", {"seed": 3, "noise": 0.3, "delay": True}),
    ("lqg", {"seed": 0}),
])
def test_a_hand_written_loop_reproduces_simulate(spec, options):
    run = simulate(controller=spec, duration=3.0, **options)
    ctl, t, x, theta, duty, ticks, modes = hand_loop(spec, run.t.size, **options)
    np.testing.assert_array_equal(t, run.t)
    np.testing.assert_array_equal(duty, run.duty)
    np.testing.assert_array_equal(x, run.x)                   # bit for bit
    np.testing.assert_array_equal(theta, run.theta)
    assert ticks == list(zip(run.x_ticks.astype(int).tolist(),
                             run.phi_ticks.astype(int).tolist(), strict=True))
    assert modes == run.mode
    assert ctl.status.mode == run.meta["final_mode"]


def test_the_issue_example_keeps_the_rod_up():
    p = pendolo.preset("thesis")
    ctl = build("cascade:tuned", p)
    assert isinstance(ctl, Supervisor)
    rig = SampledRig(p, seed=0)
    m = rig.reset("tap")
    for _ in range(1200):
        m, info = rig.step(ctl.step(m))
    assert ctl.status.mode == "RUN" and ctl.status.fault is None
    assert set(ctl.status.telemetry) == {"phi_setpoint_ticks"}
    assert info.t == pytest.approx(6.0)
    assert abs(math.degrees(info.state[2] - math.pi)) < 1.0     # |phi| < 1 deg
    assert abs(info.state[0]) < 0.01                             # |x| < 1 cm


def test_start_then_release_one_sample_later():
    rig = SampledRig(seed=0)
    m = rig.reset("tilt:3")
    assert m.start and not m.reset and rig.t == 0.0
    m, info = rig.step(0.0)                       # the START sample: still held
    assert not m.start and info.events == [] and rig.held
    assert info.state[2] == math.pi
    m, info = rig.step(0.0)                       # the hand lets go
    assert [e.kind for e in info.events] == ["release"] and info.events[0].t == 0.005
    assert rig.release_t == 0.005 and not rig.held
    assert m.phi_ticks == round(math.radians(3) * 2000 / (2 * math.pi))


def test_the_start_scenario_waits_before_start():
    rig = SampledRig(seed=0)
    m = rig.reset("start")                        # 0.2 s idle
    starts = [m.start]
    for _ in range(60):
        m, _ = rig.step(0.0)
        starts.append(m.start)
    assert starts.index(True) == 40 and starts.count(True) == 1     # 0.2 s / 5 ms


def test_buttons_and_a_tap():
    rig = SampledRig(seed=0, release_after=0)
    rig.reset("tilt:0")
    rig.step(0.0)                                 # released at once
    rig.press(reset=True)
    m, _ = rig.step(0.0)
    assert m.reset and not m.start
    m, _ = rig.step(0.0)
    assert not m.reset
    rig.tap(0.5)
    assert rig.state[1] == pytest.approx(0.5 * 1.69040, rel=1e-4)   # J P / q (thesis ch. 12)
    with pytest.raises(InputError, match="impulse must be a finite number"):
        rig.tap(math.inf)


def test_a_seed_given_to_reset_repeats_the_noise():
    rig = SampledRig(seed=1, noise=2.0)

    def counts(seed=None):
        rig.reset("tilt:1", seed=seed)
        return [rig.step(0.0)[0].phi_ticks for _ in range(50)]

    first = counts(seed=5)
    assert counts(seed=5) == first
    assert counts() != first                      # the generator runs on


@pytest.mark.parametrize(("options", "message"), [
    ({"noise": -1.0}, "noise must be a finite number >= 0"),
    ({"noise": math.nan}, "noise must be a finite number >= 0"),
    ({"miss_probability": 1.0}, "miss_probability must be < 1"),
    ({"seed": -3}, r"seed must be None or an integer >= 0 and < 2\*\*32, got -3"),
    ({"delay": 1}, "delay must be True or False, got 1"),
    ({"release_after": -1}, "release_after must be an integer >= 0, got -1"),
    ({"T_s": 1.0}, r"T_s must be >= 0.0001 s and <= 0.1 s, got 1.0"),
])
def test_bad_options_are_refused(options, message):
    with pytest.raises(InputError, match=message):
        SampledRig(**options)


def test_step_before_reset_is_an_error():
    with pytest.raises(RuntimeError, match="before reset"):
        SampledRig().step(0.0)


# ---------------------------------------------------------------- the hanging start


@pytest.mark.parametrize("options", [{}, {"noise": 0.4}])
def test_a_hanging_rod_reads_half_a_turn_from_the_first_sample(options):
    # the counts are relative to upright: hanging is -ticks_per_rev / 2, with no edges
    # counted (or missed) on the way there, and at rest it stays there with duty 0
    rig = SampledRig(seed=3, **options)
    m = rig.reset("hanging")
    half = rig.params.sensors.ticks_per_rev // 2
    jitter = 2 if options else 0                  # ticks of edge noise, not of misses
    assert abs(m.phi_ticks + half) <= jitter and abs(m.x_ticks) <= jitter and m.start
    counts, events = [], []
    for _ in range(400):
        m, info = rig.step(0.0)
        counts.append(m.phi_ticks)
        events += [e.kind for e in info.events]
    assert events == ["release"]
    assert info.state[2] == 0.0 and info.state[0] == 0.0    # hanging is an equilibrium
    assert max(abs(c + half) for c in counts) <= jitter
    # the thousand edges to hanging were never travelled, so none of them can be missed
    m = SampledRig(seed=3, miss_probability=0.5).reset("hanging")
    assert m.phi_ticks == -half


def test_a_hanging_start_is_held_hanging_then_set_swinging():
    rig = SampledRig(seed=0)
    rig.reset("hanging:4:-0.3")
    held = [rig.step(0.0)[1] for _ in range(1)]
    assert held[0].state[2] == 0.0 and held[0].state[3] == 0.0
    _, info = rig.step(0.0)                      # released at this period's start
    assert [e.kind for e in info.events] == ["release"]
    assert rig.release_t == pytest.approx(0.005)
    # the released rod, 4 degrees counter-clockwise of hanging turning at -0.3 rad/s,
    # one sample later: small-angle pendulum, theta = theta0 cos(w t) + (rate / w) sin(w t)
    w = rig.params.cartpole.natural_frequency
    t = rig.T_s
    expect = math.radians(4) * math.cos(w * t) + (-0.3 / w) * math.sin(w * t)
    assert info.state[2] == pytest.approx(expect, abs=2e-5)


@pytest.mark.parametrize(("spec", "words"), [
    ("hanging:3", "scenario must be one of"),
    ("hanging:3:1:2", "scenario must be one of"),
    ("hanging:x:0", "the offset [deg] must be a number, got 'x'"),
    ("hanging:200:0", "the offset [deg] must be between -180 and 180, got 200"),
    ("hanging:0:nan", "the rate [rad/s] must be between -50 and 50, got nan"),
    ("hanging:0:1e400", "the rate [rad/s] must be between -50 and 50, got inf"),
])
def test_bad_hanging_scenarios_are_refused(spec, words):
    with pytest.raises(InputError, match=None) as err:
        SampledRig().reset(spec)
    assert words in str(err.value)


def test_a_tilt_can_carry_a_rate():
    rig = SampledRig(seed=0)
    rig.reset("tilt:2:0.4")                      # leaning left and falling that way
    rig.step(0.0)
    _, info = rig.step(0.0)                      # released: rate given, then a free period
    assert [e.kind for e in info.events] == ["release"]
    assert info.state[3] > 0.4                   # and falling faster, the rod unstable
    assert SampledRig().reset("tilt:3").phi_ticks == 0      # held upright until the release
    with pytest.raises(InputError, match=r"the rate \[rad/s\] must be a number, got 'q'"):
        SampledRig().reset("tilt:1:q")
