"""Parameters: presets, derived values, TOML round trip, validation at every boundary."""

import math
import tomllib

import pytest

from pendolo.errors import ParameterError
from pendolo.params import (
    CartPoleParams,
    MotorParams,
    RigParams,
    load_params,
    params_from_mapping,
    preset,
    to_toml,
)


def test_thesis_preset_values():
    p = preset("thesis")
    cp, mo, sn = p.cartpole, p.motor, p.sensors
    # thesis ch. 11
    assert (cp.M, cp.m, cp.L, cp.I, cp.g, cp.b) == (0.564, 0.110, 0.25, 2.3e-3, 9.81, 0.1)
    assert (mo.K, mo.tau_m, mo.r) == (0.091, 3.0, 0.015)
    assert (sn.ticks_per_rev, sn.rail_length, sn.rail_ticks) == (2000, 0.39, 39540)
    # inferred and neglected values (docs/thesis.md)
    assert (mo.R_a, mo.L_a, mo.J_m, mo.beta, cp.eta, mo.V_max) == (24.9, 0, 0, 0, 0, 24.0)
    assert p.timing.T_s == 0.005


def test_derived_quantities():
    p = preset()
    assert pytest.approx(9.175e-3, rel=1e-12) == p.cartpole.J        # docs/thesis.md
    assert p.cartpole.q == pytest.approx(5.4277e-3, rel=1e-4)        # thesis ch. 12
    assert p.cartpole.natural_frequency == pytest.approx(5.4225, rel=1e-4)
    assert p.sensors.ticks_per_m == pytest.approx(101384.6, rel=1e-6)  # ch. 9, 39540/0.39
    assert p.sensors.ticks_per_rad == pytest.approx(2000 / (2 * math.pi))


def test_consistent_rod_preset():
    p = preset("consistent-rod")
    # docs/thesis.md: uniform rod of length 2L, I_cm = m (2L)^2 / 12 = 0.11 * 0.25 / 12
    assert pytest.approx(0.11 * 0.25 / 12, rel=1e-12) == p.cartpole.I
    assert p.cartpole.I != preset().cartpole.I
    assert p.motor == preset().motor


def test_unknown_preset():
    with pytest.raises(ParameterError, match="preset must be one of thesis, consistent-rod"):
        preset("bogus")


def test_toml_round_trip(tmp_path):
    for name in ("thesis", "consistent-rod"):
        path = tmp_path / f"{name}.toml"
        path.write_text(to_toml(preset(name)))
        tomllib.loads(path.read_text())  # valid TOML
        loaded = load_params(path)
        assert loaded == preset(name)


@pytest.mark.parametrize("name", ["thesis", "consistent-rod"])
def test_toml_comments_start_in_one_column(name):
    # consistent-rod's I = 0.11 * 0.25 / 12 has a 19-digit repr, longer than any other value
    text = to_toml(preset(name))
    rows = [line for line in text.splitlines() if " = " in line and not line.startswith("#")]
    assignments = [row.split(" #", 1)[0].rstrip() for row in rows]
    columns = {row.index(" # [") for row in rows}
    assert columns == {max(map(len, assignments))}           # one space after the longest
    assert all(tomllib.loads(row)[row.split(" = ")[0]] is not None for row in rows)


