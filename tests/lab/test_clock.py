"""The lab's pacing: samples due by the wall clock, late frames made up, the rest let go."""

from __future__ import annotations

import pytest

from pendolo.errors import InputError
from pendolo.lab.clock import SPEED_MAX, SPEED_MIN, Pacer


def test_the_samples_due_follow_the_wall_clock_exactly_over_many_frames() -> None:
    p = Pacer(0.005, now=100.0)
    total = sum(p.due(100.0 + 0.025 * k + 0.003 * (k % 3)) for k in range(1, 401))
    # 400 frames of 25 ms, jittered: the last at 10.003 s, 2000 samples of 5 ms (floor)
    assert total == p.samples == 2000
    assert p.behind_s == 0.0
    assert p.rate == pytest.approx(1.0, rel=0.05)


def test_a_late_frame_is_made_up_up_to_the_limit() -> None:
    p = Pacer(0.005, now=0.0, max_behind_s=0.5)
    assert p.due(0.3) == 60                   # 0.3 s late: all made up
    assert p.due(2.3) == 100                  # 2 s late: 0.5 s made up, 1.5 s let go
    assert p.behind_s == pytest.approx(1.5)
    assert p.due(2.325) == 5                  # and on from there in real time


def test_speed_and_pause() -> None:
    p = Pacer(0.005, now=0.0)
    p.set_speed(0.5, now=0.0)
    assert sum(p.due(0.1 * k) for k in range(1, 11)) == 100     # half real time
    p.pause(True, now=1.0)
    assert p.due(5.0) == 0 and p.rate is None
    p.pause(False, now=5.0)                   # a pause is not lateness
    assert p.due(5.1) == 10 and p.behind_s == 0.0
    for bad in (0.0, SPEED_MIN / 2, SPEED_MAX * 2, float("nan"), "2", True):
        with pytest.raises(InputError, match=r"speed must be a number >= 0\.05 and <= 5"):
            p.set_speed(bad, now=6.0)  # type: ignore[arg-type]
    assert p.speed == 0.5
