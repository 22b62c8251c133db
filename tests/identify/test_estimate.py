"""Standard errors and intervals (pendolo.identify.estimate)."""

import math

import numpy as np
import pytest

from pendolo.identify.estimate import Estimate, covariance, t_quantile


@pytest.mark.parametrize(("dof", "table"), [(1, 12.706), (10, 2.228), (59, 2.001),
                                            (1000, 1.962)])
def test_t_quantile_matches_the_printed_table(dof, table):
    # two-sided 95 % points of Student's t, as printed in any statistics table
    assert t_quantile(dof) == pytest.approx(table, abs=5e-4)


def test_t_quantile_rejects_zero_dof():
    with pytest.raises(ValueError, match="dof must be >= 1"):
        t_quantile(0)


def test_covariance_of_a_straight_line_is_the_textbook_one():
    # y = a + c x: se(c) = s / sqrt(sum (x - mean x)^2), s^2 = RSS / (n - 2)
    rng = np.random.default_rng(1)
    x = np.linspace(0.0, 1.0, 30)
    y = 2.0 + 3.0 * x + 0.1 * rng.standard_normal(x.size)
    A = np.column_stack([np.ones_like(x), x])
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    r = A @ coef - y
    cov, dof = covariance(A, r)
    s = math.sqrt(r @ r / (x.size - 2))
    assert dof == 28
    assert math.sqrt(cov[1, 1]) == pytest.approx(s / math.sqrt(np.sum((x - x.mean()) ** 2)))


def test_an_undetermined_direction_gets_infinite_variance():
    # two identical columns: only their sum is determined
    x = np.linspace(0.0, 1.0, 10)
    A = np.column_stack([np.ones_like(x), x, x])
    cov, _ = covariance(A, 0.01 * np.sin(7 * x))
    assert np.isfinite(cov[0, 0])
    assert np.isinf(cov[1, 1]) and np.isinf(cov[2, 2])


def test_covariance_needs_more_residuals_than_parameters():
    with pytest.raises(ValueError, match="more residuals than parameters"):
        covariance(np.ones((2, 2)), np.zeros(2))


def test_linear_and_positive_intervals():
    e = Estimate.linear("b", 0.1, 0.01, 1000, "N s/m")
    assert e.ci95 == pytest.approx((0.1 - 1.962e-2, 0.1 + 1.962e-2), abs=1e-5)
    assert e.relative_se == pytest.approx(0.1)
    p = Estimate.positive("R_a", 20.0, 0.5, 1000, "Ohm")       # log-space se 0.5
    assert p.se == pytest.approx(10.0)
    assert p.ci95[0] > 0.0
    assert p.ci95[0] * p.ci95[1] == pytest.approx(20.0**2)        # symmetric in log
    assert Estimate.positive("x", 1.0, math.inf, 10, "1").ci95 == (0.0, math.inf)
    assert set(e.as_dict()) == {"value", "se", "ci95", "unit"}
    assert e.text().startswith("b      0.1 N s/m  +- 0.01  95 % [")
