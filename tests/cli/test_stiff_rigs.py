"""Rigs too stiff for the integrators are refused up front by every command that runs one."""

from __future__ import annotations

import subprocess
import sys

import pytest

from pendolo.errors import InputError
from pendolo.params import params_from_mapping, preset
from pendolo.physics.rig import (
    MAX_SUBSTEPS,
    STIFF_STEP,
    check_simulable,
    decay_rates,
    stable_step,
)

STIFF = {
    # a light cart on a strong, fast motor: back-EMF damping of about 1e8 N s/m
    "drive": ("[cartpole]\nM = 0.01\n[motor]\nK = 1\ntau_m = 30\nr = 0.005\nR_a = 1\n",
              "the cart's damping by the motor's back-EMF"),
    # pivot friction on a rod of 1 g and 1 cm: eta (M + m) / q ~ 1e8 1/s
    "pivot": ("[cartpole]\neta = 10\nI = 0\nm = 0.001\nL = 0.01\n", "the pivot friction"),
    # dry friction turning over within 0.1 mm/s
    "dry": ("[cartpole]\nF_c = 100\nv_c = 0.0001\n", "the dry friction"),
}


def test_the_thesis_rig_is_fine():
    p = preset()
    check_simulable(p, T_s=p.timing.T_s, duration=3600.0)
    rates = decay_rates(p)
    # docs/model.md: the back-EMF damping 13.3 N s/m plus b = 0.1 N s/m over q / J
    assert rates["cart"] == pytest.approx(13.40 * p.cartpole.J / p.cartpole.q, rel=2e-3)
    assert rates["rod"] == 0.0
    assert stable_step(p) == 1e-3


@pytest.mark.parametrize("name", sorted(STIFF))
def test_a_stiff_rig_is_refused_with_what_makes_it_stiff(name, tmp_path):
    text, cause = STIFF[name]
    import tomllib

    p = params_from_mapping(tomllib.loads(text))
    with pytest.raises(InputError, match=f"at most {MAX_SUBSTEPS}.*{cause}"):
        check_simulable(p, T_s=0.005)
    with pytest.raises(InputError, match=f"too stiff to integrate over 60 s.*{cause}"):
        check_simulable(p, duration=60.0)


def test_the_step_follows_the_fastest_rate():
    p = params_from_mapping({"cartpole": {"eta": 0.01}})
    rate = max(decay_rates(p).values())
    assert stable_step(p) == pytest.approx(min(1e-3, STIFF_STEP / rate))


@pytest.mark.parametrize("command", [["openloop"], ["simulate"], ["animate"],
                                     ["report", "--quick", "-o", "r.html"]])
def test_every_command_refuses_at_once(command, tmp_path):
    (tmp_path / "stiff.toml").write_text(STIFF["drive"][0], encoding="utf-8")
    done = subprocess.run([sys.executable, "-m", "pendolo", *command, "--params", "stiff.toml"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120,
                          check=False)
    assert done.returncode == 2, done.stderr
    assert len(done.stderr.splitlines()) == 1 and "too stiff" in done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stiff.toml"]
