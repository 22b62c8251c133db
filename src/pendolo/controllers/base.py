"""The board's controller interface: ``reset()``, ``step(measurement) -> duty``, ``status``.

Sign conventions (thesis ch. 6; docs/model.md, "Conventions")
------------------------------------------------------------
- ``x``: the cart's position along the rail, 0 at the rail's centre, positive to the right.
- ``theta``: the rod's angle from the downward vertical (0 hanging, pi upright), positive
  counter-clockwise seen with x to the right; ``phi = theta - pi``, 0 upright. The rod's
  centre of mass is at ``x + L sin(theta) = x - L sin(phi)``, so a positive ``phi`` leans the
  rod's top to the left (towards negative x).
- Force and duty: a positive force on the cart (to the right) makes ``phi`` accelerate
  positively (the rod tips further left, linearised ``phi_dd = ... + m L F / q``). The duty
  is in [-1, 1]; a positive duty pushes the cart to the right (a positive force).

This file must stay plain Python that MicroPython runs unchanged (see ``pid.py``).
"""

# ruff: noqa: UP031  (%-formatting: every MicroPython port has it; f-strings are a build option)

import math

__all__ = ["FAULT_FALL", "FAULT_KINDS", "FAULT_LIMIT_SWITCH", "FAULT_STALL", "Controller", "Law",
           "Measurement", "Status", "matrix", "number", "vector"]


