"""The thesis' double loop (ch. 15, 17) and its supervisor: plain Python for the board.

The loops
---------
Every sample in RUN, with the counts relative to the calibration zero::

    x   = x_ticks   - x_zero          # cart [ticks], 0 at the rail's centre, + to the right
    phi = phi_ticks - phi_zero        # rod [ticks], 0 upright, + leaning left (docs/model.md)
    phi_sp = PID_X(setpoint 0, pv x)        clamped to +-phi_setpoint_limit_ticks (100)
    duty   = PID_Phi(setpoint phi_sp, pv phi) clamped to +-duty_limit (1)

Signs. Both PIDs use ``error = setpoint - pv``. Inner loop: the rod leaning left
(``phi > 0``) must be caught by moving the cart left (duty < 0); ``error = -phi`` and a
positive ``kp_phi`` give exactly that, so the angle gains are positive. Outer loop: with
the cart right of centre (``x > 0``) the rod's setpoint must move to the left (thesis
ch. 17), i.e. ``phi_sp > 0``, so that the cart, chasing the rod, heads back left; with
``error = 0 - x < 0`` that needs ``kp_x < 0``, and the derivative on the measurement
(``-kd_x * dx``) brakes a cart moving right only if ``kd_x < 0`` too: the thesis' "both
Kp and Kd must be negative" (ch. 15).

The supervisor
--------------
A state machine, one transition at most per sample::

    IDLE --START--> CALIBRATE --(calibration_samples samples)--> RUN
    CALIBRATE, RUN --limit switch--> FAULT;   RUN --fall, stall--> FAULT
    any state --RESET--> IDLE (duty 0, PIDs reset, calibration forgotten)

The duty is 0 in every state but RUN, and on the very sample that finds a fault.
CALIBRATE holds the duty at 0 and, on its last sample, takes the current counts as the
zero (rod upright, cart at the rail's centre: the encoders are relative, ch. 17), resets
the PIDs and enters RUN; the loops run from the next sample. START is ignored outside
IDLE, so START after RESET always calibrates first. FAULT stays until RESET. RESET wins
over START pressed in the same sample.

This file must stay plain Python that MicroPython runs unchanged (see ``pid.py``).
"""

# ruff: noqa: UP031  (%-formatting: every MicroPython port has it; f-strings are a build option)

import math

from .base import Controller
from .pid import PID

__all__ = ["CALIBRATE", "FAULT", "IDLE", "MODES", "RUN", "CascadeController"]

IDLE = "IDLE"
CALIBRATE = "CALIBRATE"
RUN = "RUN"
FAULT = "FAULT"
MODES = (IDLE, CALIBRATE, RUN, FAULT)


def _positive(name, value, unit):
    """``value`` if it is a finite number > 0, else an error naming the rule and the value."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError("%s must be a number, got %r" % (name, value))
    if not math.isfinite(value) or not value > 0:
        raise ValueError("%s must be a finite number > 0%s, got %r" % (name, unit, value))
    return value


def _count(name, value):
    """``value`` as an int >= 1."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError("%s must be an integer >= 1, got %r" % (name, value))
    return value


