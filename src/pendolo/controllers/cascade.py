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
The modes, START/RESET and the safety stops are the
:class:`~pendolo.controllers.supervisor.Supervisor`'s, the same for every law;
:class:`CascadeLaw` is the double loop alone and :class:`CascadeController` the two
together, as the board runs them.

This file must stay plain Python that MicroPython runs unchanged (see ``pid.py``).
"""

# ruff: noqa: UP031  (%-formatting: every MicroPython port has it; f-strings are a build option)

from .base import Law
from .pid import PID
from .supervisor import CALIBRATE, FAULT, IDLE, MODES, RUN, Supervisor, positive

__all__ = ["CALIBRATE", "FAULT", "IDLE", "MODES", "RUN", "CascadeController", "CascadeLaw"]


class CascadeLaw(Law):
    """The double loop PID_X -> PID_Phi of the thesis, as a law for the supervisor.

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
    tau_f_phi, tau_f_x : float or None, keyword-only
        Time constants [s] of the derivative filters of PID_Phi and PID_X (the PID's
        ``tau_f``); ``None`` or 0 (default): the thesis' unfiltered derivative.

    Attributes
    ----------
    pid_x, pid_phi : PID
        The two loops, for inspection.
    telemetry : dict
        ``{"phi_setpoint_ticks": the rod's setpoint of the last sample [ticks]}``.
    """

    def __init__(self, kp_phi, ki_phi, kd_phi, kp_x, ki_x, kd_x, T_s, *,
                 scaling="continuous", phi_setpoint_limit_ticks=100.0, duty_limit=1.0,
                 ticks_per_rev=2000, rail_ticks=39540, tau_f_phi=None, tau_f_x=None):
        Law.__init__(self)
        self.ticks_per_rev = positive("ticks_per_rev", ticks_per_rev, " ticks")
        self.rail_ticks = positive("rail_ticks", rail_ticks, " ticks")
        sp_limit = positive("phi_setpoint_limit_ticks", phi_setpoint_limit_ticks, " ticks")
        duty_limit = positive("duty_limit", duty_limit, "")
        if duty_limit > 1.0:
            raise ValueError("duty_limit must be <= 1, got %r" % (duty_limit,))
        berk = scaling == "berk"
        x_span = 0.5 * self.rail_ticks
        phi_span = 0.5 * self.ticks_per_rev
        self.pid_x = PID(kp_x, ki_x, kd_x, T_s, scaling=scaling,
                         output_limits=(-sp_limit, sp_limit),
                         input_limits=(-x_span, x_span) if berk else None,
                         bias=0.0 if berk else None, tau_f=tau_f_x)
        self.pid_phi = PID(kp_phi, ki_phi, kd_phi, T_s, scaling=scaling,
                           output_limits=(-duty_limit, duty_limit),
                           input_limits=(-phi_span, phi_span) if berk else None,
                           bias=0.0 if berk else None, tau_f=tau_f_phi)
        self.T_s = self.pid_phi.T_s
        self.scaling = scaling
        self.telemetry["phi_setpoint_ticks"] = 0.0
        self.reset()

    def reset(self):
        """Both PIDs reset, setpoints at the rail's centre and upright."""
        self.telemetry["phi_setpoint_ticks"] = 0.0
        self.pid_x.reset()
        self.pid_phi.reset()
        self.pid_x.set_setpoint(0.0)          # the rail's centre
        self.pid_phi.set_setpoint(0.0)        # upright

    def step(self, x, phi):
        """Cart ticks -> rod setpoint ticks (outer loop), rod ticks -> duty (inner loop)."""
        phi_setpoint = self.pid_x.update(x)
        self.telemetry["phi_setpoint_ticks"] = phi_setpoint
        return self.pid_phi.update(phi, phi_setpoint)

    def __repr__(self):
        return "CascadeLaw(pid_phi=%r, pid_x=%r)" % (self.pid_phi, self.pid_x)


class CascadeController(Supervisor):
    """The double loop of the thesis under the supervisor: what the board runs.

    ``CascadeController(...)`` is ``Supervisor(CascadeLaw(...))`` with the options of both;
    the loops' state is reachable as ``pid_x``, ``pid_phi`` and ``phi_setpoint``.

    Parameters
    ----------
    kp_phi, ki_phi, kd_phi, kp_x, ki_x, kd_x, T_s
        As :class:`CascadeLaw`, with its keyword-only ``scaling``,
        ``phi_setpoint_limit_ticks``, ``duty_limit``, ``ticks_per_rev``, ``rail_ticks``,
        ``tau_f_phi`` and ``tau_f_x``.
    fall_limit_deg, stall_duty, stall_samples, calibration_samples : keyword-only
        As :class:`~pendolo.controllers.supervisor.Supervisor`.

    Attributes
    ----------
    pid_x, pid_phi : PID
        The two loops, for inspection.
    phi_setpoint : float
        The rod's setpoint of the last sample [ticks].

    The supervisor's (``mode``, ``status``, ``fault_reason``, ``duty``, ``x``, ``phi``,
    ``x_zero``, ``phi_zero``) as :class:`~pendolo.controllers.supervisor.Supervisor`.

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
                 stall_duty=0.6, stall_samples=40, calibration_samples=1,
                 tau_f_phi=None, tau_f_x=None):
        law = CascadeLaw(kp_phi, ki_phi, kd_phi, kp_x, ki_x, kd_x, T_s, scaling=scaling,
                         phi_setpoint_limit_ticks=phi_setpoint_limit_ticks,
                         duty_limit=duty_limit, ticks_per_rev=ticks_per_rev,
                         rail_ticks=rail_ticks, tau_f_phi=tau_f_phi, tau_f_x=tau_f_x)
        Supervisor.__init__(self, law, ticks_per_rev=ticks_per_rev,
                            fall_limit_deg=fall_limit_deg, stall_duty=stall_duty,
                            stall_samples=stall_samples,
                            calibration_samples=calibration_samples)
        self.scaling = scaling
        self.rail_ticks = law.rail_ticks

    @property
    def pid_x(self):
        """PID_X, the cart's loop."""
        return self.law.pid_x

    @property
    def pid_phi(self):
        """PID_Phi, the rod's loop."""
        return self.law.pid_phi

    @property
    def phi_setpoint(self):
        """The rod's setpoint of the last sample [ticks]."""
        return self.law.telemetry["phi_setpoint_ticks"]

    def __repr__(self):
        return ("CascadeController(pid_phi=%r, pid_x=%r, mode=%r)"
                % (self.law.pid_phi, self.law.pid_x, self.mode))
