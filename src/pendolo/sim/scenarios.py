"""Scenarios: how a run starts and what disturbs it (thesis ch. 12, 15, 17).

Every scenario follows the rig's start sequence (thesis ch. 17): the rod is held upright
by hand with the cart at the rail's centre, START is pressed, the controller calibrates
(the encoders are relative), and when it enters RUN the hand lets go. What differs is
what happens at that instant, the *release*. A swing-up starts from the other rest: the
rod hangs at rest while the controller calibrates, and the release is where it is set
swinging (``hanging``, ``hanging:DEG:RAD_S``).

``tap`` or ``tap:NS``
    the thesis' disturbance: an impulse of NS newton-seconds (default 1) at the cart's
    force input, the rod exactly upright (ch. 12, 15);
``tilt:DEG`` or ``tilt:DEG:RAD_S``
    the rod let go DEG degrees from upright (``phi = +DEG``: top to the left), at rest or
    turning at RAD_S rad/s (the initial states of a region of attraction);
``pulse:N:S``
    a force of N newtons on the cart for S seconds, the rod upright;
``start``
    the whole sequence as on the rig: 0.2 s idle, then START, calibration upright, and the
    rod placed by hand 2 degrees off upright before it is let go (ch. 17);
``hanging`` or ``hanging:DEG:RAD_S``
    the rod hangs at rest, straight down, while the controller calibrates (what a swing-up
    starts from); at the release it is DEG degrees from the downward vertical (positive
    counter-clockwise, as ``theta``) turning at RAD_S rad/s (default 0 and 0: at rest).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pendolo.errors import InputError

__all__ = ["SCENARIO_HELP", "Scenario", "parse_scenario"]

SCENARIO_HELP = "tap[:NS] | tilt:DEG[:RAD_S] | pulse:N:S | start | hanging[:DEG:RAD_S]"


@dataclass(frozen=True)
class Scenario:
    """What happens around the release of the rod.

    Attributes
    ----------
    name : str
        The specification it was parsed from.
    idle_s : float
        Time before START is pressed [s].
    tilt_deg : float
        Rod angle from its rest when let go [deg]: from upright (phi, positive: top to
        the left), or from the downward vertical when ``hanging`` (theta).
    impulse_Ns : float
        Impulse on the cart at release [N s].
    pulse_N, pulse_s : float
        A force on the cart from release for ``pulse_s`` seconds [N, s].
    hanging : bool
        The rod rests hanging, not held upright, until the release.
    rate_rad_s : float
        The rod's angular rate at the release [rad/s].
    """

    name: str
    idle_s: float = 0.0
    tilt_deg: float = 0.0
    impulse_Ns: float = 0.0
    pulse_N: float = 0.0
    pulse_s: float = 0.0
    hanging: bool = False
    rate_rad_s: float = 0.0

    @property
    def theta0(self) -> float:
        """The rod's angle while held, before the release [rad]: pi upright, 0 hanging."""
        return 0.0 if self.hanging else math.pi


def _number(spec: str, field: str, text: str, *, low: float, high: float) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"scenario {spec!r}: {field} must be a number, got {text!r}") from None
    if not math.isfinite(value) or not low <= value <= high:
        raise InputError(f"scenario {spec!r}: {field} must be between {low:g} and {high:g}, "
                         f"got {value!r}")
    return value


def parse_scenario(spec: str) -> Scenario:
    """Parse a scenario specification (see the module docstring).

    Examples
    --------
    >>> parse_scenario("tilt:5").tilt_deg
    5.0
    >>> sc = parse_scenario("hanging:3:-0.2")
    >>> sc.hanging, sc.theta0, sc.tilt_deg, sc.rate_rad_s
    (True, 0.0, 3.0, -0.2)
    """
    kind, *args = spec.split(":")
    if kind == "tap" and len(args) <= 1:
        impulse = _number(spec, "the impulse [N s]", args[0], low=-100, high=100) if args else 1.0
        return Scenario(spec, impulse_Ns=impulse)
    if kind == "tilt" and len(args) in (1, 2):
        tilt = _number(spec, "the tilt [deg]", args[0], low=-180, high=180)
        rate = _number(spec, "the rate [rad/s]", args[1], low=-50, high=50) if args[1:] else 0.0
        return Scenario(spec, tilt_deg=tilt, rate_rad_s=rate)
    if kind == "pulse" and len(args) == 2:
        force = _number(spec, "the force [N]", args[0], low=-1000, high=1000)
        duration = _number(spec, "the duration [s]", args[1], low=0, high=1000)
        return Scenario(spec, pulse_N=force, pulse_s=duration)
    if kind == "start" and not args:
        return Scenario(spec, idle_s=0.2, tilt_deg=2.0)
    if kind == "hanging" and len(args) in (0, 2):
        if not args:
            return Scenario(spec, hanging=True)
        offset = _number(spec, "the offset [deg]", args[0], low=-180, high=180)
        rate = _number(spec, "the rate [rad/s]", args[1], low=-50, high=50)
        return Scenario(spec, tilt_deg=offset, hanging=True, rate_rad_s=rate)
    raise InputError(f"scenario must be one of {SCENARIO_HELP}, got {spec!r}")
