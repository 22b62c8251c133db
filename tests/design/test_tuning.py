"""The autotuner and the shipped `tuned` preset (thesis ch. 15: the promise, kept)."""

import json
from dataclasses import replace

import numpy as np
import pytest

from pendolo.cli import main
from pendolo.cli.tune import MAX_EVALS as CLI_MAX_EVALS
from pendolo.controllers.base import Measurement
from pendolo.controllers.cascade import CascadeLaw
from pendolo.controllers.gains import GainSet, build_cascade, gain_preset, load_gains
from pendolo.design.loops import cascade_poles, rig_plant
from pendolo.design.tuning import (
    DUTY_RMS_STEADY_MAX,
    MAX_EVALS,
    PROMISE,
    SEED_FILTERS,
    SEED_GRID,
    closed_loop_poles,
    cost,
    evaluate,
    gain_robust,
    lqr_gains,
    margins,
    robust_cases,
    tune,
)
from pendolo.params import preset
from pendolo.sim import simulate

RIGS = ["nominal", "R_a -20%", "R_a +20%", "b -20%", "b +20%", "V_max -20%", "V_max +20%"]
SEEDS = len(SEED_GRID) * len(SEED_FILTERS)
OLD_TUNED = GainSet(kp_phi=0.03874, ki_phi=0.0, kd_phi=0.004388, kp_x=-0.0008329, ki_x=0.0,
                    kd_x=-0.0008590)
"""The unfiltered `tuned` preset this tuner's chatter penalty replaced (docs/tuning.md)."""


@pytest.fixture(scope="module")
def shipped():
    return evaluate(gain_preset("tuned"))


def keeps_the_promise(case):
    return (not case.events and case.phi_settle_s is not None
            and case.phi_settle_s <= PROMISE["phi_settle_s"]
            and case.x_settle_s is not None and case.x_settle_s <= PROMISE["x_settle_s"])


def test_tuned_preset_keeps_the_promise_on_every_rig_late_and_jittered(shipped):
    # thesis ch. 15: the rod settles in ~1 s, the cart returns in ~10 s; on the seven rigs,
    # then on each with the duty one sample late, then with 0.3 tick of encoder jitter
    assert [c.case for c in shipped.cases] == (
        RIGS + [f"{r}, delay" for r in RIGS] + [f"{r}, noise 0.3" for r in RIGS])
    for c in shipped.cases:
        assert keeps_the_promise(c), c
        assert c.meets
    assert shipped.meets and shipped.gain_robust


def test_tuned_preset_duty_is_quiet_once_the_rod_is_up(shipped):
    # the budget: duty RMS <= 0.08 from 3 s after the tap (0.08 A of the 0.96 A stall)
    for c in shipped.cases:
        assert c.duty_rms_steady <= DUTY_RMS_STEADY_MAX, c
    # the unfiltered set it replaced chattered at 0.42 and reversed ~107 times a second
    old = simulate(gains=OLD_TUNED, scenario="tap", duration=11.0).metrics()
    assert old.duty_rms_steady > 5 * DUTY_RMS_STEADY_MAX
    nominal = shipped.cases[0]
    assert nominal.duty_reversals_per_s < old.duty_reversals_per_s / 2


@pytest.mark.parametrize("seed", [1, 3, 4])
def test_tuned_preset_with_other_encoder_jitter(seed):
    # the tuner saw jitter seed 0 only; other draws of the same 0.3 tick jitter must do too
    for name, params in robust_cases(preset()):
        run = simulate(params, gains="tuned", scenario="tap", duration=11.0, noise=0.3,
                       seed=seed)
        m = run.metrics()
        assert m.phi_settle_s is not None and m.phi_settle_s <= PROMISE["phi_settle_s"], name
        assert m.x_settle_s is not None and m.x_settle_s <= PROMISE["x_settle_s"], name
        assert m.duty_rms_steady <= DUTY_RMS_STEADY_MAX, name


def test_a_rod_zero_one_tick_off_leaves_the_cart_off_centre():
    # jitter seed 2 reads the rod one tick off at the calibration sample. Without an
    # integral the loops then balance at phi_sp = the offset: kp_x x = -1 tick, the cart
    # 1 / |kp_x| ticks off (1483 ticks, 14.6 mm > 5 mm): a calibration limit of PD-PD, not
    # of the filter (the unfiltered set rests 1 / 0.000833 ticks = 11.8 mm off)
    g = gain_preset("tuned")
    p = preset()
    run = simulate(p, gains=g, scenario="tap", duration=11.0, noise=0.3, seed=2)
    assert run.phi_ticks[1] == -1 and run.phi[1] == 0.0     # the zero is taken at sample 1
    offset_m = 1.0 / abs(g.kp_x) / p.sensors.ticks_per_m
    assert np.mean(run.x[-400:]) == pytest.approx(offset_m, rel=0.1)
    assert run.metrics().x_settle_s is None


