"""Logs no fit can use: refused in one line, never an overflow, a warning, an inf or a NaN.

Every test runs with warnings turned into errors (the autouse fixture), so a numpy
RuntimeWarning on the way fails it as surely as a traceback would.
"""

import math
import warnings
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pendolo.errors import InputError, ParameterError
from pendolo.identify import (
    FITTABLE,
    RigLog,
    coast_down,
    fit_rig,
    k_from_ratio,
    motor_constant,
    parse_table,
    read_coast_log,
    read_rig_log,
    read_speed_log,
    rig_demo_log,
    with_values,
)
from pendolo.identify.estimate import Estimate
from pendolo.identify.logs import LIMITS, MAX_RIG_INTERVAL, MAX_VOLTAGE, MIN_RIG_INTERVAL
from pendolo.identify.motor import K_MAX, MAX_RATIO
from pendolo.identify.rigcheck import MAX_FIT_STEPS, check_budget
from pendolo.params import CartPoleParams, MotorParams, SensorParams, preset
from pendolo.physics.motor import steady_state_speed

THESIS = preset()
SENSORS = SensorParams()
STIFF_MOTOR = MotorParams(K=1.0, tau_m=30.0, r=0.005, R_a=1.0)    # the review's stiff2.toml


@pytest.fixture(autouse=True)
def _warnings_are_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def table(text):
    return parse_table(text, "log.csv")


def refusal(call, *args, **kwargs):
    with pytest.raises(InputError) as info:
        call(*args, **kwargs)
    text = str(info.value)
    assert "\n" not in text
    return text


# ------------------------------------------------------------------ the readers' bounds


def test_the_bounds_are_the_documented_ones():
    assert LIMITS == {"s": 1e6, "ticks": 1e12, "m": 1e6, "rad/s": 1e6, "rev/s": 1e6,
                      "V": 1e4}
    assert MAX_VOLTAGE == LIMITS["V"] == 1e4
    from pendolo.cli.identify import MAX_VOLTAGE as CLI_VOLTAGE

    assert CLI_VOLTAGE == MAX_VOLTAGE                 # --voltage and a V_a column agree
    assert (MIN_RIG_INTERVAL, MAX_RIG_INTERVAL) == (1e-5, 0.1)


MOTOR_OK = ["1,259.2,23.7", "2,259.3,23.7", "3,259.1,23.7"]
COAST_OK = [f"{0.01 * k:.2f},{100 * k},{k % 3}" for k in range(12)]
RIG_OK = [f"{0.01 * k:.2f},0.1,{k * k},{-(k % 5)}" for k in range(25)]


def motor(cells):
    return read_speed_log(table("t,omega,V_a\n" + "\n".join(cells) + "\n"))


def coast(cells, head="t,x_ticks,phi_ticks"):
    return read_coast_log(table(head + "\n" + "\n".join(cells) + "\n"), SENSORS)


def rig(cells):
    return read_rig_log(table("t,duty,x_ticks,phi_ticks\n" + "\n".join(cells) + "\n"))


def with_row(rows, k, row):
    return [*rows[:k], row, *rows[k + 1:]]


@pytest.mark.parametrize(("read", "rows", "row", "column", "bound", "value"), [
    (motor, MOTOR_OK, "2,1e308,23.7", "omega", "+-1e+06 rad/s", "1e308"),
    (motor, MOTOR_OK, "2,259,1e308", "V_a", "+-10000 V", "1e308"),
    (motor, MOTOR_OK, "1e300,259,23.7", "t", "+-1e+06 s", "1e300"),
    (coast, COAST_OK, "0.01,1e300,0", "x_ticks", "+-1e+12 ticks", "1e300"),
    (coast, COAST_OK, "0.01,0,-2e12", "phi_ticks", "+-1e+12 ticks", "-2e12"),
    (coast, COAST_OK, "1e300,0,0", "t", "+-1e+06 s", "1e300"),
    (rig, RIG_OK, "0.01,0.1,1e300,0", "x_ticks", "+-1e+12 ticks", "1e300"),
    (rig, RIG_OK, "0.01,0.1,0,1e13", "phi_ticks", "+-1e+12 ticks", "1e13"),
])
def test_a_number_beyond_its_kind_is_refused_with_file_line_column(read, rows, row, column,
                                                                   bound, value):
    read(rows)                                          # the log itself is fine
    msg = refusal(read, with_row(rows, 1, row))         # row 1 is the file's line 3
    assert msg == f"log.csv: line 3, column '{column}': must be within {bound}, got {value!r}"


