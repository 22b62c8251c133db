"""Loop functions of the cascade: the firmware's PID as a transfer function, L_Phi, L_X, poles."""

from dataclasses import replace

import control
import numpy as np
import pytest

from pendolo.controllers.gains import GainSet, gain_preset
from pendolo.controllers.pid import PID, SCALINGS
from pendolo.design.loops import (
    PIDLaw,
    cascade_loops,
    cascade_poles,
    is_stable,
    pid_law,
    tap_response,
)
from pendolo.params import preset
from pendolo.sim import simulate

PARAMS = preset()
# a PD-PD cascade that the discrete linear analysis finds stable at 5 ms (an autotuner's)
STABLE = GainSet(kp_phi=0.03874, ki_phi=0.0, kd_phi=0.004388,
                 kp_x=-0.0008329, ki_x=0.0, kd_x=-0.000859)


@pytest.fixture(scope="module")
def theory():
    return cascade_loops(PARAMS, "theory")


def close_to(values, expected, rel):
    values = sorted(np.asarray(values, dtype=complex), key=lambda z: (z.real, z.imag))
    expected = sorted(np.asarray(expected, dtype=complex), key=lambda z: (z.real, z.imag))
    assert len(values) == len(expected)
    for v, e in zip(values, expected, strict=True):
        assert abs(v - e) <= rel * abs(e), (values, expected)


# ---------------------------------------------------------------- the PID as a transfer function


LIMIT = {"continuous": 1e9, "per-sample": 1e9, "berk": 1e6}


def firmware_outputs(kp, ki, kd, T_s, scaling, sp, pv):
    """pid.py's outputs, limits far away (no saturation, no pegging, no input clamp).

    Berk's normalised output carries ~1e-16 of the output span, so its spans stay modest.
    """
    berk = scaling == "berk"
    limit = LIMIT[scaling]
    pid = PID(kp, ki, kd, T_s, scaling=scaling, output_limits=(-limit, limit),
              input_limits=(-limit, limit) if berk else None, bias=0.0 if berk else None)
    out = []
    for s, p in zip(sp, pv, strict=True):
        pid.set_setpoint(float(s))
        out.append(pid.update(float(p)))
    return np.array(out)


@pytest.mark.parametrize("scaling", SCALINGS)
@pytest.mark.parametrize(("kp", "ki", "kd"), [(0.167, 1.73, 0.003), (-0.00014, -1.0771e-5,
                                                                     -0.00047), (0.16, 3.0, 0.0)])
@pytest.mark.parametrize("T_s", [0.001, 0.005])
def test_discrete_pid_tf_reproduces_the_firmware(scaling, kp, ki, kd, T_s):
    # u = C_sp(z) sp - C_fb(z) pv must be pid.py's output sample for sample
    rng = np.random.default_rng(7)
    n = 300
    sp = rng.normal(0.0, 50.0, n)
    pv = np.cumsum(rng.normal(0.0, 5.0, n))
    law = pid_law(kp, ki, kd, scaling=scaling, T_s=T_s)
    C_sp, C_fb = law.tf(T_s=T_s, path="setpoint"), law.tf(T_s=T_s)
    assert C_sp.dt == T_s and C_fb.dt == T_s
    t = np.arange(n) * T_s
    u = (control.forced_response(C_sp, t, sp).outputs
         - control.forced_response(C_fb, t, pv).outputs)
    expected = firmware_outputs(kp, ki, kd, T_s, scaling, sp, pv)
    assert np.max(np.abs(expected)) < 0.1 * LIMIT[scaling]   # far from the limits
    assert np.allclose(u, expected, rtol=1e-9, atol=1e-9 * np.max(np.abs(expected)))


