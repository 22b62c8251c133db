"""The Lagrangian derivation agrees with the thesis' Newton form and the analytic Jacobians."""

import numpy as np
import pytest

from pendolo import dynamics
from pendolo.analysis.linear import jacobians
from pendolo.analysis.symbolic import derive, equal, newton_form, numeric_jacobians
from pendolo.params import params_from_mapping


@pytest.fixture(scope="module")
def model():
    return derive()


def test_lagrangian_equals_newton_form(model):
    x_dd, theta_dd = newton_form(model.symbols)
    assert equal(model.x_dd, x_dd, model.symbols)
    assert equal(model.theta_dd, theta_dd, model.symbols)


def test_equal_detects_a_difference(model):
    x_dd, theta_dd = newton_form(model.symbols)
    assert not equal(model.x_dd, x_dd + model.symbols["b"] * 1e-3, model.symbols)
    assert not equal(model.theta_dd, -theta_dd, model.symbols)


def test_symbolic_analytic_and_finite_difference_jacobians_agree(model):
    p = params_from_mapping({"cartpole": {"eta": 0.003}})
    sym = numeric_jacobians(model)
    rng = np.random.default_rng(7)
    for s, F in zip(rng.normal(size=(25, 4)) * [0.1, 1, 3, 4], rng.normal(size=25), strict=True):
        A_s, B_s = sym(s, F, p)
        A_a, B_a = jacobians(s, F, p)
        h = 1e-6
        A_fd = np.column_stack([(dynamics(s + h * e, F, p) - dynamics(s - h * e, F, p)) / (2 * h)
                                for e in np.eye(4)])
        assert np.allclose(A_s, A_a, rtol=1e-10, atol=1e-12)
        assert np.allclose(B_s, B_a, rtol=1e-10, atol=1e-12)
        assert np.allclose(A_a, A_fd, rtol=1e-6, atol=1e-6)
