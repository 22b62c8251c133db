"""The vector environments: N rigs stepped by one parallel compiled call.

``gym.make_vec("pendolo/Balance-v0", num_envs=N, vectorization_mode="vector_entry_point")``
builds a :class:`BalanceVectorEnv` (``SwingUp-v0``: :class:`SwingUpVectorEnv`). Every
step runs :func:`pendolo.gym.kernel.step` over all the rigs at once, in parallel.

Autoreset is Gymnasium 1.x's default, ``NEXT_STEP`` (as ``CartPoleVectorEnv``): the step
after a rig's episode ended (terminated or truncated) resets that rig instead of stepping
it; it returns the new episode's first observation, reward 0 and neither flag, and the
action given for it is ignored.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from pendolo.errors import InputError
from pendolo.gym.core import (
    Rigs,
    Settings,
    Work,
    duties,
    observation_bounds,
    reset_state,
    settings_of,
    start_states,
)

__all__ = ["BalanceVectorEnv", "RigVectorEnv", "SwingUpVectorEnv"]

SERIAL_MAX = 64
"""Up to this many rigs a step runs on one thread: starting the threads would cost more."""

POOL = 512
"""Randomised rigs drawn per seeded reset with domain randomisation (rows are taken from
them at each autoreset)."""


class RigVectorEnv(VectorEnv[NDArray[np.float32], NDArray[np.float32], Any]):
    """N rigs of one task; options as :func:`pendolo.gym.core.settings`."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"],  # noqa: RUF012 (Gymnasium's)
                                "render_fps": 50, "autoreset_mode": AutoresetMode.NEXT_STEP}
    task = "balance"

    def __init__(self, num_envs: int = 1, render_mode: str | None = None,
                 **options: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) \
                or not 1 <= num_envs <= 1 << 24:
            raise InputError(f"num_envs must be an integer between 1 and {1 << 24}, got "
                             f"{num_envs!r}")
        if render_mode is not None and render_mode != "rgb_array":
            raise InputError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.num_envs = num_envs
        self.render_mode = render_mode
        self.settings: Settings = settings_of(self.task, options)
        s = self.settings
        self.T_s = s.T_s
        self.metadata = dict(self.metadata, render_fps=round(1.0 / s.T_s))
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, num_envs)
        low, high = observation_bounds(s)
        self.single_observation_space = spaces.Box(
            low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self._rigs = Rigs(s, num_envs, min(POOL, num_envs))
        self._config = s.config()
        n = num_envs
        self._work = Work(self._rigs)
        self._normals = np.zeros((n, 2))
        self._start = np.zeros((n, 5))
        self._done = np.zeros(n, dtype=np.bool_)
        self._frames: Any = None
        self._started = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Every rig starts a new episode; ``options={"state": S}`` starts them at ``S``
        (shape ``(num_envs, 5)``: ``x, x_dot, theta, theta_dot, i_a``) instead of the
        task's random start."""
        super().reset(seed=seed)
        rng = self.np_random
        everyone = np.arange(self.num_envs)
        rigs = self._rigs
        if self.settings.randomize > 0.0:
            rigs.draw_pool(rng)
            rigs.assign(everyone, rng)
        given = reset_state(options, self.num_envs, self.settings)
        self._start[:] = (start_states(self.settings, rigs, everyone, rng) if given is None
                          else given)
        self._started = True
        obs, *_ = self._call(np.zeros(self.num_envs), np.ones(self.num_envs, dtype=np.bool_))
        self._done[:] = False
        return obs, {}

    def step(self, actions: Any) -> tuple[NDArray[np.float32], Any, Any, Any, dict[str, Any]]:
        if not self._started:
            raise RuntimeError(f"{type(self).__name__}.step() before reset()")
        duty = duties(actions, self.num_envs)
        restart = self._done
        which = np.flatnonzero(restart)
        if which.size:
            rng = self.np_random
            self._rigs.assign(which, rng)
            self._start[which] = start_states(self.settings, self._rigs, which, rng)
        if self.settings.noise > 0.0:
            self._normals[:] = self.np_random.standard_normal((self.num_envs, 2))
        obs, reward, terminated, truncated = self._call(duty, restart)
        self._done = terminated | truncated
        return obs, reward, terminated, truncated, {}

    def _call(self, duty: NDArray[np.float64], reset: NDArray[np.bool_]) -> Any:
        n, rigs = self.num_envs, self._rigs
        obs = np.empty((n, 6), dtype=np.float32)
        reward = np.empty(n)
        terminated = np.empty(n, dtype=np.bool_)
        truncated = np.empty(n, dtype=np.bool_)
        self._work.call(n <= SERIAL_MAX, rigs, self.T_s, self._config, duty, reset, self._start,
                        self._normals, obs, reward, terminated, truncated)
        return obs, reward, terminated, truncated

    @property
    def state(self) -> NDArray[np.float64]:
        """Every rig's exact state, shape ``(num_envs, 5)`` (a copy)."""
        return self._work.state()

    def render(self) -> tuple[NDArray[np.uint8], ...] | None:
        """Every rig drawn to scale (:class:`pendolo.viz.frame.RigFrame`), one image each."""
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode; make the environments with "
                            "render_mode='rgb_array'")
            return None
        from pendolo.viz.frame import RigFrame

        if self._frames is None:
            self._frames = RigFrame(self.settings.params)
        work, T = self._work, self.T_s
        return tuple(self._frames.render(*work.place(i),
                                         work.caption(i, T, f"pendolo {self.task}, rig {i}"))
                     for i in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        if self._frames is not None:
            self._frames.close()
            self._frames = None


class BalanceVectorEnv(RigVectorEnv):
    """``num_envs`` rigs of ``pendolo/Balance-v0``."""

    task = "balance"


class SwingUpVectorEnv(RigVectorEnv):
    """``num_envs`` rigs of ``pendolo/SwingUp-v0``."""

    task = "swingup"
