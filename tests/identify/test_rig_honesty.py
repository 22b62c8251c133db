"""Honest rig identification: offsets estimated, intervals that cover, warnings that fire.

Every log here comes from the independent simulator of ``independent.py`` (equations
written out, scipy's DOP853), not from pendolo's physics, with 3 ticks of Gaussian noise
on whole-tick counts; the fits run through ``pendolo identify rig --csv F --json``.
"""

import json

import numpy as np
import pytest

from pendolo.cli import main
from pendolo.identify import fit_rig, parse_table, read_rig_log
from pendolo.params import preset

from .independent import Truth, log_csv, run

NOISE = 3.0                      # ticks, Gaussian, before whole-tick reading
SEEDS = range(12)
TRUE = Truth()                   # R_a 18 Ohm, b 0.25 N s/m, V_max 22 V, off the preset


@pytest.fixture(scope="module")
def viscous_run():
    return run(TRUE)


@pytest.fixture(scope="module")
def coulomb_run():
    return run(Truth(F_c=0.1))


def identify(tmp_path, text, *options, name="log.csv"):
    f = tmp_path / name
    f.write_text(text)
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["identify", "rig", "--csv", str(f), "--json", *options]) == 0
    return json.loads(out.getvalue())


def covers(estimate, value):
    lo, hi = estimate["ci95"]
    return lo <= value <= hi


@pytest.fixture(scope="module")
def seed_fits(viscous_run, tmp_path_factory):
    d = tmp_path_factory.mktemp("seeds")
    return [identify(d, log_csv(viscous_run, noise=NOISE, seed=s), name=f"s{s}.csv")
            for s in SEEDS]


def test_b_interval_covers_the_truth_in_10_of_12_seeds(seed_fits):
    # an honest 95 % interval covers in >= 10 of 12 with probability 0.98 (binomial); the
    # first-row offset of before covered b in 7 of 12. Measured: 12 of 12 here; over
    # 500 seeds 93 % for b, 95 % for R_a and V_max
    hits = {k: sum(covers(doc["estimates"][k], getattr(TRUE, k)) for doc in seed_fits)
            for k in ("R_a", "b", "V_max")}
    assert hits["b"] >= 10, hits
    assert hits["R_a"] >= 10 and hits["V_max"] >= 10, hits


def test_a_right_model_fits_to_the_noise_and_does_not_warn(seed_fits):
    for doc in seed_fits:
        assert doc["warnings"] == [] and doc["converged"]
        assert doc["fitted"] == ["R_a", "b", "V_max", "offset"]
        assert doc["offset_ticks"]["from"] == "fitted"
        # residual: the noise and whole ticks, sqrt(9 + 1/12) = 3.01 ticks, within the
        # spread of an RMS over 311 rows (4 %) and the rest's sd over 21 rows (16 %)
        for enc in ("x", "phi"):
            assert doc["residual_rms_ticks"][enc] == pytest.approx(3.01, rel=0.1)
            assert doc["rest_rows"] == 21
            assert doc["expected_rms_ticks"][enc] == pytest.approx(3.01, rel=0.5)


def test_offsets_are_estimated_not_read_off_the_first_row(seed_fits):
    # true count at rest: floor(u + zero + noise) averages zero - 0.5 once the noise
    # dithers it, 1233.9 and -1000.8; the fitted offset's error is about 3 / sqrt(311)
    # = 0.17 tick plus what trades with the parameters, the first row's is 3 ticks
    errors = np.array([[doc["offset_ticks"]["x"] - 1233.9,
                        doc["offset_ticks"]["phi"] + 1000.8] for doc in seed_fits])
    assert np.all(np.abs(errors) < 1.0)
    assert np.sqrt(np.mean(errors**2)) < 0.5


def test_offsets_from_the_rest_rows_keep_intervals_honest(viscous_run):
    # without offset in --fit, the offsets are the means over the 21 rest rows; their own
    # error (3/sqrt(21) = 0.65 tick and the still count's quantisation) is carried into
    # the covariance. Same >= 10 of 12 rule (measured 12 of 12; 189 of 200 seeds for b)
    hits = 0
    for s in SEEDS:
        log = read_rig_log(parse_table(log_csv(viscous_run, noise=NOISE, seed=s)))
        fit = fit_rig(log, preset(), fit="R_a,b,V_max")
        assert not fit.offsets_fitted and fit.warnings == []
        lo, hi = fit.estimates["b"].ci95
        hits += lo <= TRUE.b <= hi
    assert hits >= 10


