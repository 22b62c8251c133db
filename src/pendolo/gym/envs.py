"""The single environments: ``pendolo/Balance-v0`` and ``pendolo/SwingUp-v0``.

One step is one sample period of the rig (5 ms by default): the duty held, the rig
integrated, the encoders and switches read, as :mod:`pendolo.gym.kernel` does for many
rigs; a single environment calls its serial twin with one rig, so a step costs one
compiled call and a few Python lines (docs/learning.md has the figures).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from pendolo.gym.core import (
    Rigs,
    Settings,
    Work,
    duty_of,
    observation_bounds,
    randomized,
    reset_state,
    settings_of,
    start_states,
)

__all__ = ["BalanceEnv", "RigEnv", "SwingUpEnv"]


class RigEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """The rig as a Gymnasium environment; :class:`BalanceEnv` and :class:`SwingUpEnv`
    choose the task. Keyword options as :func:`pendolo.gym.core.settings`."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"],  # noqa: RUF012 (Gymnasium's)
                                "render_fps": 50}
    task = "balance"

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            from pendolo.errors import InputError

            raise InputError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.settings: Settings = settings_of(self.task, options)
        s = self.settings
        self.T_s = s.T_s
        self.metadata = dict(self.metadata, render_fps=round(1.0 / s.T_s))
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        low, high = observation_bounds(s)
        self.observation_space = spaces.Box(low.astype(np.float32), high.astype(np.float32),
                                            dtype=np.float32)
        self._rigs = Rigs(s, 1, 1)
        self._config = s.config()
        self._work = Work(self._rigs)
        self._action = np.zeros(1)
        self._normals = np.zeros((1, 2))
        self._reward = np.zeros(1)
        self._flags = np.zeros((2, 1), dtype=np.bool_)
        self._no = np.zeros(1, dtype=np.bool_)
        self._start = np.zeros((1, 5))           # read only when a rig restarts
        self._yes = np.ones(1, dtype=np.bool_)
        self._frame: Any = None
        self._started = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """A new episode from the task's random start, or from ``options={"state": S}``
        (``x, x_dot, theta, theta_dot, i_a``); the info holds the exact state."""
        super().reset(seed=seed)
        s, rng = self.settings, self.np_random
        rigs = self._rigs
        if s.randomize > 0.0:
            rigs._fill([randomized(s.params, s.randomize, rng)])
            rigs.assign(np.zeros(1, dtype=np.intp), rng)
        given = reset_state(options, 1, s)
        start = (start_states(s, rigs, np.zeros(1, dtype=np.intp), rng) if given is None
                 else given)
        self._started = True
        obs = self._call(self._yes, start)
        return obs, {"state": self.state}

    def step(self, action: Any) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        if not self._started:
            raise RuntimeError(f"{type(self).__name__}.step() before reset()")
        self._action[0] = duty_of(action)
        if self.settings.noise > 0.0:
            self._normals[0] = self.np_random.standard_normal(2)
        obs = self._call(self._no, self._start)
        flags = self._flags
        return obs, float(self._reward[0]), bool(flags[0, 0]), bool(flags[1, 0]), {}

    def _call(self, reset: NDArray[np.bool_], start: Any) -> NDArray[np.float32]:
        rigs, flags = self._rigs, self._flags
        out = np.empty((1, 6), dtype=np.float32)
        self._work.call(True, rigs, self.T_s, self._config, self._action, reset, start,
                        self._normals, out, self._reward, flags[0], flags[1])
        return out[0]

    @property
    def state(self) -> NDArray[np.float64]:
        """The rig's exact state ``[x, x_dot, theta, theta_dot, i_a]`` (a copy)."""
        return self._work.state()[0]

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode; make the environment with "
                            "render_mode='rgb_array'")
            return None
        if self._frame is None:
            from pendolo.viz.frame import RigFrame

            self._frame = RigFrame(self.settings.params)
        what = f"pendolo {self.task}"
        return self._frame.render(*self._work.place(0), self._work.caption(0, self.T_s, what))

    def close(self) -> None:
        if self._frame is not None:
            self._frame.close()
            self._frame = None


class BalanceEnv(RigEnv):
    """Keep the rod up from near upright (docs/learning.md, "The environments").

    The episode terminates when a limit switch is read pressed or the rod's count passes
    the supervisor's fall limit (30 degrees), and is truncated at ``time_limit_s``.
    """

    task = "balance"


class SwingUpEnv(RigEnv):
    """Swing the rod up from hanging at rest (docs/learning.md, "The environments").

    The episode terminates when the cart reaches a limit switch or an end stop, and is
    truncated at ``time_limit_s``.
    """

    task = "swingup"
