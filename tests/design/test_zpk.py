"""LoopFunction: roots instead of polynomials, exact integrators, a sectioned realisation."""

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pendolo.design.zpk import LoopFunction


def lf(zeros, poles, gain, dt=None):
    return LoopFunction(np.array(zeros, dtype=complex), np.array(poles, dtype=complex),
                        gain, dt)


def test_integrators_are_exact_in_the_realisation():
    # (z - 1)^2 as a polynomial comes back from np.roots split; the sections keep it exact
    L = lf([-0.96, 1.027, 0.998, 0.973, 0.95], [1, 1, 0.942 + 0.332j, 0.942 - 0.332j,
                                               0.9498, 0.0], -0.6, 0.005)
    poles = L.ss().poles()
    assert np.sum(poles == 1.0) == 2
    assert L.unstable_poles() == 0 and L.boundary_poles() == 2
    z = np.exp(1j * 0.005 * np.array([0.5, 5.0, 50.0]))
    assert np.allclose(L.ss()(z), L(z), rtol=1e-10)


def test_continuous_double_integrator_with_complex_zeros():
    # a complex zero pair and only real poles: two real sections merge into one
    L = lf([-1 + 2j, -1 - 2j], [0, 0, -2, -3, -4], 5.0)
    assert np.sum(L.ss().poles() == 0) == 2
    s = np.array([0.5j, 2j, 10j])
    assert np.allclose(L.ss()(s), L(s), rtol=1e-12)


def test_from_ss_cancels_what_the_output_cannot_see():
    # x' = 0 (unobservable integrator) beside 1/(s + 2): only the latter remains
    sys = control.ss([[0.0, 0.0], [0.0, -2.0]], [[1.0], [1.0]], [[0.0, 3.0]], [[0.0]])
    L = LoopFunction.from_ss(sys)
    assert L.poles.tolist() == [-2 + 0j] and L.zeros.size == 0
    assert L.gain == pytest.approx(3.0)
    assert LoopFunction.from_ss(sys, sign=-1.0).gain == pytest.approx(-3.0)


def test_from_tf_and_tf_round_trip():
    tf = control.tf([2.0, 2.0], [1.0, 5.0, 6.0])
    L = LoopFunction.from_tf(tf)
    assert sorted(L.poles.real) == pytest.approx([-3.0, -2.0])
    assert np.allclose(L.tf()(1j), tf(1j))


def test_closed_loop_poles_match_feedback():
    tf = control.tf([10.0], [1.0, 3.0, 2.0, 0.0])
    L = LoopFunction.from_tf(tf)
    expected = np.sort_complex(control.feedback(tf, 1).poles())
    assert np.allclose(np.sort_complex(L.closed_loop_poles()), expected)


def test_improper_function_is_refused():
    with pytest.raises(ValueError, match="improper"):
        lf([-1, -2], [-3], 1.0).ss()


def test_describe_is_plain():
    d = lf([-1], [0, -2], 4.0, 0.01).describe()
    assert d["gain"] == 4.0 and d["dt"] == 0.01 and len(d["poles"]) == 2


roots = st.floats(-20.0, -0.05)


@settings(max_examples=40, deadline=None)
@given(st.lists(roots, min_size=0, max_size=3), st.lists(roots, min_size=1, max_size=3),
       st.lists(st.tuples(st.floats(-5.0, -0.1), st.floats(0.5, 30.0)), max_size=2),
       st.integers(0, 2), st.floats(0.1, 100.0))
def test_realisation_has_the_function_s_response(zs, ps, pairs, integrators, gain):
    poles = ps + [complex(a, b) for a, b in pairs] + [complex(a, -b) for a, b in pairs]
    poles += [0.0] * integrators
    zeros = zs[: len(poles)]
    L = lf(zeros, poles, gain)
    s = 1j * np.array([0.07, 0.7, 7.0, 70.0])
    assert np.allclose(L.ss()(s), L(s), rtol=1e-8)
    assert np.sum(L.ss().poles() == 0) == integrators
