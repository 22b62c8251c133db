"""Many rigs at once: one compiled kernel advances N rigs, each with its own parameters.

The single-run simulator (:class:`~pendolo.sim.sampled.SampledRig`) steps one rig per
Python call. Here the same rig, sample for sample, is advanced for N rigs by one numba
kernel, parallel over the rigs (``prange``): a tuner that scores a gain set on 21 rigs, a
learner that tries a policy on thousands, a Gymnasium vector environment
(:mod:`pendolo.gym`).

What is shared, not retyped
---------------------------
The physics is :func:`pendolo.sim.kernel.rk4_step` on the rig's packed constants (one row
of :func:`~pendolo.physics.layout.pack_many` per rig), which calls the physics modules'
cores (:data:`pendolo.sim.kernel.CORES`); the sub-steps follow
:func:`~pendolo.physics.rig.stable_step` per rig through
:class:`~pendolo.sim.integrate.RigStepper`. Per sample and per rig the kernel does what
:meth:`SampledRig.advance <pendolo.sim.sampled.SampledRig.advance>` does: the duty held
(one sample late with ``delay``), the scenario's force, RK4, the end stops (the inelastic
stop of :func:`pendolo.physics.sensors.end_stop`), then the encoders (whole ticks, edge
jitter, missed edges) and the latched, delayed limit switches of
:mod:`pendolo.sim.fastsensors`.

Closed loop
-----------
:func:`simulate_batch` runs :func:`pendolo.sim.simulate`'s loop for N rigs with compiled
twins of the firmware's control laws inside the supervisor's logic (calibration, fall,
stall and limit-switch faults): the double loop (:class:`~pendolo.controllers.cascade.CascadeLaw`,
its two :class:`~pendolo.controllers.pid.PID` in all three scalings, with the derivative
filter) and the LQG law (:class:`~pendolo.controllers.lqg.LQGLaw`). The twins read their
numbers from the Python controllers themselves (built by
:func:`pendolo.controllers.build`), and the tests hold them to the plain-Python
controllers sample by sample (duty and states within 1e-12 over 10^4 samples, every
scenario). :meth:`BatchRun.trajectory` gives each rig's run as the
:class:`~pendolo.sim.trajectory.Trajectory` :func:`~pendolo.sim.simulate` returns.

Two things differ from :class:`SampledRig` by design: the encoder jitter of rig ``i`` is
drawn up front (``standard_normal((samples, 2))`` from its seed: the same numbers, in the
same order, as the single-run simulator draws them), and a missed edge is drawn by
inverting the binomial distribution with one uniform number per encoder and sample: the
same law, other draws (the single-run simulator interleaves them with the jitter).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pendolo.errors import InputError, SimulationError
from pendolo.params import RigParams, TimingParams, preset
from pendolo.physics.layout import RC, RS, STATE_SIZE, pack_many
from pendolo.physics.rig import H_MAX, rest_state, rig_tap
from pendolo.physics.sensors import TIME_TOL, end_stop_of
from pendolo.sim import fastsensors as _fastsensors
from pendolo.sim.fastsensors import HERMITE_BULGE
from pendolo.sim.fastsensors import swept_range as swept  # compiled too, below
from pendolo.sim.integrate import RigStepper
from pendolo.sim.kernel import _cache_safe, rk4_step, rk4_step_turned
from pendolo.sim.limits import check_run
from pendolo.sim.scenarios import Scenario, parse_scenario
from pendolo.sim.trajectory import Event, Trajectory

__all__ = [
    "MAX_CELLS",
    "MODES",
    "BatchRun",
    "rig_rows",
    "sensor_rows",
    "simulate_batch",
    "supports",
    "swept",
    "switch_delay",
]

Array = NDArray[np.float64]

MODES = ("IDLE", "CALIBRATE", "RUN", "FAULT")
"""The supervisor's modes by code (``BatchRun.mode``)."""
_MODE_NAMES = np.array(MODES, dtype=object)
FAULTS = (None, "limit_switch", "fall", "stall")
"""The fault kinds by code, as :data:`pendolo.controllers.base.FAULT_KINDS` names them."""
MAX_CELLS = 200_000_000
"""Most recorded numbers of one closed-loop batch (rigs x samples x columns): 1.6 GB."""

# sensor row: what the kernel reads of each rig's encoders and switches
S_TPM, S_ZERO_X, S_TPR, S_ZERO_PHI, S_PHASE, S_XSTOP, S_SWITCH, S_DELAY = range(8)
N_SENSOR = 8
# encoder state: the last cell and the count of each encoder
E_XCELL, E_XCOUNT, E_PCELL, E_PCOUNT = range(4)
# supervisor row and state
P_FALL, P_STALL_DUTY, P_STALL_N, P_CAL_N = range(4)
V_MODE, V_FAULT, V_CAL, V_STILL, V_LASTX, V_XZERO, V_PZERO, V_DUTY, V_FAULT_VALUE = range(9)
IDLE, CALIBRATE, RUN, FAULT = range(4)
F_LIMIT, F_FALL, F_STALL = 1, 2, 3
# one PID's row (its folded numbers) and state
(Q_BERK, Q_KC, Q_TAUR, Q_TAUD, Q_TAUF, Q_A, Q_B, Q_OUTMIN, Q_OUTMAX, Q_INMIN, Q_INMAX,
 Q_HASBIAS, Q_BIAS, Q_TS, Q_PEG0) = range(15)
N_PID = 15
W_PREV, W_DMEAS, W_ACC, W_PEG = range(4)
# LQG scalars
G_N, G_KI, G_LIMIT, G_MPT, G_RPT, G_TS = range(6)
CASCADE, LQG = 0, 1
TWINS = ("cascade", "lqg")
"""The laws, by spec name, the closed-loop kernel has compiled twins of."""


