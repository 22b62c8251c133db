"""The engine's scalar sensors read exactly what the vectorised RigSensors read."""

import numpy as np
import pytest

from pendolo.params import params_from_mapping
from pendolo.physics.sensors import RigSensors
from pendolo.sim.fastsensors import ScalarRigSensors, swept_range


@pytest.mark.parametrize("debounce", [0.0, 0.012, 0.0125])
def test_scalar_and_vector_sensors_agree_along_a_trajectory(debounce):
    p = params_from_mapping({"sensors": {"switch_debounce": debounce, "switch_inset": 0.01}})
    rng = np.random.default_rng(9)
    n = 4000
    t = np.arange(n) * 0.001
    # a cart wandering over the whole rail, bouncing at both switches, and a swinging rod
    x = 0.2 * np.sin(0.9 * t) * np.sign(np.sin(7 * t) + 0.3) + 1e-3 * rng.normal(size=n)
    theta = np.pi + 0.8 * np.sin(3.1 * t) + 0.01 * rng.normal(size=n)
    # where the cart went between readings: a few mm beyond the reading, now and then
    lo = x - rng.exponential(0.002, size=n) * (rng.random(n) < 0.3)
    hi = x + rng.exponential(0.002, size=n) * (rng.random(n) < 0.3)
    vec, sca = RigSensors(p), ScalarRigSensors(p)
    changes = touches = 0
    last = None
    for k in range(n):
        swept = (float(lo[k]), float(hi[k]))
        r = vec.read([x[k], 0.0, theta[k], 0.0], t[k], swept)
        s = sca.read(x[k], theta[k], t[k], swept)
        assert (int(r.x_ticks), int(r.phi_ticks), bool(r.left), bool(r.right)) == s
        changes += last is not None and s[2:] != last
        last = s[2:]
        touches += abs(x[k]) < p.sensors.switch_x <= max(-lo[k], hi[k])
    assert changes >= 4 and touches >= 4   # the switches and the latch really were exercised


def test_swept_range_is_exact_for_a_constant_acceleration():
    # the cubic Hermite through the ends of a parabola is the parabola: its extreme is
    # the vertex x0 - v0^2 / (2 a) at t = -v0 / a when that falls inside the step
    h = 0.005
    for x0, v0, a in [(0.19, 0.8, -400.0), (-0.19, -0.3, 150.0), (0.0, 0.5, 3.0)]:
        x1, v1 = x0 + v0 * h + a * h * h / 2, v0 + a * h
        lo, hi = swept_range(x0, v0, x1, v1, h)
        t_v = -v0 / a
        inside = 0.0 < t_v < h
        vertex = x0 - v0 * v0 / (2 * a)
        ref_lo = min(x1, vertex) if inside and a > 0 else x1
        ref_hi = max(x1, vertex) if inside and a < 0 else x1
        assert (lo, hi) == pytest.approx((ref_lo, ref_hi), abs=1e-15)


def test_noise_and_misses_are_seeded():
    p = params_from_mapping({})
    a = ScalarRigSensors(p, noise=0.7, miss_probability=0.1, rng=3)
    b = ScalarRigSensors(p, noise=0.7, miss_probability=0.1, rng=3)
    xs = np.linspace(0, 0.1, 200)
    ra = [a.read(x, np.pi + 10 * x, 0.0)[:2] for x in xs]
    rb = [b.read(x, np.pi + 10 * x, 0.0)[:2] for x in xs]
    assert ra == rb
    # misses accumulate: the cart count ends below the ideal count
    assert ra[-1][0] < round(0.1 * p.sensors.ticks_per_m)


def test_ideal_reading_equals_ideal_ticks():
    from pendolo.physics.sensors import ideal_ticks

    p = params_from_mapping({})
    board = ScalarRigSensors(p)
    for k, (x, th) in enumerate([(0.01, 3.0), (-0.12, 3.5), (0.0, np.pi)]):
        xt, pt, _, _ = board.read_ideal(x, th, 0.001 * k)
        ref = ideal_ticks([x, 0.0, th, 0.0], p)
        assert (xt, pt) == pytest.approx((float(ref[0]), float(ref[1])), rel=1e-14, abs=1e-12)
