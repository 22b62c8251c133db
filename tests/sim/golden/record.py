"""Record the golden trajectories that ``tests/sim/test_golden.py`` keeps.

Run from the repository root, on the code whose behaviour is to be kept::

    python tests/sim/golden/record.py tests/sim/golden/golden.npz

Every gain preset x the scenarios tap, tilt:5, pulse:2:0.1 and start, each plain, with
the one-sample delay and with 0.3 ticks of encoder noise: 4 s after the release each.
"""

import sys

import numpy as np

from pendolo.sim import simulate

PRESETS = ("theory", "practical", "tuned")
SCENARIOS = ("tap", "tilt:5", "pulse:2:0.1", "start")
OPTIONS = {"plain": {}, "delay": {"delay": True}, "noise": {"noise": 0.3, "seed": 7}}
DURATION_S = 4.0
COLUMNS = ("t", "x", "x_dot", "theta", "theta_dot", "duty", "x_ticks", "phi_ticks",
           "phi_setpoint_ticks")


def runs():
    """``(key, kwargs)`` of every golden run."""
    for gains in PRESETS:
        for scenario in SCENARIOS:
            for opt, kwargs in OPTIONS.items():
                yield (f"{gains}|{scenario}|{opt}",
                       dict(gains=gains, scenario=scenario, duration=DURATION_S, **kwargs))


def record(path):
    arrays = {}
    for key, kwargs in runs():
        traj = simulate(**kwargs)
        arrays[key] = np.column_stack([getattr(traj, c) for c in COLUMNS])
        arrays[key + "|mode"] = np.array(traj.mode)
    np.savez_compressed(path, **arrays)


if __name__ == "__main__":
    record(sys.argv[1])
