"""Encoders, limit switches, end stops and their parameters (thesis ch. 9, 11, 16-17)."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pendolo.params import MotorParams, ParameterError, SensorParams, params_from_mapping, preset
from pendolo.physics.cartpole import energy
from pendolo.physics.motor import effective_cartpole
from pendolo.physics.sensors import (
    LimitSwitch,
    QuadratureEncoder,
    RailSwitches,
    RigEncoders,
    RigSensors,
    apply_end_stops,
    end_stop,
    ideal_ticks,
    quantize,
)

S = SensorParams()
positions = st.floats(-0.5, 0.5, allow_nan=False)


# --- parameters added for the rig ---------------------------------------------------

def test_new_parameter_defaults():
    s, m = SensorParams(), MotorParams()
    assert m.dead_band == 0.0
    assert s.switch_inset == 0.0 and s.switch_debounce == 0.005
    assert s.x_stop == pytest.approx(0.195)          # the 0.39 m rail, centred
    assert s.switch_x == s.x_stop                    # default: switches trip at the stops


@pytest.mark.parametrize(("section", "key", "value", "message"), [
    ("motor", "dead_band", 0.6, r"motor\.dead_band must be >= 0 and <= 0\.5, got 0\.6"),
    ("motor", "dead_band", -0.1, r"motor\.dead_band must be >= 0 and <= 0\.5, got -0\.1"),
    ("sensors", "switch_debounce", -0.001,
     r"sensors\.switch_debounce must be >= 0 s and <= 1 s, got -0\.001"),
    ("sensors", "switch_inset", -0.01,
     r"sensors\.switch_inset must be >= 0 m and <= [\d.]+ m, got -0\.01"),
    ("sensors", "switch_inset", 0.195,
     r"sensors\.switch_inset must be < rail_length/2 = 0\.195 m, got 0\.195"),
])
def test_new_parameter_rules(section, key, value, message):
    with pytest.raises(ParameterError, match=message):
        params_from_mapping({section: {key: value}})


def test_new_parameter_boundaries_accepted():
    p = params_from_mapping({"motor": {"dead_band": 0.5},
                             "sensors": {"switch_debounce": 0, "switch_inset": 0.19}})
    assert p.motor.dead_band == 0.5 and p.sensors.switch_debounce == 0.0
    assert p.sensors.switch_x == pytest.approx(0.005)


# --- encoders -----------------------------------------------------------------------

def test_encoder_scales_of_the_thesis():
    # ch. 9: the rail is 39540 ticks over 0.39 m; the rod 2000 ticks per revolution
    x, phi = ideal_ticks([[0.39, 0, np.pi + 2 * np.pi, 0], [0, 0, np.pi, 0]], S)
    assert x.tolist() == pytest.approx([39540.0, 0.0])
    assert phi.tolist() == pytest.approx([2000.0, 0.0])
    assert S.ticks_per_m == pytest.approx(101384.6, rel=1e-6)
    assert quantize(0.39, S.ticks_per_m) == 39540
    assert quantize(2 * np.pi, S.ticks_per_rad) == 2000


@given(pos=positions, zero=positions)
def test_quantize_round_trip_half_tick(pos, zero):
    # phase 0.5: the count is the displacement rounded, at most half a tick off
    k = S.ticks_per_m
    count = int(quantize(pos, k, zero=zero))
    assert abs(count - (pos - zero) * k) <= 0.5 + 1e-6
    assert count / k + zero == pytest.approx(pos, abs=0.5 / k + 1e-9)


@given(pos=positions, phase=st.floats(0.0, 0.999))
def test_quantize_error_below_one_tick(pos, phase):
    k = S.ticks_per_rad
    err = int(quantize(pos, k, phase=phase)) - pos * k
    assert phase - 1 - 1e-9 < err <= phase + 1e-9
    assert abs(err) < 1.0 + 1e-9                          # < 1 up to round-off


def test_quantize_is_relative_to_calibration():
    assert int(quantize(0.1, S.ticks_per_m, zero=0.1)) == 0
    assert int(quantize(0.1 + 1 / S.ticks_per_m, S.ticks_per_m, zero=0.1)) == 1
    with pytest.raises(ValueError, match=r"phase must be >= 0 and < 1 tick, got 1\.0"):
        quantize(0.0, 1.0, phase=1.0)


@settings(max_examples=50)
@given(path=st.lists(st.floats(-1.0, 1.0), min_size=1, max_size=40))
def test_counter_follows_edges_path_independently(path):
    # without misses or noise a quadrature counter is the quantised displacement,
    # whatever the path that led there
    enc = QuadratureEncoder(S.ticks_per_rad)
    for pos in path:
        count = enc.update(pos)
    assert int(count) == int(quantize(path[-1], S.ticks_per_rad))


def test_counter_vectorised_and_calibration():
    enc = QuadratureEncoder(1000.0, zero=[0.0, 0.5])
    assert enc.update([0.0104, 0.4896]).tolist() == [10, -10]   # rounded ticks
    enc.calibrate([0.3, 0.3])
    assert enc.count.tolist() == [0, 0]
    assert enc.update([0.3004, 0.2994]).tolist() == [0, -1]
    assert "ticks_per_unit=1000" in repr(enc)


def test_missed_counts_are_seeded_and_lose_ticks():
    path = np.linspace(0.0, 1.0, 201)                     # 0 -> 1 rad, ~318 ticks

    def run(seed):
        enc = QuadratureEncoder(S.ticks_per_rad, miss_probability=0.1, rng=seed)
        return [int(enc.update(p)) for p in path]

    a, b = run(7), run(7)
    assert a == b                                         # deterministic
    ideal = int(quantize(1.0, S.ticks_per_rad))
    assert 0 < ideal - a[-1] < 0.2 * ideal                # about 10 % missed, never gained
    assert run(8) != a


def test_count_noise_is_seeded_and_small():
    enc = QuadratureEncoder(S.ticks_per_m, noise=0.5, rng=np.random.default_rng(3))
    x = np.full(1000, 0.1)
    counts = enc.update(x)
    ideal = int(quantize(0.1, S.ticks_per_m))
    assert np.all(np.abs(counts - ideal) <= 4)
    assert len(set(counts.tolist())) > 1                  # it does flicker
    again = QuadratureEncoder(S.ticks_per_m, noise=0.5, rng=3).update(x)
    assert np.array_equal(counts, again)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"ticks_per_unit": 0.0}, "ticks_per_unit must be > 0"),
    ({"ticks_per_unit": 1.0, "noise": -1.0}, "noise must be >= 0 ticks"),
    ({"ticks_per_unit": 1.0, "miss_probability": 1.0}, "miss_probability must be >= 0 and < 1"),
])
def test_encoder_validation(kwargs, message):
    with pytest.raises(ValueError, match=message):
        QuadratureEncoder(**kwargs)


def test_rig_encoders_relative_to_calibration():
    enc = RigEncoders(S)
    x, phi = enc.update([0.0, 0.0, np.pi, 0.0])
    assert (int(x), int(phi)) == (0, 0)                   # upright and centred: zero
    x, phi = enc.update([-0.01, 0.0, np.pi - 0.1, 0.0])
    assert int(x) == round(-0.01 * S.ticks_per_m)
    assert int(phi) == round(-0.1 * S.ticks_per_rad)      # phi = theta - pi (docs/model.md)
    enc.calibrate([0.05, 0.0, 3.0, 0.0])
    assert [int(v) for v in enc.update([0.05, 0.0, 3.0, 0.0])] == [0, 0]


# --- limit switches -----------------------------------------------------------------

def _readings(sw, feeds):
    """The switch's reading after each ``(t, contact, touched)`` feed."""
    return [bool(sw.update(c, t, touched)) for t, c, touched in feeds]


