"""The sampled-data engine: scenarios, events, options, divergence, metrics, export."""

import csv
import io
import math
from dataclasses import replace

import numpy as np
import pytest

from pendolo.controllers.base import Measurement, Status
from pendolo.controllers.gains import gain_preset
from pendolo.errors import InputError, SimulationError
from pendolo.params import params_from_mapping, preset
from pendolo.sim import parse_scenario, settling_time, simulate
from pendolo.sim.engine import MERGE_GAP_S
from pendolo.sim.fastsensors import swept_range

INNER_ONLY = replace(gain_preset("theory"), kp_x=0.0, kd_x=0.0)


class Constant:
    """A test controller: RUN at once, then a fixed duty (or a scripted sequence).

    It has the Controller protocol (reset, step, status, T_s) and no supervisor: nothing
    stops it at a limit switch. The rig lets the rod go one sample after START.
    """

    T_s = 0.005

    def __init__(self, duty=0.0):
        self.duty = duty
        self.status = Status("IDLE")
        self.seen = []

    def reset(self):
        self.status.mode = "IDLE"

    def step(self, m: Measurement):
        self.seen.append(m)
        if self.status.mode == "IDLE":
            self.status.mode = "RUN"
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
    # docs/thesis.md predicts for the outer loop: the supervisor must have stopped the motor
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


def _spans(run, kind, side):
    return [e for e in run.events if e.kind == kind and e.detail == side]


def _samples(run, events):
    """Which samples of ``run`` the interval events cover."""
    on = np.zeros(run.t.size, dtype=bool)
    for e in events:
        on |= (run.t >= e.t - 1e-9) & (run.t < e.t_end - 1e-9)
    return on


def test_first_switch_trip_comes_within_a_sample_of_the_first_contact():
    # practical gains after a 2 degree tilt: the cart first hits the left stop at 4.71 s
    # (a contact of one sample); the switch there closes, the RC delays it 5 ms
    run = simulate(gains="practical", scenario="tilt:2", duration=10.0)
    T, d = run.meta["T_s"], preset().sensors.switch_debounce
    first_stop = next(e for e in run.events if e.kind == "end_stop")
    first_switch = next(e for e in run.events if e.kind == "limit_switch")
    assert first_switch.detail == first_stop.detail
    assert first_stop.t < first_switch.t <= first_stop.t + max(T, d) + 1e-9
    # the supervisor faults on that very sample
    fault = next(e for e in run.events if e.kind == "mode" and e.detail.endswith("FAULT"))
    assert fault.t == pytest.approx(first_switch.t)
    assert run.meta["fault_reason"].startswith("limit switch: " + first_stop.detail)


GRID = [(g, scaling, sc) for g in ("theory", "practical", "tuned")
        for scaling in ("continuous", "per-sample", "berk") for sc in ("tap", "tilt:2", "start")]


@pytest.fixture(scope="module")
def grid_runs():
    runs = []
    for g, scaling, sc in GRID:
        gains = replace(gain_preset(g), scaling=scaling)
        runs.append(simulate(gains=gains, scenario=sc, duration=10.0, noise=0.3))
    return runs


def test_no_run_lists_more_than_40_events(grid_runs):
    # every preset, reading and scenario with encoder jitter, 10 s each: end-stop contacts,
    # switch presses and saturation are intervals, merged across gaps under MERGE_GAP_S
    counts = [len(r.events) for r in grid_runs]
    assert max(counts) <= 40, dict(zip(GRID, counts, strict=True))
    assert any(e.kind == "end_stop" for r in grid_runs for e in r.events)
    assert any(e.kind == "saturation" and e.count > 1 for r in grid_runs for e in r.events)
    for r in grid_runs:
        assert [e.t for e in r.events] == sorted(e.t for e in r.events)
        assert all(e.t_end is None or e.t <= e.t_end <= r.t[-1] for e in r.events)


def test_every_end_stop_contact_is_seen_and_faults_the_supervisor(grid_runs):
    d = preset().sensors.switch_debounce
    faulted = 0
    for r in grid_runs:
        T = r.meta["T_s"]
        lag = round(max(d, T) / T)
        for side in ("left", "right"):
            stop = _samples(r, _spans(r, "end_stop", side))
            pressed = _samples(r, _spans(r, "limit_switch", side))
            # every contact is read as pressed one delay later (the record may end first)
            assert np.all(pressed[lag:][stop[:-lag]])
        contacts = [e.t for e in r.events if e.kind == "end_stop"]
        run_from = next(e.t for e in r.events if e.kind == "release")
        if contacts and "RUN" in r.mode:
            fault = next(e.t for e in r.events if e.kind == "mode" and e.detail.endswith("FAULT"))
            if contacts[0] <= fault:          # not a fall or a stall first
                assert fault <= contacts[0] + lag * T + 1e-9
                faulted += 1
        assert run_from <= r.t[-1]
    assert faulted >= 3


