"""``pendolo learn``: a short learning run makes a policy file that runs as a controller."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pendolo.cli import main
from pendolo.controllers import build
from pendolo.controllers.policy import PolicyLaw
from pendolo.controllers.policy_file import load_policy
from pendolo.errors import InputError
from pendolo.gym.learn import learn
from pendolo.sim import simulate


@pytest.mark.slow
def test_learn_writes_a_policy_the_simulator_runs(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "policy.npz"
    assert main(["learn", "--budget-s", "4", "--seed", "1", "-o", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert doc["env"] == "pendolo/Balance-v0" and doc["generations"] >= 1
    assert doc["env_steps"] > 0 and len(doc["history"]) == doc["generations"]
    lines = captured.err.splitlines()                                # concise progress
    assert lines[0].startswith("learn: preparing the environment")
    assert lines[1].startswith("learn: generation 1")
    policy = load_policy(out)
    assert policy.learning["seed"] == 1 and len(policy.layers) == 1
    assert policy.layers[0][0][0][4:] == [0.0, 0.0]                 # the switches unused
    ctl = build(f"policy:{out}")
    assert isinstance(ctl.law, PolicyLaw)
    run = simulate(controller=ctl, scenario="tap", duration=1.0)
    assert run.t.size == 202 and np.all(np.abs(run.duty) <= 1.0)


def test_learning_is_seeded() -> None:
    # The generations end the runs, never the budget: the first run on a machine compiles
    # the environment's kernel, and a shorter budget would then end it after fewer of them.
    a = learn(budget_s=1e6, generations=2, seed=3, population=6, elite=2, starts=2,
              progress=False)
    b = learn(budget_s=1e6, generations=2, seed=3, population=6, elite=2, starts=2,
              progress=False)
    c = learn(budget_s=1e6, generations=2, seed=4, population=6, elite=2, starts=2,
              progress=False)
    assert a.generations == b.generations == c.generations == 2
    assert a.policy.layers == b.policy.layers and a.history == b.history
    assert a.policy.layers != c.policy.layers
    assert a.generations == 2 and a.episodes == 2 * 6 * 2


def test_learn_refuses_a_network_no_policy_file_holds() -> None:
    with pytest.raises(InputError, match=r"hidden must be an integer between 0 and 64 .* got 65"):
        learn(budget_s=1.0, hidden=65, progress=False)


def test_learn_swingup_makes_a_network(tmp_path: Path) -> None:
    result = learn("pendolo/SwingUp-v0", budget_s=60.0, generations=1, hidden=3,
                   population=4, elite=2, starts=2, progress=False)
    (W0, _), (W1, b1) = result.policy.layers
    assert np.shape(W0) == (3, 6) and np.shape(W1) == (1, 3) and len(b1) == 1
    assert result.policy.law().swing_up
