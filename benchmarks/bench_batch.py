"""Environment steps per second: pendolo's Gymnasium environments against CartPole, side by side.

- vector: ``gym.make_vec("pendolo/Balance-v0", num_envs=N, vectorization_mode=
  "vector_entry_point")`` (the full rig: RK4 on the motor, drive and cart-pendulum,
  quantised encoders, latched switches, end stops; one parallel compiled call per step)
  against Gymnasium's ``CartPoleVectorEnv`` (Euler, numpy), at N = 1, 1024, 16384;
- single: ``gym.make("pendolo/Balance-v0")`` against ``gym.make("CartPole-v1")``, both
  with the wrappers ``gym.make`` adds, reset when an episode ends.

Both see random actions drawn up front (duty uniform in [-1, 1]; CartPole's 0/1), so the
episodes end and autoreset as in training. The rounds alternate between the two, and the
best round of each counts: the machine is shared. Prints env-steps/s and ours / theirs.
No assertion: machines differ.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

import pendolo.gym  # noqa: F401  (registers the environments)

SIZES = (1, 1024, 16384)
ROUNDS = 5
ROUND_S = 0.4                 # wall time of one round, about


def _vector(env_id: str, n: int, action: Callable[[np.random.Generator, int], Any]
            ) -> Callable[[float], float]:
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
    rng = np.random.default_rng(0)
    actions = [action(rng, n) for _ in range(64)]
    env.reset(seed=0)
    for a in actions[:4]:
        env.step(a)                          # compile, warm up

    def run(seconds: float) -> float:
        t0, k = time.perf_counter(), 0
        while (now := time.perf_counter()) - t0 < seconds:
            for _ in range(8):
                env.step(actions[k & 63])
                k += 1
        return n * k / (now - t0)
    return run


def _single(env_id: str, action: Callable[[np.random.Generator, int], Any]
            ) -> Callable[[float], float]:
    env = gym.make(env_id)
    rng = np.random.default_rng(0)
    actions = [action(rng, 0) for _ in range(64)]
    env.reset(seed=0)

    def run(seconds: float) -> float:
        t0, k = time.perf_counter(), 0
        while (now := time.perf_counter()) - t0 < seconds:
            for _ in range(64):
                _, _, terminated, truncated, _ = env.step(actions[k & 63])
                k += 1
                if terminated or truncated:
                    env.reset()
        return k / (now - t0)
    return run


def _duty(rng: np.random.Generator, n: int) -> Any:
    shape = (n, 1) if n else (1,)
    return rng.uniform(-1.0, 1.0, size=shape).astype(np.float32)


def _push(rng: np.random.Generator, n: int) -> Any:
    return rng.integers(0, 2, size=n) if n else int(rng.integers(0, 2))


def _side_by_side(ours: Callable[[float], float], theirs: Callable[[float], float]
                  ) -> tuple[float, float, list[float]]:
    """Best env-steps/s of each over alternating rounds, and every round's ratio."""
    ours(ROUND_S / 4)
    theirs(ROUND_S / 4)
    a, b = [], []
    for _ in range(ROUNDS):
        a.append(ours(ROUND_S))
        b.append(theirs(ROUND_S))
    return max(a), max(b), [x / y for x, y in zip(a, b, strict=True)]


def main() -> None:
    print("bench_batch: env-steps/s, pendolo/Balance-v0 (full rig) vs Gymnasium's CartPole; "
          f"best of {ROUNDS} alternating rounds")
    for n in SIZES:
        ours, theirs, ratios = _side_by_side(_vector("pendolo/Balance-v0", n, _duty),
                                             _vector("CartPole-v1", n, _push))
        print(f"  vector N = {n:>5}: ours {ours:11.4g}  CartPoleVectorEnv {theirs:11.4g}  "
              f"ours / theirs {ours / theirs:5.2f} (rounds {min(ratios):.2f}-"
              f"{max(ratios):.2f})")
    ours, theirs, ratios = _side_by_side(_single("pendolo/Balance-v0", _duty),
                                         _single("CartPole-v1", _push))
    print(f"  single          : ours {ours:11.4g}  CartPole-v1       {theirs:11.4g}  "
          f"ours / theirs {ours / theirs:5.2f} (rounds {min(ratios):.2f}-{max(ratios):.2f})")


if __name__ == "__main__":
    main()
