"""The sampled-data simulator: the board's controller in the loop with the rig (ch. 13, 17).

Every sample period ``T_s`` the engine does what the board does::

    read the encoders (whole ticks) and the latched limit switches
    duty = controller.step(measurement)             # the very code that runs on the board
    hold the duty until the next sample              # (one sample later with delay=True)

and in between integrates the rig (:class:`~pendolo.sim.integrate.RigStepper`), applies
the end stops, and records what happened. A limit switch sees every contact: where the
cart went between two samples (:func:`~pendolo.sim.fastsensors.swept_range`, which
includes any end-stop hit) latches it, and the board reads it ``switch_debounce`` later
(the RC filter's delay). :func:`simulate` is the one entry point the command line, the
report and the tests use.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from pendolo.controllers.base import Measurement
from pendolo.errors import InputError, SimulationError
from pendolo.params import T_S_MAX, T_S_MIN, RigParams, TimingParams, preset
from pendolo.physics.rig import rest_state, rig_tap
from pendolo.physics.sensors import apply_end_stops
from pendolo.sim.fastsensors import HERMITE_BULGE, ScalarRigSensors, swept_range
from pendolo.sim.integrate import stepper as make_stepper
from pendolo.sim.scenarios import Scenario, parse_scenario
from pendolo.sim.trajectory import Event, Trajectory

__all__ = ["MAX_SAMPLES", "MERGE_GAP_S", "check_run", "simulate"]

RUN = "RUN"


MAX_SAMPLES = 2_000_000
"""Most samples one run may take after the release: about 0.9 GB of memory at
:data:`BYTES_PER_SAMPLE`, and about 100 s at some 20,000 samples per second."""

BYTES_PER_SAMPLE = 450
"""Peak memory of a run per sample [bytes], measured with tracemalloc (about 410 for a
20,000-sample run: the recorded rows and modes, then the Trajectory's arrays)."""

MAX_NOISE = 100.0
"""Largest encoder edge jitter [ticks, standard deviation]."""

MAX_SEED = 2**32
"""Seeds are integers in [0, 2**32)."""


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise InputError(f"{name} must be a number, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise InputError(f"{name} must be a finite number, got {value!r}")
    return number


def check_run(*, T_s: Any, duration: Any, seed: Any = 0, noise: Any = 0.0,
              miss_probability: Any = 0.0,
              names: dict[str, str] | None = None) -> tuple[float, float]:
    """Check the timing, length, noise and seed of a run before any work.

    The rules: ``T_S_MIN <= T_s <= T_S_MAX`` (0.1 ms to 100 ms); ``duration >= T_s``
    and at most :data:`MAX_SAMPLES` samples (``duration / T_s``), the memory that would
    need being said in the message; ``0 <= noise <= MAX_NOISE`` ticks;
    ``0 <= miss_probability < 1``; ``seed`` an integer in ``[0, 2**32)`` (or a numpy
    Generator).

    Parameters
    ----------
    names : dict, optional
        How the messages call each argument (``{"T_s": "--ts"}``); default its own name.

    Returns
    -------
    (float, float)
        ``T_s`` and the duration the run covers: ``duration`` rounded down to a whole
        number of samples, so that the last sample is at or before it.
    """
    name = {"T_s": "T_s", "duration": "duration", "seed": "seed", "noise": "noise",
            "miss_probability": "miss_probability", **(names or {})}
    T = _number(name["T_s"], T_s)
    if not T_S_MIN <= T <= T_S_MAX:
        raise InputError(f"{name['T_s']} must be >= {T_S_MIN:g} s and <= {T_S_MAX:g} s, "
                         f"got {T_s!r}")
    d = _number(name["duration"], duration)
    if not d >= T * (1.0 - 1e-9):
        raise InputError(f"{name['duration']} must be >= the sample period T_s = {T:g} s, "
                         f"got {duration!r}")
    if d > MAX_SAMPLES * T_S_MAX:
        raise InputError(f"{name['duration']} must be <= {MAX_SAMPLES * T_S_MAX:g} s "
                         f"({MAX_SAMPLES} samples of at most {T_S_MAX:g} s), got {duration!r}")
    n = math.floor(d / T + 1e-9)
    if n > MAX_SAMPLES:
        need = (n + 1) * BYTES_PER_SAMPLE
        raise InputError(f"{name['duration']} {d:g} s at T_s = {T:g} s is {n} samples, about "
                         f"{need / 1e9:.2g} GB of memory; at most {MAX_SAMPLES} samples "
                         f"({MAX_SAMPLES * T:g} s at this T_s)")
    if abs(n * T - d) > 1e-9 * max(1.0, d):
        d = n * T
    jitter = _number(name["noise"], noise)
    if not 0.0 <= jitter <= MAX_NOISE:
        raise InputError(f"{name['noise']} must be >= 0 ticks and <= {MAX_NOISE:g} ticks, "
                         f"got {noise!r}")
    miss = _number(name["miss_probability"], miss_probability)
    if not 0.0 <= miss < 1.0:
        raise InputError(f"{name['miss_probability']} must be >= 0 and < 1, "
                         f"got {miss_probability!r}")
    integer = isinstance(seed, int | np.integer) and not isinstance(seed, bool)
    if not isinstance(seed, np.random.Generator) and not (integer and 0 <= seed < MAX_SEED):
        raise InputError(f"{name['seed']} must be an integer >= 0 and < 2**32, got {seed!r}")
    return T, d


def _controller(controller: Any, gains: Any, params: RigParams) -> Any:
    if controller is None:
        from pendolo.controllers.gains import build_cascade

        return build_cascade(gains, params)
    T_c = getattr(controller, "T_s", params.timing.T_s)
    if not math.isclose(T_c, params.timing.T_s, rel_tol=1e-9):
        raise InputError(f"controller T_s must equal the simulation's {params.timing.T_s!r} s, "
                         f"got {T_c!r}")
    return controller


MERGE_GAP_S = 0.5
"""Contacts closer than this [s] are one event: the cart at an end stop, a limit switch
pressed, the duty saturated. A gap is the time between the end of one contact and the
start of the next; the merged event's ``count`` is the number of contacts."""

SATURATION = 1.0 - 1e-12
"""``|duty|`` at or above which the duty counts as saturated."""

# the intervals the recorder follows, by index in its flags
SPANS = (("end_stop", "left"), ("end_stop", "right"), ("limit_switch", "left"),
         ("limit_switch", "right"), ("saturation", ""))


def _signs(detail: str, sign: int) -> str:
    """The saturation's detail, ``duty +1``, ``duty -1`` or ``duty +-1``, with ``sign``."""
    seen = {"duty +1": {1}, "duty -1": {-1}, "duty +-1": {1, -1}}.get(detail, set()) | {sign}
    return "duty +-1" if len(seen) == 2 else f"duty {sign:+d}"


class _Recorder:
    """Collects one row per sample and the events, then builds the :class:`Trajectory`.

    Instants (mode changes, the release, faults) are events as they come. What lasts is
    followed as a flag per sample and becomes one event per stretch, merged with the
    previous one of its kind and side when less than :data:`MERGE_GAP_S` apart: the cart
    at an end stop (a hit during the interval that ends at the sample), a limit switch
    read pressed, the duty at +-1.
    """

    def __init__(self) -> None:
        self.rows: list[tuple[float, ...]] = []
        self.modes: list[str] = []
        self.events: list[Event] = []
        self.mode = RUN
        self.stop: str | None = None              # end stop hit since the last sample
        self.flags: tuple[int, ...] = (0,) * len(SPANS)
        self._last: dict[int, int] = {}           # span -> index of its last event

    def observe(self, t: float, left: bool, right: bool, mode: str, reason: str | None,
                duty: float) -> None:
        """Record what changed at this sample: end stops, switches, mode, saturation."""
        stop, self.stop = self.stop, None
        sat = 1 if duty >= SATURATION else -1 if duty <= -SATURATION else 0
        flags = (stop == "left", stop == "right", left, right, sat)
        if flags != self.flags:
            for i, (now, before) in enumerate(zip(flags, self.flags, strict=True)):
                if now != before:
                    self._span(i, t, bool(now), sat if i == 4 else 0)
            self.flags = flags
        if mode != self.mode:
            self.event("mode", t, f"{self.mode} -> {mode}")
            if mode == "FAULT" and reason:
                kind = reason.split(":")[0].replace(" ", "_")
                self.event(kind if kind in ("fall", "stall", "limit_switch") else "fault", t,
                           reason)
            self.mode = mode

    def _span(self, i: int, t: float, on: bool, sign: int = 0) -> None:
        """Span ``i`` starts (``on``) or ends at ``t``. A start less than
        :data:`MERGE_GAP_S` after the end of the last one extends it; ``sign`` is the
        saturation's (+1 or -1), 0 for the others."""
        kind, side = SPANS[i]
        last = self._last.get(i)
        if last is not None:
            ev = self.events[last]
            if not on:
                self.events[last] = replace(ev, t_end=t)
                return
            if ev.t_end is None or t - ev.t_end < MERGE_GAP_S - 1e-9:
                self.events[last] = replace(
                    ev, t_end=None, count=ev.count + (ev.t_end is not None),
                    detail=_signs(ev.detail, sign) if sign else ev.detail)
                return
        if on:
            self._last[i] = len(self.events)
            self.events.append(Event(kind, t, _signs("", sign) if sign else side))

    def row(self, t: float, s: list[float], duty: float, x_ticks: float, phi_ticks: float,
            setpoint: float, mode: str) -> None:
        self.rows.append((t, s[0], s[1], s[2], s[3], duty, x_ticks, phi_ticks, setpoint))
        self.modes.append(mode)

    def event(self, kind: str, t: float, detail: str = "") -> None:
        self.events.append(Event(kind, t, detail))

    def trajectory(self, disturbance_t: float, meta: dict[str, Any]) -> Trajectory:
        a = np.array(self.rows, dtype=float).reshape(-1, 9)
        t_last = float(a[-1, 0]) if a.size else 0.0
        events = [replace(e, t_end=t_last) if i in self._last.values() and e.t_end is None
                  else e for i, e in enumerate(self.events)]
        return Trajectory(t=a[:, 0], x=a[:, 1], x_dot=a[:, 2], theta=a[:, 3], theta_dot=a[:, 4],
                          duty=a[:, 5], x_ticks=a[:, 6], phi_ticks=a[:, 7],
                          phi_setpoint_ticks=a[:, 8], mode=self.modes, events=events,
                          disturbance_t=disturbance_t, meta=meta)


def _release(state: Any, sc: Scenario, params: RigParams) -> Any:
    """The hand lets go: the rod at its tilt, and the tap if there is one."""
    state = state.copy()
    state[2] = math.pi + math.radians(sc.tilt_deg)
    if sc.impulse_Ns:
        state = rig_tap(state, sc.impulse_Ns, params)
    return state


def simulate(params: RigParams | None = None, *, gains: Any = "theory",
             controller: Any = None, scenario: str | Scenario = "tap", duration: float = 10.0,
             T_s: float | None = None, noise: float = 0.0, miss_probability: float = 0.0,
             delay: bool = False, ideal_sensing: bool = False, bridge: str = "brake",
             seed: int = 0, integrator: str = "rk4") -> Trajectory:
    """Run the controller in the loop with the rig and return what happened.

    Parameters
    ----------
    params : RigParams, optional
        The rig (default: the ``thesis`` preset).
    gains : str or GainSet
        Gains of the default controller, the thesis' double loop: a preset name
        (``theory``, ``practical``), a TOML path, or a GainSet.
    controller : object, optional
        Anything with ``reset()`` and ``step(Measurement) -> duty`` built for the same
        ``T_s``; replaces the default cascade.
    scenario : str or Scenario
        See :mod:`pendolo.sim.scenarios` (``tap``, ``tilt:DEG``, ``pulse:N:S``, ``start``).
    duration : float
        Simulated time after the release [s], >= ``T_s`` and at most
        :data:`MAX_SAMPLES` samples; the run ends at the last sample at or before it.
    T_s : float, optional
        Sample period [s], 0.1 ms to 100 ms; default ``params.timing.T_s`` (5 ms).
    noise, miss_probability : float
        Encoder edge jitter [ticks] and probability of a missed edge.
    delay : bool
        Apply each duty one sample late (the computation delay of a slow board).
    ideal_sensing : bool
        Give the controller exact, unquantised ticks (floats) instead of whole counts.
    bridge : {"brake", "coast"}
        H-bridge mode at the duty commanded.
    seed : int
        Seed of the encoder noise, in ``[0, 2**32)``.
    integrator : {"rk4", "rk4-numpy", "scipy"}
        The compiled fixed-step RK4 (default), the same RK4 in numpy, or scipy's DOP853
        called once per sample (the reference and the benchmark's peer).

    Returns
    -------
    Trajectory
        One row per sample from the first one (START pressed) to ``duration`` after the
        release; ``disturbance_t`` is the release time.

    Raises
    ------
    InputError
        A bad argument (:func:`check_run`), before any work.
    SimulationError
        If the state becomes non-finite; the message says when and where.

    Examples
    --------
    >>> run = simulate(gains="practical", scenario="tilt:1", duration=0.5)
    >>> run.mode[-1]
    'RUN'
    """
    params = params if params is not None else preset()
    T, duration = check_run(T_s=params.timing.T_s if T_s is None else T_s, duration=duration,
                            seed=seed, noise=noise, miss_probability=miss_probability)
    if T != params.timing.T_s:
        params = replace(params, timing=TimingParams(T_s=T))
    sc = parse_scenario(scenario) if isinstance(scenario, str) else scenario
    ctrl = _controller(controller, gains, params)
    stepper = make_stepper(integrator, params, T, bridge=bridge)
    sensors = ScalarRigSensors(params, noise=noise, miss_probability=miss_probability, rng=seed)
    read = sensors.read_ideal if ideal_sensing else sensors.read
    x_stop, switch_x = params.sensors.x_stop, params.sensors.switch_x
    bulge = HERMITE_BULGE * T
    swept: tuple[float, float] | None = None     # where the cart went since the last sample
    rec = _Recorder()

    state = rest_state(params)          # held by hand, upright, centred
    held, started = True, False
    release_t = math.inf
    pulse_end = -math.inf
    ctrl.reset()
    mode, duty, applied = getattr(ctrl, "mode", RUN), 0.0, 0.0
    rec.mode = mode
    k = 0
    while True:
        t = k * T
        now = state.tolist()                     # plain floats, once per sample
        x_ticks, phi_ticks, left, right = read(now[0], now[2], t, swept)
        start = not started and t >= sc.idle_s - 1e-12
        started = started or start
        duty = float(ctrl.step(Measurement(x_ticks, phi_ticks, left, right, start, False)))
        new_mode = getattr(ctrl, "mode", RUN)
        rec.row(t, now, duty, x_ticks, phi_ticks, float(getattr(ctrl, "phi_setpoint", 0.0)),
                new_mode)
        rec.observe(t, left, right, new_mode, getattr(ctrl, "fault_reason", None), duty)
        mode = new_mode
        if held and mode == RUN:
            held = False
            state = _release(state, sc, params)
            release_t, pulse_end = t, t + sc.pulse_s
            rec.event("release", t, sc.name)
        if t >= release_t + duration - 1e-9 or (held and t > sc.idle_s + 10.0):
            break
        # ---- the plant between samples
        if not held:
            u = duty if not delay else applied
            force = sc.pulse_N if t < pulse_end - 1e-12 else 0.0
            try:
                state = stepper.advance(state, u, force)
            except FloatingPointError:
                raise SimulationError(
                    f"the state became non-finite between t = {t:.4f} s and {t + T:.4f} s, "
                    f"from x = {float(state[0])!r} m, theta = {float(state[2])!r} rad, "
                    f"duty = {float(u)!r}"
                ) from None
            x1, v1 = float(state[0]), float(state[1])
            swept = None
            if max(abs(now[0]), abs(x1)) + bulge * (abs(now[1]) + abs(v1)) >= switch_x:
                swept = swept_range(now[0], now[1], x1, v1, T)   # near a switch
            if abs(x1) >= x_stop:
                state, hit = apply_end_stops(state, params)
                if bool(np.any(hit)):
                    rec.stop = "left" if x1 < 0 else "right"    # seen at the next sample
        applied = duty
        k += 1
    if held:
        raise SimulationError(f"the controller never entered RUN within "
                              f"{sc.idle_s + 10.0:g} s of START (mode {mode})")
    meta = {"scenario": sc.name, "gains": gains if isinstance(gains, str) else "custom",
            "controller": type(ctrl).__name__, "final_mode": mode,
            "fault_reason": getattr(ctrl, "fault_reason", None),
            "ticks_per_rev": params.sensors.ticks_per_rev, "x_stop": x_stop,
            "switch_x": switch_x, "T_s": T, "duration": duration,
            "delay": delay,
            "ideal_sensing": ideal_sensing, "noise": noise, "bridge": bridge,
            "substeps": stepper.substeps, "integrator": integrator}
    return rec.trajectory(release_t, meta)
