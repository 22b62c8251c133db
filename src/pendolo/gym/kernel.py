"""The environments' compiled step: N rigs, one sample period each, in one call.

:func:`step` is the batch simulator's per-rig sample (:func:`pendolo.sim.batch._advance`:
the RK4 of :func:`pendolo.sim.kernel.rk4_step` on each rig's packed constants, the end
stops; :func:`pendolo.sim.batch._encoder` and :func:`pendolo.sim.batch._switches`: the
quantised encoders and the latched, delayed limit switches), followed by what an
environment adds: the observation, the reward, the end of the episode, and the reset of
the rigs whose episode ended (Gymnasium's next-step autoreset). Compiled twice: parallel
over the rigs for the vector environments, serial for a single one (no thread start-up).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from pendolo.sim import batch as _batch
from pendolo.sim import fastsensors as _fastsensors
from pendolo.sim.batch import (
    S_DELAY,
    S_PHASE,
    S_SWITCH,
    S_TPM,
    S_TPR,
    S_XSTOP,
    S_ZERO_PHI,
    S_ZERO_X,
    _advance,
    _encoder,
    _switches,
)
from pendolo.sim.kernel import _cache_safe

__all__ = ["BALANCE", "CONFIG", "N_WORK", "SWINGUP", "step", "step_serial"]

BALANCE, SWINGUP = 0, 1
"""The tasks, by code."""

# a rig's working row: its state, encoders, last counts, duties, sample count
(W_X, W_XD, W_TH, W_THD, W_IA, W_XCELL, W_XCOUNT, W_PCELL, W_PCOUNT, W_XPREV, W_PPREV,
 W_APPLIED, W_LAST, W_K) = range(14)
N_WORK = 14

CONFIG = ("task", "noise", "delay", "fall_ticks", "max_steps", "state_obs", "alive", "phi",
          "x", "duty", "duty_change", "rail")
"""The environment's settings, in the order of the ``config`` row the kernel reads."""
(K_TASK, K_NOISE, K_DELAY, K_FALL, K_MAX, K_STATE, K_ALIVE, K_PHI, K_X, K_DUTY, K_DDUTY,
 K_RAIL) = range(len(CONFIG))


def _read(W: Any, hist: Any, sensors: Any, i: int, k: int, lo: float, hi: float,
          near: bool, normals: Any, noise: float) -> Any:
    """The encoders and switches of rig ``i`` at its sample ``k``: ``(left, right)``."""
    nx, nphi = (normals[i, 0], normals[i, 1]) if noise > 0.0 else (0.0, 0.0)
    phase = sensors[i, S_PHASE]
    _, W[i, W_XCELL], W[i, W_XCOUNT] = _encoder(
        W[i, W_X], sensors[i, S_ZERO_X], sensors[i, S_TPM], phase, noise, nx, 0.0, 0.0,
        W[i, W_XCELL], W[i, W_XCOUNT], False)
    _, W[i, W_PCELL], W[i, W_PCOUNT] = _encoder(
        W[i, W_TH], sensors[i, S_ZERO_PHI], sensors[i, S_TPR], phase, noise, nphi, 0.0, 0.0,
        W[i, W_PCELL], W[i, W_PCOUNT], False)
    return _switches(hist, i, k, int(sensors[i, S_DELAY]), W[i, W_X], lo, hi, near,
                     sensors[i, S_SWITCH])


def _observe(W: Any, sensors: Any, i: int, left: bool, right: bool, T: float,
             state_obs: bool, obs: Any) -> None:
    """Rig ``i``'s observation: ``x, phi, x_dot, phi_dot, left, right`` (docs/learning.md)."""
    if state_obs:
        obs[i, 0], obs[i, 1] = W[i, W_X], W[i, W_TH] - math.pi
        obs[i, 2], obs[i, 3] = W[i, W_XD], W[i, W_THD]
    else:
        m_per_tick, rad_per_tick = 1.0 / sensors[i, S_TPM], 1.0 / sensors[i, S_TPR]
        obs[i, 0] = W[i, W_XCOUNT] * m_per_tick
        obs[i, 1] = W[i, W_PCOUNT] * rad_per_tick
        obs[i, 2] = (W[i, W_XCOUNT] - W[i, W_XPREV]) * m_per_tick / T
        obs[i, 3] = (W[i, W_PCOUNT] - W[i, W_PPREV]) * rad_per_tick / T
    obs[i, 4] = 1.0 if left else 0.0
    obs[i, 5] = 1.0 if right else 0.0


