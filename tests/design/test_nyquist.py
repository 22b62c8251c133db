"""Nyquist: N (counter-clockwise) vs python-control's count vs the closed-loop poles; ch. 15."""

import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pendolo.controllers.pid import SCALINGS
from pendolo.design.loops import cascade_loops
from pendolo.design.nyquist import LOOP_KEYS, loop_reports, loops_document, nyquist_analysis
from pendolo.design.zpk import LoopFunction
from pendolo.params import preset
from pendolo.viz.canvas import subplots
from pendolo.viz.nyquist import axis_labels, plot_loops, plot_nyquist

PARAMS = preset()
_REPORTS: dict = {}


def reports(gains="theory", scaling="continuous", discrete=False, T_s=None):
    key = (gains, scaling, discrete, T_s)
    if key not in _REPORTS:
        loops = cascade_loops(PARAMS, gains, scaling=scaling, discrete=discrete, T_s=T_s)
        _REPORTS[key] = loop_reports(loops)
    return _REPORTS[key]


def lf(zeros, poles, gain, dt=None):
    return LoopFunction(np.array(zeros, dtype=complex), np.array(poles, dtype=complex),
                        gain, dt)


# ---------------------------------------------------------------- closed forms


@pytest.mark.parametrize(("K", "N", "stable"), [(2.0, 1, True), (0.5, 0, False)])
def test_one_unstable_pole(K, N, stable):
    # L = K / (s - 1): closed-loop pole at 1 - K; P = 1, stable iff one ccw encirclement
    r = nyquist_analysis(lf([], [1.0], K))
    assert (r.open_loop_rhp_poles, r.encirclements, r.stable) == (1, N, stable)
    assert r.python_control_count == -N and r.criterion_agrees


@pytest.mark.parametrize(("K", "N", "Z"), [(3.0, 0, 0), (10.0, -2, 2)])
def test_integrator_and_two_lags(K, N, Z):
    # L = K / (s (s + 1)(s + 2)): stable for K < 6 (Routh); the pole at 0 is indented
    r = nyquist_analysis(lf([], [0.0, -1.0, -2.0], K))
    assert r.open_loop_boundary_poles == 1 and r.open_loop_rhp_poles == 0
    assert (r.encirclements, r.predicted_rhp_poles, r.closed_loop_rhp_poles) == (N, Z, Z)
    assert r.criterion_agrees


def test_margins_closed_form():
    # K / (s (s + 1)(s + 2)) with K = 3: phase -180 deg at sqrt(2) rad/s, |L| = K / 6 there
    r = nyquist_analysis(lf([], [0.0, -1.0, -2.0], 3.0))
    assert r.phase_crossover == pytest.approx(math.sqrt(2), rel=1e-6)
    assert r.gain_margin_db == pytest.approx(20 * math.log10(2.0), rel=1e-6)
    gm, pm, _, _, wgc, _ = control.stability_margins(control.tf([3.0], [1, 3, 2, 0]))
    assert (r.gain_margin, r.phase_margin_deg, r.gain_crossover) == pytest.approx((gm, pm, wgc))


@pytest.mark.parametrize(("K", "stable"), [(1.0, True), (3.0, False)])
def test_discrete_integrator(K, stable):
    # L = K / (z - 1): closed-loop pole 1 - K, stable for 0 < K < 2; z = 1 is passed outside
    r = nyquist_analysis(lf([], [1.0], K, 0.01))
    assert r.open_loop_boundary_poles == 1 and r.open_loop_rhp_poles == 0
    assert r.stable is stable and r.criterion_agrees


def test_discrete_double_integrator_with_lead():
    # K (z - 0.9) / (z - 1)^2, dt 0.01: the cart loop's shape; closed loop from the roots
    L = lf([0.9], [1.0, 1.0], 0.05, 0.01)
    r = nyquist_analysis(L)
    cl = np.roots(np.polyadd([1.0, -2.0, 1.0], 0.05 * np.array([1.0, -0.9])))
    assert r.stable is bool(np.all(np.abs(cl) < 1)) and r.criterion_agrees
    assert r.open_loop_boundary_poles == 2


# ---------------------------------------------------------------- thesis ch. 15


def test_p_alone_leaves_the_inner_loop_unstable():
    # ch. 15: the curve does not encircle -1, L_Phi has one RHP pole: unstable
    r = reports()["inner_p_only"]
    assert (r.encirclements, r.open_loop_rhp_poles, r.predicted_rhp_poles) == (0, 1, 1)
    assert not r.stable and r.closed_loop_rhp_poles == 1