@settings(max_examples=60, deadline=None)
@given(raw=st.lists(st.booleans(), min_size=1, max_size=40),
       touched=st.lists(st.booleans(), min_size=40, max_size=40),
       lag=st.integers(0, 6), extra=st.one_of(st.just(0.0), st.floats(0.01, 0.9)))
def test_the_reading_is_the_contact_delayed(raw, touched, lag, extra):
    # feeds every 1 ms; a delay of (lag + extra) ms reaches the feed ceil(lag + extra) back:
    # the reading is the contact, or a touch between feeds, of that feed (the RC's delay,
    # latched: thesis ch. 16), and nothing before the first one
    dt = 0.001
    debounce = (lag + extra) * dt
    back = lag + (extra > 0.0)
    sw = LimitSwitch(0.195, "right", debounce=debounce)
    touched = touched[: len(raw)]
    feeds = [(round(k * dt, 9), c, tc)
             for k, (c, tc) in enumerate(zip(raw, touched, strict=True))]
    expected = [k >= back and (raw[k - back] or touched[k - back]) for k in range(len(raw))]
    assert _readings(sw, feeds) == expected


def test_a_touch_between_two_samples_is_seen_once_and_late():
    # the cart reaches the switch and leaves it between two 5 ms samples: the latch keeps
    # it, the RC delays it by 5 ms, so the sample after the touch reads it, once
    sw = LimitSwitch(0.195, "right", debounce=0.005)
    t = [0.0, 0.005, 0.010, 0.015, 0.020]
    touched = [False, False, True, False, False]            # during (0.005, 0.010]
    out = _readings(sw, [(ti, False, tc) for ti, tc in zip(t, touched, strict=True)])
    assert out == [False, False, False, True, False]
    # a 3 ms bounce (1 ms grid) shorter than the 5 ms delay is delayed, not hidden
    sw.reset()
    grid = np.round(np.arange(0, 0.02, 0.001), 9)
    raw = (grid >= 0.003) & (grid < 0.006)
    on = grid[[bool(sw.update(r, ti)) for r, ti in zip(raw, grid, strict=True)]]
    assert on.tolist() == pytest.approx([0.008, 0.009, 0.010])


