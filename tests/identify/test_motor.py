"""The motor constant from steady-state speeds (thesis ch. 9)."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pendolo.errors import InputError
from pendolo.identify import k_from_ratio, motor_constant, motor_demo_log, read_speed_log
from pendolo.params import MotorParams, preset
from pendolo.physics.motor import steady_state_speed

THESIS = preset()


def test_the_thesis_measurement():
    # thesis ch. 9: 60 samples, 41.253 rev/s = 259.201 rad/s at 23.7 V -> 0.091
    omega = np.full(60, 2 * math.pi * 41.253)
    assert omega[0] == pytest.approx(259.201, abs=1e-3)
    fit = motor_constant(omega, 23.7, R_a=24.9)
    assert fit.K.value == pytest.approx(23.7 / 259.201, rel=1e-5)      # 0.091434
    assert round(fit.K.value, 3) == 0.091
    assert fit.K.se < 1e-15 and fit.n == 60


@settings(max_examples=60, deadline=None)
@given(K=st.floats(0.01, 1.0), R_a=st.floats(0.5, 100.0), beta=st.floats(0.0, 1e-3),
       V=st.floats(1.0, 48.0))
def test_k_inverts_the_steady_state_speed(K, R_a, beta, V):
    # oracle: the physics' Omega_0 = K V / (K^2 + R_a beta); the fit must give K back
    if K**2 < 1.01 * R_a * beta:          # the other root: friction-dominated, excluded
        return
    omega = float(steady_state_speed(V, MotorParams(K=K, R_a=R_a, beta=beta)))
    assert k_from_ratio(V / omega, R_a, beta) == pytest.approx(K, rel=1e-9)


def test_no_root_is_an_input_error():
    with pytest.raises(InputError, match=r"must be >= 2 sqrt\(R_a beta\)"):
        k_from_ratio(0.05, 25.0, 1e-3)


def test_standard_error_and_interval():
    rng = np.random.default_rng(3)
    omega = 260.0 * (1 + 0.01 * rng.standard_normal(20))
    fit = motor_constant(omega, 24.0, R_a=24.9)
    rho = 24.0 / omega
    assert fit.K.value == pytest.approx(rho.mean())                   # beta = 0: K = rho
    assert fit.K.se == pytest.approx(rho.std(ddof=1) / math.sqrt(20))
    half = 2.093 * fit.K.se                                            # t_{0.975, 19}
    assert fit.K.ci95 == pytest.approx((fit.K.value - half, fit.K.value + half), rel=1e-4)


def test_the_interval_covers_the_truth_95_times_in_100():
    # 400 synthetic experiments of 10 samples with 1 % scatter: coverage 0.95 +- 0.011
    K, V = 0.1, 24.0
    hits = 0
    for seed in range(400):
        rng = np.random.default_rng(seed)
        omega = V / K * (1 + 0.01 * rng.standard_normal(10))
        lo, hi = motor_constant(omega, V, R_a=20.0).K.ci95
        hits += lo <= K <= hi
    assert 0.91 < hits / 400 < 0.99


@pytest.mark.parametrize("case", ["thesis", "other"])
def test_recovers_k_from_a_simulated_log(case):
    # other: K, R_a and beta all changed, so R_a beta = 5.4e-4 matters (K would be 4 % off
    # without it); tolerance 0.2 %: speed scatter 0.2 % per sample over 60 samples gives
    # se ~ 0.03 %, the 1/2000 rev encoder count over 1 s adds 1e-5
    p = THESIS if case == "thesis" else replace(
        THESIS, motor=replace(THESIS.motor, K=0.12, R_a=18.0, beta=3e-5))
    log = read_speed_log(motor_demo_log(p, seed=5).table())
    fit = motor_constant(log.omega, log.V_a, R_a=p.motor.R_a, beta=p.motor.beta)
    assert fit.K.value == pytest.approx(p.motor.K, rel=2e-3)
    assert abs(fit.K.value - p.motor.K) < 4 * fit.K.se
    assert fit.K.ci95[0] < fit.K.value < fit.K.ci95[1]
    if case == "other":
        naive = motor_constant(log.omega, log.V_a, R_a=p.motor.R_a, beta=0.0).K.value
        assert naive / p.motor.K - 1 == pytest.approx(18.0 * 3e-5 / 0.12**2, rel=0.05)


def test_voltage_option_and_rad_per_s():
    demo = motor_demo_log(THESIS, voltage_column=False, unit="omega", voltage_noise=0.0)
    assert "V_a" not in demo.columns and "omega" in demo.columns
    log = read_speed_log(demo.table(), voltage=23.7)
    assert not log.voltage_column
    fit = motor_constant(log.omega, log.V_a, R_a=24.9)
    assert fit.K.value == pytest.approx(0.091, rel=2e-3)


@pytest.mark.parametrize(("omega", "V", "match"), [
    ([260.0], 24.0, ">= 2 samples"),
    ([260.0, 0.0], 24.0, "nonzero and of the sign of V_a"),
    ([260.0, -260.0], 24.0, "nonzero and of the sign of V_a"),
    ([260.0, np.nan], 24.0, "finite"),
])
def test_bad_samples(omega, V, match):
    with pytest.raises(InputError, match=match):
        motor_constant(omega, V, R_a=24.9)


def test_negative_voltage_and_speed_work():
    fit = motor_constant([-259.201, -259.201], -23.7, R_a=24.9)
    assert fit.K.value == pytest.approx(0.091434, rel=1e-5)


def test_summary_is_plain_json():
    import json

    s = motor_constant([259.0, 260.0, 261.0], 23.7, R_a=24.9).summary()
    json.dumps(s, allow_nan=False)
    assert s["estimates"]["K"]["unit"] == "V s/rad" and s["dof"] == 2