def test_partial_file_overrides_default(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text('[cartpole]\nM = 1\n\n[motor]\nR_a = 10.5\n')
    p = load_params(path)
    assert p.cartpole.M == 1.0 and isinstance(p.cartpole.M, float)
    assert p.motor.R_a == 10.5
    assert p.cartpole.m == preset().cartpole.m
    assert p.sensors == preset().sensors


def test_file_may_pick_its_preset(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text('preset = "consistent-rod"\n[cartpole]\nb = 0.2\n')
    p = load_params(path)
    assert p.cartpole.I == preset("consistent-rod").cartpole.I
    assert p.cartpole.b == 0.2


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[cartpole]\nM = -1\n", r"cartpole\.M must be >= 0.01 kg and <= 50 kg, got -1"),
        ('[cartpole]\nm = "heavy"\n', r"cartpole\.m must be a number, got 'heavy'"),
        ("[cartpole]\nmass = 1\n", r"unknown key cartpole\.mass; expected one of"),
        ("[wheels]\nn = 4\n", r"unknown section \[wheels\]"),
        ("[cartpole]\nb = -0.1\n", r"cartpole\.b must be >= 0 N s/m"),
        ("[cartpole]\nL = inf\n", r"cartpole\.L must be a finite number, got inf"),
        ("[cartpole]\nL = nan\n", r"cartpole\.L must be a finite number, got nan"),
        ("[cartpole]\nM = true\n", r"cartpole\.M must be a number, got True"),
        ("[sensors]\nticks_per_rev = 2000.5\n", r"sensors\.ticks_per_rev must be an integer"),
        ("[sensors]\nrail_ticks = 0\n", r"sensors\.rail_ticks must be an integer > 0 ticks"),
        ("[timing]\nT_s = 0\n", r"timing\.T_s must be >= 0.0001 s"),
        ("[timing]\nT_s = 2\n", r"timing\.T_s must be >= 0.0001 s and <= 0.1 s, got 2"),
        ("[motor]\nR_a = 0\n", r"motor\.R_a must be > 0 Ohm"),
        ("[motor]\nL_a = -1e-3\n", r"motor\.L_a must be >= 0 H"),
        ("cartpole = 3\n", r"cartpole must be a table of values, got 3"),
        ("preset = 4\n", r"preset must be a string, got 4"),
        ('preset = "nope"\n', r"preset must be one of"),
        ("[cartpole\nM = 1\n", r"not valid TOML"),
    ],
)
def test_bad_files_are_rejected_with_one_line(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ParameterError, match=message) as info:
        load_params(path)
    assert "\n" not in str(info.value)
    assert str(info.value).startswith(str(path))


def test_missing_file(tmp_path):
    with pytest.raises(ParameterError, match="cannot read parameter file"):
        load_params(tmp_path / "absent.toml")


def test_dataclasses_validate_directly():
    with pytest.raises(ParameterError, match=r"cartpole\.M must be >= 0.01 kg"):
        CartPoleParams(M=0.0)
    with pytest.raises(ParameterError, match=r"motor\.K must be > 0"):
        MotorParams(K=-0.1)
    assert RigParams() == preset()


def test_parameters_are_frozen():
    p = preset()
    with pytest.raises(AttributeError):
        p.cartpole.M = 2.0  # type: ignore[misc]


def test_mapping_over_explicit_base():
    base = preset("consistent-rod")
    p = params_from_mapping({"motor": {"V_max": 23.5}}, base=base)
    assert p.motor.V_max == 23.5 and p.cartpole == base.cartpole


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        (b"# caf\xe9\n[cartpole]\nM = 1\n", r"not UTF-8 text \(byte 0xe9 at offset 5\)"),
        (b"\xff\xfe\x00\x01", r"not UTF-8 text \(byte 0xff at offset 0\)"),
        (b"[cartpole]\nM = 1" + b"0" * 400 + b"\n", r"cartpole\.M must be a number below 1e308"),
        (b"[sensors]\nrail_ticks = 1" + b"0" * 400 + b"\n",
         r"sensors\.rail_ticks must be an integer > 0 ticks and <= 1e\+09 ticks, got 1000"),
        (b"[motor]\nL_a = 1e-9\n", r"motor\.L_a must be 0 or give L_a/R_a >= 1e-05 s"),
        (b"[cartpole]\nL = 20\n", r"cartpole\.L must be >= 0.01 m and <= 5 m, got 20"),
    ],
)
def test_undecodable_and_absurd_files(tmp_path, raw, message):
    path = tmp_path / "bad.toml"
    path.write_bytes(raw)
    with pytest.raises(ParameterError, match=message) as info:
        load_params(path)
    text = str(info.value)
    assert text.startswith(str(path)) and "\n" not in text and len(text) < 300


def test_a_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf[cartpole]\nM = 1\n")
    assert load_params(path).cartpole.M == 1.0