def test_press_held_is_reported_after_the_delay_and_between_feeds_the_contact_holds():
    sw = LimitSwitch(0.195, "right", debounce=0.005)
    t = np.round(np.arange(0, 0.03, 0.001), 9)
    raw = (t >= 0.004) & (t < 0.020)                      # pressed 4..20 ms
    out = np.array([bool(sw.update(r, ti)) for r, ti in zip(raw, t, strict=True)])
    on = t[out]
    assert on[0] == pytest.approx(0.009)                  # 4 ms + 5 ms delay
    assert on[-1] == pytest.approx(0.024)                 # the release is delayed too
    assert out.sum() == raw.sum()                         # as long as the press
    # fed at 0 and 1 ms (closed), then at 100 ms (open): closed until 100 ms, so the
    # readings at 100 and 100.1 ms (which look back to 95 ms) are pressed
    sw.reset()
    feeds = [(0.0, True, False), (0.001, True, False), (0.1, False, False),
             (0.1001, False, False), (0.106, False, False)]
    assert _readings(sw, feeds) == [False, False, True, True, False]


def test_switch_positions_sides_and_validation():
    s = replace(S, switch_inset=0.01, switch_debounce=0.0)
    sw = RailSwitches(s)
    assert sw.right.position == pytest.approx(0.185) and sw.left.position == pytest.approx(-0.185)
    left, right = sw.sense([-0.19, 0.0, 0.186], 0.0)
    assert left.tolist() == [True, False, False]
    assert right.tolist() == [False, False, True]         # debounce 0: the raw contact
    # where the cart went since the last reading latches a switch it touched
    left, right = sw.sense([0.0, 0.0, 0.0], 0.005, ([-0.186, -0.1, 0.0], [0.0, 0.185, 0.1]))
    assert left.tolist() == [True, False, False] and right.tolist() == [False, True, False]
    left, right = sw.sense([0.0, 0.0, 0.0], 0.010)
    assert not left.any() and not right.any()
    # a batch read through the delay has the batch's shape from the first reading on
    late = RailSwitches(replace(s, switch_debounce=0.005))
    assert [r.shape for r in late.sense([0.19, 0.0, 0.0], 0.0)] == [(3,), (3,)]
    assert late.sense([0.0, 0.0, 0.0], 0.005)[1].tolist() == [True, False, False]
    with pytest.raises(ValueError, match="unknown side 'up'"):
        LimitSwitch(0.0, "up")
    with pytest.raises(ValueError, match="debounce must be >= 0 s"):
        LimitSwitch(0.0, "left", debounce=-1.0)
    sw1 = LimitSwitch(0.0, "left")
    sw1.update(False, 1.0)
    with pytest.raises(ValueError, match="time must not go backwards"):
        sw1.update(False, 0.5)


