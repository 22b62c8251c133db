"""The lab's rig: a simulated rig, its controller and the operator's hands (thesis ch. 17).

A :class:`LabSession` is what the page drives, without any networking: a
:class:`~pendolo.sim.SampledRig` stepped one sample at a time with a controller built from a
spec string (:func:`pendolo.controllers.build`), and the three things the operator does:

START
    pressed on the board; the supervisor calibrates (the encoders are relative) and, on
    the sample it enters RUN, the hand lets go of the rod (``SampledRig.release_after``);
RESET
    pressed on the board (the supervisor returns to IDLE, duty 0) while the operator puts
    the rig back as the thesis leaves it before START: the rod held upright and at rest,
    the cart at the rail's centre (ch. 17); for a swing-up the rod hangs at rest instead;
TAP
    a finger's tap on the cart, an impulse in newton-seconds (thesis ch. 12), once the
    rod has been let go.

Choosing another controller is loading other firmware: the rig is put back as after RESET.
The cascade's six gains can be changed while it runs (``PID.set_tunings``, the firmware's
``setTunings``), and stay until another controller is chosen.

Examples
--------
>>> s = LabSession(controller="cascade:tuned")
>>> s.mode, s.held
('IDLE', True)
>>> s.start()
>>> _ = s.advance(400)                      # 2 s
>>> s.mode, s.held, abs(s.phi) < 0.01
('RUN', False, True)
>>> s.set_gains({"kp_phi": 0.02})["kp_phi"]
0.02
"""

from __future__ import annotations

import contextlib
import math
from collections import deque
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from pendolo.controllers.build import LAWS, build, parse_spec
from pendolo.controllers.cascade import CascadeLaw
from pendolo.controllers.gains import MAX_GAIN
from pendolo.controllers.supervisor import RUN, Supervisor
from pendolo.errors import InputError, SimulationError, shown
from pendolo.params import RigParams, preset
from pendolo.sim.sampled import SampledRig
from pendolo.sim.scenarios import Scenario, parse_scenario

__all__ = ["GAIN_KEYS", "GAIN_RANGES", "IMPULSE_MAX", "PRESET_CONTROLLERS", "LabSession",
           "Sample", "held_scenario", "offered_controllers"]

GAIN_KEYS = ("kp_phi", "ki_phi", "kd_phi", "kp_x", "ki_x", "kd_x")
"""The cascade's six gains, in the order of the page's sliders."""

GAIN_RANGES: dict[str, tuple[float, str]] = {
    "kp_phi": (0.5, "1/tick"),
    "ki_phi": (10.0, "1/(tick s)"),
    "kd_phi": (0.01, "s/tick"),
    "kp_x": (0.01, "1"),
    "ki_x": (0.002, "1/s"),
    "kd_x": (0.005, "s"),
}
"""Each slider's span ``+-R`` and the gain's unit (``scaling = "continuous"``): about three
times the largest preset's magnitude (theory, practical, tuned; docs/controllers.md, "Gain
sets"), both signs so that a wrong sign can be tried. The page's text boxes take any value
up to ``MAX_GAIN``."""

IMPULSE_MAX = 5.0
"""Largest tap [N s]: five times the thesis' 1 N s (ch. 12)."""

PRESET_CONTROLLERS: tuple[tuple[str, str], ...] = (
    ("cascade:theory", "cascade, the thesis' gains: theory (ch. 15)"),
    ("cascade:practical", "cascade, the thesis' gains: practical (ch. 18)"),
    ("cascade:tuned", "cascade, tuned gains (pendolo tune)"),
    ("lqg", "LQG: Kalman filter and LQR"),
    ("swingup", "swing-up from hanging"),
)
"""The controllers the page offers, as spec and label (``swingup`` only when a law of that
name exists in :data:`pendolo.controllers.build.LAWS`)."""

HISTORY_S = 10.0
"""How much of the past a session keeps for a page that connects late [s]."""

STOP_GAP_S = 0.1
"""Contacts with an end stop closer than this in time [s] are told as one."""

Sample = tuple[float, float, float, float, float | None]
"""One sample: ``(t [s], x [m], phi [rad], duty, phi setpoint [rad] or None)``; ``phi``
in (-pi, pi], 0 upright, positive leaning left (docs/model.md); the duty is the one held
during the period that ended at ``t``; the setpoint is the cascade's, in RUN."""


def offered_controllers(spec: str | None = None) -> list[tuple[str, str]]:
    """The page's controller choices: the presets whose law exists, and ``spec`` if it is
    another (a gain file, an LQG design file), last.

    Examples
    --------
    >>> [s for s, _ in offered_controllers("lqg")][:4]
    ['cascade:theory', 'cascade:practical', 'cascade:tuned', 'lqg']
    """
    offered = [(s, label) for s, label in PRESET_CONTROLLERS if s.partition(":")[0] in LAWS]
    if spec is not None and spec not in [s for s, _ in offered]:
        offered.append((spec, spec))
    return offered