def test_positions_in_metres_are_bounded_too():
    rows = [f"{0.01 * k:.2f},{0.01 * k}" for k in range(12)]
    assert coast(rows, "t,x").x[3] == pytest.approx(0.03)
    msg = refusal(coast, with_row(rows, 4, "0.04,2e6"), "t,x")
    assert msg == "log.csv: line 6, column 'x': must be within +-1e+06 m, got '2e6'"


def test_a_value_at_the_bound_passes():
    assert coast(with_row(COAST_OK, 1, "0.01,1e12,-1e12")).x[1] == pytest.approx(
        1e12 / SENSORS.ticks_per_m)
    assert motor(with_row(MOTOR_OK, 0, "1,1e6,1e4")).V_a[0] == 1e4


def test_a_rig_logs_sample_interval_is_a_boards_loop():
    # 0.4 - 0.3 = 0.10000000000000003 in floats: a decimal 0.1 s must pass
    rows = [f"{0.1 * k:.1f},0.1,{k},0" for k in range(25)]
    assert np.max(np.diff(rig(rows).t)) == pytest.approx(0.1)
    slow = [f"{10.0 * k:g},0.1,{k},0" for k in range(25)]        # t x 1000 of a 10 ms log
    assert refusal(rig, slow) == (
        "log.csv: line 3, column 't': the sample interval must be >= 1e-05 s and <= 0.1 s "
        "(a board's loop), got 10 s (10 s after 0 s)")
    fast = [f"{1e-6 * k:.6f},0.1,{k},0" for k in range(25)]
    assert "the sample interval must be >= 1e-05 s" in refusal(rig, fast)


# ------------------------------------------------------------------ motor


def test_speeds_no_motor_constant_explains_are_refused_at_their_line():
    # the review's log: 1e-300 rad/s at 23 V made rho^2 overflow
    msg = refusal(motor, ["1,1e-300,23", "2,1e-300,23", "3,1e-300,23"])
    assert msg.startswith("log.csv: line 2, column 'omega': the speed must be >= |V_a| / "
                          "(20 V s/rad) = 1.15 rad/s at V_a = 23 V")
    assert msg.endswith("got '1e-300'")
    text = "t,rev_per_s\n1,0.1\n2,0.1\n3,0.1\n"
    msg = refusal(read_speed_log, table(text), voltage=23.0)
    assert "= 0.183 rev/s at V_a = 23 V" in msg               # 23 / 20 / (2 pi)


@settings(max_examples=80, deadline=None)
@given(K=st.floats(1e-3, K_MAX), R_a=st.floats(0.1, 1000.0), share=st.floats(0.0, 0.98),
       V=st.floats(-MAX_VOLTAGE, MAX_VOLTAGE).filter(lambda v: abs(v) > 1e-3))
def test_no_motor_in_range_is_refused(K, R_a, share, V):
    # any motor of the larger-root branch, R_a beta <= K^2 (short of the double root, where
    # rounding may put rho below 2 sqrt(R_a beta)): Omega_0 = K V / (K^2 + R_a beta)
    # gives V/Omega_0 = K + R_a beta / K <= 2 K <= MAX_RATIO; the reader must take it
    beta = min(share * K * K / R_a, 10.0)
    omega = float(steady_state_speed(V, MotorParams(K=K, R_a=R_a, beta=beta)))
    assert abs(V / omega) <= MAX_RATIO * (1 + 1e-12)
    if abs(omega) > LIMITS["rad/s"]:
        return                                          # beyond the speed bound instead
    log = motor([f"{k},{omega!r},{V!r}" for k in (1, 2, 3)])
    fit = motor_constant(log.omega, log.V_a, R_a=R_a, beta=beta)
    assert fit.K.value == pytest.approx(K, rel=1e-6)


def test_the_ratio_bound_is_twice_the_largest_motor_constant():
    assert K_MAX == 10.0 and MAX_RATIO == 20.0
    MotorParams(K=K_MAX)
    with pytest.raises(ParameterError, match=r"motor\.K must be > 0 V s/rad and <= 10"):
        MotorParams(K=K_MAX * 1.001)


