"""The double loop and its supervisor: signs, calibration, faults on the same sample, RESET."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pendolo.controllers.base import Controller, Measurement
from pendolo.controllers.cascade import (
    CALIBRATE,
    FAULT,
    IDLE,
    RUN,
    CascadeController,
)

PRACTICAL = (0.16, 3.0, 0.0, -0.003, 0.0, -0.00004)  # thesis ch. 18, "valore pratico"
T_S = 0.005


def controller(**options: object) -> CascadeController:
    return CascadeController(*PRACTICAL, T_S, **options)  # type: ignore[arg-type]


def running(x0: int = 100, phi0: int = -40, **options: object) -> CascadeController:
    """A controller calibrated at the raw counts ``(x0, phi0)``, now in RUN."""
    c = controller(**options)
    c.step(Measurement(x0, phi0, start=True))
    c.step(Measurement(x0, phi0))
    assert c.mode == RUN
    return c


def test_starts_idle_with_zero_duty() -> None:
    c = controller()
    assert isinstance(c, Controller)
    assert (c.mode, c.duty, c.fault_reason, c.x_zero, c.phi_zero) == (IDLE, 0.0, None, None,
                                                                       None)
    assert c.step(Measurement(0, 300)) == 0.0  # no START: nothing happens
    assert c.mode == IDLE


def test_start_calibrates_then_runs_from_the_next_sample() -> None:
    c = controller()
    assert c.step(Measurement(7, 9, start=True)) == 0.0
    assert c.mode == CALIBRATE
    assert c.step(Measurement(100, -40)) == 0.0  # the zero: these counts
    assert (c.mode, c.x_zero, c.phi_zero) == (RUN, 100, -40)
    c.step(Measurement(100, -30))  # phi = +10 ticks
    assert c.phi == 10 and c.x == 0


def test_calibration_can_take_several_samples_and_uses_the_last() -> None:
    c = controller(calibration_samples=3)
    c.step(Measurement(0, 0, start=True))
    for k, raw in enumerate([(1, 1), (2, 2)]):
        c.step(Measurement(*raw))
        assert c.mode == CALIBRATE, k
    c.step(Measurement(3, 5))
    assert (c.mode, c.x_zero, c.phi_zero) == (RUN, 3, 5)


def test_rod_leaning_left_pushes_the_cart_left() -> None:
    # phi > 0: the rod's top to the left (docs/model.md); catching it needs duty < 0
    c = running()
    duty = c.step(Measurement(100, -40 + 5))
    assert duty == pytest.approx(0.16 * -5 + 3.0 * T_S * -5)  # Kp e + Ki T_s e, e = -5
    assert duty < 0.0


def test_cart_right_of_centre_moves_the_rod_setpoint_left() -> None:
    # thesis ch. 17: x > 0 -> PID_X moves the pendulum's setpoint to the left (phi_sp > 0)
    c = running()
    c.step(Measurement(100 + 1000, -40))
    # e = -1000, KpX = -0.003: +3; dMeas = 1000, KdX/T_s = -0.008: +8 ticks
    assert c.phi_setpoint == pytest.approx(3.0 + 8.0)
    assert c.phi_setpoint > 0.0
    c.step(Measurement(100 + 1000, -40))  # cart at rest right of centre: P only
    assert c.phi_setpoint == pytest.approx(3.0)


def test_at_the_centre_the_rod_setpoint_is_upright() -> None:
    c = running()
    assert c.step(Measurement(100, -40)) == 0.0
    assert c.phi_setpoint == 0.0


def test_rod_setpoint_saturates_at_100_ticks() -> None:
    c = running()
    c.step(Measurement(100 + 19000, -40))
    assert c.phi_setpoint == 100.0
    c.step(Measurement(100 - 19000, -40))
    assert c.phi_setpoint == -100.0


def test_duty_saturates_at_the_duty_limit() -> None:
    c = running(duty_limit=0.5)
    assert c.step(Measurement(100, 60)) == -0.5


@pytest.mark.parametrize("switch", ["left_switch", "right_switch"])
def test_limit_switch_gives_zero_duty_on_the_same_sample(switch: str) -> None:
    c = running()
    assert c.step(Measurement(100, 0)) != 0.0  # rod off upright: the loop pushes
    duty = c.step(Measurement(100, 0, **{switch: True}))
    assert duty == 0.0 and c.duty == 0.0
    assert c.mode == FAULT
    side = switch.split("_")[0]
    assert c.fault_reason == f"limit switch: {side} end of the rail reached in RUN"


def test_limit_switch_during_calibration_faults() -> None:
    c = controller()
    c.step(Measurement(0, 0, start=True))
    assert c.step(Measurement(0, 0, left_switch=True)) == 0.0
    assert c.mode == FAULT


def test_fall_beyond_the_limit_gives_zero_duty_on_the_same_sample() -> None:
    # 30 deg at 2000 ticks/rev = 166.67 ticks: 166 still runs, 167 is a fall
    c = running(x0=0, phi0=0)
    assert c.fall_limit_ticks == pytest.approx(166.6667, rel=1e-6)
    assert c.step(Measurement(0, 166)) == -1.0
    assert c.mode == RUN
    assert c.step(Measurement(0, -167)) == 0.0
    assert c.mode == FAULT
    assert c.fault_reason == "fall: |phi| = 167 ticks > 166.7 ticks (30 deg)"


def test_fall_limit_is_a_parameter() -> None:
    c = running(x0=0, phi0=0, fall_limit_deg=10.0, ticks_per_rev=4000)
    assert c.fall_limit_ticks == pytest.approx(111.111, rel=1e-5)
    c.step(Measurement(0, 112))
    assert c.mode == FAULT


def test_a_stalled_cart_faults() -> None:
    # rod held at +100 ticks: duty -1 every sample, and the cart count never changes
    c = running(x0=0, phi0=0, stall_samples=5)
    for k in range(5):
        assert c.step(Measurement(0, 100)) == -1.0, k  # the first sample had duty 0 before
    assert c.step(Measurement(0, 100)) == 0.0
    assert c.mode == FAULT
    assert c.fault_reason == "stall: cart count unchanged for 5 samples at |duty| >= 0.6"


def test_a_moving_cart_or_a_low_duty_is_no_stall() -> None:
    c = running(x0=0, phi0=0, stall_samples=3)
    for k in range(20):
        c.step(Measurement(k % 2, 100))  # moving: one tick back and forth
    assert c.mode == RUN
    c = running(x0=0, phi0=0, stall_samples=3)
    for _ in range(20):
        c.step(Measurement(0, 1))  # still, but |duty| ~ 0.175 < 0.6
    assert c.mode == RUN


def test_fault_holds_until_reset_and_start_after_reset_calibrates_first() -> None:
    c = running(x0=0, phi0=0)
    c.step(Measurement(0, 0, right_switch=True))
    assert c.step(Measurement(0, 0, start=True)) == 0.0  # START ignored in FAULT
    assert c.step(Measurement(5, 10)) == 0.0
    assert c.mode == FAULT
    assert c.step(Measurement(5, 10, reset=True)) == 0.0
    assert (c.mode, c.fault_reason, c.x_zero, c.phi_zero) == (IDLE, None, None, None)
    c.step(Measurement(5, 10, start=True))
    assert c.mode == CALIBRATE  # not RUN: the old zero is gone
    c.step(Measurement(20, 30))
    assert (c.mode, c.x_zero, c.phi_zero) == (RUN, 20, 30)


def test_reset_in_run_zeroes_the_duty_and_the_pids() -> None:
    c = running(x0=0, phi0=0)
    for _ in range(10):
        c.step(Measurement(0, 20))
    assert c.pid_phi.integral != 0.0
    assert c.step(Measurement(0, 20, reset=True)) == 0.0
    assert c.mode == IDLE
    assert c.pid_phi.integral == 0.0 and c.pid_x.integral == 0.0
    assert c.pid_phi.output == 0.0 and c.phi_setpoint == 0.0


def test_reset_wins_over_start_in_the_same_sample() -> None:
    c = controller()
    c.step(Measurement(0, 0, start=True, reset=True))
    assert c.mode == IDLE


def test_start_is_ignored_while_running() -> None:
    c = running()
    c.step(Measurement(100, -40, start=True))
    assert (c.mode, c.x_zero) == (RUN, 100)


def test_berk_cascade_is_centred_by_its_bias() -> None:
    c = CascadeController(*PRACTICAL, T_S, scaling="berk")
    assert c.pid_phi.input_limits == (-1000.0, 1000.0)
    assert c.pid_x.input_limits == (-19770.0, 19770.0)
    c.step(Measurement(0, 0, start=True))
    c.step(Measurement(0, 0))
    assert c.step(Measurement(0, 0)) == 0.0  # without bias 0 Berk's output would be -1
    assert c.step(Measurement(0, 1)) < 0.0


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"ticks_per_rev": 0}, "ticks_per_rev must be a finite number > 0 ticks, got 0"),
    ({"rail_ticks": math.inf}, "rail_ticks must be a finite number > 0 ticks, got inf"),
    ({"phi_setpoint_limit_ticks": -1.0},
     "phi_setpoint_limit_ticks must be a finite number > 0 ticks, got -1.0"),
    ({"duty_limit": 1.5}, "duty_limit must be <= 1, got 1.5"),
    ({"fall_limit_deg": 200.0}, "fall_limit_deg must be <= 180 deg, got 200.0"),
    ({"stall_duty": math.nan}, "stall_duty must be a finite number > 0, got nan"),
    ({"stall_samples": 0}, "stall_samples must be an integer >= 1, got 0"),
    ({"calibration_samples": 1.5}, "calibration_samples must be an integer >= 1, got 1.5"),
    ({"scaling": "z"}, "unknown scaling 'z'"),
])
def test_bad_options_are_refused(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError) as info:
        controller(**kwargs)
    assert str(info.value).startswith(message)


def test_repr_shows_both_pids_and_the_mode() -> None:
    text = repr(controller())
    assert text.startswith("CascadeController(pid_phi=PID(kp=0.16, ki=3.0")
    assert "pid_x=PID(kp=-0.003" in text and text.endswith("mode='IDLE')")


# ---------------------------------------------------------------- invariants

counts = st.integers(min_value=-40000, max_value=40000)
measurements = st.builds(Measurement, counts, counts, st.booleans(), st.booleans(),
                         st.booleans(), st.booleans())


@settings(max_examples=200, deadline=None)
@given(st.lists(measurements, max_size=60))
def test_duty_is_bounded_and_zero_outside_run(seq: list[Measurement]) -> None:
    c = controller()
    for m in seq:
        duty = c.step(m)
        assert -1.0 <= duty <= 1.0
        if c.mode != RUN or m.left_switch or m.right_switch or m.reset:
            assert duty == 0.0
        assert -100.0 <= c.phi_setpoint <= 100.0
        assert (c.fault_reason is not None) == (c.mode == FAULT)


@settings(max_examples=100, deadline=None)
@given(st.lists(measurements, max_size=40), st.lists(measurements, max_size=40))
def test_reset_restores_the_initial_state(first: list, second: list) -> None:
    c, fresh = controller(), controller()
    for m in first:
        c.step(m)
    c.reset()
    assert [c.step(m) for m in second] == [fresh.step(m) for m in second]
    assert (c.mode, c.fault_reason) == (fresh.mode, fresh.fault_reason)