def test_the_batch_scores_what_the_single_run_simulator_scores(shipped):
    # evaluate() runs its 21 cases on the batch simulator; each case scored from
    # simulate() itself (the reference the batch is held to) gives the same numbers
    from pendolo.design.tuning import SENSING_CASES, _case_result

    g = gain_preset("tuned")
    rigs = robust_cases(preset())
    runs = [(name, p, {}) for name, p in rigs] + [
        (f"{name}, {sensing}", p, options) for sensing, options in SENSING_CASES.items()
        for name, p in rigs]
    for (name, p, options), case in zip(runs, shipped.cases, strict=True):
        alone = _case_result(name, simulate(p, gains=g, scenario="tap", duration=11.0,
                                            **options))
        assert alone == case


def test_robust_cases_move_one_parameter_each():
    p = preset()
    cases = dict(robust_cases(p))
    assert cases["R_a -20%"].motor.R_a == pytest.approx(0.8 * p.motor.R_a)
    assert cases["V_max +20%"].motor.V_max == pytest.approx(1.2 * p.motor.V_max)
    assert cases["b +20%"].cartpole.b == pytest.approx(1.2 * p.cartpole.b)
    assert cases["b +20%"].motor == p.motor


def test_lqr_gains_make_the_cascade_a_state_feedback():
    # PD terms only: duty = -(kp_phi kp_x x + kp_phi kd_x x_dot + kp_phi phi + kd_phi phi_dot)
    # in ticks, the velocities as backward differences over T_s (module docstring)
    p = preset()
    g = lqr_gains(p, 30.0, 30.0)
    assert g.kp_x < 0 and g.kd_x < 0 and g.kp_phi > 0   # the thesis' signs (ch. 15)
    c = build_cascade(g, p)
    c.reset()
    c.step(Measurement(start=True))
    c.step(Measurement())                  # calibrated at 0, 0: RUN
    c.step(Measurement(x_ticks=0, phi_ticks=0))
    duty = c.step(Measurement(x_ticks=12, phi_ticks=-3))
    T = p.timing.T_s
    x, xd, phi, phid = 12, 12 / T, -3, -3 / T
    expected = -(g.kp_phi * g.kp_x * x + g.kp_phi * g.kd_x * xd + g.kp_phi * phi
                 + g.kd_phi * phid)
    assert abs(c.phi_setpoint) < g.phi_setpoint_limit_ticks       # not clamped here
    assert duty == pytest.approx(np.clip(expected, -1, 1), rel=1e-12)


COST_MARGIN = 0.10
"""How far above the shipped preset's cost a fresh tuning run may end.

Nelder-Mead's end point depends on round-off (numpy, scipy, BLAS and the CPU change it).
The run that made the preset ended at 1.715; the preset, rounded to 4 digits, costs
1.778. Across the seeds and refinements the cost of candidates that keep the promise
spans 1.7-16 (most of it the slack of settling times and RMS beyond 80 % of their
budgets), so 10 % above the preset separates "the tuner still works" from "the tuner
broke" without pinning its path.
"""


@pytest.mark.slow
def test_tune_from_scratch_keeps_the_promise_near_the_presets_cost(shipped):
    result = tune(progress=False)
    assert result.best.meets                          # every case, every margin check
    assert len(result.best.cases) == 21
    for c in result.best.cases:
        assert keeps_the_promise(c), c
        assert c.duty_rms_steady <= DUTY_RMS_STEADY_MAX, c
    assert result.best.gains.tau_f_phi > 0.0          # the chatter needs the filter
    assert result.best.cost <= shipped.cost * (1 + COST_MARGIN)
    assert result.evaluations <= SEEDS + MAX_EVALS     # the seeds plus the budget


def test_cost_counts_the_steady_duty_and_its_budget():
    # two candidates alike but for the steady duty: the quieter one costs less, and past
    # 80 % of the budget the cost climbs 100 times faster (0.1 vs 10 per unit of ratio)
    shipped = evaluate(gain_preset("tuned")).cases
    def with_rms(rms):
        return cost([replace(c, duty_rms_steady=rms) for c in shipped])
    quiet, loud = with_rms(0.02), with_rms(0.04)
    assert loud - quiet == pytest.approx(0.02 + 0.1 * 0.02 / (0.8 * DUTY_RMS_STEADY_MAX))
    beyond = with_rms(0.08) - with_rms(0.07)
    assert beyond == pytest.approx(0.01 + 10 * 0.01 / (0.8 * DUTY_RMS_STEADY_MAX))


def test_tune_is_deterministic_on_one_machine():
    # two runs in one process take the same path to the same gains, float for float
    first, second = tune(max_evals=2, progress=False), tune(max_evals=2, progress=False)
    assert first.best.gains == second.best.gains
    assert first.best.cost == second.best.cost
    assert first.history == second.history