# ---------------------------------------------------------------- compiled parts

def _end_stop(s: Any, c: Any, x_stop: float) -> Any:
    """:func:`pendolo.physics.sensors.apply_end_stops` on one rig's state tuple, by the
    stop's one law (:func:`~pendolo.physics.sensors.end_stop_of`). Returns ``(state, hit)``."""
    x, x_d, th, th_d, i_a = s
    x, x_d, th_d, hit = end_stop_of(x, x_d, th, th_d, -x_stop, x_stop, c[RC.M], c[RC.m],
                                    c[RC.L], c[RC.J])
    return (x, x_d, th, th_d, i_a), hit


def _advance(s: Any, u: float, F: float, h: float, n: int, c: Any, T: float,
             x_stop: float, switch_x: float, turned: bool = False) -> Any:
    """One sample period of one rig: RK4, where the cart went, the end stops.

    Returns ``(state, finite, lo, hi, near, stop)``: ``near`` when the cart came close
    enough to a switch for ``(lo, hi)`` (:func:`swept`) to matter, ``stop`` -1/0/+1 for
    an end-stop hit on the left/none/right (as :meth:`SampledRig.advance`). ``turned``
    steps with :func:`pendolo.sim.kernel.rk4_step_turned` (the environments), else with
    the simulator's :func:`~pendolo.sim.kernel.rk4_step`.
    """
    x0, v0 = s[0], s[1]
    for _ in range(n):
        s = rk4_step_turned(s, u, F, h, c) if turned else rk4_step(s, u, F, h, c)
    finite, lo, hi, near = _landed(x0, v0, s, T, switch_x)
    stop = 0
    if abs(s[0]) >= x_stop:
        s, stop = _stopped(s, c[None, :], 0, x_stop)
    return s, finite, lo, hi, near, stop


def _landed(x0: float, v0: float, s: Any, T: float, switch_x: float) -> Any:
    """Where the RK4 took the rig, from ``x0, v0`` to ``s``: ``(finite, lo, hi, near)``
    of :func:`_advance` (the environments' lanes step the RK4 apart,
    :mod:`pendolo.sim.lanes`, and read the end stops' constants only at a stop)."""
    finite = True
    for v in s:
        if not np.isfinite(v):
            finite = False
    x1, v1 = s[0], s[1]
    lo = hi = x1
    near = max(abs(x0), abs(x1)) + HERMITE_BULGE * T * (abs(v0) + abs(v1)) >= switch_x
    if near:
        lo, hi = swept(x0, v0, x1, v1, T)
    return finite, lo, hi, near


def _stopped(s: Any, C: Any, i: int, x_stop: float) -> Any:
    """The end stops on rig ``i``'s state at or beyond one (``|x| >= x_stop``; ``C[i]`` its
    constants): ``(state, stop)``, ``stop`` -1/0/+1 for a hit on the left/none/right. The
    row is taken here, not by the caller: a slice in the caller's loop, even in a branch
    taken at a stop only, costs the environments' pass a fifth of its time."""
    x1 = s[0]
    s, hit = _end_stop(s, C[i], x_stop)
    return s, (-1 if x1 < 0.0 else 1) if hit else 0


def _binomial(n: int, p: float, u: float) -> int:
    """The binomial(n, p) draw whose CDF first reaches ``u`` (inversion)."""
    if n <= 0 or p <= 0.0:
        return 0
    ratio = p / (1.0 - p)
    term = (1.0 - p) ** n
    cdf = term
    k = 0
    while u > cdf and k < n:
        term = term * (n - k) / (k + 1) * ratio
        k += 1
        cdf += term
    return k


def _encoder(position: float, zero: float, scale: float, phase: float, noise: float,
             normal: float, miss: float, uniform: float, cell: float, count: float,
             ideal: bool) -> Any:
    """One encoder read (:mod:`pendolo.sim.fastsensors`): ``(ticks, cell, count)``."""
    u = (position - zero) * scale
    if ideal:
        return u, cell, count
    if noise > 0.0:
        u += noise * normal
    new = np.floor(u + phase)
    crossed = new - cell
    if miss > 0.0 and crossed != 0.0:
        missed = _binomial(int(abs(crossed)), miss, uniform)
        crossed -= missed if crossed > 0.0 else -missed
    count += crossed
    return count, new, count


def _switches(hist: Any, i: int, k: int, d: int, x: float, lo: float, hi: float,
              near: bool, switch_x: float) -> Any:
    """Both limit switches as the board reads them at sample ``k``: ``(left, right)``.

    A contact (the cart at or beyond the switch now, or on its way since the last sample)
    is read ``d`` samples later: :mod:`pendolo.sim.fastsensors`' latch with a delay of
    ``switch_debounce`` is, on a sample grid, a delay line of ``d`` samples
    (:func:`switch_delay`). ``hist[i]`` holds rig ``i``'s last ``d + 1`` contacts of each
    switch (indexed, not sliced: a slice per rig and sample costs more than the read).
    """
    width = hist.shape[2]
    slot = k % width
    hist[i, 0, slot] = x <= -switch_x or (near and lo <= -switch_x)
    hist[i, 1, slot] = x >= switch_x or (near and hi >= switch_x)
    back = (k - d) % width
    if k < d:
        return False, False
    return hist[i, 0, back] != 0, hist[i, 1, back] != 0


