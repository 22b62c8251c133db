"""The autotuner and the shipped `tuned` preset (thesis ch. 15: the promise, kept)."""

import json

import numpy as np
import pytest

from pendolo.cli import main
from pendolo.controllers.base import Measurement
from pendolo.controllers.gains import build_cascade, gain_preset, load_gains
from pendolo.design.tuning import PROMISE, evaluate, lqr_gains, robust_cases, tune
from pendolo.params import preset


@pytest.fixture(scope="module")
def shipped():
    return evaluate(gain_preset("tuned"))


def test_tuned_preset_keeps_the_promise_on_every_rig(shipped):
    # thesis ch. 15: the rod settles in ~1 s, the cart returns in ~10 s
    assert [c.case for c in shipped.cases] == [
        "nominal", "R_a -20%", "R_a +20%", "b -20%", "b +20%", "V_max -20%", "V_max +20%"]
    for c in shipped.cases:
        assert not c.events, c
        assert c.phi_settle_s is not None and c.phi_settle_s <= PROMISE["phi_settle_s"], c
        assert c.x_settle_s is not None and c.x_settle_s <= PROMISE["x_settle_s"], c
    assert shipped.meets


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

Nelder-Mead's end point depends on round-off (numpy, scipy, BLAS and the CPU change it):
runs on different machines have ended 0 % and 2.8 % above the preset. Across the seeds
and refinements the cost of candidates that keep the promise spans 0.55-0.60, so 10 %
separates "the tuner still works" from "the tuner broke" without pinning its path.
"""


@pytest.mark.slow
def test_tune_from_scratch_keeps_the_promise_near_the_presets_cost(shipped):
    result = tune(progress=False)
    assert result.best.meets                          # every rig, every margin check
    for c in result.best.cases:
        assert not c.events, c
        assert c.phi_settle_s <= PROMISE["phi_settle_s"], c
        assert c.x_settle_s <= PROMISE["x_settle_s"], c
    assert result.best.cost <= shipped.cost * (1 + COST_MARGIN)
    assert result.evaluations <= 9 + 40                 # the seeds plus the budget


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
    assert doc["best"]["meets"] is True and doc["evaluations"] == 9
    assert set(doc["margins"]) == {"inner", "outer"}
    g = load_gains(out)
    assert g.to_dict() == pytest.approx(doc["best"]["gains"])


def test_tune_rejects_a_bad_budget(capsys):
    assert main(["tune", "--max-evals", "-3"]) == 2
    assert "--max-evals must be between 0 and 10000, got -3" in capsys.readouterr().err
