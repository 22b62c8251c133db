"""The simulator keeps the trajectories recorded before its driver was rewritten.

``golden/golden.npz`` was recorded by ``golden/record.py`` from the engine that owned its
loop, before ``simulate()`` became a driver over :class:`pendolo.sim.SampledRig`: every gain
preset x tap, tilt:5, pulse:2:0.1 and start, plain, with the one-sample delay and with
0.3 ticks of encoder noise. On the machine that recorded them the new driver reproduced
every array bit for bit. The runs of the ``tuned`` preset were recorded again when that
preset was re-tuned with its derivative filters (docs/tuning.md); the other presets' runs
are those of the old engine. Here what the controller saw and did (ticks, duty, setpoint,
modes) must be identical, and the plant state equal to 1e-6 relative: the last bits of
sin and cos may differ between C libraries and CPUs, and nothing else may.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from pendolo.sim import simulate

HERE = Path(__file__).parent / "golden"
_spec = importlib.util.spec_from_file_location("golden_record", HERE / "record.py")
assert _spec is not None and _spec.loader is not None
record = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(record)

GOLDEN = np.load(HERE / "golden.npz")
RUNS = dict(record.runs())
EXACT = ("t", "duty", "x_ticks", "phi_ticks", "phi_setpoint_ticks")
STATE = ("x", "x_dot", "theta", "theta_dot")


def test_every_golden_run_is_kept():
    assert {k for k in GOLDEN.files if not k.endswith("|mode")} == set(RUNS)
    assert len(RUNS) == 3 * 4 * 3


@pytest.mark.parametrize("key", sorted(RUNS))
def test_golden_trajectory_is_reproduced(key):
    traj = simulate(**RUNS[key])
    want = GOLDEN[key]
    assert len(traj.t) == want.shape[0]
    cols = record.COLUMNS
    for name in EXACT:
        np.testing.assert_array_equal(getattr(traj, name), want[:, cols.index(name)],
                                      err_msg=f"{key}: {name}")
    for name in STATE:
        np.testing.assert_allclose(getattr(traj, name), want[:, cols.index(name)],
                                   rtol=1e-6, atol=1e-9, err_msg=f"{key}: {name}")
    assert list(traj.mode) == GOLDEN[key + "|mode"].tolist()