@pytest.mark.parametrize(("omega", "V", "words"), [
    ([1e-300, 1e-300], 23.0, "sample 0: V_a/omega must be <= 20 V s/rad"),
    ([259.0, 5e-324], 23.0, "sample 1: V_a/omega must be <= 20 V s/rad"),
    ([1e308, 1e308], 23.0, "omega must be finite and within +-1e+06 rad/s"),
    ([259.0, 259.0], 1e308, "V_a within +-10000 V"),
    ([259.0, -np.inf], 23.0, "omega must be finite"),
])
def test_motor_constant_refuses_hostile_arrays(omega, V, words):
    assert words in refusal(motor_constant, omega, V, R_a=24.9)


def test_k_from_ratio_refuses_instead_of_overflowing():
    assert "must be a finite number > 0" in refusal(k_from_ratio, 1e200, 24.9, 0.0)
    assert "must be a finite number > 0" in refusal(k_from_ratio, math.nan, 24.9, 0.0)


def test_identical_samples_give_a_zero_error_not_a_nan():
    fit = motor_constant([100.0, 100.0, 100.0], 23.0, R_a=24.9, beta=1e-4)
    assert fit.K.se == 0.0 and fit.K.ci95[0] == fit.K.ci95[1] == fit.K.value
    # at the double root rho^2 = 4 R_a beta, dK/drho is infinite: se stays finite (the
    # ratios' mean rounds, so their spread is 1e-17 and K moves by its square root)
    fit = motor_constant([100.0, 100.0, 100.0], 20.0, R_a=1.0, beta=0.01)
    assert fit.K.value == pytest.approx(0.1, rel=1e-6) and 0.0 <= fit.K.se < 1e-8
    fit = motor_constant([99.0, 100.0, 101.0], 20.0, R_a=1.0, beta=0.01)   # rho 0.2000067
    assert math.isfinite(fit.K.se) and all(map(math.isfinite, fit.K.ci95))
    assert fit.K.ci95[0] == pytest.approx(0.1) and fit.K.ci95[0] < fit.K.value


def test_negative_voltages_with_negative_speeds_are_a_motor_run_backwards():
    log = read_speed_log(table("t,rev_per_s\n1,-41.25\n2,-41.26\n3,-41.24\n"), voltage=-23.7)
    fit = motor_constant(log.omega, log.V_a, R_a=24.9)
    assert fit.K.value == pytest.approx(23.7 / (2 * math.pi * 41.25), rel=1e-3)
    assert "the sign of V_a = -23.7 V" in refusal(
        read_speed_log, table("t,rev_per_s\n1,41.25\n2,41.26\n3,41.24\n"), voltage=-23.7)
    for bad in (-1e6, 0.0, math.nan):
        msg = refusal(read_speed_log, table("t,rev_per_s\n1,1\n2,1\n3,1\n"), voltage=bad)
        assert msg == ("the voltage option (--voltage) must be nonzero with |V| <= 10000 V, "
                       f"got {bad!r}")


# ------------------------------------------------------------------ friction


def test_a_cart_that_never_moves_determines_no_friction():
    t = np.linspace(0.0, 1.0, 50)
    msg = refusal(coast_down, t, np.full(50, 0.02), THESIS)
    assert msg.startswith("the cart must move in a coast-down, got x = 0.02 m in all 50")


def test_hostile_coast_arrays_are_refused():
    t = np.linspace(0.0, 1.0, 50)
    assert "t must be within +-1e+09 s" in refusal(coast_down, t + 1e300, t, THESIS)
    assert "x within +-1e+09 m" in refusal(coast_down, t, t * 1e300, THESIS)
    assert "t must increase strictly" in refusal(coast_down, t[::-1], t, THESIS)


def test_a_cart_without_friction_gives_no_warning():
    # x = v t exactly: lambda is 0 to rounding, tau = 1/lambda enormous but no overflow
    t = np.linspace(0.0, 1.0, 101)
    fit = coast_down(t, 0.3 * t, THESIS)
    assert abs(fit.b.value) < 1e-9 and math.isfinite(fit.b.se)


# ------------------------------------------------------------------ rig


def test_a_rig_log_whose_cart_never_moved_is_refused():
    log = read_rig_log(rig_demo_log(THESIS).table())
    still = RigLog(log.t, log.duty, log.coast, np.zeros(len(log)), log.phi_ticks, "r.csv")
    msg = refusal(fit_rig, still, THESIS)
    assert msg.startswith("r.csv: column 'x_ticks' must change for the cart to be "
                          "identified, got 0 in all 311 rows: the cart never moved")