def _pid(p: Any, w: Any, pv: float, sp: float) -> float:
    """:meth:`pendolo.controllers.pid.PID.update` (AUTO mode): its two forms."""
    lo, hi = p[Q_OUTMIN], p[Q_OUTMAX]
    if p[Q_BERK] == 0.0:
        error = sp - pv
        acc = w[W_ACC] + p[Q_TAUR] * error
        acc = hi if acc > hi else (lo if acc < lo else acc)
        d_meas = pv - w[W_PREV]
        if p[Q_TAUF] > 0.0:
            d_meas = p[Q_A] * w[W_DMEAS] + p[Q_B] * d_meas
        w[W_DMEAS] = d_meas
        out = p[Q_KC] * error + acc - (p[Q_TAUD] * d_meas)
        out = hi if out > hi else (lo if out < lo else out)
        w[W_ACC] = acc
        w[W_PREV] = pv
        return out
    span_in = p[Q_INMAX] - p[Q_INMIN]
    span = hi - lo
    spv = (pv - p[Q_INMIN]) / span_in
    spv = 1.0 if spv > 1.0 else (0.0 if spv < 0.0 else spv)
    ssp = (sp - p[Q_INMIN]) / span_in
    ssp = 1.0 if ssp > 1.0 else (0.0 if ssp < 0.0 else ssp)
    error = ssp - spv
    if not (w[W_PEG] >= 1 and error > 0) and not (w[W_PEG] <= 0 and error < 0):
        w[W_ACC] += error
    sprev = (w[W_PREV] - p[Q_INMIN]) / span_in
    sprev = 1.0 if sprev > 1.0 else (0.0 if sprev < 0.0 else sprev)
    d_meas = (spv - sprev) / p[Q_TS]
    if p[Q_TAUF] > 0.0:
        d_meas = p[Q_A] * w[W_DMEAS] + p[Q_B] * d_meas
    w[W_DMEAS] = d_meas
    bias = (p[Q_BIAS] - lo) / span if p[Q_HASBIAS] != 0.0 else 0.0
    out_n = bias + p[Q_KC] * (error + (p[Q_TAUR] * w[W_ACC]) - (p[Q_TAUD] * d_meas))
    out_n = 1.0 if out_n > 1.0 else (0.0 if out_n < 0.0 else out_n)
    w[W_PEG] = out_n
    w[W_PREV] = pv
    out = (out_n * span) + lo
    return hi if out > hi else (lo if out < lo else out)


def _law_reset(pids: Any, pid_state: Any, x_hat: Any, extra: Any, tel: Any) -> None:
    """The law's ``reset()``: every memory and its telemetry back to zero (Berk's pegging
    memory to its start)."""
    for j in range(pid_state.shape[0]):
        for q in range(pid_state.shape[1]):
            pid_state[j, q] = 0.0
        pid_state[j, W_PEG] = pids[j, Q_PEG0]
    for j in range(x_hat.shape[0]):
        x_hat[j] = 0.0
    extra[0] = 0.0      # LQG's z
    extra[1] = 0.0      # LQG's last duty
    for j in range(tel.shape[0]):
        tel[j] = 0.0


def _run(v: Any, sp: Any, law: int, pp: Any, pid_state: Any, g: Any, A: Any, B: Any, M: Any,
         K: Any, C: Any, x_hat: Any, pred: Any, extra: Any, tel: Any, x_ticks: float,
         phi_ticks: float) -> float:
    """One sample in RUN (``Supervisor._run``): the fall and stall checks, then the law."""
    x = x_ticks - v[V_XZERO]
    phi = phi_ticks - v[V_PZERO]
    if abs(phi) > sp[P_FALL]:
        v[V_MODE] = FAULT
        v[V_FAULT] = F_FALL
        v[V_FAULT_VALUE] = abs(phi)
        return 0.0
    if abs(v[V_DUTY]) >= sp[P_STALL_DUTY] and x_ticks == v[V_LASTX]:
        v[V_STILL] += 1.0
        if v[V_STILL] >= sp[P_STALL_N]:
            v[V_LASTX] = x_ticks
            v[V_MODE] = FAULT
            v[V_FAULT] = F_STALL
            v[V_FAULT_VALUE] = v[V_STILL]
            return 0.0
    else:
        v[V_STILL] = 0.0
    v[V_LASTX] = x_ticks
    if law == CASCADE:
        phi_sp = _pid(pp[0], pid_state[0], x, 0.0)
        tel[0] = phi_sp
        return _pid(pp[1], pid_state[1], phi, phi_sp)
    duty = _lqg_step(g, A, B, M, K, C, x_hat, pred, extra, x, phi)
    n = int(g[G_N])
    for j in range(n):
        tel[j] = x_hat[j]
    if g[G_KI] != 0.0:
        tel[n] = extra[0]
    return duty


def _lqg_step(g: Any, A: Any, B: Any, M: Any, K: Any, C: Any, x_hat: Any, pred: Any,
              extra: Any, x: float, phi: float) -> float:
    """:meth:`pendolo.controllers.lqg.LQGLaw.step`, its loops in its order."""
    n = int(g[G_N])
    u = extra[1]
    for i in range(n):
        s = B[i] * u
        for j in range(n):
            s = s + A[i, j] * x_hat[j]
        pred[i] = s
    e_x = x * g[G_MPT]
    e_phi = phi * g[G_RPT]
    for j in range(n):
        e_x = e_x - C[0, j] * pred[j]
        e_phi = e_phi - C[1, j] * pred[j]
    v = 0.0 - g[G_KI] * extra[0]
    for i in range(n):
        value = pred[i] + M[i, 0] * e_x + M[i, 1] * e_phi
        x_hat[i] = value
        v = v - K[i] * value
    limit = g[G_LIMIT]
    if v > limit:
        u = limit
    elif v < -limit:
        u = -limit
    else:
        u = v
        if g[G_KI] != 0.0:
            extra[0] = extra[0] + g[G_TS] * x_hat[0]
    extra[1] = u
    return u


