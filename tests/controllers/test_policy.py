"""The learned policy's law: the learner's arithmetic, its files, the spec, MicroPython."""

from __future__ import annotations

import io
import math
import struct
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import pendolo.gym  # noqa: F401  (registers the environments)
from pendolo.controllers import build
from pendolo.controllers.policy import PolicyLaw
from pendolo.controllers.policy_file import FORMAT, PolicyFile, load_policy, policy_bytes
from pendolo.errors import InputError
from pendolo.gym.kernel import V_PCOUNT, V_XCOUNT
from pendolo.gym.learn import Policies
from pendolo.params import preset
from pendolo.sim import simulate

from .mp_harness import same_under_both


def _policies(hidden: int, seed: int) -> Policies:
    rng = np.random.default_rng(seed)
    theta = rng.normal(0.0, 0.5, size=(1, Policies.dim(hidden)))
    theta[0, -3:] = np.log([0.01, 0.02, 0.004])
    if hidden == 0:
        theta[0, :4] = [2.5, -3.5, 1.2, -0.75]             # one that balances
    return Policies(theta, hidden, 0.005)


def _file(policies: Policies) -> PolicyFile:
    return policies.policy_file(0, "pendolo/Balance-v0", preset(), {"note": "test"})


@pytest.mark.parametrize("hidden", [0, 5])
def test_law_is_the_learners_policy(hidden: int) -> None:
    # the board's law fed the counts, the learner's numpy policy fed the environment's
    # observation of the same counts: the same duty (float32 observations: 1e-5)
    policies = _policies(hidden, 3)
    law = _file(policies).law()
    env = gym.make("pendolo/Balance-v0").unwrapped
    obs, _ = env.reset(seed=0, options={"state": [0.0, 0.05, math.pi, -0.2, 0.0]})
    policies.bind(np.zeros(1, dtype=np.intp))
    duties = []
    for _ in range(300):
        ours = policies.act(obs[None, :])[0]
        x, phi = int(env._work.V[0, V_XCOUNT]), int(env._work.V[0, V_PCOUNT])
        if not duties:
            assert (x, phi) == (0, 0)             # the counts' zero: the calibration
        assert law.step(x, phi) == pytest.approx(ours, rel=1e-5, abs=1e-6)
        duties.append(ours)
        obs, _, terminated, truncated, _ = env.step(np.array([ours], dtype=np.float32))
        if terminated or truncated:
            break
    assert len(set(np.round(duties, 6))) > 20


def test_filters_are_backward_euler_low_passes() -> None:
    law = PolicyLaw([([[0.0, 0.0, 0.0, 1.0, 0.0, 0.0]], [0.0])], 0.005, m_per_tick=1e-5,
                    rad_per_tick=0.01, scale=[1.0] * 6, tau_f=(0.0, 0.015, 0.005))
    # a step of one rod tick: v = 2 rad/s once; the rod's filter a = 0.75, the duty's 0.5
    duty = law.step(0, 1)
    assert law.phi_dot == pytest.approx(0.25 * 2.0)
    assert duty == pytest.approx(0.5 * 0.5)
    law.step(0, 1)
    assert law.phi_dot == pytest.approx(0.75 * 0.5)
    assert law.telemetry["phi_dot_f_rad_s"] == law.phi_dot


def test_swing_up_policies_never_fall() -> None:
    layers = [([[0.0] * 6], [0.0])]
    up = PolicyLaw(layers, 0.005, m_per_tick=1e-5, rad_per_tick=0.01, scale=[1.0] * 6,
                   swing_up=True)
    bal = PolicyLaw(layers, 0.005, m_per_tick=1e-5, rad_per_tick=0.01, scale=[1.0] * 6)
    assert not up.fallen(1000, 166.7) and bal.fallen(1000, 166.7)


def test_bad_law_numbers_are_refused() -> None:
    good = {"m_per_tick": 1e-5, "rad_per_tick": 0.01, "scale": [1.0] * 6}
    with pytest.raises(ValueError, match="the last layer must have one output"):
        PolicyLaw([([[0.0] * 6, [0.0] * 6], [0.0, 0.0])], 0.005, **good)
    with pytest.raises(ValueError, match="layers\\[0\\] W\\[0\\] must have 6 entries"):
        PolicyLaw([([[0.0] * 5], [0.0])], 0.005, **good)
    with pytest.raises(ValueError, match="tau_f must be >= 0 s"):
        PolicyLaw([([[0.0] * 6], [0.0])], 0.005, tau_f=(0.0, -1.0, 0.0), **good)
    with pytest.raises(ValueError, match="layers must hold at least one"):
        PolicyLaw([], 0.005, **good)


