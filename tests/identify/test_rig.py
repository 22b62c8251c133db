"""R_a, b and V_max from an open-loop run (pendolo.identify.rig)."""

import re

import numpy as np
import pytest

from pendolo.errors import InputError
from pendolo.identify import (
    DEFAULT_FIT,
    FITTABLE,
    RIG_EXPERIMENT,
    RigLog,
    Segment,
    fit_rig,
    noise_floor,
    parse_fit,
    read_rig_log,
    rig_demo_log,
    simulate_log,
    with_values,
)
from pendolo.identify.rigmodel import initial_rest
from pendolo.params import preset
from pendolo.physics.motor import back_emf_damping, force_per_volt

THESIS = preset()
# true values away from the thesis preset, the fits' starting point, in both directions
TRUE_A = with_values(THESIS, {"R_a": 18.0, "b": 0.25, "V_max": 22.0})
TRUE_B = with_values(THESIS, {"R_a": 32.0, "b": 0.05, "V_max": 26.0})


@pytest.fixture(scope="module")
def log_a():
    return read_rig_log(rig_demo_log(TRUE_A, noise=0.3, seed=2).table())


@pytest.fixture(scope="module")
def fit_a(log_a):
    return fit_rig(log_a, THESIS)


def test_rk4_simulation_matches_the_logged_truth(log_a):
    # oracle: the log comes from scipy's DOP853 (rtol 1e-9) through the quadrature
    # encoders; RK4 with the duty held must match it to the quantisation, half a tick,
    # plus the 0.3-tick jitter's flicker (a count off by one near an edge)
    x_sim, phi_sim = simulate_log(log_a, TRUE_A)
    assert np.max(np.abs(x_sim - log_a.x_ticks)) <= 1.6
    assert np.max(np.abs(phi_sim - log_a.phi_ticks)) <= 1.6
    assert np.sqrt(np.mean((x_sim - log_a.x_ticks) ** 2)) < 0.5
    clean = read_rig_log(rig_demo_log(TRUE_A).table())
    x_sim, phi_sim = simulate_log(clean, TRUE_A)
    assert np.max(np.abs(x_sim - clean.x_ticks)) <= 0.5 + 0.1     # RK4 error < 0.1 tick
    assert np.max(np.abs(phi_sim - clean.phi_ticks)) <= 0.5 + 0.01


def test_the_experiment_is_gentle():
    log = read_rig_log(rig_demo_log(TRUE_A).table())
    x = log.x_ticks / THESIS.sensors.ticks_per_m
    assert np.max(np.abs(x)) < 0.1                           # rail: +-0.195 m
    swing = np.abs(log.phi_ticks + 1000) / THESIS.sensors.ticks_per_rad
    assert np.degrees(np.max(swing)) < 15                     # the rod stays near hanging
    assert np.count_nonzero(log.coast) == 80
    assert sum(s.duration for s in RIG_EXPERIMENT) == pytest.approx(3.1)


def test_recovers_r_a_b_v_max(fit_a):
    # tolerance 0.2 %: the standard errors are 1e-4 relative (7000-tick motions read to
    # half a tick) and the fits land within 0.02 %, so 0.2 % leaves room for the RK4 model
    # error (< 0.1 tick) and any bias; within 5 standard errors too, as the covariance says
    true = {"R_a": 18.0, "b": 0.25, "V_max": 22.0}
    assert set(fit_a.estimates) == set(true)
    for name, value in true.items():
        est = fit_a.estimates[name]
        assert est.value == pytest.approx(value, rel=2e-3), name
        assert abs(est.value - value) < 5 * est.se, name
        assert est.ci95[0] < est.value < est.ci95[1]
    assert fit_a.start == {"R_a": 24.9, "b": 0.1, "V_max": 24.0}
    assert fit_a.converged and fit_a.warnings == []
    assert fit_a.rms_x < 0.6 and fit_a.rms_phi < 0.6          # quantisation + jitter