def _closed_loop(C: Any, nsub: Any, h: Any, T: float, samples: Any, start_k: Any,
                 release_after: Any,
                 released: Any, pulse: Any, delay: Any, noise: Any, normals: Any, miss: Any,
                 uniforms: Any, ideal: bool, sensors: Any, sup: Any, code: Any, pids: Any,
                 lqg: Any, lqg_A: Any, lqg_B: Any, lqg_M: Any, lqg_K: Any, lqg_C: Any,
                 hist: Any, rec_s: Any, rec_u: Any, rec_ticks: Any, rec_sw: Any,
                 rec_mode: Any, rec_stop: Any, rec_tel: Any, sup_state: Any,
                 bad: Any) -> None:
    """:func:`pendolo.sim.simulate`'s loop for every rig (module docstring), in parallel."""
    for i in numba.prange(C.shape[0]):
        c, sn, sp, pp, g = C[i], sensors[i], sup[i], pids[i], lqg[i]
        v = sup_state[i]
        pid_state = np.zeros((2, 4))
        x_hat = np.zeros(lqg_K.shape[1])
        pred = np.zeros(lqg_K.shape[1])
        extra = np.zeros(2)
        enc = np.zeros(4)
        tel = np.zeros(rec_tel.shape[2])
        law = code[i]
        _law_reset(pp, pid_state, x_hat, extra, tel)
        v[V_MODE] = IDLE
        d = int(sn[S_DELAY])
        s = (0.0, 0.0, math.pi, 0.0, 0.0)
        held = True
        applied = 0.0
        release_k = start_k[i] + release_after[i]
        K = samples[i]
        pulse_end = release_k * T + pulse[i, 1]
        lo = hi = 0.0
        near = False
        for k in range(K):
            t = k * T
            # the sensors at sample k (SampledRig._measure)
            nx = normals[i, k, 0] if noise[i] > 0.0 else 0.0
            nphi = normals[i, k, 1] if noise[i] > 0.0 else 0.0
            ux = uniforms[i, k, 0] if miss[i] > 0.0 else 0.0
            uphi = uniforms[i, k, 1] if miss[i] > 0.0 else 0.0
            x_ticks, enc[E_XCELL], enc[E_XCOUNT] = _encoder(
                s[0], sn[S_ZERO_X], sn[S_TPM], sn[S_PHASE], noise[i], nx, miss[i], ux,
                enc[E_XCELL], enc[E_XCOUNT], ideal)
            phi_ticks, enc[E_PCELL], enc[E_PCOUNT] = _encoder(
                s[2], sn[S_ZERO_PHI], sn[S_TPR], sn[S_PHASE], noise[i], nphi, miss[i], uphi,
                enc[E_PCELL], enc[E_PCOUNT], ideal)
            left, right = _switches(hist, i, k, d, s[0], lo, hi, near, sn[S_SWITCH])
            # the supervisor and the law (Supervisor.step)
            duty = 0.0
            mode = int(v[V_MODE])
            if mode == IDLE:
                if k == start_k[i]:
                    v[V_MODE] = CALIBRATE
                    v[V_CAL] = 0.0
            elif mode == FAULT:
                pass
            elif left or right:
                v[V_MODE] = FAULT
                v[V_FAULT] = F_LIMIT
                v[V_FAULT_VALUE] = (-1.0 if left else 1.0) * (1.0 + mode)
            elif mode == CALIBRATE:
                v[V_CAL] += 1.0
                if v[V_CAL] >= sp[P_CAL_N]:
                    v[V_XZERO], v[V_PZERO] = x_ticks, phi_ticks
                    v[V_LASTX] = x_ticks
                    v[V_STILL] = 0.0
                    _law_reset(pp, pid_state, x_hat, extra, tel)
                    v[V_MODE] = RUN
            else:
                duty = _run(v, sp, law, pp, pid_state, g, lqg_A[i], lqg_B[i], lqg_M[i],
                            lqg_K[i], lqg_C[i], x_hat, pred, extra, tel, x_ticks, phi_ticks)
            v[V_DUTY] = duty
            if rec_tel.shape[1] > 0:                 # the telemetry is recorded
                for j in range(tel.shape[0]):
                    rec_tel[i, k, j] = tel[j]
            for q in range(STATE_SIZE):
                rec_s[i, k, q] = s[q]
            rec_u[i, k] = duty
            rec_ticks[i, k, 0], rec_ticks[i, k, 1] = x_ticks, phi_ticks
            rec_sw[i, k, 0], rec_sw[i, k, 1] = left, right
            rec_mode[i, k] = int(v[V_MODE])
            if k == K - 1:
                break
            # the rig over the period (SampledRig.advance)
            near = False
            if held and k >= release_k:
                held = False
                s = (released[i, 0], released[i, 1], released[i, 2], released[i, 3],
                     released[i, 4])
            if not held:
                u = applied if delay[i] else duty
                force = pulse[i, 0] if t < pulse_end - 1e-12 else 0.0
                s, finite, lo, hi, near, stop = _advance(
                    s, u, force, h[i], nsub[i], c, T, sn[S_XSTOP], sn[S_SWITCH])
                if not finite:
                    bad[i] = k
                    break
                rec_stop[i, k + 1] = stop
            applied = duty


# ---------------------------------------------------------------- compilation

_JITABLE = (swept, _end_stop, _advance, _landed, _stopped, _binomial, _encoder, _switches, _pid,
            _law_reset, _run, _lqg_step)
"""The kernel's parts, callable from compiled code (the gym environments' kernels too)."""

try:
    import numba
    from numba.extending import register_jitable
except ImportError:  # pragma: no cover - numba is a dependency
    raise ImportError("pendolo.sim.batch needs numba") from None

_INLINED = (_landed, _switches, _run, _lqg_step)
"""The parts numba copies into the kernel instead of calling, every sample: a call passes
each array it takes (the law's matrices and memories, the switches' history) with its
reference count taken and given back, which cost the closed loop a sixth of its time."""

for _part in _JITABLE:
    register_jitable(inline="always" if _part in _INLINED else "never")(_part)

