"""Continuous-time runs of the rig with exact end stops (pendolo.experiments)."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pendolo.errors import InputError, SimulationError
from pendolo.experiments import integrate_rig, open_loop_tap, wrap_angle
from pendolo.params import preset
from pendolo.physics.motor import back_emf_damping, effective_cartpole
from pendolo.physics.rig import rest_state, rig_tap

THESIS = preset()


def test_wrap_angle():
    assert wrap_angle([np.pi, -np.pi, 3 * np.pi, 0.1]).tolist() == pytest.approx(
        [np.pi, np.pi, np.pi, 0.1])


def test_momentum_balance_gives_the_displacement():
    # d/dt[(M+m) x_d + m L cos(th) th_d] = -b_total x_d at duty 0 (no stop reached), so
    # p(t) - p(0) = -b_total (x(t) - x(0)) at every instant: the cart ends P / b_total away
    run = open_loop_tap(THESIS, duration=5.0).run
    cp = effective_cartpole(THESIS)
    x, x_d, th, th_d, _ = run.states.T
    p = (cp.M + cp.m) * x_d + cp.m * cp.L * np.cos(th) * th_d
    b_total = cp.b + back_emf_damping(THESIS.motor)
    assert p[0] == pytest.approx(1.0)                                  # the 1 N s tap
    assert np.allclose(p - p[0], -b_total * (x - x[0]), atol=1e-7)
    assert 1.0 / b_total == pytest.approx(0.074611, rel=1e-4)          # 7.46 cm


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(impulse=st.floats(-20.0, 20.0).filter(lambda j: abs(j) > 0.05),
       bridge=st.sampled_from(["brake", "coast"]))
def test_cart_never_passes_an_end_stop(impulse, bridge):
    # a tap of up to 20 N s sends the cart at up to 34 m/s towards a stop
    r = open_loop_tap(THESIS, duration=1.0, impulse=impulse, bridge=bridge, sample=0.002)
    x_stop = THESIS.sensors.x_stop
    assert r.max_abs_x_m <= x_stop + 1e-9
    # braked, the cart stops within P / 13.4 N s/m; coasting (b only), a tap above
    # ~0.13 N s carries it past 0.195 m within the second (1.69 m/s per N s): 0.5 for margin
    if abs(impulse) > 3.0 or (bridge == "coast" and abs(impulse) > 0.5):
        assert r.end_stop_hit
    hits = [ev for ev in r.run.stop_events if ev.kind == "hit"]
    assert all(ev.side == ("right" if ev.x_dot > 0 else "left") for ev in hits)


def test_pushed_against_a_stop_the_cart_stays_there():
    # full duty to the right: the cart reaches the stop, stays in contact, the rod swings
    y0 = rest_state(THESIS, theta=0.0)
    run = integrate_rig(THESIS, y0, 2.0, duty=1.0)
    after = run.t > 0.5
    assert np.all(run.states[after, 0] == pytest.approx(THESIS.sensors.x_stop))
    assert np.all(run.states[after, 1] == 0.0)
    assert run.stop_events[0].kind == "hit" and run.stop_events[0].side == "right"
    assert np.ptp(run.states[after, 2]) > 0.1                        # the rod still swings


def test_without_end_stops_the_cart_runs_on():
    y0 = rig_tap(rest_state(THESIS), 20.0, THESIS)
    run = integrate_rig(THESIS, y0, 0.5, bridge="coast", end_stops=False)
    assert np.max(run.states[:, 0]) > 1.0
    assert run.stop_events == ()


def test_five_state_rig_with_stops():
    p = replace(THESIS, motor=replace(THESIS.motor, L_a=1e-3, J_m=1e-5))
    y0 = rig_tap(rest_state(p), 5.0, p)
    run = integrate_rig(p, y0, 1.0, method="LSODA")
    assert run.states.shape[1] == 5
    assert np.max(np.abs(run.states[:, 0])) <= p.sensors.x_stop + 1e-9


def test_without_inductance_the_current_entry_is_carried():
    # L_a = 0: the run from the 5-entry state is the run from its first four, to the last
    # bit (the solver's error control sees only them), the fifth entry carried
    y0 = rig_tap(rest_state(THESIS), 0.5, THESIS)
    y0[4] = 0.25
    run5, run4 = (integrate_rig(THESIS, y, 0.3, duty=0.2) for y in (y0, y0[:4]))
    assert run5.states.shape == (len(run5.t), 5) and run4.states.shape == (len(run4.t), 4)
    assert np.array_equal(run5.states[:, :4], run4.states)
    assert np.all(run5.states[:, 4] == 0.25)


def test_grid_and_final_state():
    run = integrate_rig(THESIS, rig_tap(rest_state(THESIS), 0.1, THESIS), 0.255, sample=0.01)
    assert run.t[0] == 0.0 and run.t[-1] == 0.255 and len(run.t) == 27
    assert np.all(np.diff(run.t) > 0)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"duration": -1.0}, r"duration must be > 0 s, got -1\.0"),
    ({"duration": float("nan")}, "duration must be > 0 s, got nan"),
    ({"duration": 1.0, "sample": 0.0}, r"sample must be > 0 s, got 0\.0"),
    ({"duration": 1.0, "bridge": "off"}, "bridge must be one of brake, coast, got 'off'"),
])
def test_integrate_rig_validation(kwargs, message):
    with pytest.raises(InputError, match=message):
        integrate_rig(THESIS, rest_state(THESIS), **kwargs)


def test_bad_initial_states():
    with pytest.raises(InputError, match=r"state0 must have shape \(5,\) or \(4,\) for L_a "
                       r"= 0\.0 H, got \(3,\)"):
        integrate_rig(THESIS, [0.0, 0.0, 0.0], 1.0)
    inductive = replace(THESIS, motor=replace(THESIS.motor, L_a=1e-3))
    with pytest.raises(InputError, match=r"state0 must have shape \(5,\) for L_a = 0\.001 H"):
        integrate_rig(inductive, [0.0, 0.0, 0.0, 0.0], 1.0)
    with pytest.raises(InputError, match="state0 must be finite"):
        integrate_rig(THESIS, [np.nan, 0.0, 0.0, 0.0], 1.0)
    with pytest.raises(InputError, match="impulse must be a finite number"):
        open_loop_tap(THESIS, impulse=float("inf"))


def test_non_finite_state_is_a_simulation_error():
    with pytest.raises(SimulationError, match=r"at t = 0 s, state \[") as info:
        integrate_rig(THESIS, [0.0, 1e200, 3.0, 1e200], 1.0)
    assert "non-finite" in str(info.value)
