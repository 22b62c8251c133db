"""Random rigs around a nominal one, and the energy a run draws from the supply."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from pendolo.errors import InputError
from pendolo.params import preset
from pendolo.robustness.rigs import SPREAD_FIELDS, random_rigs, supply_energy
from pendolo.robustness.sweep import percentiles
from pendolo.sim import simulate


def test_the_same_seed_draws_the_same_rigs_within_the_spread():
    p = preset()
    a, b = random_rigs(p, 50, 20.0, seed=7), random_rigs(p, 50, 20.0, seed=7)
    assert a == b and random_rigs(p, 50, 20.0, seed=8) != a
    for section, name in SPREAD_FIELDS:
        nominal = getattr(getattr(p, section), name)
        values = np.array([getattr(getattr(r, section), name) for r in a])
        assert np.all(np.abs(values / nominal - 1.0) <= 0.2 + 1e-12)
        assert np.ptp(values / nominal) > 0.2          # they do spread, over 50 draws
    for r in a:                                        # the same rod shape: I with m L^2
        assert r.cartpole.I / (r.cartpole.m * r.cartpole.L**2) == pytest.approx(
            p.cartpole.I / (p.cartpole.m * p.cartpole.L**2))
    assert random_rigs(p, 3, 0.0, seed=1) == [p, p, p]


@pytest.mark.parametrize(("n", "spread", "words"), [
    (0, 20.0, "the number of rigs must be an integer >= 1, got 0"),
    (3, 60.0, "the spread must be between 0 and 50 %, got 60.0"),
    (3, math.nan, "the spread must be between 0 and 50 %, got nan"),
])
def test_bad_draws_are_refused(n, spread, words):
    with pytest.raises(InputError) as err:
        random_rigs(preset(), n, spread, seed=0)
    assert words in str(err.value)


def test_the_supply_energy_of_a_run_by_hand():
    p = preset()
    tr = simulate(p, controller="lqg", scenario="tap", duration=3.0)
    # by hand, from the motor's equations (thesis ch. 9): V = duty V_max across R_a with
    # the back EMF K omega, omega = x_dot tau_m / r; power drawn where V i > 0
    mo = p.motor
    V = np.clip(tr.duty, -1, 1) * mo.V_max
    i = (V - mo.K * tr.x_dot * mo.tau_m / mo.r) / mo.R_a
    expect = float(np.sum(np.clip(V * i, 0, None)) * p.timing.T_s)
    assert supply_energy(tr, p) == pytest.approx(expect, rel=1e-12)
    assert 0.5 < expect < 5.0                  # the 75 ms at full duty after the tap: ~1.7 J


def test_the_supply_energy_with_an_inductive_motor_uses_the_recorded_current():
    # with L_a > 0 the current is a state (thesis ch. 8, V = R_a i + L_a di/dt + K omega):
    # the run records it, and the power is the bridge's voltage times that current
    p = preset()
    p = replace(p, motor=replace(p.motor, L_a=2e-3))
    tr = simulate(p, controller="cascade:tuned", scenario="tap", duration=3.0)
    assert tr.i_a is not None and np.max(np.abs(tr.i_a)) > 0.5
    V = np.clip(tr.duty, -1, 1) * p.motor.V_max
    expect = float(np.sum(np.clip(V * tr.i_a, 0, None)) * p.timing.T_s)
    assert supply_energy(tr, p) == pytest.approx(expect, rel=1e-12)
    assert simulate(preset(), duration=0.1).i_a is None
    with pytest.raises(ValueError, match="no current"):
        supply_energy(replace(tr, i_a=None), p)


def test_percentiles_skip_runs_that_never_settled():
    assert percentiles([None, None]) == {"p10": None, "p50": None, "p90": None}
    assert percentiles([2.0])["p90"] == 2.0


def test_a_spread_that_leaves_the_ranges_is_refused_before_any_draw():
    # a nominal cart of 50 kg (the largest M allowed) cannot be drawn 20 % heavier: the
    # error names the spread, the key, its rule and the outermost value
    heavy = replace(preset(), cartpole=replace(preset().cartpole, M=50.0))
    with pytest.raises(InputError, match=r"--spread 20 %: .*cartpole\.M must be .* <= 50 kg, "
                                         r"got 60\.0"):
        random_rigs(heavy, 3, 20.0, seed=0)
    assert len(random_rigs(heavy, 3, 0.0, seed=0)) == 3
