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


def _read(w: Any, hist: Any, sn: Any, k: int, lo: float, hi: float, near: bool,
          normals: Any, noise: float) -> Any:
    """The encoders and switches of one rig at its sample ``k``: ``(left, right)``."""
    nx, nphi = (normals[0], normals[1]) if noise > 0.0 else (0.0, 0.0)
    _, w[W_XCELL], w[W_XCOUNT] = _encoder(w[W_X], sn[S_ZERO_X], sn[S_TPM], sn[S_PHASE],
                                          noise, nx, 0.0, 0.0, w[W_XCELL], w[W_XCOUNT],
                                          False)
    _, w[W_PCELL], w[W_PCOUNT] = _encoder(w[W_TH], sn[S_ZERO_PHI], sn[S_TPR], sn[S_PHASE],
                                          noise, nphi, 0.0, 0.0, w[W_PCELL], w[W_PCOUNT],
                                          False)
    return _switches(hist, k, int(sn[S_DELAY]), w[W_X], lo, hi, near, sn[S_SWITCH])


def _observe(w: Any, sn: Any, left: bool, right: bool, T: float, state_obs: bool,
             out: Any) -> None:
    """The observation: ``x, phi, x_dot, phi_dot, left, right`` (docs/learning.md)."""
    if state_obs:
        out[0], out[1] = w[W_X], w[W_TH] - math.pi
        out[2], out[3] = w[W_XD], w[W_THD]
    else:
        m_per_tick, rad_per_tick = 1.0 / sn[S_TPM], 1.0 / sn[S_TPR]
        out[0] = w[W_XCOUNT] * m_per_tick
        out[1] = w[W_PCOUNT] * rad_per_tick
        out[2] = (w[W_XCOUNT] - w[W_XPREV]) * m_per_tick / T
        out[3] = (w[W_PCOUNT] - w[W_PPREV]) * rad_per_tick / T
    out[4] = 1.0 if left else 0.0
    out[5] = 1.0 if right else 0.0


def _step(W: Any, hist: Any, C: Any, nsub: Any, h: Any, sensors: Any, T: float,
          config: Any, action: Any, reset: Any, start: Any, normals: Any, obs: Any,
          reward: Any, terminated: Any, truncated: Any) -> None:
    """One step of every rig (module docstring); the outputs are written in place.

    A rig with ``reset[i]`` starts a new episode from ``start[i]`` instead of stepping:
    its encoders are zeroed there (the calibration), its switches forgotten, its reward 0.
    """
    task = int(config[K_TASK])
    noise, state_obs = config[K_NOISE], config[K_STATE] != 0.0
    for i in numba.prange(W.shape[0]):
        w, sn = W[i], sensors[i]
        if reset[i]:
            for j in range(W.shape[1]):
                w[j] = 0.0
            for j in range(5):
                w[j] = start[i, j]
            for j in range(hist.shape[2]):
                hist[i, 0, j] = 0
                hist[i, 1, j] = 0
            left, right = _read(w, hist[i], sn, 0, 0.0, 0.0, False, normals[i], noise)
            w[W_XPREV], w[W_PPREV] = w[W_XCOUNT], w[W_PCOUNT]
            _observe(w, sn, left, right, T, state_obs, obs[i])
            reward[i] = 0.0
            terminated[i] = truncated[i] = False
            continue
        u = min(max(action[i], -1.0), 1.0)
        if not np.isfinite(u):
            u = 0.0
        applied = w[W_APPLIED] if config[K_DELAY] != 0.0 else u
        s = (w[W_X], w[W_XD], w[W_TH], w[W_THD], w[W_IA])
        s, finite, lo, hi, near, stop = _advance(s, applied, 0.0, h[i], nsub[i], C[i], T,
                                                 sn[S_XSTOP], sn[S_SWITCH])
        if not finite:                     # leave the rig where it was; the episode ends
            s = (w[W_X], w[W_XD], w[W_TH], w[W_THD], w[W_IA])
            near = False
        w[W_X], w[W_XD], w[W_TH], w[W_THD], w[W_IA] = s
        k = int(w[W_K]) + 1
        w[W_K] = k
        w[W_XPREV], w[W_PPREV] = w[W_XCOUNT], w[W_PCOUNT]
        left, right = _read(w, hist[i], sn, k, lo, hi, near, normals[i], noise)
        _observe(w, sn, left, right, T, state_obs, obs[i])
        last = w[W_LAST]
        w[W_APPLIED] = u
        w[W_LAST] = u
        x, phi = s[0], s[2] - math.pi
        cost = (config[K_X] * x * x + config[K_DUTY] * u * u
                + config[K_DDUTY] * (u - last) * (u - last))
        rail = left or right
        if task == BALANCE:
            done = rail or abs(w[W_PCOUNT]) > config[K_FALL] or not finite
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

for _part in (_read, _observe):
    register_jitable(_part)

step = numba.njit(parallel=True, cache=True)(_cache_safe(_step))
"""The compiled :func:`_step`, parallel over the rigs."""
step_serial = numba.njit(cache=True)(_cache_safe(_step))
"""The compiled :func:`_step`, one thread: the single environment's fast path."""