# ---------------------------------------------------------------- files and the spec


def test_policy_file_round_trip_and_spec(tmp_path: Path) -> None:
    policy = _file(_policies(0, 1))
    path = tmp_path / "p.npz"
    path.write_bytes(policy_bytes(policy))
    back = load_policy(path)
    assert back == policy
    ctl = build(f"policy:{path}", preset())
    assert isinstance(ctl.law, PolicyLaw)
    assert ctl.law.tau_f == policy.tau_f
    run = simulate(controller=ctl, scenario="tilt:1", duration=1.0)
    assert run.mode[-1] == "RUN"
    assert set(run.telemetry) == {"x_dot_f_m_s", "phi_dot_f_rad_s"}


def _arrays(policy: PolicyFile) -> dict[str, Any]:
    with np.load(io.BytesIO(policy_bytes(policy))) as a:
        return {k: a[k] for k in a.files}


def _npz(arrays: dict[str, Any]) -> bytes:
    out = io.BytesIO()
    np.savez(out, **arrays)
    return out.getvalue()


def _bad_files() -> list[tuple[str, Any, tuple[str, ...]]]:
    good = _arrays(_file(_policies(0, 1)))
    changed: list[tuple[str, Any, tuple[str, ...]]] = [
        ("text", b"not a zip", ("not a policy file", "not a numpy .npz archive", "b'not a zi'")),
        ("missing", {k: v for k, v in good.items() if k != "scale"},
         ("missing key 'scale'",)),
        ("unknown", good | {"gain": np.array(1.0)}, ("unknown key 'gain'",)),
        ("format", good | {"format": np.array("pendolo-policy-0")},
         ("key 'format' must be 'pendolo-policy-1'", "got 'pendolo-policy-0'")),
        ("shape", good | {"W0": np.zeros((1, 4))},
         ("key 'W0' must be an array of shape (n, 6)", "got float64 of shape (1, 4)")),
        ("nan", good | {"b0": np.array([np.nan])}, ("key 'b0' must be finite, got nan",)),
        ("ts", good | {"T_s": np.array(-0.005)}, ("key 'T_s' must be > 0", "-0.005")),
        ("limit", good | {"duty_limit": np.array(2.0)},
         ("key 'duty_limit' must be in (0, 1]", "2.0")),
        ("tau", good | {"tau_f": np.array([0.0, -1.0, 0.0])},
         ("key 'tau_f' must be between 0 and 1 s", "-1.0")),
        # numbers the law would overflow on, or that make it no law: refused, not run
        ("slow", good | {"tau_f": np.array([1e300, 0.0, 0.0])},
         ("key 'tau_f' must be between 0 and 1 s", "got 1e+300")),
        ("huge", good | {"W0": np.array([[1.7e308, -1.7e308, 0.0, 0.0, 0.0, 0.0]])},
         ("key 'W0' must be within +-1e+06", "got 1.7e+308")),
        ("scale", good | {"scale": np.full(6, -1e7)}, ("key 'scale' must be within +-1e+06",
                                                        "got -10000000.0")),
        ("wide", good | {"W0": np.zeros((65, 6)), "b0": np.zeros(65), "W1": np.zeros((1, 65)),
                         "b1": np.zeros(1)}, ("key 'W0' must have at most 64 rows", "got 65")),
        ("gap", good | {"W2": np.zeros((1, 1)), "b2": np.zeros(1)},
         ("key 'W2' follows no layer 1", "without a gap")),
        ("deep", good | {"W0": np.zeros((1, 6)), "b0": np.zeros(1)}
         | {f"{w}{k}": np.zeros((1, 1)) if w == "W" else np.zeros(1)
            for k in range(1, 5) for w in "Wb"},
         ("a policy has at most 4 layers (W0 to W3), got 5",)),
        ("super", good | {"W\u00b2": np.zeros((1, 1))}, ("unknown key 'W\u00b2'",)),
        ("zero", good | {"W01": np.zeros((1, 1))}, ("unknown key 'W01'",)),
        ("which", good | {"env": np.array("pendolo/SwingUp-v9")},
         ("key 'env' must be one of pendolo/Balance-v0, pendolo/SwingUp-v0",
          "got 'pendolo/SwingUp-v9'")),
        ("taus", good | {"tau_f": np.array([0.0, 0.0])},
         ("key 'tau_f' must be an array of shape (3,)",)),
        ("outputs", good | {"W0": np.zeros((2, 6)), "b0": np.zeros(2)},
         ("key 'W0' must have 1 row (the duty) in the last layer", "got 2")),
        ("layer", good | {"W1": np.zeros((1, 1))}, ("missing key 'b1'",)),
        ("env", good | {"env": np.array(3.0)}, ("key 'env' must be a text",)),
    ]
    return changed


