"""Equilibria and stability verdicts (thesis ch. 6)."""

import numpy as np
import pytest

from pendolo.analysis.equilibria import (
    equilibria,
    equilibrium_state,
    linear_verdict,
    lyapunov_verdict,
)
from pendolo.params import params_from_mapping, preset

W = 5.4225  # sqrt(m g L / J) [rad/s], docs/thesis.md


def by_name(params):
    return {e.name: e for e in equilibria(params)}


def test_upright_unstable_both_models():
    up = by_name(preset())["up"]
    assert up.theta == pytest.approx(np.pi)
    for model in ("full", "reduced"):
        assert getattr(up, f"linear_verdict_{model}") == "unstable"
        assert getattr(up, f"lyapunov_{model}") == "unstable"
    assert np.allclose(up.eigenvalues_reduced, [W, -W], rtol=1e-4)
    # full model: the open-loop poles of docs/thesis.md and the cart's integrator at 0
    assert np.allclose(np.sort(up.eigenvalues_full.real), [-5.7985, -0.14835, 0, 5.7779],
                       rtol=1e-4, atol=1e-12)


def test_down_reduced_without_pivot_friction():
    down = by_name(preset())["down"]
    assert np.allclose(down.eigenvalues_reduced, [1j * W, -1j * W], rtol=1e-4)
    assert down.linear_verdict_reduced == "marginally stable"
    assert down.lyapunov_reduced == "inconclusive"   # rule 3; the thesis calls it stable


def test_down_reduced_with_pivot_friction():
    down = by_name(params_from_mapping({"cartpole": {"eta": 0.002}}))["down"]
    assert down.linear_verdict_reduced == "asymptotically stable"
    assert down.lyapunov_reduced == "asymptotically stable"


def test_down_full_model():
    down = by_name(preset())["down"]
    # cart friction damps the swing through the cart, but x itself is free: eigenvalue 0
    assert np.sum(np.abs(down.eigenvalues_full) < 1e-9) == 1
    assert down.linear_verdict_full == "marginally stable"
    assert down.lyapunov_full == "inconclusive"


def test_frictionless_cart_has_a_defective_zero():
    # b = 0: x and x_dot form a Jordan block at 0 (x drifts linearly): linearly unstable
    down = by_name(params_from_mapping({"cartpole": {"b": 0.0}}))["down"]
    assert down.linear_verdict_full == "unstable"
    assert down.lyapunov_full == "inconclusive"


@pytest.mark.parametrize(
    ("A", "linear", "lyapunov"),
    [
        ([[-1, 0], [0, -2]], "asymptotically stable", "asymptotically stable"),
        ([[0, 1], [-4, 0]], "marginally stable", "inconclusive"),
        ([[0, 1], [0, 0]], "unstable", "inconclusive"),
        ([[0, 0], [0, 0]], "marginally stable", "inconclusive"),
        ([[1, 0], [0, -1]], "unstable", "unstable"),
        ([[0, 0], [0, -1]], "marginally stable", "inconclusive"),
    ],
)
def test_verdict_rules(A, linear, lyapunov):
    assert linear_verdict(A) == linear
    assert lyapunov_verdict(A) == lyapunov


def test_equilibrium_state():
    assert np.allclose(equilibrium_state(3, x=0.1), [0.1, 0, 3 * np.pi, 0])
