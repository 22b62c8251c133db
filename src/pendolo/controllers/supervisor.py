"""The supervisor of the board (thesis ch. 17): modes, buttons and safety around any law.

A state machine, one transition at most per sample::

    IDLE --START--> CALIBRATE --(calibration_samples samples)--> RUN
    CALIBRATE, RUN --limit switch--> FAULT;   RUN --fall, stall--> FAULT
    any state --RESET--> IDLE (duty 0, the law reset, calibration forgotten)

The duty is 0 in every state but RUN, and on the very sample that finds a fault.
CALIBRATE holds the duty at 0 and, on its last sample, takes the current counts as the
zero (the encoders are relative, ch. 17: rod upright, cart at the rail's centre), resets
the law and enters RUN; the law runs from the next sample. START is ignored outside IDLE,
so START after RESET always calibrates first. FAULT stays until RESET. RESET wins over
START pressed in the same sample.

In RUN, every sample, in this order: the counts relative to the zero, the fall check (what
"fallen" means is the law's :meth:`~pendolo.controllers.base.Law.fallen`), the stall check
(the cart's count unchanged for ``stall_samples`` samples while the last duty was at least
``stall_duty``), then the law's duty.

This file must stay plain Python that MicroPython runs unchanged (see ``pid.py``).
"""

# ruff: noqa: UP031  (%-formatting: every MicroPython port has it; f-strings are a build option)

import math

from .base import FAULT_FALL, FAULT_LIMIT_SWITCH, FAULT_STALL, Controller, Status

__all__ = ["CALIBRATE", "FAULT", "IDLE", "MODES", "RUN", "Supervisor"]

IDLE = "IDLE"
CALIBRATE = "CALIBRATE"
RUN = "RUN"
FAULT = "FAULT"
MODES = (IDLE, CALIBRATE, RUN, FAULT)


def positive(name, value, unit):
    """``value`` if it is a finite number > 0, else an error naming the rule and the value."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError("%s must be a number, got %r" % (name, value))
    if not math.isfinite(value) or not value > 0:
        raise ValueError("%s must be a finite number > 0%s, got %r" % (name, unit, value))
    return value


def count(name, value):
    """``value`` as an int >= 1."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError("%s must be an integer >= 1, got %r" % (name, value))
    return value


