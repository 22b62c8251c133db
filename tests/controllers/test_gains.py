"""Gain sets: the thesis' presets, TOML files, validation, building the cascade."""

from __future__ import annotations

import doctest
import math
from pathlib import Path

import pytest

import pendolo.controllers.cascade as cascade_module
import pendolo.controllers.gains as gains_module
import pendolo.controllers.pid as pid_module
from pendolo.controllers import CascadeController, Measurement
from pendolo.controllers.gains import (
    GAIN_PRESETS,
    GainSet,
    build_cascade,
    gain_preset,
    gains_from_mapping,
    load_gains,
    to_toml,
)
from pendolo.errors import InputError
from pendolo.params import RigParams, SensorParams, TimingParams


def test_presets_are_the_thesis_numbers() -> None:
    # thesis ch. 15 (tuner) and ch. 18 table
    theory, practical = gain_preset("theory"), gain_preset("practical")
    assert (theory.kp_phi, theory.ki_phi, theory.kd_phi) == (0.167, 1.73, 0.0)
    assert (theory.kp_x, theory.ki_x, theory.kd_x) == (-0.00014, 0.0, -0.00047)
    assert (practical.kp_phi, practical.ki_phi, practical.kd_phi) == (0.16, 3.0, 0.0)
    assert (practical.kp_x, practical.ki_x, practical.kd_x) == (-0.003, 0.0, -0.00004)
    for g in GAIN_PRESETS.values():
        assert (g.scaling, g.phi_setpoint_limit_ticks, g.duty_limit) == ("continuous", 100.0,
                                                                          1.0)
    # the thesis' firmware has no derivative filter; only the tuner's set uses one
    for g in (theory, practical):
        assert (g.tau_f_phi, g.tau_f_x) == (0.0, 0.0)
    assert gain_preset("tuned").tau_f_phi > 0 and gain_preset("tuned").tau_f_x > 0


def test_load_gains_by_name_and_unknown_name() -> None:
    assert load_gains("theory") is GAIN_PRESETS["theory"]
    with pytest.raises(InputError, match=r"gains must be a preset \(theory, practical, tuned\) "
                                         r"or a TOML file, got 'nonsense'"):
        load_gains("nonsense")
    with pytest.raises(InputError,
                       match="gain preset must be one of theory, practical, tuned, got"):
        gain_preset("best")


def test_toml_round_trip(tmp_path: Path) -> None:
    g = GainSet(0.2, 2.0, 0.001, -0.002, -1e-5, -0.0001, scaling="per-sample",
                phi_setpoint_limit_ticks=80.0, duty_limit=0.9, tau_f_phi=0.015, tau_f_x=0.01)
    assert list(g.to_dict())[-2:] == ["tau_f_phi", "tau_f_x"]
    path = tmp_path / "g.toml"
    path.write_text(to_toml(g), encoding="utf-8")
    assert load_gains(path) == g
    assert load_gains(str(path)) == g


def test_a_file_over_a_preset(tmp_path: Path) -> None:
    path = tmp_path / "tuned.toml"
    path.write_text('preset = "practical"\nkp_x = -0.002\nki_phi = 2\n', encoding="utf-8")
    g = load_gains(path)
    assert (g.kp_x, g.ki_phi, g.kp_phi) == (-0.002, 2.0, 0.16)
    assert isinstance(g.ki_phi, float)


