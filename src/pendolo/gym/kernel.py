"""The environments' compiled step: N rigs, one sample period each, in one call.

:func:`step` is the batch simulator's per-rig sample (:func:`pendolo.sim.batch._advance`:
the RK4 of :func:`pendolo.sim.kernel.rk4_step` on each rig's packed constants, the end
stops; :func:`pendolo.sim.batch._encoder` and :func:`pendolo.sim.batch._switches`: the
quantised encoders and the latched, delayed limit switches), followed by what an
environment adds: the observation, the reward, the end of the episode, and the reset of
the rigs whose episode ended (Gymnasium's next-step autoreset). Compiled twice: parallel
over the rigs for the vector environments, serial for a single one (no thread start-up).

On plain rigs (every preset and its randomisations: :func:`pendolo.sim.lanes.plain`) the
RK4 runs first, for every rig at once, in SIMD lanes (:mod:`pendolo.sim.lanes`: four rigs
per instruction), and the per-rig pass then takes the end of the sample from there
(:func:`pendolo.sim.batch._landed`); the rigs' working rows are laid out by field,
``S[W_X, i]``, so that the lanes load four rigs' entries at once.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from pendolo.sim import batch as _batch
from pendolo.sim import fastsensors as _fastsensors
from pendolo.sim import lanes as _lanes_module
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
    _landed,
    _stopped,
    _switches,
)
from pendolo.sim.kernel import _cache_safe
from pendolo.sim.lanes import FASTMATH, lane_row, rk4_lanes

__all__ = ["BALANCE", "CONFIG", "N_RIG_ROW", "N_STATE_ROWS", "RK4_LANES", "RK4_SIMULATOR",
           "RK4_TURNED", "SWINGUP", "lanes", "lanes_serial", "step", "step_serial"]

BALANCE, SWINGUP = 0, 1
"""The tasks, by code."""

RK4_SIMULATOR, RK4_TURNED, RK4_LANES = 0, 1, 2
"""The RK4 a step takes (:func:`_step`), by code."""

# the rigs' work, in two arrays: by field, S[j, i], what the lanes read (the state and
# the duty being applied); by rig, V[i, j], the rest (encoders, last counts, last duty,
# sample count), which the per-rig pass reads together
W_X, W_XD, W_TH, W_THD, W_IA, W_APPLIED = range(6)
N_STATE_ROWS = 6
V_XCELL, V_XCOUNT, V_PCELL, V_PCOUNT, V_XPREV, V_PPREV, V_LAST, V_K = range(8)
N_RIG_ROW = 8

CONFIG = ("task", "noise", "delay", "fall_ticks", "max_steps", "state_obs", "alive", "phi",
          "x", "duty", "duty_change", "rail")
"""The environment's settings, in the order of the ``config`` row the kernel reads."""
(K_TASK, K_NOISE, K_DELAY, K_FALL, K_MAX, K_STATE, K_ALIVE, K_PHI, K_X, K_DUTY, K_DDUTY,
 K_RAIL) = range(len(CONFIG))


def _read(S: Any, V: Any, hist: Any, sensors: Any, i: int, k: int, lo: float, hi: float,
          near: bool, normals: Any, noise: float) -> Any:
    """The encoders and switches of rig ``i`` at its sample ``k``: ``(left, right)``."""
    nx, nphi = normals[i, 0], normals[i, 1]           # read by _encoder only with noise
    phase = sensors[i, S_PHASE]
    _, V[i, V_XCELL], V[i, V_XCOUNT] = _encoder(
        S[W_X, i], sensors[i, S_ZERO_X], sensors[i, S_TPM], phase, noise, nx, 0.0, 0.0,
        V[i, V_XCELL], V[i, V_XCOUNT], False)
    _, V[i, V_PCELL], V[i, V_PCOUNT] = _encoder(
        S[W_TH, i], sensors[i, S_ZERO_PHI], sensors[i, S_TPR], phase, noise, nphi, 0.0, 0.0,
        V[i, V_PCELL], V[i, V_PCOUNT], False)
    return _switches(hist, i, k, int(sensors[i, S_DELAY]), S[W_X, i], lo, hi, near,
                     sensors[i, S_SWITCH])