# swept_range lives in fastsensors: hashed too, so an edit of it compiles afresh
closed_loop = numba.njit(parallel=True, cache=True)(_cache_safe(_closed_loop, _fastsensors))
"""The compiled :func:`_closed_loop`."""


# ---------------------------------------------------------------- the rows

def switch_delay(debounce: float, T_s: float) -> int:
    """Samples between a switch's contact and the board reading it, ``d``.

    :mod:`pendolo.sim.fastsensors` reads a contact of sample ``j`` at the first sample
    ``k`` with ``j T_s <= k T_s - debounce + TIME_TOL``, so ``d`` is the least whole
    number with ``d T_s >= debounce - TIME_TOL``.

    Examples
    --------
    >>> switch_delay(0.005, 0.005), switch_delay(0.0, 0.005), switch_delay(0.012, 0.005)
    (1, 0, 3)
    """
    d = 0
    while d * T_s < debounce - TIME_TOL:
        d += 1
    return d


def sensor_rows(params: Sequence[RigParams], T_s: float, *, phase: float = 0.5) -> Array:
    """What the kernels read of each rig's encoders and switches, one row per rig."""
    rows = np.empty((len(params), N_SENSOR))
    for i, p in enumerate(params):
        s = p.sensors
        rows[i] = (s.ticks_per_m, 0.0, s.ticks_per_rad, math.pi, phase, s.x_stop, s.switch_x,
                   switch_delay(s.switch_debounce, T_s))
    return rows


def rig_rows(params: Sequence[RigParams], T_s: float, *, bridge: str = "brake",
             h_max: float = H_MAX) -> tuple[Array, NDArray[np.int64], Array]:
    """The packed constants, the RK4 sub-steps per sample and their size, per rig.

    The sub-steps are :class:`~pendolo.sim.integrate.RigStepper`'s: at most ``h_max``
    and within :func:`~pendolo.physics.rig.stable_step` (which refuses a rig too stiff).
    """
    steppers = [RigStepper(p, T_s, bridge=bridge, h_max=h_max) for p in params]
    return (pack_many(params, bridge=bridge),
            np.array([s.substeps for s in steppers], dtype=np.int64),
            np.array([s.h for s in steppers], dtype=float))


def supports(spec: str) -> bool:
    """Whether the batch has a compiled twin of the law ``spec`` names (``cascade``, ``lqg``).

    Examples
    --------
    >>> supports("cascade:tuned"), supports("lqg"), supports("policy:p.npz")
    (True, True, False)
    """
    from pendolo.controllers.build import parse_spec

    return parse_spec(spec)[0] in TWINS


def _per_rig(name: str, value: Any, n: int) -> list[Any]:
    """``value`` for every rig: one value, or a sequence of ``n``."""
    if isinstance(value, str) or not isinstance(value, Sequence | np.ndarray):
        return [value] * n
    values = list(value)
    if len(values) != n:
        raise InputError(f"{name} must be one value or one per rig ({n}), got {len(values)}")
    return values


def _pid_row(pid: Any) -> list[float]:
    """A :class:`~pendolo.controllers.pid.PID`'s numbers, as its compiled twin reads them."""
    from pendolo.controllers.pid import AUTO

    if pid.mode != AUTO:
        raise InputError("the batch runs PIDs in AUTO mode only, got one in MANUAL")
    Kc, tauR, tauD = pid.folded
    a, b = type(pid)._filter_coefficients(pid.tau_f, pid.T_s)
    lo, hi = pid.output_limits
    in_lo, in_hi = pid.input_limits or (0.0, 1.0)
    bias = pid.bias
    start = 0.0 if bias is None else bias               # PID.reset: the output is 0
    berk = pid.scaling == "berk"
    return [1.0 if berk else 0.0, Kc, tauR, tauD, pid.tau_f, a, b, lo, hi, in_lo, in_hi,
            0.0 if bias is None else 1.0, 0.0 if bias is None else bias, pid.T_s,
            (start - lo) / (hi - lo) if berk else 0.0]


@dataclass(frozen=True)
class _Laws:
    """The controllers' numbers, arrays of one row per rig, for :func:`closed_loop`."""

    sup: Array
    code: NDArray[np.int64]
    pids: Array
    lqg: Array
    A: Array
    B: Array
    M: Array
    K: Array
    C: Array
    telemetry: list[list[str]]
    fall_deg: list[float]


def _laws(controllers: Sequence[Any]) -> _Laws:
    """Read each Supervisor's checks and its law's numbers (cascade or LQG)."""
    from pendolo.controllers.base import Law
    from pendolo.controllers.cascade import CascadeLaw
    from pendolo.controllers.lqg import LQGLaw
    from pendolo.controllers.supervisor import Supervisor

    n = len(controllers)
    width = max([law.n for law in (c.law for c in controllers) if isinstance(law, LQGLaw)],
                default=0)
    out = _Laws(np.zeros((n, 4)), np.zeros(n, dtype=np.int64), np.zeros((n, 2, N_PID)),
                np.zeros((n, 6)), np.zeros((n, width, width)), np.zeros((n, width)),
                np.zeros((n, width, 2)), np.zeros((n, width)), np.zeros((n, 2, width)), [], [])
    for i, ctl in enumerate(controllers):
        if not isinstance(ctl, Supervisor):
            raise InputError(f"controllers[{i}] must be a Supervisor (pendolo.controllers."
                             f"build), got {type(ctl).__name__}")
        law = ctl.law
        if type(law).fallen is not Law.fallen:
            raise InputError(f"controllers[{i}]: the batch knows the supervisor's own fall "
                             f"check only; {type(law).__name__} has its own")
        out.sup[i] = (ctl.fall_limit_ticks, ctl.stall_duty, ctl.stall_samples,
                      ctl.calibration_samples)
        out.fall_deg.append(ctl.fall_limit_deg)
        if type(law) is CascadeLaw:
            out.code[i] = CASCADE
            out.pids[i, 0] = _pid_row(law.pid_x)
            out.pids[i, 1] = _pid_row(law.pid_phi)
            out.telemetry.append(["phi_setpoint_ticks"])
        elif type(law) is LQGLaw:
            k = law.n
            out.code[i] = LQG
            out.lqg[i] = (k, law.K_i, law.duty_limit, law.m_per_tick, law.rad_per_tick,
                          law.T_s)
            out.A[i, :k, :k], out.B[i, :k], out.M[i, :k] = law.A, law.B, law.M
            out.K[i, :k], out.C[i, :, :k] = law.K, law.C
            out.telemetry.append(list(law.telemetry))
        else:
            raise InputError(f"controllers[{i}]: the batch has compiled twins of CascadeLaw "
                             f"and LQGLaw, got {type(law).__name__}")
    return out


