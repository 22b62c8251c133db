"""LQR and Kalman designs: python-control on independently built models, theory's margins."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import control
import numpy as np
import pytest

from pendolo.analysis.lq import input_model, to_duty
from pendolo.analysis.rig_linear import rig_linearize
from pendolo.controllers.lqg_file import BUILTIN_BRYSON, builtin_matrices
from pendolo.design.kalman import design_kalman, design_lqg, lqg_loop
from pendolo.design.lqr import bryson_weights, closed_loop_stable, design_lqr, loop_margins
from pendolo.errors import InputError
from pendolo.params import preset


@pytest.fixture(scope="module")
def thesis() -> Any:
    return preset("thesis")


def reference_model(params: Any, input: str) -> tuple[np.ndarray, np.ndarray]:
    """The linear model for ``input`` from ``rig_linearize`` and the motor's force law
    ``F = (K tau_m / (r R_a)) (V_max duty - K tau_m x_dot / r)`` (docs/model.md)."""
    sys_ = rig_linearize(params, disturbance=True)
    A, B_duty, B_F = sys_.A, sys_.B[:, [0]], sys_.B[:, [1]]
    mo = params.motor
    a = mo.K * mo.tau_m * mo.V_max / (mo.r * mo.R_a)        # N per unit duty
    c = (mo.K * mo.tau_m / mo.r) ** 2 / mo.R_a               # N s/m of back-EMF
    np.testing.assert_allclose(B_duty, a * B_F, rtol=1e-12)  # the duty drives via F
    if input == "duty":
        return A, B_duty
    if input == "voltage":
        return A, B_duty / mo.V_max
    A_force = A.copy()
    A_force[:, [1]] += c * B_F                               # the damping leaves A
    return A_force, B_F


@pytest.mark.parametrize("discrete", [False, True])
@pytest.mark.parametrize("input", ["force", "voltage", "duty"])
def test_gain_is_python_controls_lqr_on_the_same_model(thesis: Any, input: str,
                                                       discrete: bool) -> None:
    A, B = reference_model(thesis, input)
    Q, R = np.diag([1.0, 0.0, 1.0, 0.0]), np.array([[1.0]])
    if discrete:
        d = control.c2d(control.ss(A, B, np.eye(4), 0), 0.005, "zoh")
        K_ref, _, E = control.dlqr(d.A, d.B, Q, R)
    else:
        K_ref, _, E = control.lqr(A, B, Q, R)
    got = design_lqr(thesis, input=input, q=[1, 0, 1, 0], r=1, discrete=discrete)
    np.testing.assert_allclose(got.K, np.ravel(K_ref), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(np.sort_complex(got.closed_loop_poles), np.sort_complex(E),
                               rtol=1e-9)
    assert got.T_s == (0.005 if discrete else None)


def test_force_design_is_the_same_loop_as_its_duty_law(thesis: Any) -> None:
    # A_F - B_F K_F = A - B K_duty exactly (continuous): the duty law converts F = -K_F x
    A_F, B_F = reference_model(thesis, "force")
    A, B = reference_model(thesis, "duty")
    d = design_lqr(thesis, input="force", bryson=[0.05, 1.0, 0.1, 2.0, 5.0])
    np.testing.assert_allclose(A - B @ d.K_duty[None, :], A_F - B_F @ d.K[None, :],
                               rtol=1e-12, atol=1e-9)
    v = design_lqr(thesis, input="voltage", q=[4, 0, 9, 0], r=0.01)
    np.testing.assert_allclose(v.K_duty, v.K * thesis.motor.V_max, rtol=1e-15)


def test_bryson_rule_is_one_over_the_square_of_each_limit() -> None:
    Q, R = bryson_weights([0.02, 1.0, 0.1, math.inf, 4.0])
    np.testing.assert_allclose(Q, np.diag([1 / 0.02**2, 1.0, 1 / 0.1**2, 0.0]), rtol=1e-15)
    assert R.tolist() == [[1 / 16]]
    for bad in ([0.0, 1, 1, 1, 1], [1, 1, 1, 1, math.inf], [1, 1, 1, 1], [1, -1, 1, 1, 1]):
        with pytest.raises(InputError, match="Bryson"):
            bryson_weights(bad)


def test_default_weights_are_the_builtin_limits_in_the_inputs_unit(thesis: Any) -> None:
    d = design_lqr(thesis, input="voltage")
    np.testing.assert_allclose(np.diag(d.Q), 1 / np.array(BUILTIN_BRYSON[:4]) ** 2)
    assert d.R[0, 0] == pytest.approx(1 / thesis.motor.V_max**2)
    builtin = builtin_matrices(thesis)
    assert design_lqr(thesis, discrete=True).K.tolist() == builtin.K[:4]
    assert design_lqg(thesis, design_lqr(thesis, discrete=True),
                      design_kalman(thesis)).matrices == builtin   # to the last bit


def test_continuous_lqr_keeps_the_classical_margins(thesis: Any) -> None:
    # An LQR with scalar R has |1 + L(jw)| >= 1 (Kalman's identity): a gain margin from
    # 1/2 to infinity and at least 60 degrees of phase margin (Anderson & Moore, 1971).
    for input in ("force", "voltage", "duty"):
        for q in ([1, 0, 1, 0], [2500, 1, 100, 0.04], [10, 10, 1000, 1]):
            m = design_lqr(thesis, input=input, q=q, r=1.0).margins
            assert m.stable and m.gain_high is None
            assert m.gain_low is not None and m.gain_low <= 0.5 + 1e-9
            assert m.phase_margin_deg >= 60.0 - 1e-6


def _with_delay(Al: np.ndarray, Bl: np.ndarray, Cl: np.ndarray, d: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``L z^-d``: a chain of d unit delays in front of the loop's input."""
    n = Al.shape[0]
    A = np.zeros((n + d, n + d))
    A[:n, :n] = Al
    A[:n, [n + d - 1]] = Bl
    for k in range(1, d):
        A[n + k, n + k - 1] = 1.0
    B = np.zeros((n + d, 1))
    B[n, 0] = 1.0
    return A, B, np.hstack([Cl, np.zeros((1, d))])