def test_derived_combinations_and_correlations(fit_a):
    mo = TRUE_A.motor
    damping = TRUE_A.cartpole.b + back_emf_damping(mo)       # 0.25 + 18.40 N s/m
    assert fit_a.derived["damping"].value == pytest.approx(damping, rel=1e-3)
    assert fit_a.derived["gain"].value == pytest.approx(force_per_volt(mo) * mo.V_max,
                                                        rel=1e-3)
    c = fit_a.correlation
    assert np.allclose(c, c.T) and np.allclose(np.diag(c), 1.0)
    off = c[~np.eye(3, dtype=bool)]
    assert np.all(np.abs(off) < 0.95)                        # coast rows separate b, R_a


def test_recovers_the_other_way_round():
    log = read_rig_log(rig_demo_log(TRUE_B, noise=0.3, seed=4).table())
    fit = fit_rig(log, THESIS)
    for name, value in {"R_a": 32.0, "b": 0.05, "V_max": 26.0}.items():
        assert fit.estimates[name].value == pytest.approx(value, rel=2e-3), name


def test_known_b_fits_two_parameters(log_a):
    fit = fit_rig(log_a, THESIS, known_b=0.25)
    assert set(fit.estimates) == {"R_a", "V_max"} and fit.known_b == 0.25
    assert fit.estimates["R_a"].value == pytest.approx(18.0, rel=2e-3)
    assert fit.estimates["V_max"].value == pytest.approx(22.0, rel=2e-3)
    assert fit.summary()["assumed"]["b"] == 0.25


BRAKE_ONLY = (Segment(0.2, 0.0, "brake"), Segment(0.3, 1.0, "brake"),
              Segment(0.6, -1.0, "brake"), Segment(0.3, 1.0, "brake"),
              Segment(0.3, 0.0, "brake"))


def test_without_coast_b_and_r_a_are_not_separable():
    log = read_rig_log(rig_demo_log(TRUE_A, segments=BRAKE_ONLY).table())
    with pytest.raises(InputError) as info:
        fit_rig(log, THESIS)
    msg = str(info.value)
    assert "column 'bridge' must have >= 10 'coast' rows to fit b, got 0" in msg
    assert "b + K^2 tau_m^2/(r^2 R_a)" in msg and "--known-b" in msg
    # a wrong b is absorbed by R_a: the cart sees only b + D_emf and G, and those come
    # out right; that is the non-identifiability the coast rows remove
    fit = fit_rig(log, THESIS, known_b=1.0)
    true_damping = 0.25 + back_emf_damping(TRUE_A.motor)
    assert fit.derived["damping"].value == pytest.approx(true_damping, rel=1e-3)
    assert fit.derived["gain"].value == pytest.approx(
        force_per_volt(TRUE_A.motor) * 22.0, rel=1e-3)
    assert fit.estimates["R_a"].value > 18.5               # R_a took the difference


def test_no_driven_rows_is_an_input_error():
    log = read_rig_log(rig_demo_log(TRUE_A, segments=(Segment(0.3, 0.0, "brake"),)).table())
    with pytest.raises(InputError, match="column 'duty' must be nonzero on >= 10 'brake'"):
        fit_rig(log, THESIS, known_b=0.1)


def test_bad_known_b():
    with pytest.raises(InputError, match="known b must be >= 0"):
        fit_rig(read_rig_log(rig_demo_log(THESIS).table()), THESIS, known_b=-1.0)


def test_summary_and_plot(fit_a):
    import json

    from matplotlib.figure import Figure

    s = fit_a.summary()
    json.dumps(s, allow_nan=False)
    assert set(s["correlation"]) == {"R_a-b", "R_a-V_max", "b-V_max"}
    assert s["n_samples"] == 311 and s["n_coast"] == 80
    assert s["assumed"]["K"] == 0.091 and "b" not in s["assumed"]
    fig, (ax_x, ax_phi) = fit_a.plot(Figure())
    assert ax_x.get_ylabel() == "x_ticks [ticks]" and ax_phi.get_ylabel() == "phi_ticks [ticks]"
    assert len(ax_x.lines) == 2 and "R_a = 18" in fig.texts[0].get_text()


