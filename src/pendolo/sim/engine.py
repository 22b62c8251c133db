"""The sampled-data simulator: the board's controller in the loop with the rig (ch. 13, 17).

Every sample period ``T_s`` the engine does what the board does::

    read the encoders (whole ticks) and the debounced limit switches
    duty = controller.step(measurement)             # the very code that runs on the board
    hold the duty until the next sample              # (one sample later with delay=True)

and in between integrates the rig (:class:`~pendolo.sim.integrate.RigStepper`), applies
the end stops, and records what happened. :func:`simulate` is the one entry point the
command line, the report and the tests use.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from pendolo.controllers.base import Measurement
from pendolo.errors import InputError, SimulationError
from pendolo.params import RigParams, TimingParams, preset
from pendolo.physics.rig import rest_state, rig_tap
from pendolo.physics.sensors import apply_end_stops
from pendolo.sim.fastsensors import ScalarRigSensors
from pendolo.sim.integrate import stepper as make_stepper
from pendolo.sim.scenarios import Scenario, parse_scenario
from pendolo.sim.trajectory import Event, Trajectory

__all__ = ["simulate"]

RUN = "RUN"


def _check_positive(name: str, value: float, unit: str, *, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(f"{name} must be a finite number, got {value!r}")
    if not 0.0 < value <= high:
        raise InputError(f"{name} must be > 0 {unit} and <= {high:g} {unit}, got {value!r}")
    return float(value)


def _controller(controller: Any, gains: Any, params: RigParams) -> Any:
    if controller is None:
        from pendolo.controllers.gains import build_cascade

        return build_cascade(gains, params)
    T_c = getattr(controller, "T_s", params.timing.T_s)
    if not math.isclose(T_c, params.timing.T_s, rel_tol=1e-9):
        raise InputError(f"controller T_s must equal the simulation's {params.timing.T_s!r} s, "
                         f"got {T_c!r}")
    return controller


class _Recorder:
    """Collects one row per sample and the events, then builds the :class:`Trajectory`."""

    def __init__(self) -> None:
        self.rows: list[tuple[float, ...]] = []
        self.modes: list[str] = []
        self.events: list[Event] = []
        self.switches = (False, False)
        self.mode = RUN
        self.saturated = False

    def observe(self, t: float, left: bool, right: bool, mode: str, reason: str | None,
                duty: float) -> None:
        """Record what changed at this sample: switches, supervisor mode, saturation."""
        if (left, right) != self.switches:
            for side, pressed, before in (("left", left, self.switches[0]),
                                          ("right", right, self.switches[1])):
                if pressed and not before:
                    self.event("limit_switch", t, side)
            self.switches = (left, right)
        if mode != self.mode:
            self.event("mode", t, f"{self.mode} -> {mode}")
            if mode == "FAULT" and reason:
                kind = reason.split(":")[0].replace(" ", "_")
                self.event(kind if kind in ("fall", "stall", "limit_switch") else "fault", t,
                           reason)
            self.mode = mode
        saturated = abs(duty) >= 1.0 - 1e-12
        if saturated != self.saturated:
            self.event("saturation", t, "start" if saturated else "end")
            self.saturated = saturated

    def row(self, t: float, s: list[float], duty: float, x_ticks: float, phi_ticks: float,
            setpoint: float, mode: str) -> None:
        self.rows.append((t, s[0], s[1], s[2], s[3], duty, x_ticks, phi_ticks, setpoint))
        self.modes.append(mode)

    def event(self, kind: str, t: float, detail: str = "") -> None:
        self.events.append(Event(kind, t, detail))

    def trajectory(self, disturbance_t: float, meta: dict[str, Any]) -> Trajectory:
        a = np.array(self.rows, dtype=float).reshape(-1, 9)
        return Trajectory(t=a[:, 0], x=a[:, 1], x_dot=a[:, 2], theta=a[:, 3], theta_dot=a[:, 4],
                          duty=a[:, 5], x_ticks=a[:, 6], phi_ticks=a[:, 7],
                          phi_setpoint_ticks=a[:, 8], mode=self.modes, events=self.events,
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
        Simulated time after the release [s].
    T_s : float, optional
        Sample period [s]; default ``params.timing.T_s`` (5 ms).
    noise, miss_probability : float
        Encoder edge jitter [ticks] and probability of a missed edge.
    delay : bool
        Apply each duty one sample late (the computation delay of a slow board).
    ideal_sensing : bool
        Give the controller exact, unquantised ticks (floats) instead of whole counts.
    bridge : {"brake", "coast"}
        H-bridge mode at the duty commanded.
    seed : int
        Seed of the encoder noise.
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
    SimulationError
        If the state becomes non-finite; the message says when and where.

    Examples
    --------
    >>> run = simulate(gains="practical", scenario="tilt:1", duration=0.5)
    >>> run.mode[-1]
    'RUN'
    """
    params = params if params is not None else preset()
    if T_s is not None:
        T_s = _check_positive("T_s", T_s, "s", high=1.0)
        params = replace(params, timing=TimingParams(T_s=T_s))
    T = params.timing.T_s
    duration = _check_positive("duration", duration, "s", high=1e5)
    sc = parse_scenario(scenario) if isinstance(scenario, str) else scenario
    ctrl = _controller(controller, gains, params)
    stepper = make_stepper(integrator, params, T, bridge=bridge)
    sensors = ScalarRigSensors(params, noise=noise, miss_probability=miss_probability, rng=seed)
    read = sensors.read_ideal if ideal_sensing else sensors.read
    x_stop = params.sensors.x_stop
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
        x_ticks, phi_ticks, left, right = read(now[0], now[2], t)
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
                    f"from x = {state[0]!r} m, theta = {state[2]!r} rad, duty = {u!r}"
                ) from None
            if abs(state[0]) >= x_stop:
                state, hit = apply_end_stops(state, params)
                if bool(np.any(hit)):
                    rec.event("end_stop", (k + 1) * T, "left" if state[0] < 0 else "right")
        applied = duty
        k += 1
    if held:
        raise SimulationError(f"the controller never entered RUN within "
                              f"{sc.idle_s + 10.0:g} s of START (mode {mode})")
    meta = {"scenario": sc.name, "gains": gains if isinstance(gains, str) else "custom",
            "controller": type(ctrl).__name__, "final_mode": mode,
            "fault_reason": getattr(ctrl, "fault_reason", None),
            "ticks_per_rev": params.sensors.ticks_per_rev, "T_s": T, "duration": duration,
            "delay": delay,
            "ideal_sensing": ideal_sensing, "noise": noise, "bridge": bridge,
            "substeps": stepper.substeps, "integrator": integrator}
    return rec.trajectory(release_t, meta)