def test_margins_are_where_the_closed_loop_eigenvalues_say(thesis: Any) -> None:
    # Independent of the frequency response: scale the loop's gain just inside and just
    # outside each margin, and delay it by whole samples on each side of the delay margin.
    lqr = design_lqr(thesis, discrete=True)
    kalman = design_kalman(thesis)
    Al, Bl, Cl = lqg_loop(kalman.A, kalman.B, kalman.C, lqr.K_duty, kalman.M, 0.0, 0.005)
    m = loop_margins(Al, Bl, Cl, dt=0.005)
    assert m.stable
    for k, inside in ((m.gain_low, 1.001), (m.gain_high, 0.999)):
        assert closed_loop_stable(Al, Bl, Cl, gain=k * inside, dt=0.005)
        assert not closed_loop_stable(Al, Bl, Cl, gain=k / inside, dt=0.005)
    samples = m.delay_margin_s / 0.005
    d = math.floor(samples)
    assert 1 <= d < samples < d + 1
    assert closed_loop_stable(*_with_delay(Al, Bl, Cl, d), dt=0.005)
    assert not closed_loop_stable(*_with_delay(Al, Bl, Cl, d + 1), dt=0.005)


@pytest.mark.parametrize("sigma_zero", [0.0, 5e-6])
def test_lqg_loop_poles_are_the_separation_poles(thesis: Any, sigma_zero: float) -> None:
    lqr = design_lqr(thesis, discrete=True, integral=100.0)
    kalman = design_kalman(thesis, sigma_zero=sigma_zero)
    lqg = design_lqg(thesis, lqr, kalman)
    Al, Bl, Cl = lqg_loop(kalman.A, kalman.B, kalman.C, lqr.K_duty, kalman.M,
                          lqr.K_i_duty, 0.005)
    got = np.sort_complex(np.linalg.eigvals(Al - Bl @ Cl))
    want = np.sort_complex(np.concatenate([lqr.closed_loop_poles, kalman.poles]))
    np.testing.assert_allclose(got, want, atol=1e-9)
    np.testing.assert_allclose(np.sort_complex(lqg.closed_loop_poles), want, atol=1e-9)
    assert lqg.margins.stable and lqg.matrices.K_i == lqr.K_i_duty


