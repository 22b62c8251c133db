"""The firmware PID: hand-computed samples of each scaling, invariants, validation."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pendolo.controllers.pid import AUTO, MANUAL, PID, SCALINGS

approx = pytest.approx


def run(pid: PID, samples: list[tuple[float, float]]) -> list[float]:
    """Feed ``(setpoint, pv)`` pairs, one per sample; return the outputs."""
    out = []
    for sp, pv in samples:
        pid.set_setpoint(sp)
        out.append(pid.update(pv))
    return out


def d_terms(pid: PID, pvs: list[float]) -> list[float]:
    """Feed the process values one per sample; return the derivative term of each."""
    out = []
    for pv in pvs:
        pid.update(pv)
        out.append(pid.components[2])
    return out


def bits(values: object) -> bytes:
    """Floats (nested in tuples) as their bytes: equal bytes are the same floats."""
    if isinstance(values, tuple):
        return b"".join(bits(v) for v in values)
    return struct.pack("<d", values)


# ---------------------------------------------------------------- hand-computed samples


def test_continuous_folds_the_gains_with_the_sample_period() -> None:
    # kp 2, ki 10 1/s, kd 0.5 s, T_s 0.01 s: Kc = 2, tauR = 10 * 0.01 = 0.1, tauD = 0.5/0.01 = 50
    pid = PID(2.0, 10.0, 0.5, 0.01, output_limits=(-100.0, 100.0))
    assert pid.folded == approx((2.0, 0.1, 50.0))
    # k=1: sp 1, pv 0:   e = 1,   acc = 0.1,             dMeas = 0,   out = 2 + 0.1 = 2.1
    assert pid.update(0.0) == 0.0  # setpoint still 0: e = 0, acc = 0, out = 0
    pid.set_setpoint(1.0)
    pid.reset()
    assert pid.update(0.0) == approx(2.1)
    assert pid.components == approx((2.0, 0.1, 0.0))
    # k=2: pv 0.5:       e = 0.5, acc = 0.1 + 0.05 = 0.15, dMeas = 0.5, out = 1 + 0.15 - 25
    assert pid.update(0.5) == approx(-23.85)
    assert pid.components == approx((1.0, 0.15, -25.0))
    # k=3: pv 0.5:       e = 0.5, acc = 0.2,              dMeas = 0,   out = 1 + 0.2 = 1.2
    assert pid.update(0.5) == approx(1.2)


def test_per_sample_reads_the_thesis_code_literally() -> None:
    # "tauR corrisponde a KI, tauD a KD" (ch. 18): Kc = 2, tauR = 10, tauD = 0.5
    pid = PID(2.0, 10.0, 0.5, 0.01, scaling="per-sample", output_limits=(-100.0, 100.0))
    assert pid.folded == (2.0, 10.0, 0.5)
    # k=1: e = 1,   acc = 10,           dMeas = 0,   out = 2 + 10 = 12
    # k=2: e = 0.5, acc = 10 + 5 = 15,  dMeas = 0.5, out = 1 + 15 - 0.25 = 15.75
    # k=3: e = 0.5, acc = 20,           dMeas = 0,   out = 1 + 20 = 21
    assert run(pid, [(1.0, 0.0), (1.0, 0.5), (1.0, 0.5)]) == approx([12.0, 15.75, 21.0])


def test_integral_is_clamped_to_the_output_limits_and_unwinds_at_once() -> None:
    # pure I, tauR = 0.4 per sample, limits +-1: acc 0.4, 0.8, 1.0 (clamped), 1.0; then e = -1
    # takes it to 0.6 at once (unclamped it would be 1.6 - 0.4 = 1.2: still pegged)
    pid = PID(0.0, 0.4, 0.0, 1.0, scaling="per-sample")
    assert run(pid, [(1.0, 0.0)] * 4) == approx([0.4, 0.8, 1.0, 1.0])
    assert pid.integral == 1.0
    assert run(pid, [(-1.0, 0.0)]) == approx([0.6])


def test_output_is_clamped_but_the_terms_are_not() -> None:
    pid = PID(5.0, 0.0, 0.0, 1.0)  # e = 1: p = 5, out = clamp(5) = 1
    assert pid.update(-1.0) == 1.0
    assert pid.components == (5.0, 0.0, 0.0)


def test_derivative_is_on_the_measurement_so_a_setpoint_step_gives_no_kick() -> None:
    pid = PID(0.0, 0.0, 0.1, 0.01, output_limits=(-100.0, 100.0))  # tauD = 10
    assert run(pid, [(0.0, 0.0), (5.0, 0.0)]) == [0.0, 0.0]  # setpoint step: nothing
    assert pid.update(1.0) == approx(-10.0)  # pv up by 1: -tauD * 1


def berk_pid(**kw: object) -> PID:
    # kp 2, ki 4 1/s, kd 0.1 s, T_s 0.5 s, input 0..10, output 0..20 (Berk's spans)
    options: dict[str, object] = {"scaling": "berk", "input_limits": (0.0, 10.0),
                                  "output_limits": (0.0, 20.0)}
    options.update(kw)
    return PID(2.0, 4.0, 0.1, 0.5, **options)  # type: ignore[arg-type]


def test_berk_normalises_and_divides_the_derivative_twice() -> None:
    # Kc_n = kp * inSpan / outSpan = 2 * 10 / 20 = 1; tauI = kp/ki = 0.5 s: tauR = T_s/tauI = 1
    # tauD = kd/kp = 0.05 s: tauD_ = 0.05 / 0.5 = 0.1
    pid = berk_pid()
    assert pid.folded == approx((1.0, 1.0, 0.1))
    # k=1: sp 5, pv 2: pv_n 0.2, sp_n 0.5, e_n 0.3, acc 0.3, dMeas_n (0.2 - 0)/0.5 = 0.4
    #      out_n = 0 + 1 (0.3 + 1 * 0.3 - 0.1 * 0.4) = 0.56; out = 0.56 * 20 + 0 = 11.2
    pid.set_setpoint(5.0)
    assert pid.update(2.0) == approx(11.2)
    # in output units: p = 20 * 0.3 = 6 (= kp * e = 2 * 3), i = 20 * 0.3 = 6, d = -20*0.04
    assert pid.components == approx((6.0, 6.0, -0.8))
    # k=2: pv 4: e_n 0.1, acc 0.4, dMeas_n (0.4 - 0.2)/0.5 = 0.4: out_n 0.1 + 0.4 - 0.04 = 0.46
    assert pid.update(4.0) == approx(9.2)


def test_berk_integrates_conditionally_while_pegged() -> None:
    pid = berk_pid()
    run(pid, [(5.0, 2.0), (5.0, 4.0)])  # acc 0.4 (above)
    # k=3: sp 10, pv 0: e_n 1, not pegged (0.46): acc 1.4; dMeas_n (0 - 0.4)/0.5 = -0.8
    #      out_n = 1 + 1.4 + 0.08 = 2.48 -> 1: out 20
    pid.set_setpoint(10.0)
    assert pid.update(0.0) == 20.0
    assert pid.integral == approx(28.0)  # 20 * 1 * 1 * 1.4
    # k=4: pegged high (out_n 1) and e_n > 0: no accumulation, acc stays 1.4
    assert pid.update(0.0) == 20.0
    assert pid.integral == approx(28.0)
    # e_n < 0 while pegged high: accumulates again (0.4 = 1.4 - 1)
    pid.set_setpoint(0.0)
    pid.update(10.0)
    assert pid.integral == approx(8.0)


def test_berk_derivative_is_one_over_T_s_times_the_continuous_one() -> None:
    # kd 0.1 s, T_s 0.5 s, pv 0 -> 2: continuous d = -kd 2 / T_s = -0.4, Berk's -kd 2 / T_s^2
    kw = {"output_limits": (-100.0, 100.0)}
    cont = PID(2.0, 0.0, 0.1, 0.5, **kw)  # type: ignore[arg-type]
    berk = PID(2.0, 0.0, 0.1, 0.5, scaling="berk", input_limits=(-10.0, 10.0), bias=0.0, **kw)
    for pid in (cont, berk):
        pid.update(0.0)
        pid.update(2.0)
    assert cont.components[2] == approx(-0.4)
    assert berk.components[2] == approx(-0.8)
    assert berk.components[0] == approx(cont.components[0])  # the P term is in real units


def test_berk_output_offset_is_out_min_unless_a_bias_is_set() -> None:
    # Berk's normalised output 0 is out_min: with +-1 limits a zero error gives -1
    plain = PID(1.0, 0.0, 0.0, 0.01, scaling="berk", input_limits=(-1.0, 1.0))
    centred = PID(1.0, 0.0, 0.0, 0.01, scaling="berk", input_limits=(-1.0, 1.0), bias=0.0)
    assert plain.update(0.0) == -1.0
    assert centred.update(0.0) == 0.0
    assert centred.update(-0.25) == approx(0.25)  # kp * e in real units


def test_berk_pegged_output_is_exactly_the_limit() -> None:
    # out_n = 1: 1 * (0.2 - -0.1) + -0.1 = 0.20000000000000004 in floating point
    pid = PID(1.0, 0.0, 0.0, 0.01, scaling="berk", input_limits=(0.0, 1.0),
              output_limits=(-0.1, 0.2), bias=0.0)
    pid.set_setpoint(1.0)
    assert pid.update(0.0) == 0.2


def test_berk_clamps_the_input_to_its_span() -> None:
    pid = PID(1.0, 0.0, 0.0, 0.01, scaling="berk", input_limits=(-1.0, 1.0), bias=0.0,
              output_limits=(-10.0, 10.0))
    assert pid.update(-5.0) == approx(1.0)  # pv clamped to -1: e = 1


# ---------------------------------------------------------------- derivative filter


def test_filtered_derivative_by_hand() -> None:
    # kd 0.5 s, T_s 0.01 s, tau_f 0.02 s: tauD = 50, a = 0.02/0.03 = 2/3, 1 - a = 1/3
    pid = PID(0.0, 0.0, 0.5, 0.01, output_limits=(-100.0, 100.0), tau_f=0.02)
    # k=1: pv 0: dMeas 0, f = 0;  k=2: pv 0.3: f = 0.3/3 = 0.1, d = -50 * 0.1 = -5
    # k=3: pv 0.3: f = 2/3 * 0.1 = 0.0667, d = -3.333;  k=4: pv 0.6: f = 0.0444 + 0.1
    assert run(pid, [(0.0, 0.0), (0.0, 0.3), (0.0, 0.3), (0.0, 0.6)]) == approx(
        [0.0, -5.0, -10.0 / 3.0, -50.0 * (0.2 / 3.0 * 2.0 / 3.0 + 0.1)])
    assert pid.components[2] == pid.output       # kp = ki = 0: the output is the d term
    assert pid.tau_f == 0.02


def test_filter_is_scipys_backward_euler_of_kd_s_over_tau_s_plus_1() -> None:
    # independent reference: scipy's backward-difference map of D(s) = kd s / (tau_f s + 1)
    # from the measurement to the derivative term, run over a random measurement
    from scipy.signal import cont2discrete, lfilter

    kd, tau_f, T_s = 0.004388, 0.015, 0.005
    num, den, _ = cont2discrete(([kd, 0.0], [tau_f, 1.0]), T_s, method="backward_diff")
    pv = [float(v) for v in np.random.default_rng(1).integers(-5, 6, size=200)]
    expected = -lfilter(np.ravel(num), den, pv)       # u = -D(z) pv, from pv_{-1} = 0
    pid = PID(0.0, 0.0, kd, T_s, tau_f=tau_f, output_limits=(-1e6, 1e6))
    got = d_terms(pid, pv)
    assert got == approx(list(expected), rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("scaling", SCALINGS)
def test_filter_low_passes_the_unfiltered_derivative_term_of_every_scaling(scaling: str) -> None:
    # the filter is linear and acts on dMeas, so the filtered d term is the unfiltered one
    # through d_k = a d_{k-1} + (1 - a) d0_k, a = tau_f / (tau_f + T_s), in every reading
    from scipy.signal import lfilter

    options: dict[str, object] = {"scaling": scaling, "output_limits": (-1e6, 1e6)}
    if scaling == "berk":
        options.update(input_limits=(-100.0, 100.0), bias=0.0)
    T_s, tau_f = 0.01, 0.03
    a = tau_f / (tau_f + T_s)
    pv = [float(v) for v in np.random.default_rng(7).uniform(-50.0, 50.0, size=100)]
    plain = PID(1.0, 2.0, 0.3, T_s, **options)  # type: ignore[arg-type]
    filtered = PID(1.0, 2.0, 0.3, T_s, tau_f=tau_f, **options)  # type: ignore[arg-type]
    d0, d = d_terms(plain, pv), d_terms(filtered, pv)
    assert d == approx(list(lfilter([1.0 - a], [1.0, -a], d0)), rel=1e-9, abs=1e-12)


def test_filter_passes_a_steady_ramp_and_keeps_it_across_settings() -> None:
    # a ramp of 2 units per sample (400 /s at 5 ms): the derivative term -kd 400 = -40
    pid = PID(0.0, 0.0, 0.1, 0.005, output_limits=(-1e3, 1e3), tau_f=0.01)
    ramp = [2.0 * k for k in range(200)]
    for pv in ramp:
        pid.update(pv)
    assert pid.components[2] == approx(-40.0, rel=1e-12)
    pid.set_derivative_filter(None)                  # off: the same derivative, no bump
    assert pid.update(400.0) == approx(-40.0, rel=1e-12)
    pid.set_derivative_filter(0.05)                  # on again: still no bump
    assert pid.update(402.0) == approx(-40.0, rel=1e-12)
    pid.set_interval(0.01)                           # 4 units per sample now, same rate
    assert pid.update(406.0) == approx(-40.0, rel=1e-12)


def test_berk_filter_keeps_the_rate_when_the_input_span_changes() -> None:
    pid = PID(1.0, 0.0, 0.1, 0.01, scaling="berk", input_limits=(-100.0, 100.0), bias=0.0,
              output_limits=(-1e3, 1e3), tau_f=0.02)
    for k in range(100):
        pid.update(0.5 * k)                          # 50 units/s
    d = pid.components[2]
    pid.set_input_limits(-200.0, 200.0)
    pid.update(50.0)
    assert pid.components[2] == approx(d, rel=1e-12)


def test_reset_and_bumpless_transfer_clear_the_filter() -> None:
    pid = PID(0.0, 0.0, 1.0, 0.01, output_limits=(-1e3, 1e3), tau_f=0.05)
    run(pid, [(0.0, 10.0), (0.0, 30.0)])
    pid.reset()
    assert pid.update(0.0) == 0.0                     # no memory of the old difference
    run(pid, [(0.0, 10.0), (0.0, 30.0)])
    pid.set_mode(MANUAL)
    pid.set_output(0.0)
    pid.set_process_value(30.0)
    pid.set_mode(AUTO)
    assert pid.compute() == 0.0                      # nor after manual -> auto


def test_filter_repr_and_validation() -> None:
    pid = PID(0.01414, 0.0, 0.002493, 0.005, tau_f=0.01508)
    assert repr(pid).endswith("output_limits=(-1.0, 1.0), tau_f=0.01508)")
    assert "tau_f" not in repr(PID(0.1, 0.0, 0.1, 0.005, tau_f=0.0))
    for bad, error, message in [(-0.001, ValueError, "tau_f must be >= 0 s (0 or None: no "
                                                     "filter), got -0.001"),
                                (math.inf, ValueError, "tau_f must be a finite number, got inf"),
                                (math.nan, ValueError, "tau_f must be a finite number, got nan"),
                                ("0.01", TypeError, "tau_f must be a number, got '0.01'"),
                                (True, TypeError, "tau_f must be a number, got True")]:
        with pytest.raises(error) as info:
            PID(1.0, 0.0, 0.1, 0.01, tau_f=bad)
        assert str(info.value) == message
        with pytest.raises(error):
            pid.set_derivative_filter(bad)
    assert pid.tau_f == 0.01508                       # a refused setting changes nothing


# ---------------------------------------------------------------- modes and setters


def test_manual_mode_holds_the_output_and_the_state() -> None:
    pid = PID(1.0, 1.0, 0.0, 0.1, mode=MANUAL)
    pid.set_output(0.3)
    assert pid.update(5.0) == 0.3
    assert pid.integral == 0.0 and pid.components == (0.0, 0.0, 0.0)


def test_switching_to_auto_is_bumpless() -> None:
    # Beauregard's Initialize: outputSum = output, lastInput = input
    pid = PID(1.0, 1.0, 10.0, 0.1, mode=MANUAL)
    pid.set_output(0.3)
    pid.set_process_value(5.0)
    pid.set_setpoint(5.0)
    pid.set_mode(AUTO)
    assert pid.integral == 0.3
    assert pid.compute() == approx(0.3)  # e = 0, dMeas = 0: the output carries on
    assert pid.components == approx((0.0, 0.3, 0.0))


def test_bumpless_integral_is_clamped() -> None:
    pid = PID(1.0, 1.0, 0.0, 0.1, mode=MANUAL, output_limits=(-2.0, 2.0))
    pid.set_output(1.5)
    pid.set_output_limits(-1.0, 1.0)  # output re-clamped to 1
    pid.set_mode(AUTO)
    assert pid.integral == 1.0


def test_berk_switch_to_auto_restarts_its_sum_without_derivative_kick() -> None:
    pid = berk_pid(mode=MANUAL, bias=10.0)
    pid.set_process_value(3.0)
    pid.set_setpoint(3.0)
    pid.set_mode(AUTO)
    assert pid.integral == 0.0
    assert pid.compute() == approx(10.0)  # bias only: e = 0, no dMeas


def test_auto_to_auto_does_not_reinitialise() -> None:
    pid = PID(0.0, 1.0, 0.0, 1.0, scaling="per-sample")
    pid.update(-0.5)
    pid.set_mode(AUTO)
    assert pid.integral == 0.5


def test_set_interval_keeps_the_integral_and_refolds() -> None:
    pid = PID(1.0, 2.0, 0.5, 0.01, output_limits=(-100.0, 100.0))
    pid.set_setpoint(1.0)
    pid.update(0.0)
    before = pid.integral
    pid.set_interval(0.02)
    assert pid.integral == before
    assert pid.folded == approx((1.0, 0.04, 25.0))
    assert pid.T_s == 0.02


@pytest.mark.parametrize("change", ["interval", "tunings", "input_limits", "output_limits"])
def test_berk_changes_keep_the_integral_term(change: str) -> None:
    pid = berk_pid(bias=10.0)
    run(pid, [(5.0, 2.0), (5.0, 4.0)])
    before = pid.integral
    if change == "interval":
        pid.set_interval(0.25)
    elif change == "tunings":
        pid.set_tunings(1.0, 8.0, 0.0)
    elif change == "input_limits":
        pid.set_input_limits(-10.0, 30.0)
    else:
        pid.set_output_limits(-20.0, 40.0)
    assert pid.integral == approx(before)


def test_berk_kp_stays_in_real_units_when_spans_change() -> None:
    pid = berk_pid(bias=10.0)
    pid.set_output_limits(0.0, 40.0)
    pid.set_input_limits(0.0, 100.0)
    pid.set_setpoint(5.0)
    pid.update(5.0)
    pid.update(4.0)
    assert pid.components[0] == approx(2.0)  # kp * e = 2 * 1


def test_berk_tunings_to_zero_ki_clear_the_sum() -> None:
    pid = berk_pid()
    run(pid, [(5.0, 2.0)])
    pid.set_tunings(2.0, 0.0, 0.1)
    assert pid.integral == 0.0


def test_thesis_tunings_keep_the_integral() -> None:
    pid = PID(1.0, 2.0, 0.0, 0.1)
    pid.set_setpoint(1.0)
    pid.update(0.0)
    pid.set_tunings(3.0, 5.0, 0.0)
    assert pid.integral == approx(0.2)
    assert pid.gains == (3.0, 5.0, 0.0)


def test_reset_keeps_configuration_and_setpoint() -> None:
    pid = PID(1.0, 2.0, 0.5, 0.1)
    pid.set_setpoint(0.5)
    pid.update(0.2)
    pid.reset()
    assert (pid.output, pid.integral, pid.components, pid.process_value) == (
        0.0, 0.0, (0.0, 0.0, 0.0), 0.0)
    assert pid.setpoint == 0.5 and pid.gains == (1.0, 2.0, 0.5)


def test_c_api_aliases_are_the_methods() -> None:
    pid = PID(1.0, 0.0, 0.0, 0.1, scaling="per-sample", output_limits=(0.0, 1.0))
    pid.setOutputLimits(-5.0, 5.0)
    pid.setSetPoint(3.0)
    pid.setProcessValue(1.0)
    assert pid.compute() == 2.0
    pid.setMode(MANUAL)
    assert pid.mode == MANUAL
    pid.setInterval(0.2)
    pid.setTunings(2.0, 0.0, 0.0)
    assert (pid.T_s, pid.gains, pid.output_limits) == (0.2, (2.0, 0.0, 0.0), (-5.0, 5.0))


def test_properties_setters_and_repr() -> None:
    pid = PID(0.167, 1.73, 0.0, 0.005)
    pid.setpoint = 2
    pid.process_value = 1
    assert (pid.setpoint, pid.process_value) == (2.0, 1.0)
    assert repr(pid) == ("PID(kp=0.167, ki=1.73, kd=0.0, T_s=0.005, scaling='continuous',"
                         " output_limits=(-1.0, 1.0))")
    berk = berk_pid(bias=0.5)
    assert repr(berk).endswith("input_limits=(0.0, 10.0), bias=0.5)")
    assert (berk.scaling, berk.input_limits, berk.bias) == ("berk", (0.0, 10.0), 0.5)
    assert pid.input_limits is None


# ---------------------------------------------------------------- validation


@pytest.mark.parametrize(("kwargs", "error", "message"), [
    ({"scaling": "tustin"}, ValueError,
     "unknown scaling 'tustin'; expected one of 'continuous', 'per-sample', 'berk'"),
    ({"T_s": 0.0}, ValueError, "T_s must be > 0 s, got 0.0"),
    ({"T_s": -0.1}, ValueError, "T_s must be > 0 s, got -0.1"),
    ({"T_s": math.nan}, ValueError, "T_s must be a finite number, got nan"),
    ({"kp": math.inf}, ValueError, "kp must be a finite number, got inf"),
    ({"ki": True}, TypeError, "ki must be a number, got True"),
    ({"kd": "0.1"}, TypeError, "kd must be a number, got '0.1'"),
    ({"output_limits": (1.0, 1.0)}, ValueError,
     "output_limits must satisfy min < max, got (1.0, 1.0)"),
    ({"output_limits": (1.0, -1.0)}, ValueError,
     "output_limits must satisfy min < max, got (1.0, -1.0)"),
    ({"output_limits": 1.0}, TypeError, "output_limits must be a pair (min, max), got 1.0"),
    ({"output_limits": (0.0, math.inf)}, ValueError,
     "output_limits max must be a finite number, got inf"),
    ({"scaling": "berk"}, ValueError, "scaling 'berk' needs input_limits"),
    ({"scaling": "berk", "input_limits": (0, 1), "kp": 0.0}, ValueError,
     "scaling 'berk' needs kp != 0"),
    ({"scaling": "berk", "input_limits": (0, 1), "ki": -1.0}, ValueError,
     "scaling 'berk' needs ki of the sign of kp (tauI = kp/ki >= 0), got kp=1.0, ki=-1.0"),
    ({"scaling": "berk", "input_limits": (0, 1), "kd": -1.0}, ValueError,
     "scaling 'berk' needs kd of the sign of kp"),
    ({"scaling": "berk", "input_limits": (2, 1)}, ValueError,
     "input_limits must satisfy min < max, got (2.0, 1.0)"),
    ({"mode": 2}, ValueError, "mode must be MANUAL (0) or AUTO (1), got 2"),
    ({"mode": True}, ValueError, "mode must be MANUAL (0) or AUTO (1), got True"),
    ({"bias": math.nan}, ValueError, "bias must be a finite number, got nan"),
])
def test_bad_arguments_are_refused_with_a_one_line_message(
        kwargs: dict[str, object], error: type[Exception], message: str) -> None:
    args: dict[str, object] = {"kp": 1.0, "ki": 0.0, "kd": 0.0, "T_s": 0.01}
    args.update(kwargs)
    with pytest.raises(error) as info:
        PID(**args)  # type: ignore[arg-type]
    assert str(info.value).startswith(message)
    assert "\n" not in str(info.value)


def test_gains_that_fold_to_infinity_are_refused() -> None:
    with pytest.raises(ValueError, match=r"tauD must be finite, got inf from kp=1e-310"):
        PID(1e-310, 0.0, 1.0, 0.01, scaling="berk", input_limits=(0.0, 1.0))
    with pytest.raises(ValueError, match=r"tauD must be finite, got inf"):
        PID(1.0, 0.0, 1e308, 1e-3)


def test_negative_gains_are_fine_outside_berk() -> None:
    pid = PID(-0.003, 0.0, -0.00004, 0.005, output_limits=(-100.0, 100.0))
    assert pid.update(1000.0) == approx(3.0 + 0.00004 / 0.005 * 1000.0)


def test_bad_samples_and_setters_are_refused() -> None:
    pid = PID(1.0, 0.0, 0.0, 0.01)
    with pytest.raises(ValueError, match="process value must be a finite number, got nan"):
        pid.update(math.nan)
    with pytest.raises(ValueError, match="setpoint must be a finite number, got inf"):
        pid.setpoint = math.inf
    with pytest.raises(ValueError, match=r"T_s must be > 0 s, got -1\.0"):
        pid.set_interval(-1.0)
    with pytest.raises(ValueError, match="must satisfy min < max"):
        pid.set_output_limits(2.0, 1.0)
    with pytest.raises(ValueError, match="mode must be"):
        pid.set_mode(5)
    with pytest.raises(TypeError, match="output must be a number"):
        pid.set_output(None)


# ---------------------------------------------------------------- invariants

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)
gain = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False)
period = st.floats(min_value=1e-4, max_value=1.0)
samples = st.lists(st.tuples(finite, finite), min_size=1, max_size=40)


@st.composite
def pids(draw: st.DrawFn) -> PID:
    scaling = draw(st.sampled_from(SCALINGS))
    lo = draw(st.floats(min_value=-1e3, max_value=1e3))
    hi = lo + draw(st.floats(min_value=1e-3, max_value=1e3))
    kp, ki, kd = draw(gain), draw(gain), draw(gain)
    options: dict[str, object] = {"scaling": scaling, "output_limits": (lo, hi),
                                  "tau_f": draw(st.one_of(st.none(), st.just(0.0),
                                                          st.floats(1e-4, 1.0)))}
    if scaling == "berk":
        kp = math.copysign(max(abs(kp), 1e-6), kp)  # tauI = kp/ki and tauD = kd/kp
        ki, kd = math.copysign(ki, kp), math.copysign(kd, kp)
        in_lo = draw(st.floats(min_value=-1e6, max_value=1e6))
        options["input_limits"] = (in_lo, in_lo + draw(st.floats(min_value=1.0, max_value=1e6)))
        options["bias"] = draw(st.one_of(st.none(), st.floats(min_value=lo, max_value=hi)))
    return PID(kp, ki, kd, draw(period), **options)  # type: ignore[arg-type]


@settings(max_examples=300, deadline=None)
@given(pids(), samples)
def test_output_stays_within_its_limits_and_is_never_nan(pid: PID, seq: list) -> None:
    lo, hi = pid.output_limits
    for out in run(pid, seq):
        assert lo <= out <= hi  # also false for nan
        assert all(math.isfinite(t) for t in pid.components)


@settings(max_examples=300, deadline=None)
@given(pids().filter(lambda p: p.scaling != "berk"), samples)
def test_integral_stays_within_the_output_limits(pid: PID, seq: list) -> None:
    lo, hi = pid.output_limits
    for sp, pv in seq:
        pid.set_setpoint(sp)
        pid.update(pv)
        assert lo <= pid.integral <= hi


@settings(max_examples=200, deadline=None)
@given(pids(), samples, samples)
def test_reset_restores_the_initial_state(pid: PID, first: list, second: list) -> None:
    fresh = PID(*pid.gains, pid.T_s, scaling=pid.scaling, output_limits=pid.output_limits,
                input_limits=pid.input_limits, bias=pid.bias, tau_f=pid.tau_f)
    run(pid, first)
    pid.reset()
    assert run(pid, second) == run(fresh, second)


@settings(max_examples=100, deadline=None)
@given(pids(), samples)
def test_manual_then_auto_starts_from_the_held_output(pid: PID, seq: list) -> None:
    run(pid, seq)
    held = pid.output
    pid.set_mode(MANUAL)
    pid.set_process_value(seq[-1][1])
    pid.set_mode(AUTO)
    if pid.scaling != "berk":
        assert pid.integral == held


@settings(max_examples=100, deadline=None)
@given(pids(), samples)
def test_no_filter_is_the_thesis_pid_to_the_last_bit(pid: PID, seq: list) -> None:
    kw = {"scaling": pid.scaling, "output_limits": pid.output_limits,
          "input_limits": pid.input_limits, "bias": pid.bias}
    plain, none, zero = (PID(*pid.gains, pid.T_s, **kw),  # type: ignore[arg-type]
                         PID(*pid.gains, pid.T_s, tau_f=None, **kw),  # type: ignore[arg-type]
                         PID(*pid.gains, pid.T_s, tau_f=0.0, **kw))  # type: ignore[arg-type]
    for sp, pv in seq:
        outs = []
        for p in (plain, none, zero):
            p.set_setpoint(sp)
            outs.append(bits((p.update(pv), p.components, p.integral)))
        assert outs[0] == outs[1] == outs[2]