# ---------------------------------------------------------------- the result

@dataclass
class BatchRun:
    """N closed-loop runs: the samples of every rig, side by side.

    Arrays are ``(rigs, samples)`` unless said otherwise; sample ``k`` is at ``t[k]``. Rigs
    whose scenarios start later run longer (``start`` idles 0.2 s): rig ``i``'s run is its
    first ``samples[i]`` samples, :meth:`trajectory` cuts it there.
    """

    t: Array
    state: Array
    """``(rigs, samples, 5)``: the rig's state, ``x, x_dot, theta, theta_dot, i_a`` [SI]
    (:data:`pendolo.physics.layout.RS`; ``i_a`` is a current only where :attr:`inductive`)."""
    duty: Array
    ticks: Any
    """``(rigs, samples, 2)``: the counts the controller read, cart and rod."""
    switches: NDArray[np.bool_]
    """``(rigs, samples, 2)``: the limit switches as read, left and right."""
    mode: NDArray[np.int8]
    """The supervisor's mode after the sample, a code into :data:`MODES`."""
    end_stop: NDArray[np.int8]
    """-1/+1: the cart hit the left/right stop in the period ending at the sample."""
    telemetry: Array
    """``(rigs, samples, width)``: each law's telemetry (names in :attr:`telemetry_names`);
    ``(rigs, 0, width)`` when it was not recorded."""
    telemetry_names: list[list[str]]
    fault: list[str | None]
    """Each rig's fault kind at the end (``None``: none)."""
    fault_detail: list[str | None]
    release_t: Array
    """Each rig's release [s]: where its metrics start."""
    samples: NDArray[np.int64]
    """Each rig's samples: its run is the first ``samples[i]`` (the rest is padding)."""
    meta: list[dict[str, Any]]
    inductive: NDArray[np.bool_]
    """Whether each rig's motor has an inductance (``L_a > 0``): its current is a state."""

    @property
    def rigs(self) -> int:
        return int(self.duty.shape[0])

    def final_modes(self) -> list[str]:
        """Each rig's supervisor mode at the end of its run (:data:`MODES`)."""
        last = self.mode[np.arange(self.rigs), self.samples - 1]
        return [str(name) for name in _MODE_NAMES[last]]

    def trajectory(self, i: int, *, events: bool = True) -> Trajectory:
        """Rig ``i``'s run as :func:`pendolo.sim.simulate` returns it, events included.

        ``events=False`` leaves the events out (an empty list): the same series and
        metrics for a sweep that reads only those, without replaying the recorder.
        """
        from pendolo.sim.engine import _Recorder

        n = int(self.samples[i])
        release_t = float(self.release_t[i])
        first_moving = round(release_t / self.meta[i]["T_s"]) + 1    # after the release
        names = self.telemetry_names[i]
        rec = _Recorder(tuple(names))
        mode = self.mode[i, :n]
        modes = _MODE_NAMES[mode].tolist()
        fault_k = _first_fault(mode)
        rec.mode = "IDLE"
        t, duty = self.t[:n], self.duty[i, :n]
        sw, stops = self.switches[i, :n], self.end_stop[i, :n]
        for k in _moments(duty, mode, sw, stops, first_moving) if events else ():
            if k == first_moving:
                rec.events.append(Event("release", float(t[k - 1]), self.meta[i]["scenario"]))
            if stops[k]:
                rec.rig_events([Event("end_stop", float(t[k]), "left" if stops[k] < 0
                                      else "right")])
            faulted = fault_k is not None and k >= fault_k
            rec.observe(float(t[k]), bool(sw[k, 0]), bool(sw[k, 1]), modes[k],
                        self.fault[i] if faulted else None,
                        self.fault_detail[i] if faulted else None, float(duty[k]))
        t_last = float(t[-1])
        open_spans = set(rec._last.values())
        kept = [replace(e, t_end=t_last) if j in open_spans and e.t_end is None else e
                for j, e in enumerate(rec.events)]
        s_, ticks = self.state[i, :n], self.ticks[i, :n]
        tel = ({name: self.telemetry[i, :n, j].copy() for j, name in enumerate(names)}
               if self.telemetry.shape[1] else {})
        return Trajectory(t=t.copy(), x=s_[:, 0].copy(), x_dot=s_[:, 1].copy(),
                          theta=s_[:, 2].copy(), theta_dot=s_[:, 3].copy(),
                          duty=duty.copy(), x_ticks=ticks[:, 0].copy(),
                          phi_ticks=ticks[:, 1].copy(), telemetry=tel, mode=modes,
                          i_a=s_[:, RS.i_a].copy() if self.inductive[i] else None,
                          events=kept, disturbance_t=release_t, meta=dict(self.meta[i]))


