"""The rig one sample at a time: what the board sees and what it drives (thesis ch. 16-17).

:class:`SampledRig` is the simulated rig behind a sampled-data controller. Every sample
period ``T_s`` it is read and driven as the board reads and drives the real one::

    m = rig.reset("tap")                 # the rod held upright, the cart centred
    while ...:
        duty = controller.step(m)        # any controller: the board's code
        m, info = rig.step(duty)         # the duty held for T_s, then the next reading

:meth:`SampledRig.step` holds the duty for one period (one period later with
``delay=True``), integrates the rig (:class:`~pendolo.sim.integrate.RigStepper`), applies
the end stops, and reads the encoders (whole ticks) and the latched limit switches at the
next sample. :func:`pendolo.sim.simulate` is this loop with a recorder around it, and a
loop written by hand reproduces it sample for sample.

The start sequence is the thesis' (ch. 17): the rod is held upright by hand with the cart
at the rail's centre; START is pressed at the scenario's ``idle_s`` (the first
measurement at or after it carries ``start=True``); the hand lets go ``release_after``
samples later (1: the sample on which the supervisor, having calibrated, enters RUN),
and what the scenario does to the rod happens then (:mod:`pendolo.sim.scenarios`).
Until the release the rig does not move.

A limit switch sees every contact: where the cart went between two samples
(:func:`~pendolo.sim.fastsensors.swept_range`, which includes any end-stop hit) latches
it, and the board reads it ``switch_debounce`` later (the RC filter's delay).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from pendolo.controllers.base import Measurement
from pendolo.errors import InputError, SimulationError
from pendolo.params import RigParams, TimingParams, preset
from pendolo.physics.rig import rest_state, rig_tap
from pendolo.physics.sensors import apply_end_stops
from pendolo.sim.fastsensors import HERMITE_BULGE, ScalarRigSensors, swept_range
from pendolo.sim.integrate import stepper as make_stepper
from pendolo.sim.limits import check_run
from pendolo.sim.scenarios import Scenario, parse_scenario
from pendolo.sim.trajectory import Event

__all__ = ["SampledRig", "StepInfo"]

Array = NDArray[np.float64]


class StepInfo(NamedTuple):
    """What :meth:`SampledRig.step` tells beside the measurement."""

    t: float
    """The time of the new sample [s]."""
    state: Array
    """The rig's state at ``t``: ``[x, x_dot, theta, theta_dot, i_a]`` [SI] (``i_a`` a
    placeholder 0 when ``L_a = 0``, docs/model.md); a copy, yours to keep."""
    events: list[Event]
    """What happened during the period just simulated: ``release`` (the hand let go, at
    the period's start), ``end_stop`` (the cart hit a stop: at the period's end)."""


def _check_options(noise: Any, miss_probability: Any, seed: Any, delay: Any,
                   ideal_sensing: Any, release_after: Any) -> None:
    for name, value in (("noise", noise), ("miss_probability", miss_probability)):
        if isinstance(value, bool) or not isinstance(value, int | float) \
                or not math.isfinite(value) or value < 0:
            raise InputError(f"{name} must be a finite number >= 0, got {value!r}")
    if not miss_probability < 1.0:
        raise InputError(f"miss_probability must be < 1, got {miss_probability!r}")
    if seed is not None and not isinstance(seed, np.random.Generator) and (
            isinstance(seed, bool) or not isinstance(seed, int | np.integer)
            or not 0 <= seed < 2**32):
        raise InputError(f"seed must be None or an integer >= 0 and < 2**32, got {seed!r}")
    for name, flag in (("delay", delay), ("ideal_sensing", ideal_sensing)):
        if not isinstance(flag, bool):
            raise InputError(f"{name} must be True or False, got {flag!r}")
    if isinstance(release_after, bool) or not isinstance(release_after, int) \
            or release_after < 0:
        raise InputError(f"release_after must be an integer >= 0, got {release_after!r}")


class SampledRig:
    """The simulated rig as the board sees it, stepped one sample period at a time.

    Parameters
    ----------
    params : RigParams, optional
        The rig (default: the ``thesis`` preset).
    T_s : float, optional
        Sample period [s]; default ``params.timing.T_s`` (5 ms).
    seed : int or numpy.random.Generator, optional
        Seed of the encoder noise and misses; ``None`` takes fresh entropy. The generator
        runs on across :meth:`reset` unless ``reset`` is given a seed.
    noise : float
        Encoder edge jitter, standard deviation [ticks].
    miss_probability : float
        Probability that an encoder misses an edge it crosses, in [0, 1).
    delay : bool
        Apply each duty one sample late (the computation delay of a slow board).
    ideal_sensing : bool
        Exact, unquantised ticks (floats) instead of whole counts.
    bridge : {"brake", "coast"}
        H-bridge mode at the duty commanded.
    integrator : {"rk4", "rk4-numpy", "scipy"}
        See :func:`pendolo.sim.integrate.stepper`.
    release_after : int
        Samples from START to the hand letting go; 1 matches a supervisor that
        calibrates in one sample.

    Examples
    --------
    >>> from pendolo.controllers import build
    >>> rig = SampledRig(seed=0)
    >>> ctl = build("cascade:tuned")
    >>> m = rig.reset("tap")
    >>> for _ in range(400):
    ...     m, info = rig.step(ctl.step(m))
    >>> ctl.status.mode, round(info.t, 3), bool(abs(info.state[2] - 3.14159) < 0.02)
    ('RUN', 2.0, True)
    """

    def __init__(self, params: RigParams | None = None, *, T_s: float | None = None,
                 seed: int | np.random.Generator | None = None, noise: float = 0.0,
                 miss_probability: float = 0.0, delay: bool = False,
                 ideal_sensing: bool = False, bridge: str = "brake", integrator: str = "rk4",
                 release_after: int = 1) -> None:
        params = params if params is not None else preset()
        T, _ = check_run(T_s=params.timing.T_s if T_s is None else T_s,
                         duration=params.timing.T_s if T_s is None else T_s)
        _check_options(noise, miss_probability, seed, delay, ideal_sensing, release_after)
        if T != params.timing.T_s:
            params = replace(params, timing=TimingParams(T_s=T))
        self.params = params
        self.T_s = T
        self.noise, self.miss_probability = float(noise), float(miss_probability)
        self.delay, self.ideal_sensing = delay, ideal_sensing
        self.bridge, self.integrator = bridge, integrator
        self.release_after = release_after
        self.rng = np.random.default_rng(seed)
        self.stepper = make_stepper(integrator, params, T, bridge=bridge)
        self._plant = self.stepper.fast
        s = params.sensors
        self._x_stop, self._switch_x = s.x_stop, s.switch_x
        self._bulge = HERMITE_BULGE * T
        self.scenario: Scenario | None = None

    # ---------------------------------------------------------------- the interface

    def reset(self, scenario: str | Scenario = "tap", *,
              seed: int | np.random.Generator | None = None) -> Measurement:
        """The rig as the operator leaves it: rod held upright (or hanging, for a
        ``hanging`` scenario), cart centred, at t = 0.

        Returns the first measurement (with ``start=True`` when the scenario presses
        START at once). ``seed`` restarts the noise generator.
        """
        self.scenario = parse_scenario(scenario) if isinstance(scenario, str) else scenario
        if seed is not None:
            _check_options(0.0, 0.0, seed, False, False, 1)
            self.rng = np.random.default_rng(seed)
        self._sensors = ScalarRigSensors(self.params, noise=self.noise,
                                         miss_probability=self.miss_probability, rng=self.rng)
        self._read = self._sensors.read_ideal if self.ideal_sensing else self._sensors.read
        self.state = rest_state(self.params)          # held by hand, upright, centred
        self.state[2] = self.scenario.theta0          # or hanging, for a swing-up
        self.floats: list[float] = self.state.tolist()
        self._sensors.prime(self.floats[0], self.floats[2])
        """:attr:`state` as plain floats (do not modify)."""
        self.k = 0
        self.held = True
        self.release_t = math.inf
        self._start_k: int | None = None
        self._pulse_end = -math.inf
        self._applied = 0.0
        self._start = self._reset = False
        self._quiet = False                  # True once started with no button pending
        self._idle_s = self.scenario.idle_s
        return self._measure(None)

    @property
    def t(self) -> float:
        """The time of the current sample [s]."""
        return self.k * self.T_s

    def press(self, *, start: bool = False, reset: bool = False) -> None:
        """Press START and/or RESET: the next measurement carries them."""
        self._start = self._start or start
        self._reset = self._reset or reset
        self._quiet = False

    def tap(self, impulse: float) -> None:
        """An impulse [N s] on the cart now, as a finger's tap (thesis ch. 12)."""
        if not isinstance(impulse, int | float) or not math.isfinite(impulse):
            raise InputError(f"impulse must be a finite number [N s], got {impulse!r}")
        self.state = rig_tap(self.state, float(impulse), self.params)
        self.floats = self.state.tolist()

    def step(self, duty: float) -> tuple[Measurement, StepInfo]:
        """Hold ``duty`` for one sample period; return the next measurement and what
        happened.

        Raises
        ------
        SimulationError
            When the state becomes non-finite; the message says when and from where.
        """
        m, events = self.advance(duty)
        return m, StepInfo(self.k * self.T_s, self.state.copy(), list(events))

    def advance(self, duty: float) -> tuple[Measurement, tuple[Event, ...] | list[Event]]:
        """:meth:`step` without the :class:`StepInfo`: the measurement and the events.

        The simulator's own loop (:func:`pendolo.sim.simulate`) calls this; the state and
        the time are :attr:`state` and :attr:`t`.
        """
        sc = self.scenario
        if sc is None:
            raise RuntimeError("SampledRig.step() before reset()")
        duty = float(duty)
        events: tuple[Event, ...] | list[Event] = ()
        k, T = self.k, self.T_s
        t = k * T
        if self.held and self._start_k is not None and k >= self._start_k + self.release_after:
            events = [self._release(t, sc)]
        swept = None
        if not self.held:
            now = self.state
            x0, v0 = self.floats[0], self.floats[1]
            u = self._applied if self.delay else duty
            force = sc.pulse_N if t < self._pulse_end - 1e-12 else 0.0
            try:
                state = self._plant(now, u, force)
            except FloatingPointError:
                raise SimulationError(
                    f"the state became non-finite between t = {t:.4f} s and {t + T:.4f} s, "
                    f"from x = {x0!r} m, theta = {float(now[2])!r} rad, duty = {u!r}"
                ) from None
            self.floats = floats = state.tolist()          # plain floats, once per sample
            x1, v1 = floats[0], floats[1]
            if max(abs(x0), abs(x1)) + self._bulge * (abs(v0) + abs(v1)) >= self._switch_x:
                swept = swept_range(x0, v0, x1, v1, T)      # near a switch
            if abs(x1) >= self._x_stop:
                state, hit = apply_end_stops(state, self.params)
                self.floats = state.tolist()
                if bool(np.any(hit)):
                    events = [*events, Event("end_stop", t + T, "left" if x1 < 0 else "right")]
            self.state = state
        self._applied = duty
        self.k = k + 1
        return self._measure(swept), events

    def _release(self, t: float, sc: Scenario) -> Event:
        """The hand lets go: the rod at the scenario's tilt and rate, and its tap."""
        self.held = False
        state = self.state.copy()
        state[2] = sc.theta0 + math.radians(sc.tilt_deg)
        state[3] = sc.rate_rad_s
        if sc.impulse_Ns:
            state = rig_tap(state, sc.impulse_Ns, self.params)
        self.state = state
        self.floats = state.tolist()
        self.release_t, self._pulse_end = t, t + sc.pulse_s
        return Event("release", t, sc.name)

    # ---------------------------------------------------------------- the sensors

    def _measure(self, swept: tuple[float, float] | None) -> Measurement:
        k = self.k
        t = k * self.T_s
        floats = self.floats
        x_ticks, phi_ticks, left, right = self._read(floats[0], floats[2], t, swept)
        if self._quiet:                                # started, no button pressed
            return Measurement(x_ticks, phi_ticks, left, right, False, False)
        start, reset = self._start, self._reset
        if self._start_k is None:
            if t >= self._idle_s - 1e-12:
                start = True
            if start:
                self._start_k = k
        self._start = self._reset = False
        self._quiet = self._start_k is not None
        return Measurement(x_ticks, phi_ticks, left, right, start, reset)

    def __repr__(self) -> str:
        return (f"SampledRig(T_s={self.T_s!r}, noise={self.noise!r}, delay={self.delay!r}, "
                f"ideal_sensing={self.ideal_sensing!r}, integrator={self.integrator!r})")
