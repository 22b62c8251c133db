"""The swing-up: its arithmetic, its spec and files, what it does on the rig, MicroPython."""

from __future__ import annotations

import math
import struct
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from pendolo.analysis.lq import input_model, zoh
from pendolo.controllers import build
from pendolo.controllers.lqg import LQGLaw
from pendolo.controllers.lqg_file import builtin_matrices
from pendolo.controllers.supervisor import Supervisor
from pendolo.controllers.swingup import (
    BALANCE,
    CATCH,
    CATCH_BRYSON,
    DEFAULTS,
    SWING_UP,
    SwingUpLaw,
    cosine,
    sine,
)
from pendolo.controllers.swingup_file import catch_gain, load_settings, rig_numbers
from pendolo.errors import InputError
from pendolo.params import preset
from pendolo.sim import simulate

from .mp_harness import same_under_both

HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def thesis() -> Any:
    return preset("thesis")


# ---------------------------------------------------------------- the arithmetic

def test_the_polynomial_sine_and_cosine_match_the_c_library() -> None:
    # reference: the platform's libm through math.sin/cos (correct to ~1 ulp)
    for a in np.linspace(-math.pi, math.pi, 20001):
        assert abs(cosine(float(a)) - math.cos(a)) < 2e-15
        assert abs(sine(float(a)) - math.sin(a)) < 2e-15
    assert cosine(0.0) == 1.0 and cosine(math.pi) == -1.0 and sine(0.0) == 0.0


def test_the_rigs_numbers_are_the_motors_own(thesis: Any) -> None:
    n = rig_numbers(thesis)
    # by hand from the thesis' motor (ch. 9): K tau_m / (r R_a) V_max and K^2 tau_m^2/(r^2 R_a)
    assert n["F_max"] == pytest.approx(24 * 0.091 * 3 / (0.015 * 24.9), rel=1e-12)
    assert n["c"] == pytest.approx(0.091**2 * 9 / (0.015**2 * 24.9) + 0.1, rel=1e-12)
    assert n["J"] == pytest.approx(0.0023 + 0.11 * 0.25**2, rel=1e-12)
    assert n["mgL"] == pytest.approx(0.11 * 9.81 * 0.25, rel=1e-12)
    assert n["M_eff"] == pytest.approx(0.564 + 0.11) and n["half_rev_ticks"] == 1000


def test_the_catch_gain_stabilises_the_rig_and_is_softer_than_the_balance(thesis: Any) -> None:
    K = catch_gain(thesis)
    if CATCH_BRYSON is None:
        assert K is None
        return
    assert K is not None and len(K) == 4
    A, B = zoh(*input_model(thesis, "duty"), thesis.timing.T_s)
    poles = np.linalg.eigvals(A - B @ np.array([K]))
    assert max(abs(poles)) < 1.0
    balance = builtin_matrices(thesis).K
    assert abs(K[2]) < abs(balance[2]) and abs(K[0]) < abs(balance[0])


def law(thesis: Any, **tuning: Any) -> SwingUpLaw:
    n = rig_numbers(thesis)
    return SwingUpLaw(builtin_matrices(thesis).law(), n["T_s"], n["m_per_tick"],
                      n["rad_per_tick"], n["half_rev_ticks"], n["J"], n["mgL"], n["F_max"],
                      n["c"], n["M_eff"], catch_K=catch_gain(thesis), **tuning)


def test_hanging_is_never_a_fall_and_a_rod_at_rest_is_set_swinging(thesis: Any) -> None:
    w = law(thesis)
    assert not any(w.fallen(phi, 166.7) for phi in (-3000, -1000, 0, 500, 1000, 2500))
    c = Supervisor(w, thesis)
    from pendolo.controllers.base import Measurement
    c.step(Measurement(0, -1000, start=True))
    c.step(Measurement(0, -1000))
    assert c.mode == "RUN" and c.status.mode == SWING_UP
    duties = [c.step(Measurement(0, -1000)) for _ in range(20)]
    assert max(abs(d) for d in duties) > 0.05        # the pump is zero at rest: a kick
    assert all(-1.0 <= d <= 1.0 for d in duties)