def _observe(S: Any, V: Any, sensors: Any, i: int, left: bool, right: bool, T: float,
             state_obs: bool, obs: Any) -> None:
    """Rig ``i``'s observation: ``x, phi, x_dot, phi_dot, left, right`` (docs/learning.md)."""
    if state_obs:
        obs[i, 0], obs[i, 1] = S[W_X, i], S[W_TH, i] - math.pi
        obs[i, 2], obs[i, 3] = S[W_XD, i], S[W_THD, i]
    else:
        m_per_tick, rad_per_tick = 1.0 / sensors[i, S_TPM], 1.0 / sensors[i, S_TPR]
        obs[i, 0] = V[i, V_XCOUNT] * m_per_tick
        obs[i, 1] = V[i, V_PCOUNT] * rad_per_tick
        obs[i, 2] = (V[i, V_XCOUNT] - V[i, V_XPREV]) * m_per_tick / T
        obs[i, 3] = (V[i, V_PCOUNT] - V[i, V_PPREV]) * rad_per_tick / T
    obs[i, 4] = left
    obs[i, 5] = right


def _state(S: Any, i: int) -> Any:
    """Rig ``i``'s state as the tuple the RK4 steps."""
    return (S[W_X, i], S[W_XD, i], S[W_TH, i], S[W_THD, i], S[W_IA, i])


def _restart(S: Any, V: Any, hist: Any, i: int, start: Any) -> None:
    """Rig ``i`` at ``start[i]`` with its sample count, encoders and switches forgotten."""
    for j in range(S.shape[0]):
        S[j, i] = 0.0
    for j in range(V.shape[1]):
        V[i, j] = 0.0
    for j in range(5):
        S[j, i] = start[i, j]
    for j in range(hist.shape[2]):
        hist[i, 0, j] = 0
        hist[i, 1, j] = 0


def _duty(action: float) -> float:
    """An action as the duty a rig applies: clipped to [-1, 1], 0 when not a number (two
    returns, not a reassignment, which numba's inliner warns of)."""
    if np.isnan(action):
        return 0.0
    return min(max(action, -1.0), 1.0)


def _lanes(S: Any, nxt: Any, CT: Any, nsub: Any, k: int, h: Any, delay: bool,
           action: Any) -> None:
    """Sub-step ``k`` of every rig's RK4 in SIMD lanes (:func:`pendolo.sim.lanes.rk4_lanes`),
    from ``S``'s state (``k == 0``) or ``nxt``'s into ``nxt``; a rig with fewer sub-steps
    than ``k + 1`` keeps its state. Plain rigs only (:func:`pendolo.sim.lanes.plain`)."""
    src = S if k == 0 else nxt
    for i in numba.prange(action.shape[0]):
        u = _duty(action[i])
        applied = S[W_APPLIED, i] if delay else u
        s = (src[0, i], src[1, i], src[2, i], src[3, i], src[4, i])
        t = rk4_lanes(s, applied, h[i], lane_row(CT, i))
        if k >= nsub[i]:
            t = s
        nxt[0, i], nxt[1, i], nxt[2, i], nxt[3, i], nxt[4, i] = t