class CascadeController(Controller):
    """The double loop PID_X -> PID_Phi of the thesis, with calibration and safety stops.

    Parameters
    ----------
    kp_phi, ki_phi, kd_phi : float
        Gains of the rod's loop PID_Phi (ticks in, duty out): the thesis' ROTKP, ROTKI,
        ROTKD. Units as :class:`~pendolo.controllers.pid.PID` gives them for ``scaling``.
    kp_x, ki_x, kd_x : float
        Gains of the cart's loop PID_X (ticks in, rod setpoint ticks out): LINKP, LINKI,
        LINKD; negative (module docstring).
    T_s : float
        Sample period [s] (the thesis' TCAMP).
    scaling : {"continuous", "per-sample", "berk"}, keyword-only
        How the gains relate to ``T_s``, for both PIDs. With ``"berk"`` the input spans are
        the rail (``+-rail_ticks/2``) and a half turn (``+-ticks_per_rev/2``) and the bias is
        0, the centre of the symmetric output ranges.
    phi_setpoint_limit_ticks : float, keyword-only
        Clamp of PID_X's output, the rod's setpoint [ticks]; 100 in the thesis (ch. 15).
    duty_limit : float, keyword-only
        Clamp of PID_Phi's output, the duty; in (0, 1], default 1.
    ticks_per_rev : int, keyword-only
        Rod encoder ticks per revolution (2000).
    rail_ticks : int, keyword-only
        Cart encoder ticks over the rail (39540).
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
    fault_reason : str or None
        Why the controller entered FAULT (one line), ``None`` otherwise.
    pid_x, pid_phi : PID
        The two loops, for inspection.
    phi_setpoint : float
        The rod's setpoint of the last sample [ticks].
    duty : float
        The duty of the last sample.
    x, phi : int or float
        The last counts relative to the calibration zero [ticks].
    x_zero, phi_zero : int or None
        The calibration zero (raw counts); ``None`` before calibration.

    Examples
    --------
    >>> from pendolo.controllers.base import Measurement
    >>> c = CascadeController(0.16, 3.0, 0.0, -0.003, 0.0, -0.00004, 0.005)
    >>> c.step(Measurement(120, 7, start=True)), c.mode
    (0.0, 'CALIBRATE')
    >>> c.step(Measurement(120, 7)), c.mode, c.phi_zero
    (0.0, 'RUN', 7)
    >>> round(c.step(Measurement(120, 9)), 4)    # the rod 2 ticks to the left: push left
    -0.35
    """

    def __init__(self, kp_phi, ki_phi, kd_phi, kp_x, ki_x, kd_x, T_s, *,
                 scaling="continuous", phi_setpoint_limit_ticks=100.0, duty_limit=1.0,
                 ticks_per_rev=2000, rail_ticks=39540, fall_limit_deg=30.0,
                 stall_duty=0.6, stall_samples=40, calibration_samples=1):
        self.ticks_per_rev = _positive("ticks_per_rev", ticks_per_rev, " ticks")
        self.rail_ticks = _positive("rail_ticks", rail_ticks, " ticks")
        sp_limit = _positive("phi_setpoint_limit_ticks", phi_setpoint_limit_ticks, " ticks")
        duty_limit = _positive("duty_limit", duty_limit, "")
        if duty_limit > 1.0:
            raise ValueError("duty_limit must be <= 1, got %r" % (duty_limit,))
        fall = _positive("fall_limit_deg", fall_limit_deg, " deg")
        if fall > 180.0:
            raise ValueError("fall_limit_deg must be <= 180 deg, got %r" % (fall,))
        self.fall_limit_deg = fall
        self.stall_duty = _positive("stall_duty", stall_duty, "")
        self.stall_samples = _count("stall_samples", stall_samples)
        self.calibration_samples = _count("calibration_samples", calibration_samples)
        berk = scaling == "berk"
        x_span = 0.5 * self.rail_ticks
        phi_span = 0.5 * self.ticks_per_rev
        self.pid_x = PID(kp_x, ki_x, kd_x, T_s, scaling=scaling,
                         output_limits=(-sp_limit, sp_limit),
                         input_limits=(-x_span, x_span) if berk else None,
                         bias=0.0 if berk else None)
        self.pid_phi = PID(kp_phi, ki_phi, kd_phi, T_s, scaling=scaling,
                           output_limits=(-duty_limit, duty_limit),
                           input_limits=(-phi_span, phi_span) if berk else None,
                           bias=0.0 if berk else None)
        self.T_s = self.pid_phi.T_s
        self.scaling = scaling
        self.reset()

    @property
    def fall_limit_ticks(self):
        """The fall limit in rod ticks: ``fall_limit_deg * ticks_per_rev / 360``."""
        return self.fall_limit_deg * self.ticks_per_rev / 360.0

    # ---------------------------------------------------------------- the interface

    def reset(self):
        """RESET: back to IDLE with duty 0, the PIDs reset, the calibration forgotten."""
        self.mode = IDLE
        self.fault_reason = None
        self.x_zero = None
        self.phi_zero = None
        self.x = 0.0
        self.phi = 0.0
        self.phi_setpoint = 0.0
        self.duty = 0.0
        self._calibrated_for = 0
        self._still_for = 0
        self._last_x_ticks = None
        self.pid_x.reset()
        self.pid_phi.reset()
        self.pid_x.set_setpoint(0.0)          # the rail's centre
        self.pid_phi.set_setpoint(0.0)        # upright

    def step(self, measurement):
        """One sample: the supervisor, then (in RUN) the two loops. Returns the duty."""
        m = measurement
        if m.reset:
            self.reset()
            return 0.0
        if self.mode == IDLE:
            if m.start:
                self.mode = CALIBRATE
                self._calibrated_for = 0
            return self._hold()
        if self.mode == FAULT:
            return self._hold()
        if m.left_switch or m.right_switch:
            side = "left" if m.left_switch else "right"
            return self._fault("limit switch: %s end of the rail reached in %s"
                               % (side, self.mode))
        if self.mode == CALIBRATE:
            return self._calibrate(m)
        return self._run(m)

    # ---------------------------------------------------------------- the states

    def _hold(self):
        self.duty = 0.0
        return 0.0

    def _fault(self, reason):
        self.mode = FAULT
        self.fault_reason = reason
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
            self.pid_x.reset()
            self.pid_phi.reset()
            self.mode = RUN
        return self._hold()

    def _run(self, m):
        self.x = m.x_ticks - self.x_zero
        self.phi = m.phi_ticks - self.phi_zero
        if abs(self.phi) > self.fall_limit_ticks:
            return self._fault("fall: |phi| = %r ticks > %.1f ticks (%g deg)"
                               % (abs(self.phi), self.fall_limit_ticks, self.fall_limit_deg))
        if self._stalled(m.x_ticks):
            return self._fault("stall: cart count unchanged for %d samples at |duty| >= %g"
                               % (self._still_for, self.stall_duty))
        # outer loop: cart ticks -> rod setpoint ticks; inner loop: rod ticks -> duty
        self.phi_setpoint = self.pid_x.update(self.x)
        self.pid_phi.set_setpoint(self.phi_setpoint)
        self.duty = self.pid_phi.update(self.phi)
        return self.duty

    def _stalled(self, x_ticks):
        """Count the samples the cart has not moved while the last duty was high."""
        if abs(self.duty) >= self.stall_duty and x_ticks == self._last_x_ticks:
            self._still_for += 1
        else:
            self._still_for = 0
        self._last_x_ticks = x_ticks
        return self._still_for >= self.stall_samples

    def __repr__(self):
        return ("CascadeController(pid_phi=%r, pid_x=%r, mode=%r)"
                % (self.pid_phi, self.pid_x, self.mode))