def test_without_delay_the_switch_trips_with_the_contact():
    p = params_from_mapping({"sensors": {"switch_debounce": 0.0}})
    run = simulate(p, gains="practical", scenario="tilt:2", duration=10.0)
    for side in ("left", "right"):
        stop = _samples(run, _spans(run, "end_stop", side))
        assert np.all(_samples(run, _spans(run, "limit_switch", side))[stop])
    first_stop = next(e for e in run.events if e.kind == "end_stop")
    assert next(e for e in run.events if e.kind == "limit_switch").t == first_stop.t


def test_consecutive_contacts_are_one_event_with_their_count():
    # bang against the right stop (+1 for 7 samples, -1 for 5) for 1.1 s, rest, go left
    def duty(k):
        if k < 80:
            return 1.0
        if k < 300:
            return -1.0 if k % 12 < 5 else 1.0
        return 0.0 if k < 320 else -1.0

    run = simulate(controller=Constant(duty), scenario="tilt:0", duration=2.0)
    x_stop = preset().sensors.x_stop
    # independently: the samples where the cart sits clamped at the stop
    at = np.diff(np.r_[0, (run.x >= x_stop).astype(int), 0])
    starts, ends = np.flatnonzero(at == 1), np.flatnonzero(at == -1)
    assert starts.size >= 5 and np.all(run.t[starts[1:]] - run.t[ends[:-1]] < MERGE_GAP_S)
    (right,) = _spans(run, "end_stop", "right")
    assert right.count == starts.size
    assert right.t == pytest.approx(run.t[starts[0]])
    assert right.t_end == pytest.approx(run.t[ends[-1]])
    assert right.as_dict() == {"kind": "end_stop", "t": right.t, "t_end": right.t_end,
                               "count": right.count, "detail": "right"}
    assert f"({starts.size} contacts)" in right.describe()
    (switch,) = _spans(run, "limit_switch", "right")
    assert switch.count == starts.size
    (sat,) = [e for e in run.events if e.kind == "saturation"]
    assert sat.detail == "duty +-1" and sat.count == 2      # +-1 bangs, then 0 for 0.1 s
    left = _spans(run, "end_stop", "left")
    assert len(left) == 1 and left[0].t_end == run.t[-1]    # still there at the end


def test_saturation_stretches_apart_are_separate_events():
    def duty(k):
        return 1.0 if k < 20 else 0.3 if k < 150 else -1.0 if k < 160 else 0.0

    run = simulate(controller=Constant(duty), scenario="tilt:0", duration=1.0)
    sat = [e for e in run.events if e.kind == "saturation"]
    assert [(e.detail, e.count) for e in sat] == [("duty +1", 1), ("duty -1", 1)]
    # step k (from 1, the IDLE one) runs at t = (k - 1) T_s: +1 on steps 2..19, -1 on 150..159
    assert sat[0].t == pytest.approx(0.005) and sat[0].duration == pytest.approx(18 * 0.005)
    assert sat[1].t == pytest.approx(149 * 0.005) and sat[1].duration == pytest.approx(0.05)


