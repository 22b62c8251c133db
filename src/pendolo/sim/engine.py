"""The sampled-data simulator: the board's controller in the loop with the rig (ch. 13, 17).

:func:`simulate` is a short driver over a :class:`~pendolo.sim.sampled.SampledRig`, a
controller and a recorder; every sample period ``T_s`` it does what the board does::

    duty = controller.step(measurement)          # the very code that runs on the board
    record the sample: state, counts, duty, the controller's status and telemetry
    measurement, info = rig.step(duty)           # the duty held for T_s, the next reading

The controller is seen only through its protocol (``reset()``, ``step(measurement)``,
``status``): the mode and the fault kind come from ``status``, and every number in
``status.telemetry`` becomes a column of the :class:`~pendolo.sim.trajectory.Trajectory`.
A loop written by hand over the same rig and controller reproduces :func:`simulate`
sample for sample (docs/simulation.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from pendolo.errors import InputError
from pendolo.params import RigParams, preset
from pendolo.sim.limits import MAX_SAMPLES, check_run
from pendolo.sim.sampled import SampledRig
from pendolo.sim.scenarios import Scenario, parse_scenario
from pendolo.sim.trajectory import Event, Trajectory

__all__ = ["MAX_SAMPLES", "MERGE_GAP_S", "check_run", "simulate"]

RUN = "RUN"


def _controller(controller: Any, gains: Any, params: RigParams) -> tuple[Any, str]:
    """The controller to run and its label: a spec string, a controller, or the cascade."""
    from pendolo.controllers.build import build
    from pendolo.controllers.gains import GainSet, build_cascade

    if controller is None:
        if isinstance(gains, GainSet):
            return build_cascade(gains, params), "cascade (custom gains)"
        return build_cascade(gains, params), f"cascade:{gains}"
    if isinstance(controller, str):
        return build(controller, params), controller
    missing = [a for a in ("reset", "step", "status", "T_s") if not hasattr(controller, a)]
    if missing:
        raise InputError(f"controller must have reset(), step(measurement), status and T_s "
                         f"(the Controller protocol); {type(controller).__name__} lacks "
                         f"{', '.join(missing)}")
    if not math.isclose(controller.T_s, params.timing.T_s, rel_tol=1e-9):
        raise InputError(f"controller T_s must equal the simulation's {params.timing.T_s!r} s, "
                         f"got {controller.T_s!r}")
    return controller, type(controller).__name__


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

    def __init__(self, telemetry: tuple[str, ...] = (), *, inductive: bool = False) -> None:
        self.telemetry = telemetry
        self.inductive = inductive                # the state's current is kept (L_a > 0)
        self.rows: list[tuple[float, ...]] = []
        self.modes: list[str] = []
        self.events: list[Event] = []
        self.mode = RUN
        self.fault: str | None = None
        self.stop: str | None = None              # end stop hit since the last sample
        self.flags: tuple[int, ...] = (0,) * len(SPANS)
        self._quiet: int | None = 0               # see observe()
        self._last: dict[int, int] = {}           # span -> index of its last event

    def observe(self, t: float, left: bool, right: bool, mode: str, fault: str | None,
                detail: str | None, duty: float) -> None:
        """Record what changed at this sample: end stops, switches, mode, saturation."""
        stop = self.stop
        sat = 1 if duty >= SATURATION else -1 if duty <= -SATURATION else 0
        if (stop is None and not left and not right and sat == self._quiet
                and mode == self.mode and fault is self.fault):
            return                                 # most samples: nothing changed
        self.stop = None
        flags = (stop == "left", stop == "right", left, right, sat)
        if flags != self.flags:
            for i, (now, before) in enumerate(zip(flags, self.flags, strict=True)):
                if now != before:
                    self._span(i, t, bool(now), sat if i == 4 else 0)
            self.flags = flags
            # the saturation of a sample with no contact, the rest unchanged: the quick path
            self._quiet = sat if not any(flags[:4]) else None
        if mode != self.mode:
            self.event("mode", t, f"{self.mode} -> {mode}")
            if fault is not None and self.fault is None:
                self.event(fault, t, detail or "")      # the status' kind, never parsed
            self.mode = mode
        self.fault = fault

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
            telemetry: dict[str, float], mode: str) -> None:
        """One sample (``s`` the state as floats); ``telemetry``'s names are those the
        recorder was made with."""
        self.rows.append((t, s[0], s[1], s[2], s[3], duty, x_ticks, phi_ticks, s[4],
                          *telemetry.values()))
        self.modes.append(mode)

    def rig_events(self, events: Sequence[Event]) -> None:
        """What the rig reported for the period just simulated."""
        for e in events:
            if e.kind == "end_stop":
                self.stop = e.detail               # an interval, seen at the next sample
            else:
                self.events.append(e)

    def event(self, kind: str, t: float, detail: str = "") -> None:
        self.events.append(Event(kind, t, detail))

    def trajectory(self, disturbance_t: float, meta: dict[str, Any]) -> Trajectory:
        width = 9 + len(self.telemetry)
        if any(len(r) != width for r in self.rows):
            raise ValueError(f"the controller's telemetry changed its names during the run "
                             f"(expected {list(self.telemetry)})")
        a = np.array(self.rows, dtype=float).reshape(-1, width)
        t_last = float(a[-1, 0]) if a.size else 0.0
        events = [replace(e, t_end=t_last) if i in self._last.values() and e.t_end is None
                  else e for i, e in enumerate(self.events)]
        return Trajectory(t=a[:, 0], x=a[:, 1], x_dot=a[:, 2], theta=a[:, 3], theta_dot=a[:, 4],
                          duty=a[:, 5], x_ticks=a[:, 6], phi_ticks=a[:, 7],
                          telemetry={n: a[:, 9 + i] for i, n in enumerate(self.telemetry)},
                          i_a=a[:, 8] if self.inductive else None, mode=self.modes, events=events,
                          disturbance_t=disturbance_t, meta=meta)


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
        (``theory``, ``practical``, ``tuned``), a TOML path, or a GainSet.
    controller : str or Controller, optional
        A spec string for :func:`pendolo.controllers.build` (``cascade:tuned``, ...), or
        a controller: anything with ``reset()``, ``step(Measurement) -> duty``, a
        ``status`` (:class:`~pendolo.controllers.base.Status`) and ``T_s`` equal to the
        run's; replaces the default cascade.
    scenario : str or Scenario
        See :mod:`pendolo.sim.scenarios` (``tap``, ``tilt:DEG[:RAD_S]``, ``pulse:N:S``,
        ``start``, ``hanging[:DEG:RAD_S]``).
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
    from pendolo.controllers.supervisor import Supervisor

    params = params if params is not None else preset()
    T, duration = check_run(T_s=params.timing.T_s if T_s is None else T_s, duration=duration,
                            seed=seed, noise=noise, miss_probability=miss_probability)
    sc = parse_scenario(scenario) if isinstance(scenario, str) else scenario
    rig = SampledRig(params, T_s=T, seed=seed, noise=noise, miss_probability=miss_probability,
                     delay=delay, ideal_sensing=ideal_sensing, bridge=bridge,
                     integrator=integrator)
    ctrl, label = _controller(controller, gains, rig.params)
    if isinstance(ctrl, Supervisor):
        rig.release_after = ctrl.calibration_samples     # the hand lets go in RUN
    ctrl.reset()
    status = ctrl.status
    rec = _Recorder(tuple(status.telemetry), inductive=rig.params.motor.L_a > 0.0)
    rec.mode = status.mode
    telemetry = status.telemetry
    control, advance, row, observe = ctrl.step, rig.advance, rec.row, rec.observe
    m = rig.reset(sc)
    T = rig.T_s
    while True:
        duty = float(control(m))
        t = rig.k * T
        mode = status.mode
        row(t, rig.floats, duty, m.x_ticks, m.phi_ticks, telemetry, mode)
        observe(t, m.left_switch, m.right_switch, mode, status.fault, status.detail, duty)
        if t >= rig.release_t + duration - 1e-9:
            break
        m, events = advance(duty)
        if events:
            rec.rig_events(events)
    s_ = rig.params.sensors
    meta = {"scenario": sc.name, "controller": label,
            "gains": gains if controller is None and isinstance(gains, str) else None,
            "final_mode": status.mode, "fault": status.fault, "fault_reason": status.detail,
            "ticks_per_rev": s_.ticks_per_rev, "x_stop": s_.x_stop, "switch_x": s_.switch_x,
            "T_s": T, "duration": duration, "delay": delay, "ideal_sensing": ideal_sensing,
            "noise": noise, "bridge": bridge, "substeps": rig.stepper.substeps,
            "integrator": integrator, "telemetry": list(status.telemetry)}
    return rec.trajectory(rig.release_t, meta)
