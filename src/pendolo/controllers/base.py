"""The board's controller interface: ``reset()``, then ``step(measurement) -> duty`` every T_s.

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

__all__ = ["Controller", "Measurement"]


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


class Controller:
    """The interface every board-side controller has.

    Call :meth:`reset` once, then :meth:`step` once per sample period ``T_s`` [s] with
    the sample's :class:`Measurement`; it returns the duty in [-1, 1] to apply until the
    next sample. The sample period is fixed at construction and never read from a clock.
    """

    T_s = 0.0
    """The sample period [s] the controller was built for."""

    def reset(self):
        """Return to the initial state (as after construction)."""
        raise NotImplementedError("reset() is not implemented by " + type(self).__name__)

    def step(self, measurement):
        """One sample: read ``measurement``, return the duty in [-1, 1]."""
        raise NotImplementedError("step() is not implemented by " + type(self).__name__)