@pytest.mark.parametrize("name, content, words", _bad_files(), ids=[c[0] for c in _bad_files()])
def test_bad_policy_files_name_file_key_rule_value(tmp_path: Path, name: str, content: Any,
                                                  words: tuple[str, ...]) -> None:
    path = tmp_path / f"{name}.npz"
    path.write_bytes(content if isinstance(content, bytes) else _npz(content))
    with pytest.raises(InputError) as caught:
        load_policy(path)
    message = str(caught.value)
    assert message.startswith(str(path)) and "\n" not in message
    assert "np.float64" not in message                  # plain numbers, as the user wrote
    for word in words:
        assert word in message, message


def test_spec_checks_the_file_against_the_rig(tmp_path: Path) -> None:
    path = tmp_path / "p.npz"
    path.write_bytes(policy_bytes(_file(_policies(0, 1))))
    from dataclasses import replace

    p = preset()
    fast = replace(p, timing=replace(p.timing, T_s=0.002))
    with pytest.raises(InputError, match=r"T_s = 0\.005 s but the rig has 0\.002 s"):
        build(f"policy:{path}", fast)
    with pytest.raises(InputError, match=r"needs a file: policy:FILE\.npz"):
        build("policy", p)
    with pytest.raises(InputError, match="no such policy file"):
        build(f"policy:{tmp_path / 'none.npz'}", p)
    assert FORMAT == "pendolo-policy-1"


# ---------------------------------------------------------------- MicroPython

SCRIPT = '''
from mp_common import Lcg, decode, show

from pendolo.controllers.base import Measurement
from pendolo.controllers.policy import PolicyLaw
from pendolo.controllers.supervisor import Supervisor



for name in sorted(NUMBERS):
    d = decode(NUMBERS[name])
    layers = [(d["W%d" % k], d["b%d" % k]) for k in range(len(d) // 2)
              if ("W%d" % k) in d]
    law = PolicyLaw(layers, d["T_s"], m_per_tick=d["m_per_tick"],
                    rad_per_tick=d["rad_per_tick"], scale=d["scale"], tau_f=d["tau_f"])
    ctl = Supervisor(law, ticks_per_rev=2000)
    rng = Lcg(7)
    x, phi = 0, 0
    ctl.step(Measurement(0, 0, start=True))
    for k in range(1500):
        x = x + int(rng.uniform(-30.0, 30.0))
        phi = phi + int(rng.uniform(-3.0, 3.0))
        if phi > 150 or phi < -150:
            phi = 0
        if k == 600:
            phi = 300                             # past the fall limit: FAULT
        duty = ctl.step(Measurement(x, phi, reset=(k == 900)))
        if k == 901:
            ctl.step(Measurement(x, phi, start=True))
        show("%s.%d %s" % (name, k, ctl.status.mode), duty, law.x_dot, law.phi_dot)
print("done")
'''


def _hex(tree: Any) -> Any:
    if isinstance(tree, (list, tuple)):
        return [_hex(v) for v in tree]
    return struct.pack("<d", float(tree)).hex()


def test_same_duty_under_micropython_to_the_last_bit(node: str, tmp_path: Path) -> None:
    numbers = {}
    for name, hidden in (("linear", 0), ("relu", 6)):
        policy = _file(_policies(hidden, 5))
        entry = {"T_s": _hex(policy.T_s), "m_per_tick": _hex(policy.m_per_tick),
                 "rad_per_tick": _hex(policy.rad_per_tick), "scale": _hex(policy.scale),
                 "tau_f": _hex(policy.tau_f)}
        for k, (W, b) in enumerate(policy.layers):
            entry[f"W{k}"], entry[f"b{k}"] = _hex(W), _hex(b)
        numbers[name] = entry
    script = tmp_path / "policy_run.py"
    script.write_text(f"NUMBERS = {numbers!r}\n{SCRIPT}", encoding="utf-8")
    lines = same_under_both(node, script, tmp_path)
    assert lines[-1] == "done" and len(lines) == 3001
    # the runs do what they are there for: duties that move, a fall, the reset
    duties = {line.split()[2] for line in lines[:-1]}
    assert len(duties) > 500
    assert any(".600 FAULT " in line for line in lines)
    assert any(".900 IDLE " in line for line in lines)
    assert any(".1499 RUN " in line for line in lines)