def test_rig_sensors_read():
    board = RigSensors(preset())
    r = board.read([0.195, 0.0, np.pi, 0.0], t=0.0)
    assert int(r.x_ticks) == 19770 and int(r.phi_ticks) == 0   # half the rail
    assert not bool(r.right)                                   # not yet through the RC
    r = board.read([0.0, 0.0, np.pi, 0.0], t=0.005)
    assert bool(r.right) and not bool(r.left)                  # 5 ms later, though gone
    r = board.read([0.0, 0.0, np.pi, 0.0], t=0.010, swept=(-0.195, 0.0))
    assert not bool(r.right) and not bool(r.left)              # the left touch: 5 ms on
    r = board.read([0.0, 0.0, np.pi, 0.0], t=0.015)
    assert bool(r.left) and not bool(r.right)


# --- end stops ----------------------------------------------------------------------

speeds = st.floats(-100.0, 100.0, allow_nan=False)
angles = st.floats(-10.0, 10.0)


@given(x=st.floats(-1.0, 1.0), x_d=speeds, th=angles, th_d=st.floats(-50, 50),
       J_m=st.sampled_from([0.0, 1e-5]))
def test_end_stop_never_lets_the_cart_pass(x, x_d, th, th_d, J_m):
    p = preset()
    p = replace(p, motor=replace(p.motor, J_m=J_m))
    before = np.array([x, x_d, th, th_d])
    after, hit = apply_end_stops(before, p)
    x_stop = p.sensors.x_stop
    assert -x_stop <= after[0] <= x_stop
    at_right, at_left = after[0] >= x_stop, after[0] <= -x_stop
    assert not (at_right and after[1] > 0) and not (at_left and after[1] < 0)
    assert bool(hit) == (abs(x) > x_stop or (abs(x) == x_stop and x * x_d > 0))
    assert after[2] == th                                  # positions do not jump
    cp = effective_cartpole(p)
    # an impulse on the cart leaves the rod's angular momentum about the pivot alone
    h = cp.m * cp.L * np.cos(th)
    assert h * after[1] + cp.J * after[3] == pytest.approx(h * x_d + cp.J * th_d,
                                                           rel=1e-9, abs=1e-9)
    # an inelastic stop never adds energy
    assert float(energy(after, cp)) <= float(energy(before, cp)) + 1e-9 * (1 + x_d**2 + th_d**2)


def test_end_stop_inward_motion_and_current_pass_through():
    p = preset()
    s, hit = end_stop([0.3, -1.0, 2.0, 0.5, 0.7], p, x_min=-0.195, x_max=0.195)
    assert s.tolist() == pytest.approx([0.195, -1.0, 2.0, 0.5, 0.7])   # clamped only
    assert bool(hit)
    s, hit = end_stop([[0.0, 3.0, 2.0, 0.5]], p.cartpole, x_min=-0.195, x_max=0.195)
    assert s.tolist() == [[0.0, 3.0, 2.0, 0.5]] and not bool(hit[0])
    s, _ = end_stop([0.2, 1.0, np.pi, 0.0], p.cartpole, x_min=-0.195, x_max=0.195)
    # upright: the rod's pivot stops, its top keeps going: theta_dot += m L cos x_d / J
    cp = p.cartpole
    assert s[3] == pytest.approx(cp.m * cp.L * math.cos(np.pi) * 1.0 / cp.J)
    assert s[3] < 0                       # the rod's top runs on: phi decreases
    with pytest.raises(ValueError, match="x_min must be < x_max"):
        end_stop([0, 0, 0, 0], p, x_min=1.0, x_max=0.0)