def _moments(duty: Array, mode: NDArray[np.int8], switches: NDArray[np.bool_],
             stops: NDArray[np.int8], release: int) -> list[int]:
    """The samples at which the recorder has something to note.

    Elsewhere nothing changed since the sample before (no contact then or now, the same
    saturation and mode), and ``_Recorder.observe`` returns at once.
    """
    from pendolo.sim.engine import SATURATION

    sat = np.where(duty >= SATURATION, 1, np.where(duty <= -SATURATION, -1, 0))
    contact = (stops != 0) | switches[:, 0] | switches[:, 1]
    moment = np.ones(duty.size, dtype=bool)
    moment[1:] = (sat[1:] != sat[:-1]) | (mode[1:] != mode[:-1]) | contact[1:] | contact[:-1]
    if 0 <= release < duty.size:
        moment[release] = True
    return np.flatnonzero(moment).tolist()


def _first_fault(modes: NDArray[np.int8]) -> int | None:
    hits = np.flatnonzero(modes == FAULT)
    return int(hits[0]) if hits.size else None


def _detail(kind: int, value: float, fall_deg: float, limit: float, ideal: bool,
            stall_duty: float) -> tuple[str | None, str | None]:
    """The fault's kind and the Supervisor's one-line detail for it."""
    name = FAULTS[kind]
    if kind == F_LIMIT:
        side = "left" if value < 0 else "right"
        return name, (f"limit switch: {side} end of the rail reached in "
                      f"{MODES[int(abs(value)) - 1]}")
    if kind == F_FALL:
        shown = repr(value) if ideal else repr(int(value))
        return name, f"fall: |phi| = {shown} ticks > {limit:.1f} ticks ({fall_deg:g} deg)"
    if kind == F_STALL:
        return name, (f"stall: cart count unchanged for {int(value)} samples at "
                      f"|duty| >= {stall_duty:g}")
    return None, None


# ---------------------------------------------------------------- the driver

def _samples(release_t: float, duration: float, T: float) -> int:
    """Samples of a run released at ``release_t``: to the last one at or before
    ``release_t + duration`` (:func:`pendolo.sim.simulate`'s loop: the first ``k`` with
    ``k T`` not below the end, plus one).

    The division lands on that ``k`` or next to it; the two loops settle it by the very
    comparison the simulator's loop makes, so the count is the same to the sample.
    """
    end = release_t + duration - 1e-9
    k = max(0, math.ceil(end / T))
    while k > 0 and (k - 1) * T >= end:
        k -= 1
    while k * T < end:
        k += 1
    return k + 1


def _start_sample(sc: Scenario, T: float) -> int:
    """The sample at which START is pressed (``SampledRig._measure``)."""
    k = 0
    while k * T < sc.idle_s - 1e-12:
        k += 1
    return k