@pytest.mark.parametrize("turns", [0, 1, -1, 2])
def test_upright_is_half_a_turn_from_hanging_either_way(thesis: Any, turns: int) -> None:
    # the rod's count grows through whole turns; upright is where it is, turn after turn
    w = law(thesis)
    for side in (1, -1):
        w.reset()
        phi = side * 1000 + 2000 * turns
        for _ in range(3):
            w.step(0, phi)
        assert w.mode in (CATCH, BALANCE), (side, turns, w.mode)
        assert abs(w.telemetry["phi_hat_rad"]) < 1e-3


def test_telemetry_names_are_fixed_and_the_modes_are_reported(thesis: Any) -> None:
    c = build("swingup", thesis)
    names = set(c.status.telemetry)
    assert {"energy_J", "x_hat_m", "phi_hat_rad"} <= names
    tr = simulate(thesis, controller="swingup", scenario="hanging", duration=8.0)
    assert set(tr.telemetry) == names
    first = [tr.mode.index(m) for m in ("CALIBRATE", SWING_UP, CATCH, BALANCE)]
    assert first == sorted(first) and first[0] == 0     # in this order, each at least once


# ---------------------------------------------------------------- spec and files

def test_the_spec_builds_the_supervisor_around_the_law(thesis: Any) -> None:
    c = build("swingup", thesis)
    assert isinstance(c, Supervisor) and isinstance(c.law, SwingUpLaw)
    assert isinstance(c.law.balance, LQGLaw) and c.status.mode == "IDLE"


def test_a_settings_file_overrides_the_tuning(thesis: Any, tmp_path: Path) -> None:
    from pendolo.cli import main

    design = tmp_path / "lqg.toml"
    assert main(["lqr", "--discrete", "--estimator", "--input", "duty", "-o",
                 str(design)]) == 0
    key = sorted(DEFAULTS)[0]
    value = DEFAULTS[key] * 1.1 if DEFAULTS[key] else 0.01
    path = tmp_path / "su.toml"
    path.write_text(f'{key} = {value!r}\ncatch_bryson = [0.2, 1.0, 0.5, 5.0, 1.0]\n'
                    f'balance = "lqg.toml"\n', encoding="utf-8")
    settings = load_settings(path)
    assert settings.tuning == {key: value} and settings.balance == design
    c = build(f"swingup:{path}", thesis)
    assert getattr(c.law, key) == pytest.approx(value)
    assert c.law.catch_K == pytest.approx(catch_gain(thesis, [0.2, 1.0, 0.5, 5.0, 1.0]))


@pytest.mark.parametrize(("text", "words"), [
    ("speed = 1\n", "unknown key 'speed'"),
    (f"{sorted(DEFAULTS)[0]} = 'x'\n", f"{sorted(DEFAULTS)[0]} must be a number, got 'x'"),
    (f"{sorted(DEFAULTS)[0]} = nan\n", "must be a finite number, got nan"),
    ("catch_bryson = [1, 2]\n", "catch_bryson must be a list of 5 numbers"),
    ("catch_bryson = [1, 2, 3, 4, -5]\n", "catch_bryson must be 5 numbers > 0"),
    ("balance = 3\n", "balance must be the path of an LQG design file, got 3"),
    ('balance = "missing.toml"\n', "missing.toml"),
    ("[tuning\n", "not valid TOML"),
])
def test_bad_settings_files_are_one_line(tmp_path: Path, text: str, words: str) -> None:
    path = tmp_path / "su.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as err:
        build(f"swingup:{path}")
    message = str(err.value)
    assert words in message and "\n" not in message and str(path.name) in message


# ---------------------------------------------------------------- on the rig