class Supervisor(Controller):
    """Modes, START/RESET and the limit-switch, fall and stall checks around a law.

    Parameters
    ----------
    law : Law
        The control law run in RUN (:class:`~pendolo.controllers.base.Law`).
    params : RigParams, optional
        The rig; only ``params.sensors.ticks_per_rev`` is read (duck-typed, so a board
        may pass any object with that attribute chain). Default: ``ticks_per_rev``.
    ticks_per_rev : int, keyword-only
        Rod encoder ticks per revolution when ``params`` is not given (2000).
    fall_limit_deg : float, keyword-only
        |phi| beyond which the rod counts as fallen [degrees], in (0, 180]; default 30
        (167 ticks at 2000 ticks/rev).
    stall_duty : float, keyword-only
        |duty| at or above which a cart that does not move counts as stalled; default 0.6.
    stall_samples : int, keyword-only
        Consecutive samples of unchanged cart count at ``|duty| >= stall_duty`` that make a
        stall; default 40 (0.2 s at 5 ms).
    calibration_samples : int, keyword-only
        Samples spent in CALIBRATE (duty 0) before the zero is taken; default 1.

    Attributes
    ----------
    mode : str
        One of :data:`MODES`.
    status : Status
        Mode (the law's own in RUN, if it has one), fault kind, detail and telemetry;
        updated in place every sample.
    law : Law
    duty : float
        The duty of the last sample.
    x, phi : int or float
        The last counts relative to the calibration zero [ticks].
    x_zero, phi_zero : int or None
        The calibration zero (raw counts); ``None`` before calibration.
    """

    def __init__(self, law, params=None, *, ticks_per_rev=2000, fall_limit_deg=30.0,
                 stall_duty=0.6, stall_samples=40, calibration_samples=1):
        if params is not None:
            ticks_per_rev = params.sensors.ticks_per_rev
        self.law = law
        self.T_s = law.T_s
        self.ticks_per_rev = positive("ticks_per_rev", ticks_per_rev, " ticks")
        fall = positive("fall_limit_deg", fall_limit_deg, " deg")
        if fall > 180.0:
            raise ValueError("fall_limit_deg must be <= 180 deg, got %r" % (fall,))
        self.fall_limit_deg = fall
        self.fall_limit_ticks = fall * self.ticks_per_rev / 360.0
        """The fall limit in rod ticks: ``fall_limit_deg * ticks_per_rev / 360``."""
        self.stall_duty = positive("stall_duty", stall_duty, "")
        self.stall_samples = count("stall_samples", stall_samples)
        self.calibration_samples = count("calibration_samples", calibration_samples)
        self.status = Status(IDLE, law.telemetry)
        self.reset()


    @property
    def fault_reason(self):
        """The fault's one-line detail (``status.detail``), ``None`` outside FAULT."""
        return self.status.detail

    # ---------------------------------------------------------------- the interface

    def reset(self):
        """RESET: back to IDLE with duty 0, the law reset, the calibration forgotten."""
        self.x_zero = None
        self.phi_zero = None
        self.x = 0.0
        self.phi = 0.0
        self.duty = 0.0
        self._calibrated_for = 0
        self._still_for = 0
        self._last_x_ticks = None
        self.law.reset()
        self._set_mode(IDLE)
        self.status.fault = None
        self.status.detail = None

    def step(self, measurement):
        """One sample: the supervisor, then (in RUN) the law. Returns the duty."""
        m = measurement
        if m.reset:
            self.reset()
            return 0.0
        if self.mode == IDLE:
            if m.start:
                self._set_mode(CALIBRATE)
                self._calibrated_for = 0
            return self._hold()
        if self.mode == FAULT:
            return self._hold()
        if m.left_switch or m.right_switch:
            side = "left" if m.left_switch else "right"
            return self._fault(FAULT_LIMIT_SWITCH, "limit switch: %s end of the rail reached"
                               " in %s" % (side, self.mode))
        if self.mode == CALIBRATE:
            return self._calibrate(m)
        return self._run(m)

    # ---------------------------------------------------------------- the states

    def _set_mode(self, mode):
        self.mode = mode
        law_mode = self.law.mode
        self.status.mode = law_mode if mode == RUN and law_mode is not None else mode

    def _hold(self):
        self.duty = 0.0
        return 0.0

    def _fault(self, kind, detail):
        self._set_mode(FAULT)
        self.status.fault = kind
        self.status.detail = detail
        return self._hold()

    def _calibrate(self, m):
        self._calibrated_for += 1
        if self._calibrated_for >= self.calibration_samples:
            self.x_zero = m.x_ticks               # rod upright, cart centred (ch. 17)
            self.phi_zero = m.phi_ticks
            self.x = 0.0
            self.phi = 0.0
            self._last_x_ticks = m.x_ticks
            self._still_for = 0
            self.law.reset()
            self._set_mode(RUN)
        return self._hold()

    def _run(self, m):
        x_ticks = m.x_ticks
        self.x = x = x_ticks - self.x_zero
        self.phi = phi = m.phi_ticks - self.phi_zero
        law = self.law
        limit = self.fall_limit_ticks
        if law.fallen(phi, limit):
            return self._fault(FAULT_FALL, "fall: |phi| = %r ticks > %.1f ticks (%g deg)"
                               % (abs(phi), limit, self.fall_limit_deg))
        # stall: the samples the cart has not moved while the last duty was high
        if abs(self.duty) >= self.stall_duty and x_ticks == self._last_x_ticks:
            self._still_for += 1
            if self._still_for >= self.stall_samples:
                self._last_x_ticks = x_ticks
                return self._fault(FAULT_STALL, "stall: cart count unchanged for %d samples"
                                   " at |duty| >= %g" % (self._still_for, self.stall_duty))
        else:
            self._still_for = 0
        self._last_x_ticks = x_ticks
        self.duty = duty = law.step(x, phi)
        if law.mode is not None:
            self.status.mode = law.mode
        return duty

    def __repr__(self):
        return "Supervisor(law=%r, mode=%r)" % (self.law, self.mode)
