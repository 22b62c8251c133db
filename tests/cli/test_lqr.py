"""``pendolo lqr``: python-control's LQR to 1e-9 for each input, the design file, bad input."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path
from typing import Any

import control
import numpy as np
import pytest

from pendolo.analysis.rig_linear import rig_linearize
from pendolo.cli import main
from pendolo.controllers import build
from pendolo.controllers.lqg_file import builtin_matrices, load_design
from pendolo.params import preset


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(["lqr", *argv])
    return status, out.getvalue(), err.getvalue()


def run_json(*argv: str) -> dict[str, Any]:
    status, out, err = run(*argv, "--json")
    assert status == 0, err
    doc: dict[str, Any] = json.loads(out)
    return doc


def model(input: str) -> tuple[np.ndarray, np.ndarray]:
    """The thesis rig's linear model for ``input``, from ``rig_linearize`` and the motor's
    force ``F = (K tau_m / (r R_a)) (V_max duty - K tau_m x_dot / r)`` (docs/model.md)."""
    p = preset("thesis")
    sys_ = rig_linearize(p, disturbance=True)
    A, B_duty, B_F = sys_.A, sys_.B[:, [0]], sys_.B[:, [1]]
    mo = p.motor
    if input == "duty":
        return A, B_duty
    if input == "voltage":
        return A, B_duty / mo.V_max
    return A + (mo.K * mo.tau_m / mo.r) ** 2 / mo.R_a * B_F @ np.array([[0, 1, 0, 0]]), B_F


@pytest.mark.parametrize("input", ["force", "voltage", "duty"])
def test_agrees_with_python_control_lqr(input: str) -> None:
    doc = run_json("--input", input, "--q", "1,0,1,0", "--r", "1")
    K, _, E = control.lqr(*model(input), np.diag([1.0, 0.0, 1.0, 0.0]), [[1.0]])
    assert len(doc["K"]) == 4
    np.testing.assert_allclose(doc["K"], np.ravel(K), rtol=1e-9, atol=1e-9)
    poles = np.sort_complex([complex(*p) for p in doc["closed_loop_poles"]])
    np.testing.assert_allclose(poles, np.sort_complex(E), rtol=1e-9)
    assert doc["input"] == input and doc["discrete"] is False and doc["T_s"] is None
    m = doc["margins"]
    assert m["stable"] and m["gain_margin_low"] <= 0.5 and m["phase_margin_deg"] >= 60
    assert "L" not in doc


@pytest.mark.parametrize("input", ["force", "voltage", "duty"])
def test_discrete_agrees_with_python_control_dlqr(input: str) -> None:
    doc = run_json("--input", input, "--q", "1,0,1,0", "--r", "1", "--discrete", "--ts",
                   "0.01")
    d = control.c2d(control.ss(*model(input), np.eye(4), 0), 0.01, "zoh")
    K, _, _ = control.dlqr(d.A, d.B, np.diag([1.0, 0.0, 1.0, 0.0]), [[1.0]])
    np.testing.assert_allclose(doc["K"], np.ravel(K), rtol=1e-9, atol=1e-9)
    assert doc["discrete"] is True and doc["T_s"] == 0.01


def test_bryson_and_estimator() -> None:
    doc = run_json("--bryson", "0.05,inf,0.2,inf,0.5", "--discrete", "--estimator")
    assert doc["Q"] == pytest.approx([400.0, 0.0, 25.0, 0.0]) and doc["R"] == 4.0
    assert len(doc["L"]) == 5 and all(len(row) == 2 for row in doc["L"])
    assert doc["T_s"] == 0.005 and doc["margins_with_estimator"]["stable"]
    plain = run_json("--discrete", "--estimator", "--sigma-zero", "0")
    assert len(plain["L"]) == 4


def test_writes_the_design_the_board_runs(tmp_path: Path) -> None:
    path = tmp_path / "design.toml"
    status, out, err = run("--discrete", "-o", str(path))
    assert status == 0, err
    assert f"wrote {path}" in out and "Kalman filter" in out
    assert load_design(path) == builtin_matrices(preset("thesis"))   # the built-in lqg
    ctl = build(f"lqg:{path}")
    assert ctl.law.T_s == 0.005
    force = tmp_path / "force.toml"
    assert run("--input", "force", "--integral", "10", "-o", str(force))[0] == 0
    m = load_design(force)
    assert m.K_i != 0.0 and m.design["input"] == "force"


@pytest.mark.parametrize(("argv", "words"), [
    (["--q", "1,2,3"], "--q must be 4 comma-separated numbers, got '1,2,3'"),
    (["--q", "1,a,1,1"], "--q must be 4 comma-separated numbers"),
    (["--q", "1,-1,1,1"], "--q must be finite numbers >= 0"),
    (["--bryson", "0.1,1,0.1,1"], "--bryson must be 5 comma-separated numbers"),
    (["--bryson", "0,1,0.1,1,1"], "Bryson limit of x must be > 0"),
    (["--q", "1,0,1,0", "--r", "0"], "--r must be a finite number > 0, got 0.0"),
    (["--r", "2"], "--r weights the input together with --q"),
    (["--ts", "0"], "--ts must be > 0 s and <= 1 s, got 0.0"),
    (["--ts", "0.01"], "--ts is the sample period of --discrete, --estimator or -o"),
    (["--integral", "-1"], "--integral must be a finite weight >= 0, got -1.0"),
    (["--estimator", "--sigma-u", "0"], "--sigma-u must be a finite number > 0, got 0.0"),
    (["--sigma-u", "0.1"], "--sigma-u sets the Kalman filter"),
    (["--estimator", "--sigma-zero", "-1"], "--sigma-zero must be a finite number >= 0"),
    (["-o", "/nonexistent/dir/d.toml"], "-o: output directory '/nonexistent/dir' does not exist"),
    (["-o", "d.txt"], "-o must name a .toml file, got 'd.txt'"),
    (["-o", "/tmp"], "-o must name a .toml file, got '/tmp'"),
    # weights 24 decades apart: the Riccati solve fails quietly into an unstable "LQR"
    (["--q", "1e12,1,1,1", "--r", "1e-12", "-o", "never.toml"],
     "the LQR for these weights is not stabilising"),
])
def test_bad_input_is_one_line_and_exit_2(argv: list[str], words: str) -> None:
    status, out, err = run(*argv)
    assert status == 2 and out == ""
    assert err.startswith("pendolo lqr: error: ") and err.count("\n") == 1
    assert words in err


def test_a_rig_with_armature_inductance_is_refused(tmp_path: Path) -> None:
    params = tmp_path / "p.toml"
    params.write_text("[motor]\nL_a = 0.001\n", encoding="utf-8")
    status, _, err = run("--params", str(params))
    assert status == 2 and "motor.L_a" in err and err.count("\n") == 1


def test_text_report() -> None:
    status, out, _ = run("--input", "voltage", "--estimator")
    assert status == 0
    assert "voltage input [V], continuous" in out and "K_duty" in out
    assert "with the estimator, margins at the plant input" in out
