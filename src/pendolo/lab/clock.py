"""Simulated time against the wall clock: how many samples are due now.

The lab runs the rig in real time, times a speed factor: every frame the server asks a
:class:`Pacer` how many sample periods are due since the last frame and runs that many, so a
frame that came late is made up in the next one. When the machine cannot keep up (more than
``max_behind_s`` of wall time due at once), the rest is let go: the simulated time then runs
slower than the wall clock, and :attr:`Pacer.rate` says by how much.

Examples
--------
>>> p = Pacer(0.005, now=0.0)
>>> p.due(0.1), p.due(0.1), p.due(0.1025)
(20, 0, 0)
>>> p.set_speed(2.0, now=0.1025); p.due(0.2025)
40
>>> p.due(10.2025), p.behind_s               # 10 s late: 0.5 s made up, 9.5 s let go
(200, 9.5)
"""

from __future__ import annotations

import math
from collections import deque

from pendolo.errors import InputError

__all__ = ["SPEED_MAX", "SPEED_MIN", "Pacer"]

SPEED_MIN = 0.05
"""The slowest the lab runs: a twentieth of real time."""
SPEED_MAX = 5.0
"""The fastest the lab runs: five times real time."""


class Pacer:
    """Counts the sample periods due at a wall-clock instant.

    Parameters
    ----------
    T_s : float
        Sample period [s].
    now : float
        The wall clock's reading at the start [s] (any monotonic clock).
    speed : float
        Simulated seconds per wall-clock second, in [SPEED_MIN, SPEED_MAX].
    max_behind_s : float
        Wall time that one call may make up [s]; more than that is let go.

    Attributes
    ----------
    samples : int
        Samples counted out so far.
    behind_s : float
        Wall time let go so far [s] (the machine was too slow, or the process stopped).
    paused : bool
    speed : float
    """

    def __init__(self, T_s: float, now: float, *, speed: float = 1.0,
                 max_behind_s: float = 0.5) -> None:
        self.T_s = T_s
        self.max_behind_s = max_behind_s
        self.speed = self._check_speed(speed)
        self.samples = 0
        self.behind_s = 0.0
        self.paused = False
        self._anchor(now)
        self._seen: deque[tuple[float, int]] = deque([(now, 0)])

    @staticmethod
    def _check_speed(speed: float) -> float:
        if isinstance(speed, bool) or not isinstance(speed, int | float) \
                or not SPEED_MIN <= speed <= SPEED_MAX:
            raise InputError(f"speed must be a number >= {SPEED_MIN:g} and <= {SPEED_MAX:g} "
                             f"(simulated seconds per second), got {speed!r}")
        return float(speed)

    def _anchor(self, now: float) -> None:
        """Count from ``now`` on, with the samples counted so far."""
        self._wall0, self._samples0 = now, self.samples

    def due(self, now: float) -> int:
        """The samples due at ``now`` that were not counted yet (0 while paused)."""
        if self.paused:
            return 0
        late = now - self._wall0
        target = self._samples0 + math.floor(late * self.speed / self.T_s + 1e-9)
        n = target - self.samples
        limit = math.ceil(self.max_behind_s * self.speed / self.T_s)
        if n > limit:
            lost = (n - limit) * self.T_s / self.speed
            self.behind_s = round(self.behind_s + lost, 9)
            self._wall0 += lost
            n = limit
        self.samples += max(n, 0)
        self._seen.append((now, self.samples))
        while len(self._seen) > 2 and now - self._seen[1][0] >= 1.0:
            self._seen.popleft()
        return max(n, 0)

    @property
    def rate(self) -> float | None:
        """Simulated seconds per wall second over about the last second, ``None`` while
        paused or before there is a span to measure."""
        (t0, n0), (t1, n1) = self._seen[0], self._seen[-1]
        if self.paused or t1 - t0 < 0.2:
            return None
        return (n1 - n0) * self.T_s / (t1 - t0)

    def pause(self, paused: bool, now: float) -> None:
        """Stop counting, or count on from ``now`` (the pause does not count as late)."""
        if paused == self.paused:
            return
        self.paused = paused
        self._anchor(now)
        self._seen.clear()
        self._seen.append((now, self.samples))

    def set_speed(self, speed: float, now: float) -> None:
        """Run at ``speed`` from ``now`` on."""
        self.speed = self._check_speed(speed)
        self._anchor(now)
        self._seen.clear()
        self._seen.append((now, self.samples))