@pytest.mark.parametrize(("text", "message"), [
    ('preset = "theory"\nkp = 1.0\n', "unknown key 'kp'; expected one of kp_phi, ki_phi"),
    ('preset = "theory"\nkp_x = "fast"\n', "kp_x must be a number, got 'fast'"),
    ('preset = "theory"\nkd_phi = true\n', "kd_phi must be a number, got True"),
    ('preset = "theory"\nki_x = nan\n', "ki_x must be a finite number, got nan"),
    ('preset = "theory"\nkp_phi = inf\n', "kp_phi must be a finite number, got inf"),
    ('preset = "theory"\nscaling = "tustin"\n',
     "scaling must be one of continuous, per-sample, berk, got 'tustin'"),
    ('preset = "theory"\nduty_limit = 1.5\n', "duty_limit must be > 0 and <= 1, got 1.5"),
    ('preset = "theory"\nphi_setpoint_limit_ticks = 0\n',
     "phi_setpoint_limit_ticks must be > 0 ticks and <= 1e+07 ticks, got 0.0"),
    ('preset = "theory"\nkp_phi = 1e308\n', "kp_phi must be >= -10000 and <= 10000, got 1e+308"),
    ('preset = "theory"\nkd_x = -1' + "0" * 400 + '\n', "kd_x must be a finite number, got -1000"),
    ('preset = "theory"\nki_phi = 10001\n', "ki_phi must be >= -10000 and <= 10000, got 10001"),
    ('preset = 3\n', "preset must be a string, got 3"),
    ('preset = "best"\n', "gain preset must be one of theory, practical, tuned, got 'best'"),
    ("kp_phi = 0.1\n", "missing key ki_phi: a gain file without a preset needs all of"),
    ('preset = "theory"\nscaling = "berk"\nki_phi = -1.0\n',
     "ki_phi must have the sign of kp_phi with scaling 'berk', got ki_phi=-1.0"),
    ('preset = "theory"\nscaling = "berk"\nkp_x = 0.0\n',
     "kp_x must be != 0 with scaling 'berk', got 0.0"),
    ("kp_phi = [\n", "not valid TOML"),
    ('preset = "theory"\ntau_f_phi = -0.01\n',
     "tau_f_phi must be >= 0 s and <= 10 s (0: no filter), got -0.01"),
    ('preset = "theory"\ntau_f_x = 11\n',
     "tau_f_x must be >= 0 s and <= 10 s (0: no filter), got 11.0"),
    ('preset = "theory"\ntau_f_x = nan\n', "tau_f_x must be a finite number, got nan"),
    ('preset = "theory"\ntau_f_phi = "20 ms"\n', "tau_f_phi must be a number, got '20 ms'"),
])
def test_bad_files_give_one_line_messages_with_the_path(tmp_path: Path, text: str,
                                                        message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_gains(path)
    assert str(info.value).startswith(f"{path}: ")
    assert message in str(info.value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(("raw", "message"), [
    (b"preset = 'theory' # caf\xe9\n", "not UTF-8 text (byte 0xe9 at offset 23)"),
    (b"\x89PNG\r\n\x1a\n\x00", "not UTF-8 text (byte 0x89 at offset 0)"),
])
def test_files_that_are_not_utf8(tmp_path: Path, raw: bytes, message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_bytes(raw)
    with pytest.raises(InputError) as info:
        load_gains(path)
    assert str(info.value) == f"{path}: {message}"


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot read gain file"):
        load_gains(tmp_path / "absent.toml")


def test_mapping_without_preset_needs_every_gain() -> None:
    g = gains_from_mapping({"kp_phi": 1, "ki_phi": 0, "kd_phi": 0, "kp_x": -1, "ki_x": 0,
                            "kd_x": 0})
    assert g.kp_phi == 1.0 and isinstance(g.kp_x, float)


def test_berk_gains_of_the_thesis_are_accepted() -> None:
    # KpX and KdX both negative: tauD = KdX/KpX > 0
    g = gains_from_mapping({"preset": "theory", "scaling": "berk"})
    assert g.scaling == "berk"


def test_build_cascade_takes_the_rig_numbers() -> None:
    params = RigParams(sensors=SensorParams(ticks_per_rev=4000, rail_ticks=50000),
                       timing=TimingParams(T_s=0.002))
    c = build_cascade("practical", params, fall_limit_deg=20.0)
    assert isinstance(c, CascadeController)
    assert (c.T_s, c.ticks_per_rev, c.rail_ticks, c.fall_limit_deg) == (0.002, 4000, 50000, 20.0)
    assert c.pid_phi.gains == (0.16, 3.0, 0.0)
    assert c.pid_x.output_limits == (-100.0, 100.0)
    assert c.pid_phi.folded == pytest.approx((0.16, 3.0 * 0.002, 0.0))


def test_build_cascade_defaults_to_the_thesis_rig() -> None:
    c = build_cascade(GainSet(0.16, 3.0, 0.0, -0.003, 0.0, -0.00004, duty_limit=0.8))
    assert c.T_s == 0.005 and c.pid_phi.output_limits == (-0.8, 0.8)
    c.step(Measurement(0, 0, start=True))
    c.step(Measurement(0, 0))
    assert c.step(Measurement(0, 50)) == -0.8


def test_a_file_sets_the_derivative_filters(tmp_path: Path) -> None:
    path = tmp_path / "filtered.toml"
    path.write_text('preset = "theory"\ntau_f_phi = 0.02\n', encoding="utf-8")
    g = load_gains(path)
    assert (g.tau_f_phi, g.tau_f_x, g.kp_phi) == (0.02, 0.0, 0.167)
    c = build_cascade(g)
    assert (c.pid_phi.tau_f, c.pid_x.tau_f) == (0.02, 0.0)
    assert repr(c.pid_phi).endswith("tau_f=0.02)")


def test_build_cascade_runs_the_filters_of_the_gain_set() -> None:
    # derivative alone on the rod (kd_phi / T_s = 1 duty per tick), the cart loop off: a
    # 2-tick step of the rod, then held; the filtered term is -(1 - a) 2, then decays by a
    g = GainSet(0.0, 0.0, 0.005, 0.0, 0.0, 0.0, tau_f_phi=0.015, tau_f_x=0.01)
    c = build_cascade(g)
    c.step(Measurement(0, 0, start=True))
    c.step(Measurement(0, 0))
    a = 0.015 / (0.015 + 0.005)
    first = c.step(Measurement(0, 2))
    assert first == pytest.approx(-(1 - a) * 2)
    assert c.step(Measurement(0, 2)) == pytest.approx(a * first)
    assert (c.pid_phi.tau_f, c.pid_x.tau_f) == (0.015, 0.01)


def test_gainset_rejects_nonfinite_directly() -> None:
    with pytest.raises(InputError, match="kd_x must be a finite number, got inf"):
        GainSet(0.1, 0.0, 0.0, -0.1, 0.0, math.inf)


@pytest.mark.parametrize("module", [cascade_module, gains_module, pid_module])
def test_docstring_examples(module: object) -> None:
    result = doctest.testmod(module)  # type: ignore[arg-type]
    assert result.attempted > 0 and result.failed == 0