def test_coulomb_friction_fitted_explains_the_log(coulomb_run, tmp_path):
    # 0.1 N of dry friction in the log. Fitted: b within 10 % (measured 0.4 %), F_c
    # within 10 % (measured 0.1 %), and the residual back at the noise
    doc = identify(tmp_path, log_csv(coulomb_run, noise=NOISE, seed=0),
                   "--fit", "R_a,b,V_max,F_c,offset")
    est = doc["estimates"]
    assert est["b"]["value"] == pytest.approx(0.25, rel=0.1)
    assert est["F_c"]["value"] == pytest.approx(0.1, rel=0.1)
    assert covers(est["b"], 0.25) and covers(est["F_c"], 0.1)
    assert doc["warnings"] == []
    assert doc["residual_rms_ticks"]["x"] < 1.2 * 3.01


def test_coulomb_friction_not_fitted_warns(coulomb_run, tmp_path):
    # the viscous model misreads the 0.1 N as b = 1.2 N s/m; the residual, ~146 ticks
    # on the cart against 3, makes the fit say so (exit 0, a warning in the list)
    doc = identify(tmp_path, log_csv(coulomb_run, noise=NOISE, seed=0))
    assert doc["estimates"]["b"]["value"] > 0.5                   # distorted, as expected
    assert any("the model does not explain the log: x_ticks" in w for w in doc["warnings"])
    assert doc["residual_rms_ticks"]["x"] > 10 * doc["residual_limit_ticks"]["x"]


def test_sharper_dry_friction_warns_until_its_smoothing_is_fitted(tmp_path):
    # the log's dry friction turns over within 2 mm/s, the model's within 10 mm/s: fitting
    # F_c alone leaves b 25 % off and a residual 3 times the noise, which warns (limit 2);
    # fitting v_c too recovers b within 10 % (measured 0.5 %) and v_c within 20 %
    text = log_csv(run(Truth(F_c=0.1, v_c=0.002)), noise=NOISE, seed=0)
    doc = identify(tmp_path, text, "--fit", "R_a,b,V_max,F_c,offset")
    assert any("does not explain the log" in w for w in doc["warnings"])
    doc = identify(tmp_path, text, "--fit", "R_a,b,V_max,F_c,v_c,offset")
    assert doc["warnings"] == []
    assert doc["estimates"]["b"]["value"] == pytest.approx(0.25, rel=0.1)
    assert doc["estimates"]["v_c"]["value"] == pytest.approx(0.002, rel=0.2)


def test_dead_band_fitted_or_warned(tmp_path):
    # a 3 % dead band; the schedule's two duty levels (0.1 and 0.2) tell it from V_max.
    # Fitted: within 10 % (measured 0.1 %), b and V_max within 10 %; not fitted, V_max
    # drops 26 % to absorb it and the residual (83 ticks) warns
    text = log_csv(run(Truth(dead_band=0.03)), noise=NOISE, seed=1)
    doc = identify(tmp_path, text, "--fit", "R_a,b,V_max,dead_band,offset")
    est = doc["estimates"]
    assert doc["warnings"] == []
    assert est["dead_band"]["value"] == pytest.approx(0.03, rel=0.1)
    assert est["b"]["value"] == pytest.approx(0.25, rel=0.1)
    assert est["V_max"]["value"] == pytest.approx(22.0, rel=0.1)
    doc = identify(tmp_path, text)
    assert any("does not explain the log" in w for w in doc["warnings"])


def test_absent_dry_friction_comes_out_near_zero(viscous_run):
    # fitting F_c on a log without it: consistent with 0 (its interval holds 0, its value
    # is below 3 standard errors), b unchanged within 10 %
    log = read_rig_log(parse_table(log_csv(viscous_run, noise=NOISE, seed=2)))
    fit = fit_rig(log, preset(), fit=("R_a", "b", "V_max", "F_c", "offset"))
    F_c = fit.estimates["F_c"]
    assert 0.0 <= F_c.value < 3 * F_c.se and F_c.ci95[0] <= 0.0
    assert fit.estimates["b"].value == pytest.approx(0.25, rel=0.1)