def test_preset_asked_for_and_the_files_own(tmp_path):
    from pendolo.params import load_params_file

    plain, own = tmp_path / "plain.toml", tmp_path / "own.toml"
    plain.write_text("[cartpole]\nb = 0.2\n")
    own.write_text('preset = "thesis"\n[cartpole]\nb = 0.2\n')
    p, name = load_params_file(plain, preset_name="consistent-rod")
    assert name == "consistent-rod" and p.cartpole.b == 0.2
    assert p.cartpole.I == preset("consistent-rod").cartpole.I      # the preset is honoured
    assert load_params_file(own, preset_name="thesis")[1] == "thesis"
    with pytest.raises(ParameterError, match=r"the file's preset = 'thesis' differs from "
                                             r"--preset 'consistent-rod'"):
        load_params_file(own, preset_name="consistent-rod", asked_by="--preset")


def test_descriptions_follow_the_values():
    from pendolo.params import fields_of

    p = params_from_mapping({"motor": {"R_a": 10.0}}, base=preset("consistent-rod"))
    docs = {f"{f.section}.{f.name}": f.doc for f in
            fields_of(p, base="consistent-rod", source="p.toml")}
    assert docs["motor.R_a"] == "armature resistance (from p.toml)"
    assert docs["cartpole.I"] == "rod inertia about its centre of mass (preset consistent-rod)"
    thesis = {f"{f.section}.{f.name}": f.doc for f in fields_of(preset())}
    assert docs["motor.K"] == thesis["motor.K"] and "(" in thesis["motor.K"]
    assert "inferred" in thesis["motor.R_a"]


def test_the_rotor_seen_at_the_cart_stays_within_the_carts_ranges():
    # J_m (tau_m / r)^2 adds to M and beta (tau_m / r)^2 to b (thesis ch. 9, the gearing
    # tau_m / r = 3 / 0.015 = 200): a rotor within its own range can still make the cart
    # heavier than M's range; the error names the rotor's key and the largest it may be
    with pytest.raises(ParameterError, match=r"motor\.J_m must keep cartpole\.M .* "
                                             r"motor\.J_m <= 0\.00124 kg m\^2 .* got 1\.0"):
        params_from_mapping({"motor": {"J_m": 1.0}})
    with pytest.raises(ParameterError, match=r"motor\.beta must keep cartpole\.b .* got 0\.1"):
        params_from_mapping({"motor": {"beta": 0.1}})
    ok = params_from_mapping({"motor": {"J_m": 1e-3, "beta": 1e-4}})
    assert ok.cartpole.M + ok.motor.J_m * 200**2 == pytest.approx(40.564)


def test_a_written_file_keeps_its_preset(tmp_path):
    # a key deleted from a consistent-rod file comes back from consistent-rod, not thesis
    text = to_toml(preset("consistent-rod"), base="consistent-rod")
    assert 'preset = "consistent-rod"' in text and "preset =" not in to_toml(preset())
    path = tmp_path / "cr.toml"
    path.write_text("\n".join(line for line in text.splitlines() if not line.startswith("I ")),
                    encoding="utf-8")
    assert load_params(path) == preset("consistent-rod")


def test_a_key_above_the_sections_is_named_with_its_section(tmp_path):
    path = tmp_path / "top.toml"
    path.write_text("M = 1\n", encoding="utf-8")
    with pytest.raises(ParameterError, match=r"key 'M' must be inside a section, .* \(it "
                                             r"belongs in \[cartpole\]\)"):
        load_params(path)


def test_the_armatures_time_constant_may_sit_on_its_limit():
    # 0.0003 H over 30 Ohm is the 1e-5 s allowed, though the quotient rounds below it
    from pendolo.params import MotorParams

    assert MotorParams(L_a=3e-4, R_a=30.0).L_a == 3e-4
    with pytest.raises(ParameterError, match=r"L_a >= 0\.0003 H with R_a = 30 Ohm"):
        MotorParams(L_a=2.99e-4, R_a=30.0)