def test_tune_command_writes_a_gain_file(tmp_path, capsys):
    out = tmp_path / "g.toml"
    assert main(["tune", "--max-evals", "0", "--json", "-o", str(out)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["best"]["meets"] is True and doc["evaluations"] == SEEDS
    assert doc["best"]["worst_duty_rms_steady"] <= DUTY_RMS_STEADY_MAX
    assert {"duty_rms_steady", "duty_reversals_per_s"} <= set(doc["best"]["cases"][0])
    assert {"tau_f_phi", "tau_f_x"} <= set(doc["seeds"][0])
    assert set(doc["margins"]) == {"inner", "outer"}
    g = load_gains(out)
    assert g.to_dict() == pytest.approx(doc["best"]["gains"])
    assert g.tau_f_phi > 0.0


def test_tune_command_default_budget_is_the_tuners():
    assert CLI_MAX_EVALS == MAX_EVALS


# ---------------------------------------------------------------- the linear check


@pytest.mark.parametrize("gains", ["theory", "practical", OLD_TUNED], ids=str)
def test_closed_loop_poles_without_filters_are_the_loops_cascade_poles(gains):
    # independent reference: pendolo.design.loops (control.interconnect of the firmware PIDs)
    p = preset()
    g = load_gains(gains) if isinstance(gains, str) else gains
    ours, theirs = closed_loop_poles(p, g), cascade_poles(p, g, discrete=True)
    ours = np.sort_complex(ours[np.abs(ours) > 1e-9])
    theirs = np.sort_complex(theirs[np.abs(theirs) > 1e-9])
    assert ours == pytest.approx(theirs, abs=1e-9)


def _firmware_envelope(gains, x_factor, samples=1500):
    """The board's CascadeLaw on the ZOH plant, from a 0.001-tick tilt: |duty| per 250."""
    p = preset()
    T = p.timing.T_s
    plant = rig_plant(p, T_s=T)
    A, B, C = (np.asarray(M, dtype=float) for M in (plant.A, plant.B, plant.C))
    g = gains
    law = CascadeLaw(g.kp_phi, g.ki_phi, g.kd_phi, x_factor * g.kp_x, x_factor * g.ki_x,
                     x_factor * g.kd_x, T, tau_f_phi=g.tau_f_phi, tau_f_x=g.tau_f_x)
    state = np.array([0.0, 0.0, 0.001 / p.sensors.ticks_per_rad, 0.0])
    duty = []
    for _ in range(samples):
        x, phi = (float(v) for v in C @ state)     # unquantised: the linear loop
        duty.append(law.step(x, phi))
        state = A @ state + B[:, 0] * duty[-1]
    envelope = np.abs(np.array(duty)).reshape(-1, 250).max(axis=1)
    assert np.all(envelope < 0.1)                  # far from every clamp: linear
    return envelope


def test_closed_loop_poles_with_filters_predict_the_firmwares_stability_limit():
    # the cart loop's gains raised until the poles cross the unit circle; the board's own
    # PIDs (pid.py, filters included) on the same plant grow beyond that factor and decay
    # below it: the linear model is the firmware's
    g = gain_preset("tuned")
    p = preset()
    lo, hi = 1.0, 3.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        stable = np.max(np.abs(closed_loop_poles(p, g, x_factor=mid))) < 1.0
        lo, hi = (mid, hi) if stable else (lo, mid)
    decays = _firmware_envelope(g, 0.98 * lo)
    grows = _firmware_envelope(g, 1.02 * lo)
    assert decays[-1] < decays[1] and grows[-1] > grows[1]
    # without the filters in the model the limit is elsewhere: the filters matter
    bare = replace(g, tau_f_phi=0.0, tau_f_x=0.0)
    assert abs(np.max(np.abs(closed_loop_poles(p, bare, x_factor=lo))) - 1.0) > 1e-3


def test_gain_robust_uses_the_filtered_loops():
    p = preset()
    g = gain_preset("tuned")
    assert gain_robust(p, g)
    # a filter this slow on the rod leaves no 3 dB margin (docs/tuning.md)
    assert not gain_robust(p, replace(g, tau_f_phi=0.04))


def test_margins_of_the_filtered_preset_are_those_of_its_firmware():
    # the loop functions model pid.py's derivative filter, so margins() reports numbers
    # only after checking their closed double loop has the firmware's poles
    out = margins(preset(), gain_preset("tuned"))
    assert out["outer"]["stable"] is True and "stable" in out["outer"]["verdict"]
    assert out["outer"]["gain_margin_db"] > 1.0 and out["outer"]["phase_margin_deg"] > 10.0
    # L_Phi's zero at s = 0: PD alone cannot hold the rod, the cascade does (N = 0, P = 1)
    assert out["inner"]["stable"] is False and "P = 1" in out["inner"]["verdict"]
    unfiltered = margins(preset(), OLD_TUNED)
    assert unfiltered["outer"]["gain_margin_db"] == pytest.approx(2.95, abs=0.05)


def test_tune_rejects_a_bad_budget(capsys):
    assert main(["tune", "--max-evals", "-3"]) == 2
    assert "--max-evals must be between 0 and 10000, got -3" in capsys.readouterr().err