def _state(W: Any, i: int) -> Any:
    """Rig ``i``'s state as the tuple the RK4 steps."""
    return (W[i, W_X], W[i, W_XD], W[i, W_TH], W[i, W_THD], W[i, W_IA])


def _restart(W: Any, hist: Any, i: int, start: Any) -> None:
    """Rig ``i`` at ``start[i]`` with its sample count, encoders and switches forgotten."""
    for j in range(W.shape[1]):
        W[i, j] = 0.0
    for j in range(5):
        W[i, j] = start[i, j]
    for j in range(hist.shape[2]):
        hist[i, 0, j] = 0
        hist[i, 1, j] = 0


def _step(W: Any, hist: Any, C: Any, nsub: Any, h: Any, sensors: Any, T: float,
          config: Any, action: Any, reset: Any, start: Any, normals: Any, obs: Any,
          reward: Any, terminated: Any, truncated: Any, turned: bool) -> None:
    """One step of every rig (module docstring); the outputs are written in place.

    ``turned`` steps the rigs with :func:`pendolo.sim.kernel.rk4_step_turned` (the
    environments' default: it reads the same ticks, tests/gym), else with the
    simulator's :func:`~pendolo.sim.kernel.rk4_step`.

    A rig with ``reset[i]`` starts a new episode from ``start[i]`` instead of stepping:
    its encoders are zeroed there (the calibration), its switches forgotten, its reward 0.
    The rows are indexed, never sliced, inside the loop: a slice per rig and step is
    reference counted, and those counts cost more than the rig's physics.
    """
    task = int(config[K_TASK])
    noise, state_obs = config[K_NOISE], config[K_STATE] != 0.0
    for i in numba.prange(W.shape[0]):
        if reset[i]:
            _restart(W, hist, i, start)
            left, right = _read(W, hist, sensors, i, 0, 0.0, 0.0, False, normals, noise)
            W[i, W_XPREV], W[i, W_PPREV] = W[i, W_XCOUNT], W[i, W_PCOUNT]
            _observe(W, sensors, i, left, right, T, state_obs, obs)
            reward[i] = 0.0
            terminated[i] = truncated[i] = False
            continue
        u = min(max(action[i], -1.0), 1.0)
        if not np.isfinite(u):
            u = 0.0
        applied = W[i, W_APPLIED] if config[K_DELAY] != 0.0 else u
        s, finite, lo, hi, near, stop = _advance(_state(W, i), applied, 0.0, h[i], nsub[i],
                                                 C[i], T, sensors[i, S_XSTOP],
                                                 sensors[i, S_SWITCH], turned)
        if not finite:                     # leave the rig where it was; the episode ends
            s = _state(W, i)
            near = False
        W[i, W_X], W[i, W_XD], W[i, W_TH], W[i, W_THD], W[i, W_IA] = s
        k = int(W[i, W_K]) + 1
        W[i, W_K] = k
        W[i, W_XPREV], W[i, W_PPREV] = W[i, W_XCOUNT], W[i, W_PCOUNT]
        left, right = _read(W, hist, sensors, i, k, lo, hi, near, normals, noise)
        _observe(W, sensors, i, left, right, T, state_obs, obs)
        last = W[i, W_LAST]
        W[i, W_APPLIED] = u
        W[i, W_LAST] = u
        x, phi = s[0], s[2] - math.pi
        cost = (config[K_X] * x * x + config[K_DUTY] * u * u
                + config[K_DDUTY] * (u - last) * (u - last))
        rail = left or right
        if task == BALANCE:
            done = rail or abs(W[i, W_PCOUNT]) > config[K_FALL] or not finite
            r = config[K_ALIVE] - config[K_PHI] * phi * phi - cost
        else:
            done = rail or stop != 0 or not finite
            r = config[K_ALIVE] * 0.5 * (1.0 + math.cos(phi)) - cost
            if rail or stop != 0:
                r -= config[K_RAIL]
        reward[i] = r
        terminated[i] = done
        truncated[i] = not done and k >= config[K_MAX]


try:
    import numba
except ImportError:  # pragma: no cover - numba is a dependency
    raise ImportError("pendolo.gym needs numba") from None

from numba.extending import register_jitable  # noqa: E402

for _part in (_read, _observe, _state, _restart):
    register_jitable(_part)

step = numba.njit(parallel=True, cache=True)(_cache_safe(_step, _batch, _fastsensors))
"""The compiled :func:`_step`, parallel over the rigs."""
step_serial = numba.njit(cache=True)(_cache_safe(_step, _batch, _fastsensors))
"""The compiled :func:`_step`, one thread: the single environment's fast path."""
