"""The cart's friction from a coast-down (pendolo.identify.friction)."""

from dataclasses import replace

import numpy as np
import pytest

from pendolo.errors import InputError
from pendolo.identify import coast_down, coast_position, friction_demo_log, read_coast_log
from pendolo.params import preset
from pendolo.physics.motor import effective_cartpole, reflected_damping

THESIS = preset()
OTHER = replace(THESIS, cartpole=replace(THESIS.cartpole, b=0.25))


def test_coast_position_solves_the_coast_ode():
    # x_dd = -lam x_d, x(0) = x0, x_d(0) = v0; and the lam -> 0 limit is x0 + v0 s
    s = np.linspace(0.0, 2.0, 2001)
    x = coast_position(s, 0.1, 0.3, 0.5)
    v = np.gradient(x, s)
    a = np.gradient(v, s)
    assert np.allclose(a[5:-5], -0.5 * v[5:-5], atol=1e-5)
    assert x[0] == 0.1 and v[0] == pytest.approx(0.3, rel=1e-3)
    assert coast_position(s, 0.1, 0.3, 1e-12) == pytest.approx(0.1 + 0.3 * s)
    assert coast_position(s, 0.1, 0.3, 0.0) == pytest.approx(0.1 + 0.3 * s)


def test_exact_on_the_closed_form():
    # rod still: the log is the exponential itself; only trapezoid error (h^2) remains
    t = np.linspace(0.0, 1.0, 201)
    lam = 0.25 / 0.674
    fit = coast_down(t, coast_position(t, -0.15, 0.3, lam), THESIS)
    assert fit.b.value == pytest.approx(0.25, rel=1e-5)
    assert fit.tau.value == pytest.approx(1 / lam, rel=1e-5)
    assert fit.v0.value == pytest.approx(0.3, rel=1e-6)
    assert not fit.centre_of_mass and fit.M_total == pytest.approx(0.674)


@pytest.mark.parametrize("params", [THESIS, OTHER], ids=["b=0.1", "b=0.25"])
def test_recovers_b_from_a_simulated_log_with_the_rod_swinging(params):
    # the tap swings the rod by +-9 degrees; 0.3-tick jitter on whole ticks. Tolerance 1 %:
    # the se is 0.2-0.3 % (the rod encoder's 1/318 rad tick moves x_c by 0.13 mm), and the
    # estimator is exact apart from sin(theta) about the swing's midpoint (< 0.01 %)
    for seed in range(3):
        log = read_coast_log(friction_demo_log(params, noise=0.3, seed=seed).table(),
                             params.sensors)
        fit = coast_down(log.t, log.x, THESIS, theta=log.theta)     # start: thesis masses
        assert fit.b.value == pytest.approx(params.cartpole.b, rel=1e-2)
        assert abs(fit.b.value - params.cartpole.b) < 4 * fit.b.se
        assert fit.centre_of_mass and fit.warnings == []


def test_ignoring_the_swinging_rod_biases_b():
    # why the rod's angle is used: without it the swing (6 mm at the cart) looks like
    # friction; docs/identification.md quotes this
    log = read_coast_log(friction_demo_log(THESIS).table(), THESIS.sensors)
    blind = coast_down(log.t, log.x, THESIS)
    assert blind.b.value / 0.1 - 1 > 0.5


def test_the_rotors_share_is_removed():
    # the rotor turns with the cart: M_tot gains J_m (tau_m/r)^2, the damping beta (tau_m/r)^2
    p = replace(THESIS, motor=replace(THESIS.motor, J_m=2e-6, beta=2e-6))
    log = read_coast_log(friction_demo_log(p, seed=1).table(), p.sensors)
    fit = coast_down(log.t, log.x, p, theta=log.theta)
    cp = effective_cartpole(p)
    assert fit.M_total == pytest.approx(cp.M + cp.m) and fit.M_total > 0.674 + 0.07
    assert fit.b_rotor == pytest.approx(reflected_damping(p.motor)) == pytest.approx(0.08)
    assert fit.b.value == pytest.approx(0.1, rel=1e-2)


def test_no_deceleration_is_a_warning():
    t = np.linspace(0.0, 1.0, 101)
    fit = coast_down(t, 0.1 * t + 0.01 * t**2, THESIS)      # speeding up: pushed still
    assert fit.b.value < 0
    assert any("no deceleration" in w for w in fit.warnings)
    assert fit.summary()["warnings"] == fit.warnings


def test_bad_arrays():
    with pytest.raises(InputError, match="same shape"):
        coast_down([0.0, 1.0, 2.0], [0.0, 1.0], THESIS)
    with pytest.raises(InputError, match="theta must have the shape of t"):
        coast_down(np.arange(5.0), np.arange(5.0), THESIS, theta=np.zeros(4))