@pytest.mark.parametrize("name", sorted(FITTABLE))
def test_the_search_stays_inside_each_fields_range(name):
    spec = FITTABLE[name]
    lo, hi = spec.value_range(THESIS)
    with_values(THESIS, {name: lo})                   # both ends are valid rigs
    with_values(THESIS, {name: hi})
    with pytest.raises(ParameterError):               # the field's own upper end
        with_values(THESIS, {name: hi * 1.01 + 1e-9})
    z_lo, z_hi = spec.bounds(THESIS)
    assert spec.decode(z_hi, THESIS) <= hi and spec.decode(z_lo, THESIS) >= lo
    assert spec.decode(z_hi + 1.0, THESIS) == hi      # clamped, whatever the optimiser asks


def test_r_a_keeps_the_electrical_time_constant_rule():
    p = replace(THESIS, motor=MotorParams(L_a=1e-3))
    _, hi = FITTABLE["R_a"].value_range(p)
    assert hi == pytest.approx(1e-3 / 1e-5)            # L_a / R_a >= 1e-5 s: R_a <= 100
    with_values(p, {"R_a": hi})
    with pytest.raises(ParameterError, match=r"motor\.L_a must be 0 or give L_a/R_a"):
        with_values(p, {"R_a": hi * 1.01})


def test_fitting_everything_stays_valid_and_says_what_is_undetermined():
    # the review's --fit R_a,b,V_max,F_c,v_c,dead_band,offset on a log without dry
    # friction: v_c (the tanh's width of an F_c of 0) wandered below its 1e-4 m/s floor
    log = read_rig_log(rig_demo_log(THESIS).table())
    fit = fit_rig(log, THESIS, fit="R_a,b,V_max,F_c,v_c,dead_band,offset")
    for name, e in fit.estimates.items():
        lo, hi = FITTABLE[name].value_range(THESIS)
        assert lo <= e.value <= hi, name
    assert fit.estimates["R_a"].value == pytest.approx(24.9, rel=1e-3)
    assert any("v_c" in w for w in fit.warnings)       # on a bound, or undetermined
    for e in fit.derived.values():                     # b + D_emf and G do not need v_c
        assert math.isfinite(e.se) and e.se > 0
    corr = fit.summary()["correlation"]
    assert all(math.isfinite(v) for v in corr.values())


def never(*args, **kwargs):
    raise AssertionError("simulated a rig that should have been refused first")


def test_stiff_starting_values_are_refused_before_the_fit(monkeypatch):
    stiff = replace(THESIS, cartpole=CartPoleParams(M=0.01), motor=STIFF_MOTOR)
    log = read_rig_log(rig_demo_log(THESIS).table())
    monkeypatch.setattr("pendolo.identify.rig.simulate_log", never)
    assert refusal(fit_rig, log, stiff).startswith("the rig is too stiff")


def test_a_log_too_long_to_simulate_is_refused_up_front():
    n = 6000                                     # 600 s at 0.1 s: 599900 RK4 steps of 1 ms
    t = 0.1 * np.arange(n)
    duty = np.where(t < 300.0, 0.1, 0.0)
    log = RigLog(t, duty, t >= 300.0, np.arange(n, dtype=float), np.zeros(n), "long.csv")
    msg = refusal(fit_rig, log, THESIS)
    assert msg.startswith("long.csv: the log is too long to fit: it lasts 599.9 s")
    assert f"599900 for one simulation of the log (at most {MAX_FIT_STEPS}" in msg


def test_a_search_that_reaches_a_stiff_rig_says_the_fit_failed():
    log = read_rig_log(rig_demo_log(THESIS).table())
    check_budget(log, 1e-3)                          # 3100 steps: fine
    msg = refusal(check_budget, log, 1e-8, "R_a = 0.001 Ohm")
    assert msg.startswith("<demo rig log>: the rig fit failed: the search reached R_a = "
                          "0.001 Ohm, a rig that needs RK4 steps of 1e-08 s")


def test_demo_rig_log_refuses_a_stiff_rig_before_simulating(monkeypatch):
    stiff = replace(THESIS, motor=STIFF_MOTOR)
    monkeypatch.setattr("pendolo.identify.demo.integrate_rig", never)
    assert refusal(rig_demo_log, stiff).startswith("the rig is too stiff")


# ------------------------------------------------------------------ estimates


def test_an_interval_that_would_overflow_is_undetermined():
    e = Estimate.positive("R_a", 24.9, 1e3, 300, "Ohm")           # exp(1960): OverflowError
    assert e.se == math.inf and e.ci95 == (0.0, math.inf)
    assert Estimate.linear("b", 0.1, math.nan, 300, "N s/m").se == math.inf
