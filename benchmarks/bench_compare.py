"""Speed of ``pendolo compare`` against the obvious peer, measured in one run.

1000 random rigs (+-20 %, seed 1) x 10 s of the closed loop after the tap, the built-in
LQG, through

- ours: :func:`pendolo.robustness.compare.compare` (the batch simulator, its compiled twin
  of the LQG, the outcomes of every run);
- the peer: 1000 sequential :func:`pendolo.sim.simulate` calls on the same rigs, with the
  same controller (designed once, for the nominal rig, as compare does) and the same
  outcomes computed from each trajectory.

Both are warmed up first (numba compiles once per process), then timed in alternating
rounds; the best round of each counts (the machine is shared: what slows a round is the
other load, not the code). Prints every round, the ratio of the best, and whether the
two agree on every run's success. No assertion: machines differ.
"""

from __future__ import annotations

import time

from pendolo.controllers.build import build
from pendolo.params import preset
from pendolo.robustness.compare import compare, rig_seeds
from pendolo.robustness.rigs import random_rigs
from pendolo.robustness.sweep import outcome_of
from pendolo.sim import simulate

RIGS, SPREAD, SEED, DURATION, CONTROLLER = 1000, 20.0, 1, 10.0, "lqg"
ROUNDS = 3


def main() -> None:
    params = preset()
    compare(params, [CONTROLLER], rigs=4, seed=SEED, duration=1.0)          # compile
    simulate(params, controller=CONTROLLER, duration=1.0)
    rigs, seeds = random_rigs(params, RIGS, SPREAD, SEED), rig_seeds(SEED, RIGS)
    t_ours, t_peer = [], []
    for k in range(ROUNDS):
        t0 = time.perf_counter()
        ours = compare(params, [CONTROLLER], rigs=RIGS, spread_pct=SPREAD, seed=SEED,
                       duration=DURATION)
        t_ours.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        controller = build(CONTROLLER, params)        # simulate() resets it for each run
        peer = [outcome_of(simulate(p, controller=controller, scenario="tap",
                                    duration=DURATION, seed=s), p)
                for p, s in zip(rigs, seeds, strict=True)]
        t_peer.append(time.perf_counter() - t0)
        print(f"round {k + 1}: compare {t_ours[-1]:6.2f} s, simulate() x {RIGS} "
              f"{t_peer[-1]:6.2f} s", flush=True)
    agree = [o.success for o in ours.outcomes[CONTROLLER]] == [o.success for o in peer]
    print(f"compare, {RIGS} rigs x {DURATION:g} s ({CONTROLLER}), best: {min(t_ours):7.2f} s")
    print(f"{RIGS} sequential simulate() calls, best:     {min(t_peer):7.2f} s")
    print(f"ours / peer: {min(t_peer) / min(t_ours):.1f}x faster; the same successes: {agree}")


if __name__ == "__main__":
    main()
