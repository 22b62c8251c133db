"""The investigation of the printed gains: rows, claims, filter ranges, Markdown (full run: CLI)."""

import pytest

from pendolo.design.investigate import (
    CLAIM_TOLERANCE,
    Investigation,
    ReadingRow,
    SimulationRow,
    docs_block,
    investigate,
    stable_filter_range,
)
from pendolo.params import preset

PARAMS = preset()


@pytest.fixture(scope="module")
def small():
    return investigate(PARAMS, gain_sets=["theory"], scalings=["per-sample", "continuous"],
                       sample_times=[0.001], filters=[5.0], progress=False)


def test_rows_of_a_small_run(small):
    assert [(r.gains, r.scaling, r.T_s) for r in small.simulations] == [
        ("theory", "per-sample", 0.001), ("theory", "continuous", 0.001)]
    per_sample, continuous = small.simulations
    # per-sample at 1 ms: Ki 1730/s, the angle loop unstable in z, yet the rod stays up
    assert not per_sample.inner_stable and not per_sample.cascade_stable
    assert per_sample.outcome == "up, not settled" and per_sample.fault_after_s is None
    assert per_sample.residual_phi_deg is not None and per_sample.residual_phi_deg < 5.0
    # continuous: the angle loop is stable, the cascade is not (docs/thesis.md), the cart runs off
    assert continuous.inner_stable and not continuous.cascade_stable
    assert continuous.spectral_radius > 1.0 and continuous.fault_after_s is not None
    assert not any(r.as_claimed for r in small.simulations)
    kinds = {(r.form, r.N) for r in small.readings}
    assert kinds == {("parallel", None), ("parallel", 5.0), ("ideal", None), ("ideal", 100.0)}


def test_filtered_derivative_stabilises_theory(small):
    # continuous, Kd N s / (s + N): the theory set is stable only for small N (not
    # Simulink's default 100)
    (lo, hi), = small.filter_ranges["theory"]
    assert lo == pytest.approx(0.01) and hi == pytest.approx(10.5, abs=0.3)
    row = next(r for r in small.readings if r.N == 5.0)
    assert row.cascade_stable and row.slowest < 0 and row.peak_duty > 1.0
    assert not next(r for r in small.readings if r.N is None and r.form == "parallel"
                    ).cascade_stable


def test_filter_range_of_practical():
    (lo, hi), = stable_filter_range(PARAMS, "practical", points=31)
    assert lo == pytest.approx(0.25, abs=0.02) and hi == pytest.approx(23, abs=1.0)


def test_claim_needs_about_the_thesis_times():
    base = dict(gains="g", scaling="continuous", T_s=0.005, inner_stable=True,
                cascade_stable=True, spectral_radius=0.99, outcome="settled",
                fault_after_s=None, peak_x_m=0.1, residual_phi_deg=0.1)
    assert SimulationRow(**base, phi_settle_s=1.0, x_settle_s=10.0).as_claimed
    assert SimulationRow(**base, phi_settle_s=CLAIM_TOLERANCE, x_settle_s=5.0).as_claimed
    assert not SimulationRow(**base, phi_settle_s=0.4, x_settle_s=10.0).as_claimed
    assert not SimulationRow(**base, phi_settle_s=1.0, x_settle_s=0.3).as_claimed
    assert not SimulationRow(**base, phi_settle_s=1.0, x_settle_s=None).as_claimed
    reading = ReadingRow("g", "parallel", 5.0, True, True, -0.3, 1.2, 9.0, 2.0)
    assert reading.as_claimed


def test_round_trip_and_markdown(small):
    again = Investigation.from_dict(small.as_dict())
    assert again.markdown() == small.markdown()
    text = small.markdown()
    assert text.startswith("<!-- investigation:begin -->")
    assert text.endswith("<!-- investigation:end -->")
    assert docs_block("intro\n" + text + "\nafter") == text
    assert "| theory | per-sample | 1 |" in text
    assert small.findings()[0].startswith("theory: no firmware reading")