def held_scenario(law: str) -> Scenario:
    """How the operator leaves the rig for ``law`` until START: the rod held upright
    (``hanging`` at rest for a swing-up), START never pressed by itself.

    Examples
    --------
    >>> held_scenario("lqg").idle_s
    inf
    """
    base = Scenario("held")
    if law == "swingup":
        with contextlib.suppress(InputError):     # a rig without a hanging start: upright
            base = parse_scenario("hanging")
    return replace(base, idle_s=math.inf)


def _wrap(angle: float) -> float:
    """``angle`` in [-pi, pi] [rad]."""
    return math.remainder(angle, 2.0 * math.pi)


class LabSession:
    """The rig, its controller and the operator, stepped by whoever keeps the time.

    Parameters
    ----------
    params : RigParams, optional
        The rig (default: the ``thesis`` preset).
    controller : str
        The spec of the first controller (:func:`pendolo.controllers.build`).
    seed : int
        Seed of the rig's noise generator (no noise by default: kept for repeatability).

    Raises
    ------
    InputError
        A spec that names no controller, or a controller made for another sample period.
    """

    def __init__(self, params: RigParams | None = None, controller: str = "lqg", *,
                 seed: int = 0) -> None:
        self.params = params if params is not None else preset()
        self.rig = SampledRig(self.params, seed=seed)
        self.T_s = self.rig.T_s
        self.history: deque[Sample] = deque(maxlen=round(HISTORY_S / self.T_s))
        self.events: list[dict[str, Any]] = []
        self.offered = offered_controllers(controller)
        self.install(controller, self.make(controller))
        self._warm_up()

    # ---------------------------------------------------------------- controllers

    def make(self, spec: str) -> Supervisor:
        """A new controller for ``spec`` on this rig (slow for some laws: callers may run
        it off the loop); ``InputError`` for a bad spec or sample period."""
        controller = build(spec, self.params)
        if not math.isclose(controller.T_s, self.T_s, rel_tol=1e-9):
            raise InputError(f"controller {spec!r} was made for T_s = {controller.T_s!r} s, "
                             f"the rig samples every {self.T_s!r} s")
        return controller

    def install(self, spec: str, controller: Supervisor) -> None:
        """Run ``controller`` from now on (loading firmware): the rig is put back too."""
        self.spec = spec
        self.law_name = parse_spec(spec)[0]
        self.controller = controller
        self.reset()

    @property
    def is_cascade(self) -> bool:
        """Whether the controller is the double loop, whose six gains can be changed."""
        return isinstance(self.controller.law, CascadeLaw)

    @property
    def gains(self) -> dict[str, float] | None:
        """The cascade's gains as its two PIDs use them now; ``None`` for another law."""
        law = self.controller.law
        if not isinstance(law, CascadeLaw):
            return None
        kp_phi, ki_phi, kd_phi = law.pid_phi.gains
        kp_x, ki_x, kd_x = law.pid_x.gains
        return {"kp_phi": kp_phi, "ki_phi": ki_phi, "kd_phi": kd_phi,
                "kp_x": kp_x, "ki_x": ki_x, "kd_x": kd_x}

    def set_gains(self, changes: Mapping[str, Any]) -> dict[str, float]:
        """Change some of the cascade's gains at once; the others keep their values.

        Every value is checked before any is applied: a number, finite, ``|gain| <=
        MAX_GAIN``. Returns the gains now in use. ``InputError`` otherwise, naming the key.
        """
        gains = self.gains
        if gains is None:
            raise InputError(f"gains: the controller {self.spec} is not a cascade and has no "
                             "PID gains")
        if not changes:
            raise InputError(f"gains: name at least one of {', '.join(GAIN_KEYS)}")
        new = dict(gains)
        for key, value in changes.items():
            if key not in GAIN_KEYS:
                raise InputError(f"gains: unknown gain {shown(key)}; expected one of "
                                 f"{', '.join(GAIN_KEYS)}")
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InputError(f"{key} must be a number, got {shown(value)}")
            if not math.isfinite(value) or abs(value) > MAX_GAIN:
                raise InputError(f"{key} must be a finite number >= {-MAX_GAIN:g} and <= "
                                 f"{MAX_GAIN:g}, got {shown(value)}")
            new[key] = float(value)
        law = self.controller.law
        assert isinstance(law, CascadeLaw)
        try:
            law.pid_phi.set_tunings(new["kp_phi"], new["ki_phi"], new["kd_phi"])
            law.pid_x.set_tunings(new["kp_x"], new["ki_x"], new["kd_x"])
        except (TypeError, ValueError) as exc:          # e.g. the signs "berk" needs
            law.pid_phi.set_tunings(gains["kp_phi"], gains["ki_phi"], gains["kd_phi"])
            law.pid_x.set_tunings(gains["kp_x"], gains["ki_x"], gains["kd_x"])
            raise InputError(f"gains: {exc}") from None
        return new

    # ---------------------------------------------------------------- the operator

    def reset(self) -> None:
        """RESET on the board (the supervisor's ``reset()``: IDLE, duty 0), and the rig put
        back as the operator leaves it."""
        self.scenario = held_scenario(self.law_name)
        self._m = self.rig.reset(self.scenario)
        self.controller.reset()
        self.duty = 0.0
        self.mode = self.controller.status.mode
        self.history.clear()
        self._at_stop: dict[str, float] = {}
        rod = "hanging" if self.hanging else "held upright"
        self._note("reset", f"the rod {rod}, the cart centred; controller {self.spec}")

    def start(self) -> None:
        """Press START: the next sample carries it."""
        self.rig.press(start=True)

    def tap(self, impulse: float) -> None:
        """Tap the cart with ``impulse`` [N s] (positive: to the right), once let go."""
        if isinstance(impulse, bool) or not isinstance(impulse, int | float) \
                or not math.isfinite(impulse) or not 0 < abs(impulse) <= IMPULSE_MAX:
            raise InputError(f"tap: impulse must be a number with 0 < |impulse| <= "
                             f"{IMPULSE_MAX:g} N s, got {shown(impulse)}")
        if self.rig.held:
            raise InputError("tap: the rod is still held by hand; press START first")
        self.rig.tap(float(impulse))
        self._note("tap", f"{impulse:+g} N s on the cart")

    # ---------------------------------------------------------------- the time

    def advance(self, n: int) -> list[Sample]:
        """Run ``n`` samples; return them (also kept in :attr:`history`).

        A simulation that fails numerically puts the rig back (as RESET) and raises
        :class:`~pendolo.errors.SimulationError` with the reason.
        """
        rig, ctl = self.rig, self.controller
        status = ctl.status
        telemetry = status.telemetry
        rad_per_tick = 2.0 * math.pi / self.params.sensors.ticks_per_rev
        out: list[Sample] = []
        m = self._m
        for _ in range(n):
            duty = ctl.step(m)
            try:
                m, events = rig.advance(duty)
            except SimulationError:
                self.reset()
                raise
            floats = rig.floats
            sp = telemetry.get("phi_setpoint_ticks") if ctl.mode == RUN else None
            out.append((rig.t, floats[0], _wrap(floats[2] - math.pi), duty,
                        None if sp is None else sp * rad_per_tick))
            for event in events:
                self._event(event.kind, event.detail)
            if status.mode != self.mode:
                self.mode = status.mode
                self._note("mode", self.mode + (f": {status.detail}" if status.detail else ""))
        self._m = m
        self.duty = out[-1][3] if out else self.duty
        self.history.extend(out)
        return out

    def _event(self, kind: str, detail: str) -> None:
        """Note a rig's event: the release in words, one cart's stay at an end stop once."""
        if kind == "release":
            self._note(kind, "the rod is free to swing" if abs(self.phi) > math.pi / 2
                       else "the hand lets go of the rod")
        elif kind == "end_stop":
            last = self._at_stop.get(detail, -math.inf)
            self._at_stop[detail] = self.rig.t
            if self.rig.t - last > STOP_GAP_S:
                self._note(kind, f"the cart hits the {detail} end stop")
        else:
            self._note(kind, detail)

    def _note(self, kind: str, detail: str) -> None:
        self.events.append({"t": round(self.rig.t, 9), "kind": kind, "detail": detail})

    def take_events(self) -> list[dict[str, Any]]:
        """The events since the last call: ``{"t", "kind", "detail"}``, oldest first."""
        events, self.events = self.events, []
        return events

    def _warm_up(self) -> None:
        """Step a spare rig through a release once, so that the first START does not wait
        for the integrator's compilation."""
        spare = SampledRig(self.params, seed=0)
        spare.reset(self.scenario)
        spare.press(start=True)
        for _ in range(spare.release_after + 2):
            spare.advance(0.0)

    # ---------------------------------------------------------------- what is seen

    @property
    def t(self) -> float:
        """The time of the current sample [s]."""
        return self.rig.t

    @property
    def x(self) -> float:
        """The cart's position [m], 0 at the rail's centre."""
        return self.rig.floats[0]

    @property
    def phi(self) -> float:
        """The rod's angle from upright [rad], in [-pi, pi]."""
        return _wrap(self.rig.floats[2] - math.pi)

    @property
    def held(self) -> bool:
        """Whether the operator's hand still holds the rod (before the release)."""
        return self.rig.held

    @property
    def hanging(self) -> bool:
        """Whether the rig waits with the rod hanging (a swing-up's start)."""
        return abs(self.phi) > math.pi / 2 and self.held

    def snapshot(self) -> dict[str, Any]:
        """The session as JSON types: what the server reports of itself."""
        status = self.controller.status
        return {"t": self.t, "x_m": self.x, "phi_rad": self.phi, "duty": self.duty,
                "mode": status.mode, "fault": status.fault, "detail": status.detail,
                "held": self.held, "controller": self.spec, "gains": self.gains}
