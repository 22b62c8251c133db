"""Linearisation: analytic Jacobians, state space and transfer functions (thesis ch. 6, 12)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pendolo import CartPoleParams, dynamics
from pendolo.analysis.linear import (
    jacobians,
    linearize,
    monic,
    open_loop_poles,
    transfer_functions,
)
from pendolo.params import params_from_mapping, preset

P = preset().cartpole


def page_A_B(p):
    """A and B of docs/model.md (thesis ch. 6), typed from the page as an independent check."""
    M, m, L, J, g, b, eta = p.M, p.m, p.L, p.J, p.g, p.b, p.eta
    q = (M + m) * J - m**2 * L**2
    A = [[0, 1, 0, 0],
         [0, -b * J / q, m**2 * L**2 * g / q, -m * L * eta / q],
         [0, 0, 0, 1],
         [0, -m * L * b / q, m * g * L * (M + m) / q, -(M + m) * eta / q]]
    B = [[0], [J / q], [0], [m * L / q]]
    return np.array(A), np.array(B)


@pytest.mark.parametrize("eta", [0.0, 0.004])
def test_upright_jacobian_matches_the_page(eta):
    p = CartPoleParams(eta=eta)
    A, B = jacobians([0.0, 0.0, np.pi, 0.0], 0.0, p)
    A_ref, B_ref = page_A_B(p)
    assert np.allclose(A, A_ref, rtol=1e-12, atol=1e-14)
    assert np.allclose(B, B_ref, rtol=1e-12, atol=1e-14)


finite = st.floats(-3, 3, allow_nan=False)


@settings(max_examples=100, deadline=None)
@given(st.tuples(finite, finite, st.floats(-7, 7), finite), finite)
def test_jacobian_matches_finite_differences(state, u):
    p = CartPoleParams(eta=0.002)
    s = np.array(state)
    A, B = jacobians(s, u, p)
    h = 1e-6
    A_fd = np.column_stack([(dynamics(s + h * e, u, p) - dynamics(s - h * e, u, p)) / (2 * h)
                            for e in np.eye(4)])
    B_fd = (dynamics(s, u + h, p) - dynamics(s, u - h, p)) / (2 * h)
    assert np.allclose(A, A_fd, rtol=1e-6, atol=1e-6)
    assert np.allclose(B[:, 0], B_fd, rtol=1e-6, atol=1e-6)


def test_jacobians_vectorised():
    s = np.random.default_rng(0).normal(size=(3, 5, 4))
    A, B = jacobians(s, 0.3, P)
    assert A.shape == (3, 5, 4, 4) and B.shape == (3, 5, 4, 1)
    assert np.allclose(A[2, 1], jacobians(s[2, 1], 0.3, P)[0])


def test_state_space_named():
    sys = linearize(preset(), "up")
    assert list(sys.state_labels) == ["x", "x_dot", "phi", "phi_dot"]
    assert list(sys.input_labels) == ["F"] and list(sys.output_labels) == ["x", "phi"]
    down = linearize(preset(), "down")
    assert list(down.state_labels) == ["x", "x_dot", "theta", "theta_dot"]
    with pytest.raises(ValueError, match="unknown equilibrium 'left'"):
        linearize(preset(), "left")


def test_transfer_functions_match_the_thesis():
    tfs = transfer_functions(preset())
    num, den = monic(tfs["phi_over_force"])
    # docs/thesis.md (ch. 12): 5.06660 s / (s^3 + 0.169040 s^2 - 33.5001 s - 4.97034)
    assert np.allclose(num, [5.06660, 0.0], rtol=1e-5, atol=1e-9)
    assert np.allclose(den, [1.0, 0.169040, -33.5001, -4.97034], rtol=1e-5)
    num, den = monic(tfs["x_over_force"])
    # docs/thesis.md: X/U = (1.69040 s^2 - 49.7034) / (s^4 + 0.16904 s^3 - 33.5001 s^2 - 4.97034 s)
    assert np.allclose(num, [1.69040, 0.0, -49.7034], rtol=1e-5, atol=1e-9)
    assert np.allclose(den, [1.0, 0.169040, -33.5001, -4.97034, 0.0], rtol=1e-5, atol=1e-9)
    # X/Phi = (J s^2 - m g L) / (m L s^2) (docs/thesis.md) = (J/(mL) s^2 - g) / s^2
    num, den = monic(tfs["x_over_phi"])
    assert np.allclose(num, [P.J / (P.m * P.L), 0.0, -P.g], rtol=1e-9, atol=1e-9)
    assert np.allclose(den, [1.0, 0.0, 0.0], atol=1e-12)


def test_transfer_function_raw_coefficients_match_the_thesis():
    # docs/thesis.md, unnormalised: 0.0275 s / (5.4277e-3 s^3 + 9.175e-4 s^2 - 0.18183 s - 0.026977)
    num, den = monic(transfer_functions(preset())["phi_over_force"])
    q = P.q
    assert np.allclose(num * q, [0.0275, 0.0], rtol=1e-4, atol=1e-12)
    assert np.allclose(den * q, [5.4277e-3, 9.175e-4, -0.18183, -0.026977], rtol=1e-4)


def test_open_loop_poles():
    # docs/thesis.md: +5.7779, -5.7985, -0.14835
    poles = open_loop_poles(preset())
    assert np.allclose(np.sort(poles.real), [-5.7985, -0.14835, 5.7779], rtol=1e-4)
    assert np.all(poles.imag == 0)


def test_transfer_functions_with_pivot_friction():
    # with eta the closed forms change; the linear model is still what ss2tf says
    p = params_from_mapping({"cartpole": {"eta": 0.01}})
    tfs = transfer_functions(p)
    num, _den = monic(tfs["x_over_phi"])
    cp = p.cartpole
    # X/Phi = (J s^2 + eta s - m g L) / (m L s^2)
    assert np.allclose(num, np.array([cp.J, cp.eta, -cp.m * cp.g * cp.L]) / (cp.m * cp.L))
    sys = linearize(p)
    assert np.allclose(np.sort_complex(tfs["phi_over_force"].poles()),
                       np.sort_complex(np.linalg.eigvals(sys.A)[np.abs(np.linalg.eigvals(sys.A))
                                                                 > 1e-9]))