@pytest.mark.parametrize("start", [(200.0, 0.001, 100.0), (2.0, 5.0, 5.0)])
def test_converges_from_ten_times_off(log_a, start):
    fit = fit_rig(log_a, with_values(THESIS, dict(zip(("R_a", "b", "V_max"), start,
                                                      strict=True))))
    for name, value in {"R_a": 18.0, "b": 0.25, "V_max": 22.0}.items():
        assert fit.estimates[name].value == pytest.approx(value, rel=2e-3), name


def test_armature_inductance_is_a_fifth_state(log_a):
    # L_a = 1 mH: tau_e = L_a / R_a = 56 us against a 36 ms mechanical time constant; the
    # force lags by tau_e, so the cart trails by about x_dot tau_e = 0.15 m/s * 56 us, one
    # tick; the RK4 step drops below 0.3 tau_e to stay stable
    from dataclasses import replace

    p = replace(TRUE_A, motor=replace(TRUE_A.motor, L_a=1e-3))
    x4, phi4 = simulate_log(log_a, TRUE_A)
    x5, phi5 = simulate_log(log_a, p)
    assert np.max(np.abs(x5 - x4)) < 2.0 and np.max(np.abs(phi5 - phi4)) < 0.05
    assert np.max(np.abs(x5 - x4)) > 0.5                      # but it is a different model


def test_parse_fit():
    assert parse_fit("R_a, b,V_max,F_c,offset") == ("R_a", "b", "V_max", "F_c", "offset")
    assert parse_fit(["dead_band"]) == ("dead_band",)
    for text, part in (("R_a,c", "--fit must list names from R_a, b, V_max, F_c, v_c, "
                                 "dead_band, offset, got 'c' in 'R_a,c'"),
                       ("b,b", "each parameter once"),
                       ("offset", "at least one of R_a, b, V_max, F_c, v_c, dead_band")):
        with pytest.raises(InputError, match=re.escape(part)):
            parse_fit(text)
    with pytest.raises(InputError, match=r"must not list b when b is given \(--known-b 0.2"):
        parse_fit("R_a,b", known_b=0.2)


def test_default_fit_estimates_offsets(fit_a, log_a):
    assert fit_a.offsets_fitted and fit_a.summary()["fitted"] == list(DEFAULT_FIT)
    # the demo counts read the rod at -1000 and the cart at 0 while at rest; the fitted
    # offsets are the least-squares ones, within the half tick of quantisation
    assert fit_a.offsets == pytest.approx((0.0, -1000.0), abs=0.5)
    xs, ps = simulate_log(log_a, fit_a.params, offsets=fit_a.offsets)
    assert np.mean(xs - log_a.x_ticks) == pytest.approx(0.0, abs=1e-6)  # the mean residual
    assert np.mean(ps - log_a.phi_ticks) == pytest.approx(0.0, abs=1e-6)


def test_noise_floor_from_the_initial_rest():
    n = 40
    t = 0.01 * np.arange(n)
    duty = np.where(np.arange(n) >= 10, 0.1, 0.0)
    rng = np.random.default_rng(0)
    x = 100.0 + np.round(rng.normal(0.0, 2.0, n))
    log = RigLog(t, duty, np.zeros(n, dtype=bool), x, np.full(n, -1000.0))
    assert initial_rest(log) == 11                 # rows 0-9 at rest, row 10 read before
    floor = noise_floor(log)
    assert floor.rest_rows == 11
    assert floor.mean[0] == pytest.approx(np.mean(x[:11]))
    assert floor.sd == (pytest.approx(np.std(x[:11], ddof=1)), 0.0)
    # a still encoder: only the quantisation of motion, 1/sqrt(12) tick, limit twice that
    assert floor.expected_rms[1] == pytest.approx(1 / np.sqrt(12))
    assert floor.limit_rms()[1] == pytest.approx(2 / np.sqrt(12))
    # 11 rest rows measure the noise loosely: the limit is the 99.9 % upper bound
    # (n - 1) / chi2_0.001(10) = 10 / 1.479 = 6.76 times its variance (scipy.stats.chi2)
    assert floor.limit_rms()[0] == pytest.approx(
        np.sqrt(10 / 1.4787 * floor.sd[0] ** 2 + 4 / 12), rel=1e-3)