def test_a_touch_between_two_samples_trips_the_switch():
    # the cart turns back between two samples; put the right switch inside the bit of
    # travel that no sample sees: only the path between the samples reaches it
    def duty(k):
        return 1.0 if k < 25 else -1.0

    base = simulate(controller=Constant(duty), scenario="tilt:0", duration=0.4)
    k = int(np.argmax(base.x))
    peaks = [swept_range(base.x[j], base.x_dot[j], base.x[j + 1], base.x_dot[j + 1], 0.005)[1]
             for j in (k - 1, k)]
    peak_j = k - 1 + int(np.argmax(peaks))
    assert max(peaks) > base.x[k]
    switch_x = (base.x[k] + max(peaks)) / 2
    p = params_from_mapping({"sensors": {"switch_inset": preset().sensors.x_stop - switch_x}})
    run = simulate(p, controller=Constant(duty), scenario="tilt:0", duration=0.4)
    assert np.all(run.x < p.sensors.switch_x)              # no sample is at the switch
    (press,) = _spans(run, "limit_switch", "right")
    assert press.t == pytest.approx(run.t[peak_j + 1] + p.sensors.switch_debounce)
    assert press.duration == pytest.approx(0.005)          # seen once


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
    [({"duration": -1.0}, r"duration must be >= the sample period T_s = 0.005 s, got -1.0"),
     ({"T_s": 0.0}, r"T_s must be >= 0.0001 s and <= 0.1 s, got 0.0"),
     ({"T_s": 0.5, "duration": 0.1}, r"T_s must be >= 0.0001 s and <= 0.1 s, got 0.5"),
     ({"T_s": 0.01, "duration": 0.005}, r"duration must be >= the sample period"),
     ({"duration": 1e5}, r"duration 100000 s at T_s = 0.005 s is 20000000 samples, about "
                         r"9 GB of memory; at most 2000000 samples"),
     ({"seed": -1}, r"seed must be an integer >= 0 and < 2\*\*32, got -1"),
     ({"seed": 2**32}, r"seed must be an integer >= 0 and < 2\*\*32"),
     ({"seed": 1.5}, r"seed must be an integer"),
     ({"noise": math.nan}, r"noise must be a finite number, got nan"),
     ({"noise": 1e3}, r"noise must be >= 0 ticks and <= 100 ticks"),
     ({"miss_probability": 1.0}, r"miss_probability must be >= 0 and < 1"),
     ({"duration": math.inf}, r"duration must be a finite number"),
     ({"scenario": "wobble"}, r"scenario must be one of"),
     ({"scenario": "tilt:x"}, r"the tilt \[deg\] must be a number, got 'x'"),
     ({"scenario": "tilt:400"}, r"must be between -180 and 180, got 400")],
)
def test_bad_options(kwargs, message):
    with pytest.raises(InputError, match=message):
        simulate(**kwargs)


def test_the_run_ends_at_the_last_sample_within_the_duration():
    run = simulate(scenario="tilt:1", duration=0.0123, T_s=0.005)
    after = run.t[run.t >= run.disturbance_t - 1e-12] - run.disturbance_t
    # 0.0123 s holds two whole 5 ms periods: samples at 0, 5 and 10 ms after the release
    assert after.tolist() == pytest.approx([0.0, 0.005, 0.01])
    assert run.meta["duration"] == pytest.approx(0.01)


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


def test_the_row_metrics_are_each_runs_own():
    # three runs sampled together: settled at 1.0 s, never, inside throughout (by hand)
    from pendolo.sim.trajectory import settling_times, steady_duties, steady_duty

    t = np.arange(0, 3, 0.5)
    y = np.array([[5, 2, 0.1, 0.0, 0.2, 0.1], [5, 2, 0.1, 0.0, 0.2, 3.0], np.zeros(6)])
    found = settling_times(t, y, 1.0)
    assert found[0] == 1.0 and np.isnan(found[1]) and found[2] == 0.0
    assert [settling_time(t, row, 1.0) for row in y] == [1.0, None, 0.0]
    # the duty's RMS and sign changes, zeros skipped: +, -, (0), + is two reversals
    duty = np.array([[0.1, -0.1, 0.0, 0.1, 0.1, 0.1], [0.2] * 6, [0.0] * 6])
    rms, flips = steady_duties(t, duty, since=0.0, after=0.0)
    assert flips.tolist() == [2 / 2.5, 0.0, 0.0]                # over the 2.5 s span
    assert rms[1] == pytest.approx(0.2, rel=1e-15) and rms[2] == 0.0
    assert [steady_duty(t, row, since=0.0, after=0.0) for row in duty] == list(zip(
        rms.tolist(), flips.tolist(), strict=True))
    assert steady_duty(t, duty[0], since=0.0, after=2.5) == (None, None)


def test_metrics_and_csv():
    run = simulate(gains=INNER_ONLY, scenario="tilt:1", duration=2.0)
    m = run.metrics()
    assert m.peak_phi_deg == pytest.approx(np.max(np.abs(np.degrees(run.phi))), rel=1e-12)
    assert 0 < m.rms_duty <= m.peak_duty <= 1.0
    rows = list(csv.reader(io.StringIO(run.to_csv())))
    assert rows[0][:3] == ["t", "x", "x_dot"] and len(rows) == run.t.size + 1
    assert float(rows[-1][0]) == pytest.approx(run.t[-1])
