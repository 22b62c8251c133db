"""The board's sensors for one rig in plain floats: the simulator's per-sample path.

:class:`pendolo.physics.sensors.RigSensors` is vectorised over a batch of rigs and costs
tens of microseconds per reading for a single one; a closed-loop run reads the sensors
every sample, so the engine uses this scalar twin. It implements the same rules (whole
ticks ``floor(u + phase)`` counted edge by edge, misses that accumulate, switches read
``debounce`` seconds late through a latch that keeps every contact, even one between two
samples) and the tests check that the two give identical readings along random
trajectories. :func:`swept_range` tells the switches where the cart went between samples.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np

from pendolo.params import RigParams
from pendolo.physics.sensors import TIME_TOL

__all__ = ["HERMITE_BULGE", "ScalarRigSensors", "swept_range"]


class _Switch:
    """:class:`pendolo.physics.sensors.LimitSwitch` for one rig: delayed, latched."""

    __slots__ = ("debounce", "level", "loud", "pending", "position", "pressed", "right")

    def __init__(self, position: float, right: bool, debounce: float) -> None:
        self.position, self.right, self.debounce = position, right, debounce
        self.pressed = self.level = False
        self.pending: deque[tuple[float, bool, bool]] = deque()   # (t, contact, reached)
        self.loud = 0                       # entries of ``pending`` with ``reached``

    def sense(self, x: float, t: float, reach: float | None) -> bool:
        pos = self.position
        raw = x >= pos if self.right else x <= pos
        reached = raw or (reach is not None and (reach >= pos if self.right else reach <= pos))
        pending = self.pending
        if not reached and not self.loud and not self.level:
            # nothing reached the switch within the delay: it reads open, whatever is due
            if pending:
                pending.clear()
            self.pressed = False
            return False
        pending.append((t, raw, reached))
        self.loud += reached
        due = t - self.debounce + TIME_TOL
        if pending[0][0] > due:
            self.pressed = self.level
            return self.pressed
        seen = False
        while pending and pending[0][0] <= due:
            _, self.level, got = pending.popleft()
            self.loud -= got
            seen = seen or got
        self.pressed = seen
        return seen


class _Encoder:
    __slots__ = ("cell", "count", "miss", "noise", "phase", "rng", "scale", "zero")

    def __init__(self, scale: float, zero: float, phase: float, noise: float, miss: float,
                 rng: np.random.Generator) -> None:
        self.scale, self.zero, self.phase = scale, zero, phase
        self.noise, self.miss, self.rng = noise, miss, rng
        self.cell = 0
        self.count = 0

    def prime(self, position: float) -> None:
        """Count from ``position`` as if the encoder had followed the shaft there."""
        self.cell = self.count = math.floor((position - self.zero) * self.scale + self.phase)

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

    def prime(self, x: float, theta: float) -> None:
        """Start the counts at the rig's first pose, edges not counted one by one.

        The counts are relative to the rod upright and the cart centred, so a rod that
        rests hanging reads ``-ticks_per_rev / 2`` from the first sample, with no noise or
        misses on the way there (it never travelled that way).
        """
        self.cart.prime(x)
        self.rod.prime(theta)

    def read(self, x: float, theta: float, t: float,
             swept: tuple[float, float] | None = None) -> tuple[int, int, bool, bool]:
        """``(x_ticks, phi_ticks, left, right)`` at cart position ``x`` [m], ``theta``
        [rad] and time ``t`` [s].

        ``swept = (x_lo, x_hi)`` [m], optional: the lowest and highest cart positions since
        the previous reading (:func:`swept_range`), which latch a switch touched in between.
        """
        lo, hi = (None, None) if swept is None else swept
        return (self.cart.update(x), self.rod.update(theta), self.left.sense(x, t, lo),
                self.right.sense(x, t, hi))

    def read_ideal(self, x: float, theta: float, t: float,
                   swept: tuple[float, float] | None = None
                   ) -> tuple[float, float, bool, bool]:
        """:meth:`read` with exact, unquantised ticks (floats): "ideal sensing".

        Equals :func:`pendolo.physics.sensors.ideal_ticks` (tested).
        """
        lo, hi = (None, None) if swept is None else swept
        return ((x - self.cart.zero) * self.cart.scale, (theta - self.rod.zero) * self.rod.scale,
                self.left.sense(x, t, lo), self.right.sense(x, t, hi))


HERMITE_BULGE = 4.0 / 27.0
"""Largest weight of an end slope in a cubic Hermite segment, ``max |s (1 - s)^2|``."""


def swept_range(x0: float, v0: float, x1: float, v1: float, h: float) -> tuple[float, float]:
    """Lowest and highest cart positions [m] over a step of ``h`` [s], after its start.

    The path between two samples is taken as the cubic Hermite segment through the
    positions ``x0, x1`` [m] and velocities ``v0, v1`` [m/s] at its ends (the fourth-order
    integrator's own accuracy is far better than the switches need), so a cart that
    reaches a limit switch and turns back between two samples still touches it. The
    range covers ``(0, h]``: the start belongs to the previous step.

    Examples
    --------
    >>> lo, hi = swept_range(0.19, 1.0, 0.19, -1.0, 0.005)     # out and back
    >>> round(lo, 6), round(hi, 6)
    (0.19, 0.19125)
    >>> swept_range(0.0, 1.0, 0.005, 1.0, 0.005)               # straight on
    (0.005, 0.005)
    """
    lo = hi = x1
    # p(s) = x0 h00 + h v0 h10 + x1 h01 + h v1 h11; p'(s) = a s^2 + b s + c on s in [0, 1]
    a = 6.0 * (x0 - x1) + 3.0 * h * (v0 + v1)
    b = 6.0 * (x1 - x0) - h * (4.0 * v0 + 2.0 * v1)
    c = h * v0
    disc = b * b - 4.0 * a * c
    if disc >= 0.0:
        q = -0.5 * (b + math.copysign(math.sqrt(disc), b))   # no cancellation when a ~ 0
        # the two roots of p', c / q and q / a, each where it exists; no list, so the
        # batch kernels compile this very function (pendolo.sim.batch)
        for k in range(2):
            if k == 0:
                if q == 0.0:
                    continue
                s = c / q
            else:
                if a == 0.0:
                    continue
                s = q / a
            if 0.0 < s < 1.0:
                u = 1.0 - s
                p = (x0 * (1.0 + 2.0 * s) * u * u + h * v0 * s * u * u
                     + x1 * s * s * (3.0 - 2.0 * s) - h * v1 * s * s * u)
                lo, hi = min(lo, p), max(hi, p)
    return lo, hi
