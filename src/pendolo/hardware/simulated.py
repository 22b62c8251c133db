"""The board's hardware layer on the simulated rig: the firmware's loop on a SampledRig.

:class:`SimulatedHardware` has the methods of the hardware layer
(:mod:`pendolo.hardware.firmware`): the counts and switches come from a
:class:`~pendolo.sim.sampled.SampledRig`, the duty drives it, and the rig advances one
sample period each time the loop waits for its tick, with the duty last driven held over
the period (as the PWM holds it). The serial link is a *link* object with
``receive() -> bytes`` and ``transmit(data)`` (a pseudo-terminal in the virtual rig,
:mod:`pendolo.hardware.virtual`; memory in the tests); the tick comes from a *clock*
with ``wait() -> n`` and ``set_period(T_s)`` (real time in the virtual rig; none: as fast
as the computer goes).

The operator is simulated as thesis ch. 17 describes the rig's start: the rod held
upright by hand, the cart at the rail's centre; START calibrates and, as the supervisor
enters RUN, the hand lets go with a small tilt (``tilt_deg``, 2 degrees as the ``start``
scenario). RESET brings the hand back: the rod upright and the cart centred again, ready
for the next START; a START with the rod already let go (after STOP) does the same first.

A swing-up starts from the other rest (the ``hanging`` scenario): when the firmware loads
a law that starts hanging (:meth:`SimulatedHardware.pose`), the operator leaves the rod
hanging at rest with the cart centred, and RESET puts it back there; loading a law that
starts upright brings the hand back to hold the rod up. The tilt is for the upright start
only: a hanging rod is let go at rest.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Protocol

from pendolo.params import RigParams, TimingParams, preset
from pendolo.sim.sampled import SampledRig
from pendolo.sim.scenarios import Scenario

__all__ = ["HANGING", "Clock", "Link", "MemoryLink", "SimulatedHardware", "rig_config"]

HANGING = Scenario("hanging", idle_s=math.inf, hanging=True)
"""The rest a swing-up starts from: the rod hanging at rest, START by the host only."""


class Link(Protocol):
    """The serial link as the hardware layer sees it."""

    def receive(self) -> bytes:
        """What the host sent since the last call (``b""`` for nothing), at once."""

    def transmit(self, data: bytes) -> None:
        """Bytes to the host; never holds the loop up."""


class Clock(Protocol):
    """The loop's tick."""

    def wait(self) -> int:
        """Until the next tick; the periods elapsed (0: stop the loop)."""

    def set_period(self, T_s: float) -> None:
        """The new sample period [s]."""


class MemoryLink:
    """A link in memory: bytes queued for the board, frames the board sent.

    ``inbox`` is consumed by :meth:`receive` (all of it at each call); ``sent`` collects
    what the board transmits, one item per call.
    """

    def __init__(self) -> None:
        self.inbox = bytearray()
        self.sent: list[bytes] = []

    def receive(self) -> bytes:
        data = bytes(self.inbox)
        self.inbox.clear()
        return data

    def transmit(self, data: bytes) -> None:
        self.sent.append(bytes(data))


def rig_config(params: RigParams) -> object:
    """The board's :class:`~pendolo.hardware.firmware.RigConfig` for ``params``."""
    from pendolo.hardware.firmware import RigConfig

    s = params.sensors
    return RigConfig(params.timing.T_s, ticks_per_rev=s.ticks_per_rev, rail_ticks=s.rail_ticks,
                     rail_length=s.rail_length)


class SimulatedHardware:
    """The hardware layer of the firmware's loop on the simulated rig (module docstring).

    Parameters
    ----------
    params : RigParams, optional
        The rig (default: the thesis preset); its ``timing.T_s`` is the first period.
    link : Link, optional
        The serial link (default: a :class:`MemoryLink`).
    clock : Clock, optional
        The tick; ``None``: every wait is one period, at once.
    tilt_deg : float
        The rod's tilt from upright when the hand lets go [deg].
    seed : int
        Seed of the encoders' noise.
    noise : float
        Encoder edge jitter [ticks] (``SampledRig``'s).
    """

    repl = False
    """There is no REPL to leave for."""

    def __init__(self, params: RigParams | None = None, *, link: Link | None = None,
                 clock: Clock | None = None, tilt_deg: float = 2.0, seed: int = 0,
                 noise: float = 0.0) -> None:
        self.params = params if params is not None else preset()
        self.link: Link = link if link is not None else MemoryLink()
        self.clock = clock
        self.upright = Scenario(f"tilt:{tilt_deg:g}", idle_s=math.inf, tilt_deg=tilt_deg)
        self.scenario = self.upright
        self.seed, self.noise = seed, noise
        self.duty = 0.0
        self._make_rig(self.params.timing.T_s)

    def _make_rig(self, T_s: float) -> None:
        params = replace(self.params, timing=TimingParams(T_s=T_s))
        self.rig = SampledRig(params, seed=self.seed, noise=self.noise)
        self._m = self.rig.reset(self.scenario)
        self._reset = False

    # ---------------------------------------------------------------- the layer

    def wait(self) -> int:
        """The next tick: the rig advances one period with the duty last driven."""
        elapsed = 1 if self.clock is None else self.clock.wait()
        if elapsed > 0:
            self._m, _ = self.rig.advance(self.duty)
        return elapsed

    def read(self) -> tuple[int, int, bool, bool, bool, bool]:
        m = self._m
        reset, self._reset = self._reset, False
        return (int(m.x_ticks), int(m.phi_ticks), bool(m.left_switch), bool(m.right_switch),
                bool(m.start), bool(m.reset) or reset)

    def drive(self, duty: float) -> None:
        self.duty = float(duty)

    def press(self, start: bool = False, reset: bool = False) -> None:
        """START or RESET from the host; the simulated hand acts on them."""
        if reset or (start and not self.rig.held):
            self._m = self.rig.reset(self.scenario)      # rod at its rest, cart centred
            self._reset = self._reset or reset
        if start:
            self.rig.press(start=True)                   # let go after the calibration

    def pose(self, hanging: bool) -> None:
        """A law that starts hanging (or upright) was loaded: the rod put there, at rest,
        the cart centred, if it is not the rest the rig was left in."""
        if hanging == self.scenario.hanging:
            return
        self.scenario = HANGING if hanging else self.upright
        self._m = self.rig.reset(self.scenario)

    def receive(self) -> bytes:
        return self.link.receive()

    def transmit(self, data: bytes) -> None:
        self.link.transmit(data)

    def set_period(self, T_s: float) -> None:
        """A new sample period: the rig made again for it, held as at the start."""
        self._make_rig(T_s)
        if self.clock is not None:
            self.clock.set_period(T_s)

    def leave(self) -> None:
        """Nothing to leave for (:attr:`repl` is False)."""