def simulate_batch(params: Sequence[RigParams] | RigParams | None = None, *,
                   controller: str | Sequence[Any] = "cascade:tuned",
                   scenario: str | Scenario | Sequence[str | Scenario] = "tap",
                   duration: float = 10.0,
                   T_s: float | None = None, noise: float | Sequence[float] = 0.0,
                   miss_probability: float | Sequence[float] = 0.0,
                   delay: bool | Sequence[bool] = False, ideal_sensing: bool = False,
                   bridge: str = "brake", seed: int | Sequence[int] = 0,
                   h_max: float = H_MAX, telemetry: bool = True) -> BatchRun:
    """:func:`pendolo.sim.simulate` for many rigs at once, on the compiled kernel.

    Parameters
    ----------
    params : RigParams or sequence of RigParams, optional
        The rigs, one run each (default: the ``thesis`` preset, once).
    controller : str or sequence of Supervisor
        A spec (``cascade:tuned``, ``lqg``, ...; built for each rig) or one ready
        controller per rig; the batch reads their numbers and runs compiled twins.
    duration, T_s, ideal_sensing, bridge
        As :func:`pendolo.sim.simulate`, the same for every rig; every rig must have
        ``T_s`` (the first rig's ``timing.T_s`` by default).
    scenario, noise, miss_probability, delay, seed
        As :func:`pendolo.sim.simulate`: one value, or one per rig.
    h_max : float
        Largest RK4 sub-step [s] (:data:`~pendolo.physics.rig.H_MAX` as the simulator).
    telemetry : bool
        Record each law's telemetry (the cascade's setpoint, the LQG's estimate). False
        leaves it out, and the trajectories' ``telemetry`` empty: a sweep that reads the
        state, duty and modes only writes half the memory (the LQG's nine numbers per
        sample are most of a record).

    Returns
    -------
    BatchRun

    Examples
    --------
    >>> from dataclasses import replace
    >>> p = preset()
    >>> rigs = [replace(p, motor=replace(p.motor, R_a=p.motor.R_a * f)) for f in (0.8, 1, 1.2)]
    >>> run = simulate_batch(rigs, controller="cascade:tuned", duration=3.0)
    >>> [MODES[m] for m in run.mode[:, -1]], run.duty.shape
    (['RUN', 'RUN', 'RUN'], (3, 602))
    """
    rigs = [preset()] if params is None else [params] if isinstance(params, RigParams) \
        else list(params)
    if not rigs:
        raise InputError("params must hold at least one rig, got none")
    n = len(rigs)
    T = rigs[0].timing.T_s if T_s is None else T_s
    noises = [float(v) for v in _per_rig("noise", noise, n)]
    misses = [float(v) for v in _per_rig("miss_probability", miss_probability, n)]
    delays = [bool(v) for v in _per_rig("delay", delay, n)]
    seeds = [int(v) for v in _per_rig("seed", seed, n)]
    for i in range(n):
        T, duration = check_run(T_s=T, duration=duration, seed=seeds[i], noise=noises[i],
                                miss_probability=misses[i])
    rigs = [p if p.timing.T_s == T else replace(p, timing=TimingParams(T_s=T)) for p in rigs]
    scenarios = [parse_scenario(v) if isinstance(v, str) else v
                 for v in _per_rig("scenario", scenario, n)]
    if isinstance(controller, str):
        from pendolo.controllers.build import build

        controllers = [build(controller, p) for p in rigs]
    else:
        controllers = list(controller)      # type: ignore[arg-type]
        if len(controllers) != n:
            raise InputError(f"controller must be a spec or one per rig ({n}), got "
                             f"{len(controllers)}")
    for i, ctl in enumerate(controllers):
        if not math.isclose(ctl.T_s, T, rel_tol=1e-9):
            raise InputError(f"controllers[{i}] T_s must equal the simulation's {T!r} s, got "
                             f"{ctl.T_s!r}")
    laws = _laws(controllers)
    C, nsub, h = rig_rows(rigs, T, bridge=bridge, h_max=h_max)
    release_after = laws.sup[:, P_CAL_N].astype(np.int64)    # the hand lets go in RUN
    start_k = np.array([_start_sample(sc, T) for sc in scenarios], dtype=np.int64)
    release_t = ((start_k + release_after) * T).astype(float)
    samples = np.array([_samples(float(r), duration, T) for r in release_t], dtype=np.int64)
    K = int(samples.max())
    width = max(len(names) for names in laws.telemetry)
    if n * K * (12 + (width if telemetry else 0)) > MAX_CELLS:
        raise InputError(f"a batch of {n} rigs x {K} samples records more than {MAX_CELLS:.3g} "
                         "numbers; split it")
    released = np.empty((n, STATE_SIZE))
    pulse = np.empty((n, 2))
    for i, (p, sc) in enumerate(zip(rigs, scenarios, strict=True)):
        if sc.hanging:
            raise InputError(f"scenario {sc.name!r}: the batch holds the rod upright until "
                             "the release; run a hanging start with pendolo.sim.simulate")
        state = rest_state(p)
        state[2] = math.pi + math.radians(sc.tilt_deg)
        state[3] = sc.rate_rad_s
        if sc.impulse_Ns:
            state = rig_tap(state, sc.impulse_Ns, p)
        released[i] = state
        pulse[i] = (sc.pulse_N, sc.pulse_s)
    normals = np.zeros((n, K if any(noises) else 0, 2))
    for i in range(n):
        if noises[i] > 0.0:
            normals[i] = np.random.default_rng(seeds[i]).standard_normal((K, 2))
    uniforms = np.zeros((n, K if any(misses) else 0, 2))
    for i in range(n):
        if misses[i] > 0.0:
            uniforms[i] = np.random.default_rng([seeds[i], 1]).random((K, 2))
    sensors = sensor_rows(rigs, T)
    hist = np.zeros((n, 2, int(sensors[:, S_DELAY].max()) + 1), dtype=np.int8)
    rec_s = np.zeros((n, K, STATE_SIZE))
    rec_u = np.zeros((n, K))
    rec_ticks = np.zeros((n, K, 2))
    rec_sw = np.zeros((n, K, 2), dtype=np.bool_)
    rec_mode = np.zeros((n, K), dtype=np.int8)
    rec_stop = np.zeros((n, K), dtype=np.int8)
    rec_tel = np.zeros((n, K if telemetry else 0, width))
    sup_state = np.zeros((n, 9))
    bad = np.full(n, -1, dtype=np.int64)
    closed_loop(C, nsub, h, T, samples, start_k, release_after, released, pulse,
                np.array(delays), np.array(noises), normals, np.array(misses), uniforms,
                ideal_sensing, sensors, laws.sup, laws.code, laws.pids, laws.lqg, laws.A,
                laws.B, laws.M, laws.K, laws.C, hist, rec_s, rec_u, rec_ticks, rec_sw,
                rec_mode, rec_stop, rec_tel, sup_state, bad)
    for i in np.flatnonzero(bad >= 0).tolist():
        k = int(bad[i])
        raise SimulationError(
            f"rig {i}: the state became non-finite between t = {k * T:.4f} s and "
            f"{(k + 1) * T:.4f} s, from x = {float(rec_s[i, k, 0])!r} m, theta = "
            f"{float(rec_s[i, k, 2])!r} rad, duty = {float(rec_u[i, k])!r}")
    faults, details = [], []
    for i in range(n):
        kind, detail = _detail(int(sup_state[i, V_FAULT]), float(sup_state[i, V_FAULT_VALUE]),
                               laws.fall_deg[i], float(laws.sup[i, P_FALL]), ideal_sensing,
                               float(laws.sup[i, P_STALL_DUTY]))
        faults.append(kind)
        details.append(detail)
    meta = [{"scenario": scenarios[i].name, "controller": controller if isinstance(controller, str)
             else type(controllers[i]).__name__, "final_mode": MODES[int(rec_mode[i, -1])],
             "fault": faults[i], "fault_reason": details[i],
             "ticks_per_rev": rigs[i].sensors.ticks_per_rev,
             "x_stop": rigs[i].sensors.x_stop, "switch_x": rigs[i].sensors.switch_x, "T_s": T,
             "duration": duration, "delay": delays[i],
             "ideal_sensing": ideal_sensing, "noise": noises[i], "bridge": bridge,
             "substeps": int(nsub[i]), "integrator": "rk4-batch",
             "telemetry": laws.telemetry[i] if telemetry else []} for i in range(n)]
    return BatchRun(t=np.arange(K, dtype=float) * T, state=rec_s, duty=rec_u, ticks=rec_ticks,
                    switches=rec_sw, mode=rec_mode, end_stop=rec_stop, telemetry=rec_tel,
                    telemetry_names=laws.telemetry, fault=faults, fault_detail=details,
                    release_t=release_t, samples=samples, meta=meta,
                    inductive=C[:, RC.L_a] > 0.0)
