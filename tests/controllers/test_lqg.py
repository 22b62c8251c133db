"""The LQG law: its arithmetic, its design files, the ``lqg`` spec, MicroPython bit-equality."""

from __future__ import annotations

import struct
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from pendolo.controllers import build
from pendolo.controllers.base import Measurement
from pendolo.controllers.lqg_file import (
    BUILTIN_BRYSON,
    FORMAT,
    LQGMatrices,
    builtin_matrices,
    load_design,
    matrices_from_mapping,
)
from pendolo.errors import InputError
from pendolo.params import preset

from .mp_harness import same_under_both

HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def thesis() -> Any:
    return preset("thesis")


@pytest.fixture(scope="module")
def builtin(thesis: Any) -> LQGMatrices:
    return builtin_matrices(thesis)


# ---------------------------------------------------------------- the law's arithmetic

def test_builtin_models_the_rods_zero_error(builtin: LQGMatrices) -> None:
    # five states: the rig's four and the zero error, read with the rod, not fed back
    assert len(builtin.A) == 5 and builtin.C == [[1.0, 0.0, 0.0, 0.0, 0.0],
                                                 [0.0, 0.0, 1.0, 0.0, 1.0]]
    assert builtin.K[4] == 0.0 and builtin.A[4] == [0.0, 0.0, 0.0, 0.0, 1.0]
    assert builtin.B[4] == 0.0


def test_step_is_predict_correct_feedback(builtin: LQGMatrices) -> None:
    # The law's update written out with numpy: x_pred = A x_hat + B u, x_hat = x_pred +
    # M (y - C x_pred), u = clamp(-K x_hat); run on an arbitrary sequence of counts.
    law = builtin.law()
    A, B, C, M, K = (np.array(v) for v in (builtin.A, builtin.B, builtin.C, builtin.M,
                                           builtin.K))
    x_hat, u = np.zeros(5), 0.0
    rng = np.random.default_rng(3)
    for x, phi in rng.integers(-40, 40, size=(60, 2)):
        pred = A @ x_hat + B * u
        y = np.array([x * builtin.m_per_tick, phi * builtin.rad_per_tick])
        x_hat = pred + M @ (y - C @ pred)
        u = float(np.clip(-K @ x_hat, -1.0, 1.0))
        assert law.step(int(x), int(phi)) == pytest.approx(u, rel=1e-12, abs=1e-15)
        np.testing.assert_allclose(law.x_hat, x_hat, rtol=1e-12, atol=1e-15)
    assert law.telemetry["phi_hat_rad"] == law.x_hat[2]
    assert law.telemetry["x_hat_4"] == law.x_hat[4]


@pytest.mark.parametrize("sigma_zero", [0.0, 5e-6])
def test_linear_closed_loop_has_the_separation_poles(thesis: Any, sigma_zero: float) -> None:
    # Independent of the design code: the law itself in the loop with its model, away
    # from the clamp, is linear; its one-sample map, probed column by column, must have
    # the eigenvalues of A - B K and of A (I - M C) (the separation principle), and 1 for
    # a zero error (constant: the feedback cannot move it) and 0 (u is a function of the
    # rest).
    from pendolo.analysis.lq import bryson, input_model, lqr_gain, zoh
    from pendolo.controllers.lqg_file import lqg_matrices

    A4, B4 = zoh(*input_model(thesis, "duty"), 0.005)
    K, _ = lqr_gain(A4, B4, *bryson(BUILTIN_BRYSON), discrete=True)
    m = lqg_matrices(thesis, K, sigma_zero=sigma_zero)
    A, B, C = np.array(m.A), np.array(m.B), np.array(m.C)
    n = A.shape[0]

    def one_sample(plant: np.ndarray, law_hat: np.ndarray, law_u: float) -> np.ndarray:
        law = m.law()
        law.x_hat, law.duty = list(law_hat), law_u
        y = C @ plant                    # ideal counts (floats): the law is linear in them
        u = law.step(y[0] / m.m_per_tick, y[1] / m.rad_per_tick)
        return np.concatenate([A @ plant + B * u, law.x_hat, [u]])

    eps = 1e-6
    T = np.column_stack([one_sample(e[:n], e[n:2 * n], e[2 * n]) / eps
                         for e in np.eye(2 * n + 1) * eps])
    got = np.sort_complex(np.linalg.eigvals(T))
    want = np.sort_complex(np.concatenate([m.closed_loop_poles(), [1.0] * (n - 4), [0.0]]))
    np.testing.assert_allclose(got, want, atol=1e-6)


def test_duty_is_clamped_and_the_integral_does_not_wind_up(builtin: LQGMatrices) -> None:
    law = replace(builtin, K_i=-2.0, duty_limit=0.5).law()
    assert "integral_m_s" in law.telemetry
    clamped = free = 0
    for k in range(200):
        before = law.z
        duty = law.step(-3000 if k < 100 else 0, 0)   # the cart held left, then centred
        assert -0.5 <= duty <= 0.5
        if abs(duty) == 0.5:                          # clamped: nothing integrated
            clamped += 1
            assert law.z == before
        else:
            free += 1
            assert law.z == before + law.T_s * law.x_hat[0]
    assert clamped > 10 and free > 10
    law.reset()
    assert law.x_hat == [0.0] * 5 and law.duty == 0.0 and law.z == 0.0