@pytest.mark.parametrize("tau_f", [0.002, 0.015])
def test_discrete_filtered_pid_tf_reproduces_the_firmware(tau_f):
    # pid.py's backward-Euler filter on the measurement difference, N = 1 / tau_f in the
    # law: u = C_sp sp - C_fb pv, sample for sample
    from pendolo.controllers.pid import PID

    T_s, (kp, ki, kd) = 0.005, (0.0141, 0.0, 0.0025)
    rng = np.random.default_rng(3)
    sp, pv = rng.normal(0.0, 5.0, 300), np.cumsum(rng.normal(0.0, 2.0, 300))
    pid = PID(kp, ki, kd, T_s, tau_f=tau_f, output_limits=(-1e6, 1e6))
    expected = []
    for s_, p_ in zip(sp, pv, strict=True):
        pid.set_setpoint(float(s_))
        expected.append(pid.update(float(p_)))
    law = pid_law(kp, ki, kd, T_s=T_s, N=1.0 / tau_f)
    t = np.arange(300) * T_s
    u = (control.forced_response(law.tf(T_s=T_s, path="setpoint"), t, sp).outputs
         - control.forced_response(law.tf(T_s=T_s), t, pv).outputs)
    assert np.allclose(u, expected, rtol=1e-9, atol=1e-9 * np.max(np.abs(expected)))


def test_equivalent_gains_of_each_reading():
    # docs/controllers.md table: per-sample Ki/T_s, Kd T_s; berk Kd/T_s (docs/controllers.md)
    T = 0.005
    assert pid_law(0.167, 1.73, 0.0, T_s=T) == PIDLaw(0.167, 1.73, 0.0)
    ps = pid_law(0.167, 1.73, 0.003, scaling="per-sample", T_s=T)
    assert ps.ki == pytest.approx(346.0) and ps.kd == pytest.approx(1.5e-5)
    bk = pid_law(-0.00014, 0.0, -0.00047, scaling="berk", T_s=T)
    assert bk.kd == pytest.approx(-0.094)
    ideal = pid_law(-0.00014, 0.0, -0.00047, form="ideal", T_s=T)
    assert ideal.kd == pytest.approx(6.58e-8)        # Kp Kd > 0: the derivative's sign flips
    assert PIDLaw(0.167, 1.73, 0.0).folded(T) == pytest.approx((0.167, 0.00865, 0.0))


def test_continuous_pid_tf():
    s = control.tf("s")
    C = PIDLaw(2.0, 3.0, 0.5).tf()
    assert np.allclose(C(2j), (2.0 + 3.0 / s + 0.5 * s)(2j))
    Cf = PIDLaw(2.0, 3.0, 0.5, N=10.0).tf()
    assert np.allclose(Cf(2j), (2.0 + 3.0 / s + 0.5 * 10 * s / (s + 10))(2j))
    assert np.allclose(PIDLaw(2.0, 3.0, 0.5).tf(path="setpoint")(2j), (2.0 + 3.0 / s)(2j))