def number(name, value):
    """``value`` as a float, or TypeError/ValueError naming ``name`` if it is not finite."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError("%s must be a number, got %r" % (name, value))
    if not math.isfinite(value):
        raise ValueError("%s must be a finite number, got %r" % (name, value))
    return float(value)


def vector(name, values, n):
    """A list of ``n`` finite floats (the laws' gains and columns)."""
    try:
        items = list(values)
    except TypeError:
        raise TypeError("%s must be a list of %d numbers, got %r" % (name, n, values)) from None
    if len(items) != n:
        raise ValueError("%s must have %d entries, got %d" % (name, n, len(items)))
    return [number("%s[%d]" % (name, i), v) for i, v in enumerate(items)]


def matrix(name, rows, n, m):
    """A list of ``n`` lists of ``m`` finite floats."""
    try:
        items = list(rows)
    except TypeError:
        raise TypeError("%s must be a list of %d rows, got %r" % (name, n, rows)) from None
    if len(items) != n:
        raise ValueError("%s must have %d rows, got %d" % (name, n, len(items)))
    return [vector("%s[%d]" % (name, i), row, m) for i, row in enumerate(items)]


class Measurement:
    """What the controller reads from the rig at one sample.

    Parameters
    ----------
    x_ticks : int
        Cart (motor) encoder count [ticks]; positive to the right. The encoders are
        relative: the count is 0 wherever counting began, and the controller's calibration
        subtracts the count it reads with the cart at the rail's centre.
    phi_ticks : int
        Rod encoder count [ticks], in the sense of ``phi`` (positive: the rod's top to the
        left). The controller's calibration subtracts the count it reads with the rod
        upright, so a count already relative to upright (as the simulator's) works too.
    left_switch, right_switch : bool
        The limit switches at the rail's ends; True while pressed.
    start, reset : bool
        The START and RESET push buttons; True on the sample in which they are pressed.

    Notes
    -----
    No validation is done here: the board builds one of these every sample. The encoder
    counts are the raw, relative counts of the quadrature decoders (500 lines, x4 = 2000
    ticks/rev on the rod; 39540 ticks over the 0.39 m rail; thesis ch. 9).
    """

    __slots__ = ("left_switch", "phi_ticks", "reset", "right_switch", "start", "x_ticks")

    def __init__(self, x_ticks=0, phi_ticks=0, left_switch=False, right_switch=False,
                 start=False, reset=False):
        self.x_ticks = x_ticks
        self.phi_ticks = phi_ticks
        self.left_switch = left_switch
        self.right_switch = right_switch
        self.start = start
        self.reset = reset

    def _fields(self):
        return (self.x_ticks, self.phi_ticks, self.left_switch, self.right_switch,
                self.start, self.reset)

    def __eq__(self, other):
        if not isinstance(other, Measurement):
            return NotImplemented
        return self._fields() == other._fields()

    def __repr__(self):
        return ("Measurement(x_ticks=%r, phi_ticks=%r, left_switch=%r, right_switch=%r,"
                " start=%r, reset=%r)" % self._fields())


FAULT_LIMIT_SWITCH = "limit_switch"
"""Fault kind: a limit switch closed in CALIBRATE or RUN."""
FAULT_FALL = "fall"
"""Fault kind: the law's notion of "fallen" held (default: ``|phi|`` past the fall limit)."""
FAULT_STALL = "stall"
"""Fault kind: the cart's count did not change for a while at a high duty."""
FAULT_KINDS = (FAULT_LIMIT_SWITCH, FAULT_FALL, FAULT_STALL)


class Status:
    """What a controller reports of itself after each sample.

    One record per controller, updated in place every sample (the board allocates
    nothing per sample); copy what you want to keep, e.g. with :meth:`snapshot`.

    Attributes
    ----------
    mode : str
        The supervisor's mode (``IDLE``, ``CALIBRATE``, ``RUN``, ``FAULT``), or in RUN the
        law's own mode when it has several (e.g. a swing-up's).
    fault : str or None
        The kind of the fault, one of :data:`FAULT_KINDS`, in FAULT; ``None`` otherwise.
        A constant to compare with, never text to parse.
    detail : str or None
        One line for people saying why the controller faulted; ``None`` otherwise.
    telemetry : dict
        Named numbers the law wants recorded (e.g. the cascade's ``phi_setpoint_ticks``);
        the names are fixed when the law is built.
    """

    def __init__(self, mode, telemetry=None):
        self.mode = mode
        self.fault = None
        self.detail = None
        self.telemetry = telemetry if telemetry is not None else {}

    def snapshot(self):
        """An independent copy of the record as it is now."""
        s = Status(self.mode, dict(self.telemetry))
        s.fault = self.fault
        s.detail = self.detail
        return s

    def __repr__(self):
        return ("Status(mode=%r, fault=%r, detail=%r, telemetry=%r)"
                % (self.mode, self.fault, self.detail, self.telemetry))


class Law:
    """A control law the :class:`~pendolo.controllers.supervisor.Supervisor` runs in RUN.

    The supervisor owns the modes, the calibration and the safety checks; a law only maps
    the counts relative to the calibration zero to a duty. Subclasses set :attr:`T_s`
    and :attr:`telemetry` and implement :meth:`reset` and :meth:`step`.
    """

    T_s = 0.0
    """The sample period [s] the law was built for."""

    mode = None
    """The law's own mode, reported as the controller's mode in RUN; ``None``: ``RUN``."""

    def __init__(self):
        self.telemetry = {}

    def reset(self):
        """Forget the past: called at RESET and when a calibration completes."""
        raise NotImplementedError("reset() is not implemented by " + type(self).__name__)

    def step(self, x, phi):
        """One sample in RUN: cart ``x`` and rod ``phi`` [ticks] from the calibration
        zero (``phi`` 0 upright, positive leaning left); return the duty in [-1, 1]."""
        raise NotImplementedError("step() is not implemented by " + type(self).__name__)

    def fallen(self, phi, limit_ticks):
        """Whether the rod at ``phi`` [ticks] counts as fallen, for this law.

        Default: ``|phi| > limit_ticks`` (the supervisor's fall limit). A law that
        starts with the rod hanging (a swing-up) says otherwise.
        """
        return abs(phi) > limit_ticks


class Controller:
    """The interface every board-side controller has (a protocol, documented here).

    Call :meth:`reset` once, then :meth:`step` once per sample period ``T_s`` [s] with
    the sample's :class:`Measurement`; it returns the duty in [-1, 1] to apply until the
    next sample, and :attr:`status` tells the mode, the fault kind and the telemetry. The
    sample period is fixed at construction and never read from a clock.
    :class:`~pendolo.controllers.supervisor.Supervisor` is the implementation.
    """

    T_s = 0.0
    """The sample period [s] the controller was built for."""

    status = Status("IDLE")
    """The record of the last sample (see :class:`Status`)."""

    def reset(self):
        """Return to the initial state (as after construction)."""
        raise NotImplementedError("reset() is not implemented by " + type(self).__name__)

    def step(self, measurement):
        """One sample: read ``measurement``, return the duty in [-1, 1]."""
        raise NotImplementedError("step() is not implemented by " + type(self).__name__)
