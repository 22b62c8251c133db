"""The sampled-data engine: scenarios, events, options, divergence, metrics, export."""

import csv
import io
import math
from dataclasses import replace

import numpy as np
import pytest

from pendolo.controllers.base import Measurement
from pendolo.controllers.gains import gain_preset
from pendolo.errors import InputError, SimulationError
from pendolo.params import preset
from pendolo.sim import parse_scenario, settling_time, simulate

INNER_ONLY = replace(gain_preset("theory"), kp_x=0.0, kd_x=0.0)


class Constant:
    """A test controller: RUN at once, then a fixed duty (or a scripted sequence)."""

    T_s = 0.005

    def __init__(self, duty=0.0):
        self.duty = duty
        self.mode = "IDLE"
        self.seen = []

    def reset(self):
        self.mode = "IDLE"

    def step(self, m: Measurement):
        self.seen.append(m)
        if self.mode == "IDLE":
            self.mode = "RUN"
            return 0.0
        return self.duty(len(self.seen)) if callable(self.duty) else self.duty


@pytest.mark.parametrize("gains", ["theory", "practical"])
def test_thesis_gain_sets_run_to_the_end_after_the_tap(gains):
    run = simulate(gains=gains, scenario="tap", duration=10.0)
    assert run.t[-1] - run.disturbance_t == pytest.approx(10.0)
    kinds = {e.kind for e in run.events}
    assert {"mode", "release"} <= kinds
    m = run.metrics()
    # with the default (continuous) reading both sets lose the rod after the tap, as
    # SPEC §6 predicts for the outer loop: the supervisor must have stopped the motor
    assert m.phi_settle_s is None
    assert kinds & {"fall", "limit_switch", "end_stop"}
    assert run.mode[-1] == "FAULT"
    after = np.array(run.mode) == "FAULT"
    assert np.all(run.duty[after] == 0.0)


def test_start_sequence_calibrates_then_runs():
    run = simulate(gains=INNER_ONLY, scenario="start", duration=1.0)
    modes = [e.detail for e in run.events if e.kind == "mode"]
    assert modes[:2] == ["IDLE -> CALIBRATE", "CALIBRATE -> RUN"]
    first = next(e for e in run.events if e.kind == "mode")
    assert first.t == pytest.approx(0.2)            # 0.2 s idle before START
    release = next(e for e in run.events if e.kind == "release")
    k = int(np.flatnonzero(run.t >= release.t)[1])
    assert math.degrees(run.phi[k]) == pytest.approx(2.0, abs=0.2)   # placed 2 deg off


def test_inner_loop_balances_a_small_tilt():
    run = simulate(gains=INNER_ONLY, scenario="tilt:1", duration=5.0)
    assert run.mode[-1] == "RUN"
    assert run.metrics().peak_phi_deg < 1.5


def test_limit_switch_event_and_end_stop():
    run = simulate(controller=Constant(1.0), scenario="tilt:0", duration=1.0)
    kinds = [e.kind for e in run.events]
    assert "limit_switch" in kinds and "end_stop" in kinds
    assert np.max(run.x) <= preset().sensors.x_stop + 1e-12   # never past the stop


def test_divergence_stops_with_when_and_where():
    with pytest.raises(SimulationError, match=r"non-finite between t = 0\.0\d+ s"):
        simulate(controller=Constant(lambda k: math.nan if k > 3 else 0.0), scenario="tilt:1",
                 duration=1.0)


def test_delay_shifts_the_duty_by_one_sample():
    def pulse(k):
        return 1.0 if k == 3 else 0.0

    now = simulate(controller=Constant(pulse), scenario="tilt:0", duration=0.05)
    late = simulate(controller=Constant(pulse), scenario="tilt:0", duration=0.05, delay=True)
    # with the delay the cart starts moving one sample later
    first_move = [int(np.flatnonzero(np.abs(r.x_dot) > 1e-6)[0]) for r in (now, late)]
    assert first_move[1] == first_move[0] + 1


def test_ideal_sensing_gives_exact_ticks():
    c = Constant(0.2)
    simulate(controller=c, scenario="tilt:3", duration=0.05, ideal_sensing=True)
    m = c.seen[3]
    assert isinstance(m.phi_ticks, float) and not float(m.phi_ticks).is_integer()
    c = Constant(0.2)
    simulate(controller=c, scenario="tilt:3", duration=0.05)
    assert all(isinstance(m.phi_ticks, int) for m in c.seen)
    assert c.seen[2].phi_ticks == round(math.radians(3) * 2000 / (2 * math.pi))   # 17


def test_pulse_scenario_moves_the_cart():
    run = simulate(controller=Constant(0.0), scenario="pulse:2:0.1", duration=0.3)
    assert run.x[-1] > 0.001


def test_controller_period_must_match():
    c = Constant()
    c.T_s = 0.001
    with pytest.raises(InputError, match=r"controller T_s must equal the simulation's 0\.005"):
        simulate(controller=c)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"duration": -1.0}, r"duration must be > 0 s"),
     ({"T_s": 0.0}, r"T_s must be > 0 s"),
     ({"duration": math.inf}, r"duration must be a finite number"),
     ({"scenario": "wobble"}, r"scenario must be one of"),
     ({"scenario": "tilt:x"}, r"the tilt \[deg\] must be a number, got 'x'"),
     ({"scenario": "tilt:400"}, r"must be between -180 and 180, got 400")],
)
def test_bad_options(kwargs, message):
    with pytest.raises(InputError, match=message):
        simulate(**kwargs)


def test_scenarios_parse():
    assert parse_scenario("tap").impulse_Ns == 1.0
    assert parse_scenario("tap:0.5").impulse_Ns == 0.5
    assert parse_scenario("pulse:3:0.2").pulse_s == 0.2
    assert parse_scenario("start").idle_s == 0.2


def test_settling_time():
    t = np.arange(0, 3, 0.5)
    assert settling_time(t, np.array([5, 2, 0.1, 0.0, 0.2, 0.1]), 1.0) == 1.0
    assert settling_time(t, np.array([5, 2, 0.1, 0.0, 0.2, 3.0]), 1.0) is None
    assert settling_time(t, np.zeros(6), 1.0, since=1.0) == 0.0
    # entered the band only at the very end: not seen to settle
    assert settling_time(t, np.array([5, 5, 5, 5, 5, 0.0]), 1.0, min_hold=0.5) is None


def test_metrics_and_csv():
    run = simulate(gains=INNER_ONLY, scenario="tilt:1", duration=2.0)
    m = run.metrics()
    assert m.peak_phi_deg == pytest.approx(np.max(np.abs(np.degrees(run.phi))), rel=1e-12)
    assert 0 < m.rms_duty <= m.peak_duty <= 1.0
    rows = list(csv.reader(io.StringIO(run.to_csv())))
    assert rows[0][:3] == ["t", "x", "x_dot"] and len(rows) == run.t.size + 1
    assert float(rows[-1][0]) == pytest.approx(run.t[-1])
