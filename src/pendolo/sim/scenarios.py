"""Scenarios: how a run starts and what disturbs it (thesis ch. 12, 15, 17).

Every scenario follows the rig's start sequence (thesis ch. 17): the rod is held upright
by hand with the cart at the rail's centre, START is pressed, the controller calibrates
(the encoders are relative), and when it enters RUN the hand lets go. What differs is
what happens at that instant, the *release*:

``tap`` or ``tap:NS``
    the thesis' disturbance: an impulse of NS newton-seconds (default 1) at the cart's
    force input, the rod exactly upright (ch. 12, 15);
``tilt:DEG``
    the rod let go DEG degrees from upright, at rest (``phi = +DEG``: top to the left);
``pulse:N:S``
    a force of N newtons on the cart for S seconds, the rod upright;
``start``
    the whole sequence as on the rig: 0.2 s idle, then START, calibration upright, and the
    rod placed by hand 2 degrees off upright before it is let go (ch. 17).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pendolo.errors import InputError

__all__ = ["SCENARIO_HELP", "Scenario", "parse_scenario"]

SCENARIO_HELP = "tap[:NS] | tilt:DEG | pulse:N:S | start"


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
        Rod angle from upright when let go [deg] (phi, positive: top to the left).
    impulse_Ns : float
        Impulse on the cart at release [N s].
    pulse_N, pulse_s : float
        A force on the cart from release for ``pulse_s`` seconds [N, s].
    """

    name: str
    idle_s: float = 0.0
    tilt_deg: float = 0.0
    impulse_Ns: float = 0.0
    pulse_N: float = 0.0
    pulse_s: float = 0.0


def _number(spec: str, field: str, text: str, *, low: float, high: float) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"scenario {spec!r}: {field} must be a number, got {text!r}") from None
    if not math.isfinite(value) or not low <= value <= high:
        raise InputError(f"scenario {spec!r}: {field} must be between {low:g} and {high:g}, "
                         f"got {value:g}")
    return value


def parse_scenario(spec: str) -> Scenario:
    """Parse a scenario specification (see the module docstring).

    Examples
    --------
    >>> parse_scenario("tilt:5")
    Scenario(name='tilt:5', idle_s=0.0, tilt_deg=5.0, impulse_Ns=0.0, pulse_N=0.0, pulse_s=0.0)
    """
    kind, *args = spec.split(":")
    if kind == "tap" and len(args) <= 1:
        impulse = _number(spec, "the impulse [N s]", args[0], low=-100, high=100) if args else 1.0
        return Scenario(spec, impulse_Ns=impulse)
    if kind == "tilt" and len(args) == 1:
        return Scenario(spec, tilt_deg=_number(spec, "the tilt [deg]", args[0],
                                               low=-180, high=180))
    if kind == "pulse" and len(args) == 2:
        force = _number(spec, "the force [N]", args[0], low=-1000, high=1000)
        duration = _number(spec, "the duration [s]", args[1], low=0, high=1000)
        return Scenario(spec, pulse_N=force, pulse_s=duration)
    if kind == "start" and not args:
        return Scenario(spec, idle_s=0.2, tilt_deg=2.0)
    raise InputError(f"scenario must be one of {SCENARIO_HELP}, got {spec!r}")
