"""The board's sensors for one rig in plain floats: the simulator's per-sample path.

:class:`pendolo.physics.sensors.RigSensors` is vectorised over a batch of rigs and costs
tens of microseconds per reading for a single one; a closed-loop run reads the sensors
every sample, so the engine uses this scalar twin. It implements the same rules (whole
ticks ``floor(u + phase)`` counted edge by edge, misses that accumulate, switches that
follow the contact only after ``debounce`` seconds) and the tests check that the two
give identical readings along random trajectories.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from pendolo.params import RigParams
from pendolo.physics.sensors import TIME_TOL

__all__ = ["ScalarRigSensors"]


class _Switch:
    __slots__ = ("debounce", "position", "pressed", "right", "since")

    def __init__(self, position: float, right: bool, debounce: float) -> None:
        self.position, self.right, self.debounce = position, right, debounce
        self.pressed = False
        self.since: float | None = None        # when the contact began to differ

    def sense(self, x: float, t: float) -> bool:
        raw = x >= self.position if self.right else x <= self.position
        if raw == self.pressed:
            self.since = None
            return self.pressed
        if self.since is None:
            self.since = t
        if t - self.since >= self.debounce - TIME_TOL:
            self.pressed, self.since = raw, None
        return self.pressed


class _Encoder:
    __slots__ = ("cell", "count", "miss", "noise", "phase", "rng", "scale", "zero")

    def __init__(self, scale: float, zero: float, phase: float, noise: float, miss: float,
                 rng: np.random.Generator) -> None:
        self.scale, self.zero, self.phase = scale, zero, phase
        self.noise, self.miss, self.rng = noise, miss, rng
        self.cell = 0
        self.count = 0

    def update(self, position: float) -> int:
        u = (position - self.zero) * self.scale
        if self.noise > 0.0:
            u += self.noise * float(self.rng.standard_normal())
        cell = math.floor(u + self.phase)
        crossed = cell - self.cell                          # signed edges crossed
        if self.miss > 0.0 and crossed:
            missed = int(self.rng.binomial(abs(crossed), self.miss))
            crossed -= missed if crossed > 0 else -missed
        self.cell = cell
        self.count += crossed
        return self.count


class ScalarRigSensors:
    """Encoders and limit switches of one rig, read once per sample (see module doc).

    Parameters
    ----------
    params : RigParams
    phase, noise, miss_probability, rng
        As in :class:`pendolo.physics.sensors.QuadratureEncoder`; calibration is the rod
        upright and the cart centred.
    """

    def __init__(self, params: RigParams, *, phase: float = 0.5, noise: float = 0.0,
                 miss_probability: float = 0.0, rng: Any = None) -> None:
        s = params.sensors
        gen = np.random.default_rng(rng)
        self.cart = _Encoder(s.ticks_per_m, 0.0, phase, noise, miss_probability, gen)
        self.rod = _Encoder(s.ticks_per_rad, math.pi, phase, noise, miss_probability, gen)
        self.left = _Switch(-s.switch_x, False, s.switch_debounce)
        self.right = _Switch(s.switch_x, True, s.switch_debounce)

    def read(self, x: float, theta: float, t: float) -> tuple[int, int, bool, bool]:
        """``(x_ticks, phi_ticks, left, right)`` at cart position ``x`` [m], ``theta``
        [rad] and time ``t`` [s]."""
        return (self.cart.update(x), self.rod.update(theta), self.left.sense(x, t),
                self.right.sense(x, t))

    def read_ideal(self, x: float, theta: float, t: float) -> tuple[float, float, bool, bool]:
        """:meth:`read` with exact, unquantised ticks (floats): "ideal sensing".

        Equals :func:`pendolo.physics.sensors.ideal_ticks` (tested).
        """
        return ((x - self.cart.zero) * self.cart.scale, (theta - self.rod.zero) * self.rod.scale,
                self.left.sense(x, t), self.right.sense(x, t))