def _step(S: Any, V: Any, nxt: Any, hist: Any, C: Any, nsub: Any, h: Any, sensors: Any,
          T: float, config: Any, action: Any, reset: Any, start: Any, normals: Any, obs: Any,
          reward: Any, terminated: Any, truncated: Any, rk4: int) -> None:
    """One step of every rig (module docstring); the outputs are written in place.

    ``S`` and ``V`` are the rigs' work (by field and by rig: ``S[W_X, i]``,
    ``V[i, V_K]``), ``C`` their packed constants. ``rk4`` picks the RK4:
    :data:`RK4_LANES` takes the states :func:`_lanes` left in ``nxt`` (shape ``(5, N)``),
    :data:`RK4_TURNED` steps each rig with :func:`pendolo.sim.kernel.rk4_step_turned`,
    :data:`RK4_SIMULATOR` with the simulator's :func:`~pendolo.sim.kernel.rk4_step` (all
    three read the same ticks, tests/gym).

    A rig with ``reset[i]`` starts a new episode from ``start[i]`` instead of stepping:
    its encoders are zeroed there (the calibration, read without noise), its switches
    forgotten, its reward 0.
    The work is indexed, never sliced, inside the loop: a slice per rig and step is
    reference counted, and those counts cost more than the rig's physics (the one slice,
    ``C[i]``, is the constants' row the per-rig RK4 reads, and the end stop when a rig
    reaches one: the lanes' rigs take it only then, which made their pass 15 % faster).
    """
    task = int(config[K_TASK])
    noise, state_obs = config[K_NOISE], config[K_STATE] != 0.0
    for i in numba.prange(action.shape[0]):
        if reset[i]:
            _restart(S, V, hist, i, start)
            # the calibration's reading, without noise (a restart's, as a reset's)
            left, right = _read(S, V, hist, sensors, i, 0, 0.0, 0.0, False, normals, 0.0)
            V[i, V_XPREV], V[i, V_PPREV] = V[i, V_XCOUNT], V[i, V_PCOUNT]
            _observe(S, V, sensors, i, left, right, T, state_obs, obs)
            reward[i] = 0.0
            terminated[i] = truncated[i] = False
            continue
        u = _duty(action[i])
        if rk4 == RK4_LANES:
            s = (nxt[0, i], nxt[1, i], nxt[2, i], nxt[3, i], nxt[4, i])
            finite, lo, hi, near = _landed(S[W_X, i], S[W_XD, i], s, T, sensors[i, S_SWITCH])
            stop = 0
            if abs(s[0]) >= sensors[i, S_XSTOP]:        # the only rigs that need their row
                s, stop = _stopped(s, C, i, sensors[i, S_XSTOP])
        else:
            applied = S[W_APPLIED, i] if config[K_DELAY] != 0.0 else u
            s, finite, lo, hi, near, stop = _advance(
                _state(S, i), applied, 0.0, h[i], nsub[i], C[i], T, sensors[i, S_XSTOP],
                sensors[i, S_SWITCH], rk4 == RK4_TURNED)
        if not finite:                     # leave the rig where it was; the episode ends
            s = _state(S, i)
            near = False
        S[W_X, i], S[W_XD, i], S[W_TH, i], S[W_THD, i], S[W_IA, i] = s
        k = int(V[i, V_K]) + 1
        V[i, V_K] = k
        V[i, V_XPREV], V[i, V_PPREV] = V[i, V_XCOUNT], V[i, V_PCOUNT]
        left, right = _read(S, V, hist, sensors, i, k, lo, hi, near, normals, noise)
        _observe(S, V, sensors, i, left, right, T, state_obs, obs)
        last = V[i, V_LAST]
        S[W_APPLIED, i] = u
        V[i, V_LAST] = u
        x, phi = s[0], s[2] - math.pi
        cost = (config[K_X] * x * x + config[K_DUTY] * u * u
                + config[K_DDUTY] * (u - last) * (u - last))
        rail = left or right
        if task == BALANCE:
            done = rail or abs(V[i, V_PCOUNT]) > config[K_FALL] or not finite
            tilt = phi - 2.0 * math.pi * np.rint(phi / (2.0 * math.pi))   # within +-pi
            r = config[K_ALIVE] - config[K_PHI] * tilt * tilt - cost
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

# inlined: a call would take and give back the reference count of every array it is
# passed, and with two threads on the same arrays those counts cost more than the step
for _part in (_read, _observe, _state, _restart, _duty):
    register_jitable(inline="always")(_part)

# error_model="numpy": a division is the float's, without the check for a zero divisor
# that Python's rule adds, which would keep the lanes from being vectorised
_SHARED = (_batch, _fastsensors, _lanes_module)
step = numba.njit(parallel=True, cache=True, error_model="numpy")(
    _cache_safe(_step, *_SHARED, tag="_parallel"))
"""The compiled :func:`_step`, parallel over the rigs."""
step_serial = numba.njit(cache=True, error_model="numpy")(_cache_safe(_step, *_SHARED))
"""The compiled :func:`_step`, one thread: the single environment's fast path."""
lanes = numba.njit(parallel=True, cache=True, error_model="numpy", fastmath=set(FASTMATH))(
    _cache_safe(_lanes, *_SHARED, tag="_parallel"))
"""The compiled :func:`_lanes`, parallel over the rigs."""
lanes_serial = numba.njit(cache=True, error_model="numpy", fastmath=set(FASTMATH))(
    _cache_safe(_lanes, *_SHARED))
"""The compiled :func:`_lanes`, one thread."""