def test_the_thesis_PI_encircles_once_counter_clockwise():
    # ch. 15: "un giro in senso antiorario attorno al punto -1": stable
    r = reports()["inner"]
    assert (r.encirclements, r.open_loop_rhp_poles, r.predicted_rhp_poles) == (1, 1, 0)
    assert r.stable and r.python_control_count == -1


@pytest.mark.parametrize("gains", ["theory", "practical"])
def test_outer_loop_verdict_continuous(gains):
    # the thesis' L_X has no RHP pole (P = 0); with its PD the curve encircles -1 twice
    # clockwise: two closed-loop poles in the RHP (docs/thesis.md), not the thesis' "no turn"
    r = reports(gains)["outer"]
    assert r.open_loop_rhp_poles == 0 and r.open_loop_boundary_poles == 2
    assert (r.encirclements, r.predicted_rhp_poles) == (-2, 2) and not r.stable


CASES = ([(g, s, False, None) for g in ("theory", "practical") for s in SCALINGS]
         + [(g, s, True, 0.005) for g in ("theory", "practical") for s in SCALINGS]
         + [("theory", "continuous", True, 0.001), ("practical", "continuous", True, 0.001),
            ("theory", "per-sample", True, 0.010)])


@pytest.mark.parametrize(("gains", "scaling", "discrete", "T_s"), CASES)
def test_criterion_agrees_with_python_control_and_the_poles(gains, scaling, discrete, T_s):
    # Z = P - N (N ccw) = python-control's count + P = the closed-loop RHP poles
    for key, r in reports(gains, scaling, discrete, T_s).items():
        assert r.python_control_count == -r.encirclements, key
        assert abs(r.winding - r.encirclements) < 0.01, key
        assert r.closed_loop_rhp_poles == r.open_loop_rhp_poles - r.encirclements, key
        assert r.criterion_agrees, key


def test_cascade_poles_agree_with_the_outer_verdict():
    for discrete in (False, True):
        loops = cascade_loops(PARAMS, "theory", discrete=discrete)
        r = reports("theory", "continuous", discrete)["outer"]
        unstable = (np.sum(loops.cascade_poles.real > 0) if not discrete
                    else np.sum(np.abs(loops.cascade_poles) > 1))
        assert unstable == r.closed_loop_rhp_poles


# ---------------------------------------------------------------- margins


@pytest.mark.parametrize("key", LOOP_KEYS)
def test_margins_continuous_match_python_control(key):
    r = reports()[key]
    gm, pm, _, wpc, wgc, _ = control.stability_margins(r.loop.tf())
    if r.gain_margin is not None:
        assert r.gain_margin == pytest.approx(gm) and r.phase_crossover == pytest.approx(wpc)
    if r.phase_margin_deg is not None:
        assert r.phase_margin_deg == pytest.approx(pm)
        assert r.gain_crossover == pytest.approx(wgc)


@pytest.mark.parametrize("key", LOOP_KEYS)
def test_margins_discrete_mean_what_they_say(key):
    # at the gain crossover |L| = 1 and the phase is PM - 180; at the phase crossover the
    # phase is 180 and |L| = 1 / GM
    r = reports("theory", "continuous", True, None)[key]
    T = r.loop.dt
    if r.phase_margin_deg is not None:
        L = r.loop(np.exp(1j * r.gain_crossover * T))
        assert abs(L) == pytest.approx(1.0, rel=1e-3)
        phase = math.degrees(np.angle(L))
        assert (phase + 180.0 - r.phase_margin_deg + 180.0) % 360.0 - 180.0 == pytest.approx(
            0.0, abs=0.1)
    if r.gain_margin is not None:
        L = r.loop(np.exp(1j * r.phase_crossover * T))
        assert abs(L.imag) < 1e-3 * abs(L) and L.real < 0
        assert abs(L) == pytest.approx(1.0 / r.gain_margin, rel=1e-3)


# ---------------------------------------------------------------- invariants


def _loop(data):
    ks, stable, unstable, pairs, integrators = data
    poles = [-a for a in stable] + list(unstable) + [0.0] * integrators
    poles += [complex(-a, b) for a, b in pairs] + [complex(-a, -b) for a, b in pairs]
    return lf([], poles, ks * np.prod([max(1.0, abs(p)) for p in poles]))


loops_st = st.tuples(st.floats(0.05, 20.0), st.lists(st.floats(0.2, 20.0), max_size=3),
                     st.lists(st.floats(0.2, 5.0), max_size=1),
                     st.lists(st.tuples(st.floats(0.3, 5.0), st.floats(1.0, 20.0)),
                              max_size=1),
                     st.integers(0, 1))