def test_offsets_from_the_rest_need_rest_rows():
    log = read_rig_log(rig_demo_log(TRUE_A, segments=RIG_EXPERIMENT[1:]).table())
    with pytest.raises(InputError, match=r"start with >= 5 rows at rest .* got 1; fit them"):
        fit_rig(log, THESIS, fit="R_a,b,V_max")
    fit = fit_rig(log, THESIS)                      # offsets fitted: fine, with a caveat
    assert fit.estimates["b"].value == pytest.approx(0.25, rel=2e-3)
    assert fit.warnings == ["only 1 row at rest before the first drive: the counts' noise "
                            "is hardly measured, so the residual check leans on "
                            "quantisation alone; log >= 5 rest rows"]


def test_dead_band_needs_two_duty_levels():
    one_level = tuple(s for s in RIG_EXPERIMENT if abs(s.duty) != 2.0)
    log = read_rig_log(rig_demo_log(TRUE_A, segments=one_level).table())
    with pytest.raises(InputError, match=r"must take >= 2 magnitudes .* got 1 \(0.1\)"):
        fit_rig(log, THESIS, fit="R_a,b,V_max,dead_band,offset")


def test_parameters_on_a_bound_are_named(log_a):
    # no dead band in the log: the fit puts it on 0, says so, and still gives it a finite
    # standard error (the Jacobian is taken inside the bounds, not zeroed there)
    fit = fit_rig(log_a, THESIS, fit="R_a,b,V_max,dead_band,offset")
    assert fit.at_bound == ("dead_band",)
    db = fit.estimates["dead_band"]
    assert 0.0 <= db.value < 1e-6 and 0.0 < db.se < 1e-3
    assert any(w.startswith("dead_band = ") and "ended on a bound" in w
               for w in fit.warnings)
    assert fit.estimates["R_a"].value == pytest.approx(18.0, rel=2e-3)


def test_summary_reports_the_model_check(fit_a):
    s = fit_a.summary()
    assert s["offset_ticks"]["from"] == "fitted" and s["rest_rows"] == 21
    assert s["rest_sd_ticks"]["phi"] >= 0.0
    for enc in ("x", "phi"):
        assert s["residual_rms_ticks"][enc] <= s["residual_limit_ticks"][enc]
        assert s["residual_limit_ticks"][enc] >= 2 * s["expected_rms_ticks"][enc] - 1e-12
    assert s["assumed"]["F_c"] == 0.0 and s["assumed"]["v_c"] == 0.01
    assert "R_a" not in s["assumed"] and s["warnings"] == []


def test_with_values_reaches_every_fittable_field():
    p = with_values(THESIS, {"F_c": 0.2, "v_c": 0.005, "dead_band": 0.03, "R_a": 20.0})
    assert (p.cartpole.F_c, p.cartpole.v_c) == (0.2, 0.005)
    assert (p.motor.dead_band, p.motor.R_a) == (0.03, 20.0)
    assert set(FITTABLE) == {"R_a", "b", "V_max", "F_c", "v_c", "dead_band"}


def test_known_b_with_b_in_the_fit_is_refused(log_a):
    with pytest.raises(InputError, match="must not list b"):
        fit_rig(log_a, THESIS, known_b=0.25, fit="R_a,b,V_max")
