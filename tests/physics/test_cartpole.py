"""The cart-pendulum physics: equilibria, energy, the tap, vectorisation."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from pendolo import CartPoleParams, dynamics, energy, tap
from pendolo.params import preset
from pendolo.physics.cartpole import accelerations, mass_matrix

P = preset().cartpole
finite = st.floats(-50, 50, allow_nan=False, allow_infinity=False)
states = st.tuples(finite, finite, finite, finite)


@pytest.mark.parametrize("theta", [0.0, np.pi, -np.pi, 2 * np.pi, 3 * np.pi])
@pytest.mark.parametrize("x", [-0.1, 0.0, 0.17])
def test_equilibria_are_at_rest(theta, x):
    # thesis ch. 6: theta = k pi, any x, zero velocities, F = 0
    assert np.allclose(dynamics([x, 0.0, theta, 0.0], 0.0, P), 0.0, atol=1e-13)


def test_newton_form_holds():
    # thesis ch. 6: both equations of the Newton form are satisfied by the accelerations
    rng = np.random.default_rng(1)
    s = rng.normal(size=(200, 4)) * [0.1, 1, 3, 5]
    F = rng.normal(size=200)
    p = CartPoleParams(eta=0.003)
    x_dd, th_dd = accelerations(s, F, p)
    _, x_d, th, th_d = s.T
    r1 = p.J * th_dd + p.m * p.g * p.L * np.sin(th) + p.m * p.L * x_dd * np.cos(th) + p.eta * th_d
    r2 = ((p.M + p.m) * x_dd + p.b * x_d - p.m * p.L * th_d**2 * np.sin(th)
          + p.m * p.L * th_dd * np.cos(th) - F)
    assert np.abs(r1).max() < 1e-12 and np.abs(r2).max() < 1e-12


def test_positive_force_tips_rod_positive_phi():
    # docs/model.md sign convention: near upright a positive force makes phi_dd > 0
    d = dynamics([0, 0, np.pi, 0], 1.0, P)
    assert d[1] > 0 and d[3] > 0


def test_energy_conserved_without_friction_or_input():
    # b = eta = 0, no input, 20 s from theta = 3 rad, 1e-6 relative
    p = CartPoleParams(b=0.0, eta=0.0)
    s0 = np.array([0.0, 0.0, 3.0, 0.0])
    sol = solve_ivp(lambda t, s: dynamics(s, 0.0, p), (0, 20), s0, method="DOP853",
                    rtol=1e-12, atol=1e-12, dense_output=False, t_eval=np.linspace(0, 20, 401))
    E = energy(sol.y.T, p)
    assert np.abs(E - E[0]).max() / abs(E[0]) < 1e-6
    assert np.ptp(sol.y[2]) > 5.0  # it really swung


def test_power_balance_with_friction_and_force():
    # dE/dt = F x_d - b x_d^2 - eta theta_d^2, checked by differentiating along a state
    p = CartPoleParams(eta=0.01)
    rng = np.random.default_rng(2)
    for s, F in zip(rng.normal(size=(50, 4)), rng.normal(size=50), strict=True):
        d = dynamics(s, F, p)
        h = 1e-6
        dE = (energy(s + h * d, p) - energy(s - h * d, p)) / (2 * h)
        expected = F * s[1] - p.b * s[1] ** 2 - p.eta * s[3] ** 2
        assert dE == pytest.approx(expected, rel=1e-6, abs=1e-8)


def test_tap_velocity_jump_upright():
    # an impulse P changes the velocities by Mq^-1 [P, 0]; upright: J P / q and m L P / q
    s = tap([0, 0, np.pi, 0], 1.0, P)
    assert s[1] == pytest.approx(P.J / P.q, rel=1e-12)      # 1.6904 m/s (J/q, docs/thesis.md)
    assert s[3] == pytest.approx(P.m * P.L / P.q, rel=1e-12)  # 5.0666 rad/s
    assert s[0] == 0 and s[2] == np.pi


def test_tap_conserves_momentum_equations():
    rng = np.random.default_rng(3)
    s = rng.normal(size=(20, 4))
    after = tap(s, 0.7, P)
    dv = (after - s)[:, [1, 3]]
    assert np.allclose(np.einsum("nij,nj->ni", mass_matrix(s[:, 2], P), dv), [0.7, 0.0])


@settings(max_examples=200, deadline=None)
@given(states, finite)
def test_dynamics_finite_for_finite_input(state, u):
    assert np.all(np.isfinite(dynamics(state, u, P)))


@settings(max_examples=50, deadline=None)
@given(st.lists(states, min_size=1, max_size=12), st.lists(finite, min_size=12, max_size=12))
def test_batched_equals_scalar(batch, forces):
    s = np.array(batch)
    u = np.array(forces[: len(batch)])
    out = dynamics(s, u, P)
    for i in range(len(batch)):
        assert np.array_equal(out[i], dynamics(s[i], u[i], P))
    grid = dynamics(s.reshape(1, -1, 4).repeat(2, axis=0), 0.0, P)  # any leading dimensions
    assert grid.shape == (2, len(batch), 4)


def test_rig_params_accepted_and_bad_type_rejected():
    assert np.array_equal(dynamics([0, 1, 2, 3], 0.5, preset()), dynamics([0, 1, 2, 3], 0.5, P))
    with pytest.raises(TypeError, match="params must be CartPoleParams or RigParams"):
        dynamics([0, 0, 0, 0], 0.0, {"M": 1})


@given(theta=st.floats(-7, 7))
def test_q_is_the_mass_matrix_determinant(theta):
    # q(theta) = det Mq(theta) (thesis ch. 6), the determinant taken numerically
    assert P.q_at(theta) == pytest.approx(np.linalg.det(mass_matrix(theta, P)), rel=1e-12)
    assert P.q == pytest.approx(np.linalg.det(mass_matrix(np.pi, P)), rel=1e-12)