@settings(max_examples=40, deadline=None)
@given(loops_st)
def test_criterion_is_a_theorem(data):
    L = _loop(data)
    if L.poles.size == 0:
        return
    r = nyquist_analysis(L)
    if r.closed_loop_marginal_poles or np.min(np.abs(r.curve + 1)) < 1e-6:
        return                                   # the curve through -1: no count
    assert r.python_control_count == -r.encirclements
    assert r.predicted_rhp_poles == r.closed_loop_rhp_poles


def test_arguments_are_checked():
    L = lf([], [-1.0], 1.0)
    with pytest.raises(ValueError, match="density"):
        nyquist_analysis(L, density=2)
    with pytest.raises(ValueError, match="indent_radius"):
        nyquist_analysis(L, indent_radius=0.0)


def test_as_dict_has_the_cli_keys():
    d = reports()["inner"].as_dict()
    for key in ("open_loop_rhp_poles", "encirclements", "closed_loop_rhp_poles", "stable",
                "gain_margin_db", "phase_margin_deg", "closed_loop_poles"):
        assert key in d
    assert d["encirclements"] == 1 and d["stable"] is True


# ---------------------------------------------------------------- plots


def test_plot_shows_curve_critical_point_and_verdict():
    r = reports()["inner"]
    _, (full, zoom) = plot_nyquist(r)
    assert full.get_xlabel() == "Re L(jω)" and full.get_ylabel() == "Im L(jω)"
    assert "N = +1" in full.get_title() and "P = 1" in full.get_title()
    assert "Z = P - N = 0: stable" in full.get_title() and "PI" in full.get_title()
    labels = [line.get_label() for line in full.get_lines()]
    assert "ω > 0" in labels and "ω < 0 (mirror)" in labels and "-1" in labels
    minus_one = next(line for line in full.get_lines() if line.get_label() == "-1")
    assert list(minus_one.get_xdata()) == [-1.0] and list(minus_one.get_ydata()) == [0.0]
    branch = next(line for line in full.get_lines() if line.get_label() == "ω > 0")
    assert np.nanmin(branch.get_xdata()) == pytest.approx(np.min(r.curve.real), rel=1e-6)
    assert zoom.get_xlim() == pytest.approx((-3.0, 1.0)) and zoom.get_ylim() == pytest.approx(
        (-2.0, 2.0))
    arrows = [c for c in full.get_children() if type(c).__name__ == "Annotation"]
    assert len(arrows) >= 4


def test_plot_far_parts_on_a_circle_and_discrete_labels():
    r = reports("theory", "continuous", True, None)["outer"]
    _, (full, zoom) = plot_nyquist(r, max_magnitude=50.0, zoom=1.5)
    assert full.get_xlabel() == axis_labels(True)[0] and "omega" in full.get_xlabel()
    far = [line for line in full.get_lines() if line.get_linestyle() == ":"]
    assert far and all(np.nanmax(np.hypot(line.get_xdata(), line.get_ydata())) <= 50.0 + 1e-9
                       for line in far)
    assert zoom.get_xlim() == pytest.approx((-2.5, 0.5))


def test_plot_into_one_axes_adds_an_inset_and_loops_grid():
    fig, ax = subplots(1, 1, width=6.0, height=4.0)
    _, (full, zoom) = plot_nyquist(reports()["inner_p_only"], axes=ax)
    assert full is ax and zoom in ax.child_axes
    fig, grid = plot_loops(reports(), suptitle="theory")
    assert grid.shape == (3, 2) and fig._suptitle.get_text() == "theory"
    assert "P alone" in grid[0, 0].get_title() and "outer" in grid[2, 0].get_title()
    with pytest.raises(ValueError, match="at least one"):
        plot_loops([])
    with pytest.raises(ValueError, match="max_magnitude"):
        plot_nyquist(reports()["inner"], max_magnitude=0.5)


# ---------------------------------------------------------------- the document


def test_loops_document_holds_every_loop_and_the_cascade():
    loops = cascade_loops(PARAMS, "theory")
    reps = reports()
    doc = loops_document(loops, reps)
    assert [k for k in doc if k in LOOP_KEYS] == list(LOOP_KEYS)
    for key, rep in reps.items():
        assert doc[key]["stable"] is rep.stable
        assert doc[key]["encirclements"] == rep.encirclements
    assert doc["scaling"] == "continuous" and doc["discrete"] is False
    assert doc["cascade"]["stable"] is loops.cascade_stable is False   # the thesis' gains fail
    assert len(doc["cascade"]["closed_loop_poles"]) == len(loops.cascade_poles)
    assert doc["inner_law"] == loops.inner_law.as_dict()