@pytest.mark.parametrize(("change", "match"), [
    ({"K": [1.0, 2.0]}, "K must be a list of >= 4"),
    ({"A": [[1.0] * 5] * 3}, "A must have 5 rows"),
    ({"M": [[1.0]] * 5}, r"M\[0\] must have 2 entries"),
    ({"C": [[1.0] * 5]}, "C must have 2 rows"),
    ({"T_s": 0.0}, "T_s must be a finite number > 0"),
    ({"duty_limit": 1.5}, "duty_limit must be <= 1"),
    ({"K_i": float("nan")}, "K_i must be a finite number"),
])
def test_law_rejects_bad_numbers(builtin: LQGMatrices, change: dict[str, Any],
                                 match: str) -> None:
    with pytest.raises((TypeError, ValueError), match=match):
        replace(builtin, **change).law()


# ---------------------------------------------------------------- design files and specs

def test_design_file_round_trip(builtin: LQGMatrices, tmp_path: Path) -> None:
    path = tmp_path / "d.toml"
    path.write_text(builtin.to_toml(), encoding="utf-8")
    back = load_design(path)
    assert back == builtin                              # every float to the last bit
    assert back.design["bryson"] == list(BUILTIN_BRYSON)
    a, b = builtin.law(), back.law()
    for x, phi in [(0, 0), (120, -3), (400, 2), (-50, 7)]:
        assert a.step(x, phi) == b.step(x, phi)


def test_build_lqg_designs_for_the_rig_it_is_given(thesis: Any, tmp_path: Path) -> None:
    ctl = build("lqg", thesis)
    assert ctl.law.T_s == thesis.timing.T_s and ctl.mode == "IDLE"
    weak = replace(thesis, motor=replace(thesis.motor, V_max=19.2))
    assert build("lqg", weak).law.B != ctl.law.B       # the model is that rig's
    path = tmp_path / "d.toml"
    path.write_text(builtin_matrices(thesis).to_toml(), encoding="utf-8")
    from_file = build(f"lqg:{path}", weak, fall_limit_deg=20.0)   # the file pins them
    assert from_file.law.B == ctl.law.B and from_file.fall_limit_deg == 20.0
    assert from_file.step(Measurement(0, 0, start=True)) == 0.0


def test_design_file_for_another_sample_period_is_refused(thesis: Any, builtin: LQGMatrices,
                                                          tmp_path: Path) -> None:
    path = tmp_path / "d.toml"
    path.write_text(replace(builtin, T_s=0.01).to_toml(), encoding="utf-8")
    with pytest.raises(InputError, match=r"T_s = 0.01 s but the rig has 0.005 s"):
        build(f"lqg:{path}", thesis)


@pytest.mark.parametrize(("edit", "match"), [
    ({"K": [1.0, 2.0, 3.0]}, "K must be a list of >= 4 gains"),
    ({"A": [[1.0, 0.0]]}, "A must be a 5x5 array"),
    ({"M": [[1.0, "a"]] * 5}, r"M\[0\]\[1\] must be a number"),
    ({"C": [[1.0, 0.0, 0.0, 0.0]] * 2}, r"C\[0\] must be a list of 5 numbers"),
    ({"T_s": -1.0}, "T_s must be > 0"),
    ({"duty_limit": 2.0}, r"duty_limit must be in \(0, 1\]"),
    ({"gain": 1.0}, "unknown key 'gain'"),
    ({"format": "other"}, "format must be 'pendolo-lqg-1'"),
])
def test_bad_design_mappings_name_the_key(builtin: LQGMatrices, edit: dict[str, Any],
                                          match: str) -> None:
    data = {**builtin.to_dict(), **edit}
    with pytest.raises(InputError, match=match):
        matrices_from_mapping(data)


def test_missing_key_and_bad_file(builtin: LQGMatrices, tmp_path: Path) -> None:
    data = builtin.to_dict()
    del data["M"]
    with pytest.raises(InputError, match="missing key 'M'"):
        matrices_from_mapping(data)
    bad = tmp_path / "bad.toml"
    bad.write_text("K = [1, 2\n", encoding="utf-8")
    with pytest.raises(InputError, match=r"bad.toml: not valid TOML"):
        build(f"lqg:{bad}")
    with pytest.raises(InputError, match="cannot read LQG design file"):
        build(f"lqg:{tmp_path / 'none.toml'}")
    assert builtin.to_dict()["format"] == FORMAT


# ---------------------------------------------------------------- MicroPython

def _hex(tree: Any) -> Any:
    if isinstance(tree, (list, tuple)):
        return [_hex(v) for v in tree]
    return struct.pack("<d", float(tree)).hex()


def _design_hex(m: LQGMatrices) -> dict[str, Any]:
    keys = ("A", "B", "C", "M", "K", "K_i", "T_s", "m_per_tick", "rad_per_tick")
    return {k: _hex(getattr(m, k)) for k in keys}


def test_same_duty_under_micropython_to_the_last_bit(node: str, thesis: Any,
                                                     builtin: LQGMatrices,
                                                     tmp_path: Path) -> None:
    from pendolo.design.kalman import design_kalman, design_lqg
    from pendolo.design.lqr import design_lqr

    # the built-in (five states) and a four-state filter with integral action
    with_integral = design_lqg(thesis, design_lqr(thesis, discrete=True, integral=100.0),
                               design_kalman(thesis, sigma_zero=0.0)).matrices
    assert with_integral.K_i != 0.0 and len(with_integral.K) == 4
    designs = {"builtin": _design_hex(builtin), "integral": _design_hex(with_integral)}
    script = tmp_path / "lqg_run.py"
    body = (HERE / "mp_lqg.py").read_text(encoding="utf-8")
    script.write_text(f"NUMBERS = {designs!r}\n{body}", encoding="utf-8")
    a = same_under_both(node, script, tmp_path)
    assert a[-1] == "done" and len(a) > 2000
    # the runs do what they are there for: a saturated start, a fall, a reset
    assert any(line.startswith("fall.") and "FAULT fall" in line for line in a)
    assert "rf.4 IDLE None" in a and "rf.9 FAULT fall" in a