@pytest.mark.parametrize(
    ("call", "match"),
    [(lambda: pid_law(1, 1, 1, scaling="nope", T_s=0.005), "scaling"),
     (lambda: pid_law(1, 1, 1, form="series", T_s=0.005), "form"),
     (lambda: pid_law(1, 1, 1, T_s=0.0), "T_s"),
     (lambda: PIDLaw(1, float("nan"), 0), "ki"),
     (lambda: PIDLaw(1, 1, 1, N=-1.0), "N"),
     (lambda: PIDLaw(1, 1, 1).tf(path="error"), "path"),
     (lambda: cascade_loops(PARAMS, "theory", discrete=True, derivative_filter=5.0), "filter")],
)
def test_bad_arguments_are_named(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# ---------------------------------------------------------------- the loops (ch. 15)


def test_plant_is_the_thesis_L_phi(theory):
    # docs/thesis.md: poles -22.846, +5.4957, -5.3057, gain 28291 (thesis 27718 at V_max 23.5 V)
    P = theory.plant_phi
    close_to(P.poles, [-22.846, 5.4957, -5.3057], 1e-4)
    assert P.zeros.tolist() == [0j] and P.gain == pytest.approx(28291, rel=1e-4)


def test_inner_closed_loop_poles_with_the_thesis_PI(theory):
    # docs/thesis.md: -10.58, -6.04 +- 67.3j (the denominator of the thesis' L_X to ~2 %)
    close_to(theory.inner.closed_loop_poles(), [-10.58, -6.04 + 67.3j, -6.04 - 67.3j], 0.01)
    # the PI cancels the plant's zero at the origin (ch. 15)
    assert theory.inner.boundary_poles() == 0 and theory.inner.zeros.size == 1
    assert theory.inner.zeros[0].real == pytest.approx(-1.73 / 0.167)
    # the cart's position and drift stay at 0 with PID_X open ("cosa succede al carrello")
    assert np.sum(np.abs(theory.inner_all_poles) < 1e-9) == 2


def test_our_L_X_is_the_thesis_L_X(theory):
    # thesis ch. 15: 4.9062e5 (s - 5.425)(s + 5.425)(s + 10.36)
    #                          / (s^2 (s + 10.59)(s^2 + 12.08 s + 4460))
    LX = theory.x_from_phi_setpoint
    close_to(LX.zeros, [5.425, -5.425, -10.36], 2e-3)
    assert np.sum(LX.poles == 0) == 2 and LX.boundary_poles() == 2
    rest = [p for p in LX.poles if p != 0]
    close_to(rest, theory.inner.closed_loop_poles(), 1e-9)   # the inner loop, closed
    thesis = control.tf([1, 12.08, 4460], [1])
    close_to(rest, np.concatenate([[-10.59], thesis.zeros()]), 0.025)
    # the gain is Kp_Phi times X/PWM's: L_X holds PID_Phi but not PID_X; the thesis' is
    # 2.3 % lower, as its L_Phi gain 27718 is against our 28291 (V_max 23.5 V vs 24 V)
    assert LX.gain == pytest.approx(0.167 * theory.plant_x.gain, rel=1e-9)
    assert LX.gain / 4.9062e5 == pytest.approx(28291 / 27718, rel=0.005)


def test_outer_closed_loop_is_the_cascade(theory):
    close_to(theory.outer.closed_loop_poles(), theory.cascade_poles, 1e-7)
    close_to(cascade_poles(PARAMS, "theory"), theory.cascade_poles, 1e-12)


@pytest.mark.parametrize("discrete", [False, True])
@pytest.mark.parametrize("gains", ["theory", "practical"])
def test_loop_functions_equal_the_transfer_function_algebra(gains, discrete):
    loops = cascade_loops(PARAMS, gains, discrete=discrete)
    T = loops.T_s
    pts = np.array([0.3j, 2j, 20j, 70j]) if not discrete else np.exp(1j * T * np.array(
        [3.0, 20.0, 70.0, 300.0]))
    a, b = loops.inner_law, loops.outer_law
    dt = T if discrete else None
    Lphi, Px = loops.plant_phi(pts), loops.plant_x(pts)
    C_fb, C_sp, Cx = a.tf(T_s=dt)(pts), a.tf(T_s=dt, path="setpoint")(pts), b.tf(T_s=dt)(pts)
    assert np.allclose(loops.inner(pts), C_fb * Lphi, rtol=1e-7)
    assert np.allclose(loops.inner_p_only(pts), a.kp * Lphi, rtol=1e-7)
    LX = C_sp * Px / (1 + C_fb * Lphi)
    assert np.allclose(loops.x_from_phi_setpoint(pts), LX, rtol=1e-6)
    assert np.allclose(loops.outer(pts), Cx * LX, rtol=1e-6)


def test_discrete_plant_is_the_zoh_of_the_continuous():
    loops = cascade_loops(PARAMS, "theory", discrete=True)
    ref = control.c2d(cascade_loops(PARAMS, "theory").plant_phi.tf(), loops.T_s, "zoh")
    z = np.exp(1j * loops.T_s * np.array([1.0, 10.0, 100.0]))
    assert np.allclose(loops.plant_phi(z), ref(z), rtol=1e-7)
    # its zero at z = 1 (the continuous one at s = 0) is exact
    assert 1.0 in loops.plant_phi.zeros


# ---------------------------------------------------------------- the thesis' own L_X


def thesis_L_X():
    s = control.tf("s")
    return (4.9062e5 * (s - 5.425) * (s + 5.425) * (s + 10.36)
            / (s**2 * (s + 10.59) * (s**2 + 12.08 * s + 4460)))


def closed_loop(kp, kd):
    s = control.tf("s")
    return control.feedback((kd * s + kp) * thesis_L_X(), 1)


@pytest.mark.parametrize("kd", [-0.00047, -4e-5, -1e-5, 0.0])
def test_thesis_L_X_s4_coefficient(kd):
    # docs/thesis.md, "Loops": the closed-loop polynomial's s^4 coefficient is 22.67 + 4.906e5 KdX
    den = np.asarray(closed_loop(-0.00014, kd).den[0][0], dtype=float)
    den = den / den[0]
    assert len(den) == 6 and den[1] == pytest.approx(22.67 + 4.9062e5 * kd, abs=1e-6)


def test_thesis_L_X_theoretical_kd_is_unstable():
    # docs/thesis.md: KdX = -0.00047 gives real poles near +24 and +196; KdX > -4.6e-5 is needed
    poles = closed_loop(-0.00014, -0.00047).poles()
    unstable = sorted(p.real for p in poles if p.real > 0)
    assert unstable == pytest.approx([24.2, 195.6], abs=0.5)
    assert -22.67 / 4.9062e5 == pytest.approx(-4.6e-5, rel=0.01)
    assert not is_stable(closed_loop(-0.00014, -4.7e-5).poles(), None)


@pytest.mark.parametrize("kd", [-9e-6, -5e-6, -1e-6])
def test_thesis_L_X_small_kd_is_stable_with_a_slow_cart(kd):
    # docs/thesis.md: -1e-5 < KdX < 0 is stable, the cart mode at about +-0.67j nearly undamped
    poles = closed_loop(-0.00014, kd).poles()
    assert is_stable(poles, None)
    cart = min(poles, key=lambda p: abs(p))
    assert abs(cart.imag) == pytest.approx(0.67, abs=0.01)
    assert -cart.real / abs(cart) < 0.03                      # damping ratio


def test_practical_is_unstable_continuous():
    # docs/thesis.md: the practical pair on the practical inner loop, continuous reading
    loops = cascade_loops(PARAMS, "practical")
    assert loops.inner.closed_loop_poles().real.max() < 0 and not loops.cascade_stable


# ---------------------------------------------------------------- the linear tap


def test_linear_tap_matches_the_simulated_rig_for_a_small_tap():
    # discrete linear closed loop vs the nonlinear rig with exact sensing, 0.02 N s tap
    lin = tap_response(PARAMS, STABLE, discrete=True, impulse_Ns=0.02, duration=3.0)
    assert is_stable(cascade_poles(PARAMS, STABLE, discrete=True), PARAMS.timing.T_s)
    run = simulate(PARAMS, gains=STABLE, scenario="tap:0.02", duration=3.0,
                   ideal_sensing=True)
    after = run.t >= run.disturbance_t - 1e-12
    x, phi = run.x[after][: lin.t.size], np.degrees(run.phi[after][: lin.t.size])
    scale_x, scale_phi = np.max(np.abs(lin.x)), np.max(np.abs(lin.phi))
    assert np.max(np.abs(x - lin.x[: x.size])) < 0.03 * scale_x
    assert np.max(np.abs(phi - lin.phi[: phi.size])) < 0.03 * scale_phi
    m = lin.metrics()
    assert m["peak_duty"] < 1.0 and m["phi_settle_s"] is not None


def test_scaling_override_and_validation():
    loops = cascade_loops(PARAMS, gain_preset("theory"), scaling="per-sample", T_s=0.002)
    assert loops.gains.scaling == "per-sample"
    assert loops.inner_law.ki == pytest.approx(1.73 / 0.002)
    with pytest.raises(ValueError, match="kd_x"):
        cascade_loops(PARAMS, replace(gain_preset("theory"), kd_x=0.001), scaling="berk")