@pytest.mark.parametrize("sigma_zero", [0.0, 5e-6])
def test_kalman_filter_is_the_riccati_fixed_point(thesis: Any, sigma_zero: float) -> None:
    f = design_kalman(thesis, sigma_zero=sigma_zero)
    A, C, G, M, P, Z = f.A, f.C, f.G, f.M, f.P, f.Z
    R = np.diag(f.measurement_std**2)
    s = thesis.sensors
    np.testing.assert_allclose(f.measurement_std**2,
                               [1 / s.ticks_per_m**2 / 12, 1 / s.ticks_per_rad**2 / 12])
    assert A.shape == ((5, 5) if sigma_zero else (4, 4))
    np.testing.assert_allclose(np.diag(f.QN), [0.01**2, sigma_zero**2][:G.shape[1]])
    np.testing.assert_allclose(M, P @ C.T @ np.linalg.inv(C @ P @ C.T + R), rtol=1e-10)
    np.testing.assert_allclose(A @ Z @ A.T + G @ f.QN @ G.T, P, rtol=1e-8,
                               atol=1e-14)                         # predict the posterior
    L_p, _, _ = control.dlqe(A, G, C, f.QN, R)
    np.testing.assert_allclose(f.L_predictor, L_p, rtol=1e-9)
    assert np.all(np.abs(f.poles) < 1.0)


def test_estimation_errors_have_the_predicted_spread(thesis: Any) -> None:
    # The law itself on the model with the noises the filter assumes (duty noise, a
    # random-walk rod zero, measurement noise): the error of its current estimate has the
    # posterior covariance Z (the separation principle makes it independent of the
    # feedback).
    lqg = design_lqg(thesis, design_lqr(thesis, discrete=True), design_kalman(thesis))
    f, law = lqg.kalman, lqg.matrices.law()
    rng = np.random.default_rng(7)
    n = 30000
    w = np.sqrt(np.diag(f.QN))[:, None] * rng.standard_normal((2, n))
    v = f.measurement_std[:, None] * rng.standard_normal((2, n))
    x, u = np.zeros(5), 0.0
    errors = np.empty((n, 5))
    for k in range(n):
        y = f.C @ x + v[:, k]
        u = law.step(y[0] / law.m_per_tick, y[1] / law.rad_per_tick)
        errors[k] = x - np.array(law.x_hat)
        x = f.A @ x + f.B[:, 0] * u + f.G @ w[:, k]
    np.testing.assert_allclose(errors[1000:].std(axis=0), np.sqrt(np.diag(f.Z)), rtol=0.1)


def test_bad_weights_and_options(thesis: Any) -> None:
    cases = [
        (dict(input="torque"), "input must be one of"),
        (dict(q=[1, 2, 3]), "q must be 4 finite numbers"),
        (dict(q=[1, -1, 1, 1]), "q must be 4 finite numbers"),
        (dict(q=[1, 0, 1, 0], r=0.0), "r must be a finite number > 0"),
        (dict(q=[1, 0, 1, 0], bryson=[1, 1, 1, 1, 1]), "either as q"),
        (dict(r=2.0), "r needs q"),
        (dict(T_s=0.01), "give discrete too"),
        (dict(discrete=True, T_s=2.0), r"T_s must be a number in \(0, 1\]"),
        (dict(integral=-1.0), "integral must be a finite weight"),
    ]
    for kwargs, match in cases:
        with pytest.raises(InputError, match=match):
            design_lqr(thesis, **kwargs)
    with pytest.raises(InputError, match=r"motor\.L_a"):
        design_lqr(replace(thesis, motor=replace(thesis.motor, L_a=1e-3)))
    with pytest.raises(InputError, match="sigma_u"):
        design_kalman(thesis, sigma_u=0.0)
    with pytest.raises(InputError, match="measurement_std"):
        design_kalman(thesis, measurement_std=[1e-6])


@pytest.mark.parametrize("module", ["pendolo.analysis.lq", "pendolo.design.lqr",
                                    "pendolo.design.kalman", "pendolo.controllers.lqg",
                                    "pendolo.controllers.lqg_file"])
def test_docstring_examples(module: str) -> None:
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module(module))
    assert result.failed == 0


def test_input_model_and_to_duty_agree_with_the_reference(thesis: Any) -> None:
    for input in ("force", "voltage", "duty"):
        A, B = input_model(thesis, input)
        A_ref, B_ref = reference_model(thesis, input)
        np.testing.assert_allclose(A, A_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(B, B_ref, rtol=1e-12)
    assert to_duty([1.0, 2.0, 3.0, 4.0], "duty", thesis).tolist() == [1.0, 2.0, 3.0, 4.0]
