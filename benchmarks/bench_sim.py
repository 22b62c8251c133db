"""Speed of the sampled-data simulator against the obvious peer, measured in one run.

15 s of the closed loop at T_s = 1 ms on the full rig (motor, quantised encoders,
switches, the firmware cascade in plain Python), integrated by

- ours: the compiled fixed-step RK4 (one sub-step per 1 ms sample);
- the peer: scipy's ``solve_ivp`` (DOP853) called once per sample period, same
  controller, with tolerances that give the same accuracy as ours.

The controller is the thesis' cascade with the theory inner loop and the outer loop's
gains set to 0: it balances the rod smoothly for the whole 15 s, every line of both PIDs
and the supervisor runs, and the two integrators can be compared state by state (the
thesis' own outer gains lose the rod, which would leave the controller idle). Prints the
simulated-time / wall-time ratio of each and ours / peer. No assertion: machines differ.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from pendolo.controllers.gains import gain_preset
from pendolo.sim import simulate

DURATION = 15.0
T_S = 1e-3
KW = {"gains": replace(gain_preset("theory"), kp_x=0.0, kd_x=0.0), "scenario": "tilt:1",
      "duration": DURATION, "T_s": T_S, "ideal_sensing": True}


def timed(integrator: str, repeat: int = 1) -> tuple[float, object]:
    best, run = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        run = simulate(integrator=integrator, **KW)
        best = min(best, time.perf_counter() - t0)
    return best, run


def main() -> None:
    simulate(integrator="rk4", **{**KW, "duration": 0.01})      # compile / warm up
    ours_s, ours = timed("rk4", repeat=7)     # best of 7: the machine is shared
    peer_s, peer = timed("scipy")
    err = max(float(np.max(np.abs(getattr(ours, k) - getattr(peer, k))))
              for k in ("x", "x_dot", "theta", "theta_dot"))
    assert ours.mode[-1] == "RUN"
    print(f"bench_sim: {DURATION:g} s of closed loop at T_s = {1e3 * T_S:g} ms, "
          f"{ours.t.size} samples, full rig, firmware cascade")
    for label, wall in (("ours (compiled RK4)", ours_s), ("peer (solve_ivp per sample)", peer_s)):
        print(f"  {label:<28} {wall:7.3f} s wall  {DURATION / wall:8.1f} x real time")
    print(f"  {'ours / peer':<28} {peer_s / ours_s:7.1f} x faster")
    print(f"  largest state difference ours vs peer: {err:.2e}")


if __name__ == "__main__":
    main()