def _rigs() -> list[tuple[str, Any]]:
    p = preset("thesis")
    out = [("thesis", p)]
    for name in ("R_a", "V_max"):
        for f in (0.8, 1.2):
            out.append((f"{name} x{f}", replace(p, motor=replace(
                p.motor, **{name: getattr(p.motor, name) * f}))))
    for f in (0.8, 1.2):
        out.append((f"b x{f}", replace(p, cartpole=replace(p.cartpole, b=p.cartpole.b * f))))
    return out


def _caught(params: Any, scenario: str) -> tuple[bool, str]:
    tr = simulate(params, controller="swingup", scenario=scenario, duration=15.0)
    m = tr.metrics()
    bad = [e.kind for e in tr.events if e.kind in ("end_stop", "limit_switch")]
    ok = (m.phi_settle_s is not None and m.phi_settle_s <= 6.0 and m.peak_x_m <= 0.17
          and not bad and tr.mode[-1] != "FAULT")
    return ok, f"settle {m.phi_settle_s} s, peak x {m.peak_x_m:.3f} m, {bad}, {tr.mode[-1]}"


@pytest.mark.slow
@pytest.mark.parametrize(("name", "params"), _rigs(), ids=[n for n, _ in _rigs()])
def test_the_rod_is_up_within_6_s_on_20_percent_rigs(name: str, params: Any) -> None:
    ok, what = _caught(params, "hanging")
    assert ok, f"{name}: {what}"


@pytest.mark.slow
def test_random_hanging_starts_succeed_95_percent() -> None:
    rng = np.random.default_rng(20261218)           # a fixed set of 20 starts
    starts = [f"hanging:{rng.uniform(-5, 5):.3f}:{rng.uniform(-0.5, 0.5):.3f}"
              for _ in range(20)]
    results = [(_caught(preset("thesis"), s), s) for s in starts]
    failed = [(s, what) for (ok, what), s in results if not ok]
    assert len(failed) <= 1, failed                 # at least 19 of 20


# ---------------------------------------------------------------- MicroPython

def _hex(tree: Any) -> Any:
    if isinstance(tree, dict):
        return {k: _hex(v) for k, v in tree.items()}
    if isinstance(tree, (list, tuple)):
        return [_hex(v) for v in tree]
    return struct.pack("<d", float(tree)).hex()


def test_same_duty_under_micropython_to_the_last_bit(node: str, thesis: Any,
                                                     tmp_path: Path) -> None:
    m = builtin_matrices(thesis)
    lqg = {k: getattr(m, k) for k in ("A", "B", "C", "M", "K", "K_i", "T_s", "m_per_tick",
                                      "rad_per_tick")}
    n = rig_numbers(thesis)
    rig = {k: n[k] for k in ("T_s", "m_per_tick", "rad_per_tick", "J", "mgL", "F_max", "c",
                             "M_eff")}
    rig.update(mL=thesis.cartpole.m * thesis.cartpole.L, pi=math.pi,
               offset=math.radians(3.0), rate=-0.3)
    numbers = {"lqg": _hex(lqg), "rig": _hex(rig), "catch_K": _hex(catch_gain(thesis) or []),
               "tuning": _hex(dict(DEFAULTS))}
    if catch_gain(thesis) is None:
        numbers["catch_K"] = None
    script = tmp_path / "swingup_run.py"
    body = (HERE / "mp_swingup.py").read_text(encoding="utf-8")
    script.write_text(f"NUMBERS = {numbers!r}\n{body}", encoding="utf-8")
    a = same_under_both(node, script, tmp_path)
    assert a[-1] == "done" and len(a) > 3000
    # the runs go through every mode and end as RESET leaves them
    for tag in ("rest", "nudged"):
        assert f"{tag} reset IDLE None" in a
        modes = [line.split()[-1] for line in a if line.startswith(f"{tag}.")
                 and " mode " in line]
        assert modes[:2] == ["RUN", SWING_UP] or modes[0] == SWING_UP
        assert CATCH in modes and BALANCE in modes
