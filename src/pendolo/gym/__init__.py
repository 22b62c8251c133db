"""Gymnasium environments of the rig (thesis ch. 19): balance and swing-up, single and vector.

Importing this package registers two environments with Gymnasium (docs/learning.md)::

    import gymnasium as gym
    import pendolo.gym

    env = gym.make("pendolo/Balance-v0")                 # or "pendolo/SwingUp-v0"
    envs = gym.make_vec("pendolo/Balance-v0", num_envs=1024,
                        vectorization_mode="vector_entry_point")

Both run the full rig of the simulator (RK4 on the motor, the drive and the cart-pendulum;
quantised encoders; latched limit switches; end stops) through the batch kernel
(:mod:`pendolo.sim.batch`, :mod:`pendolo.gym.kernel`). Gymnasium is needed here only:
``import pendolo`` works without it.
"""

from __future__ import annotations

import gymnasium as gym

__all__ = ["ENVIRONMENTS"]

ENVIRONMENTS = {
    "pendolo/Balance-v0": ("pendolo.gym.envs:BalanceEnv",
                           "pendolo.gym.vector:BalanceVectorEnv"),
    "pendolo/SwingUp-v0": ("pendolo.gym.envs:SwingUpEnv",
                           "pendolo.gym.vector:SwingUpVectorEnv"),
}
"""The environments registered on import: id -> (entry point, vector entry point)."""

for _id, (_entry, _vector) in ENVIRONMENTS.items():
    if _id not in gym.registry:
        gym.register(id=_id, entry_point=_entry, vector_entry_point=_vector)
