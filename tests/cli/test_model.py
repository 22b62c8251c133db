"""``pendolo model``: the JSON document against docs/thesis.md (thesis ch. 6, 12)."""

import json

import numpy as np
import pytest

from pendolo.cli import main


@pytest.fixture(scope="module")
def doc():
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["model", "--json"]) == 0
    return json.loads(buf.getvalue())


def cplx(pairs):
    return np.array([complex(re, im) for re, im in pairs])


def test_derived(doc):
    assert doc["derived"]["q"] == pytest.approx(5.4277e-3, rel=1e-4)  # thesis ch. 12
    assert doc["derived"]["J"] == pytest.approx(9.175e-3, rel=1e-4)
    assert doc["params"]["cartpole"]["M"] == 0.564


def test_transfer_functions(doc):
    tf = doc["tf"]
    assert np.allclose(tf["phi_over_force"]["num"], [5.06660, 0], rtol=1e-4, atol=1e-9)
    assert np.allclose(tf["phi_over_force"]["den"], [1, 0.169040, -33.5001, -4.97034], rtol=1e-4)
    assert np.allclose(tf["x_over_force"]["num"], [1.69040, 0, -49.7034], rtol=1e-4, atol=1e-9)
    assert np.allclose(tf["x_over_force"]["den"], [1, 0.169040, -33.5001, -4.97034, 0],
                       rtol=1e-4, atol=1e-9)
    assert tf["x_over_phi"]["den"][0] == 1.0
    for key in ("phi_over_force", "x_over_force", "x_over_phi"):
        assert set(tf[key]) >= {"num", "den"}


def test_poles_and_linear(doc):
    poles = np.sort(cplx(doc["poles"]["open_loop"]).real)
    assert np.allclose(poles, [-5.7985, -0.14835, 5.7779], rtol=1e-4)   # docs/thesis.md
    assert np.array(doc["linear"]["A"]).shape == (4, 4)
    assert np.array(doc["linear"]["B"]).shape == (4, 1)
    assert np.array(doc["linear"]["C"]).shape == (2, 4)
    assert np.array(doc["linear"]["D"]).shape == (2, 1)


def test_equilibria(doc):
    eqs = {e["name"]: e for e in doc["equilibria"]}
    assert set(eqs) == {"down", "up"}
    up, down = eqs["up"], eqs["down"]
    assert up["linear_verdict_full"] == up["linear_verdict_reduced"] == "unstable"
    assert up["lyapunov_full"] == up["lyapunov_reduced"] == "unstable"
    assert np.allclose(np.sort(cplx(up["eigenvalues_reduced"]).real), [-5.4225, 5.4225],
                       rtol=1e-4)
    assert np.allclose(np.sort(cplx(down["eigenvalues_reduced"]).imag), [-5.4225, 5.4225],
                       rtol=1e-4)
    assert down["linear_verdict_reduced"] == "marginally stable"
    assert down["lyapunov_reduced"] == "inconclusive"
    assert down["theta"] == 0.0 and up["theta"] == pytest.approx(np.pi)


def test_down_with_pivot_friction(tmp_path, capsys):
    path = tmp_path / "eta.toml"
    path.write_text("[cartpole]\neta = 0.002\n")
    assert main(["model", "--params", str(path), "--json"]) == 0
    eqs = {e["name"]: e for e in json.loads(capsys.readouterr().out)["equilibria"]}
    assert eqs["down"]["linear_verdict_reduced"] == "asymptotically stable"
    assert eqs["down"]["lyapunov_reduced"] == "asymptotically stable"


def test_text_output(capsys):
    assert main(["model"]) == 0
    out = capsys.readouterr().out
    assert "Phi/U  = (5.0666 s) / (s^3 + 0.16904 s^2 - 33.5001 s - 4.97034)" in out
    assert "Open-loop poles of Phi/U: 5.77786, -0.148354, -5.79854" in out
    assert "Lyapunov (1st method) inconclusive" in out


def test_rig_transfer_functions(capsys):
    assert main(["model", "--rig", "--json"]) == 0
    rig = json.loads(capsys.readouterr().out)["rig_tf"]
    L = rig["phi_ticks_over_pwm"]
    poles = np.sort(cplx(L["poles"]).real)
    # thesis ch. 15: L_Phi = 27718 s / ((s + 22.85)(s + 5.308)(s - 5.498))
    assert np.allclose(poles, [-22.85, -5.308, 5.498], rtol=5e-3)
    assert L["gain"] == pytest.approx(27718, rel=0.03)   # 28291 with V_max = 24 V (docs/thesis.md)
    X = rig["x_ticks_over_pwm"]
    assert np.allclose(np.sort(cplx(X["zeros"]).real), [-5.42, 5.42], rtol=1e-3)
    for entry in (L, X):
        assert set(entry) >= {"num", "den", "zeros", "poles", "gain"}
        assert entry["den"][0] == 1.0


def test_rig_text(capsys):
    assert main(["model", "--rig"]) == 0
    assert "L_Phi = Phi_ticks/PWM = (28291.1 s)" in capsys.readouterr().out
