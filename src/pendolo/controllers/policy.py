"""A learned policy as a law for the board (thesis ch. 19): the environment's inputs, a network.

``pendolo learn`` trains a policy on the Gymnasium environments (docs/learning.md); this
law runs it on the board, on the same inputs the environment gave it. Every sample in
RUN, with the counts relative to the calibration zero::

    obs   = [x m_per_tick, phi rad_per_tick,                 # the counts in SI units
             (x - x_prev) m_per_tick / T_s,                  # the board's velocities:
             (phi - phi_prev) rad_per_tick / T_s,            #   backward differences
             0, 0]                                           # the switches (open in RUN)
    v_f   = a v_f + (1 - a) v,   a = tau_f / (tau_f + T_s)    # each velocity low-passed
    z     = obs * scale                                      # the inputs, normalised
    h     = max(0, W_k h + b_k)   for the hidden layers      # ReLU
    y     = W_out h + b_out
    u     = a_u u + (1 - a_u) y                              # the duty low-passed too
    duty  = u clamped to +-duty_limit

(the PID's derivative filter, ``pid.py``, is the same backward-Euler low-pass; the duty's,
of time constant ``tau_f[2]``, keeps the quantised counts' steps out of the motor). The
numbers come from a policy file (:mod:`pendolo.controllers.policy_file`, CPython) as
plain lists. A swing-up policy starts with the rod hanging: it never counts as fallen.

This file must stay plain Python that MicroPython runs unchanged (see ``pid.py``); the
per-sample arithmetic is ``+ - * /``, ``max`` and comparisons only, so the duty is the
same to the last bit under CPython and MicroPython.
"""

# ruff: noqa: UP031  (%-formatting: every MicroPython port has it; f-strings are a build option)


from .base import Law
from .base import vector as _vector
from .supervisor import positive

__all__ = ["N_INPUTS", "PolicyLaw"]

N_INPUTS = 6
"""The network's inputs: x, phi, x_dot, phi_dot, left switch, right switch."""






def _layers(layers):
    """``[(W, b), ...]`` checked: each W a list of rows as wide as the layer's input."""
    try:
        pairs = list(layers)
    except TypeError:
        raise TypeError("layers must be a list of (W, b) pairs, got %r" % (layers,)) from None
    if not pairs:
        raise ValueError("layers must hold at least one (W, b) pair, got none")
    width = N_INPUTS
    out = []
    for k, pair in enumerate(pairs):
        try:
            W, b = pair
        except (TypeError, ValueError):
            raise TypeError("layers[%d] must be a pair (W, b), got %r" % (k, pair)) from None
        bias = _vector("layers[%d] b" % k, b, len(b) if isinstance(b, (list, tuple)) else -1)
        rows = list(W)
        if len(rows) != len(bias) or not rows:
            raise ValueError("layers[%d]: W must have one row per entry of b (%d), got %d"
                             % (k, len(bias), len(rows)))
        out.append(([_vector("layers[%d] W[%d]" % (k, i), row, width)
                     for i, row in enumerate(rows)], bias))
        width = len(bias)
    if width != 1:
        raise ValueError("the last layer must have one output (the duty), got %d" % width)
    return out


def _pole(tau_f, T_s):
    """``(a, 1 - a)`` of the velocity filter; ``(0, 1)`` without one."""
    return tau_f / (tau_f + T_s), T_s / (tau_f + T_s)


class PolicyLaw(Law):
    """A learned policy (module docstring) as a law for the supervisor.

    Parameters
    ----------
    layers : list of (W, b)
        The network: hidden layers (ReLU) then the output layer of one row; the first W
        has :data:`N_INPUTS` columns.
    T_s : float
        Sample period [s] the policy was learnt at.
    m_per_tick, rad_per_tick : float, keyword-only
        One count of the cart's and the rod's encoder [m, rad].
    scale : list of 6 floats, keyword-only
        What each input is multiplied by before the network.
    tau_f : (float, float, float), keyword-only
        Time constants [s] of the low-passes on the cart's and the rod's velocity and on
        the duty; 0: none.
    duty_limit : float, keyword-only
        Clamp of the duty, in (0, 1].
    swing_up : bool, keyword-only
        A swing-up policy: the rod is never "fallen" (it starts hanging).

    Examples
    --------
    A linear policy pushing against the rod's lean, ``duty = -2 phi``:

    >>> law = PolicyLaw([([[0.0, -2.0, 0.0, 0.0, 0.0, 0.0]], [0.0])], 0.005,
    ...                 m_per_tick=1e-5, rad_per_tick=0.01, scale=[1.0] * 6)
    >>> law.step(0, 5)                           # 5 ticks = 0.05 rad to the left: push left
    -0.1
    """

    def __init__(self, layers, T_s, *, m_per_tick, rad_per_tick, scale, tau_f=(0.0, 0.0, 0.0),
                 duty_limit=1.0, swing_up=False):
        Law.__init__(self)
        self.layers = _layers(layers)
        self.T_s = positive("T_s", T_s, " s")
        self.m_per_tick = positive("m_per_tick", m_per_tick, " m")
        self.rad_per_tick = positive("rad_per_tick", rad_per_tick, " rad")
        self.scale = _vector("scale", scale, N_INPUTS)
        taus = _vector("tau_f", tau_f, 3)
        for tau in taus:
            if tau < 0.0:
                raise ValueError("tau_f must be >= 0 s, got %r" % (tau,))
        self.tau_f = taus
        self._x_pole = _pole(taus[0], self.T_s)
        self._phi_pole = _pole(taus[1], self.T_s)
        self._duty_pole = _pole(taus[2], self.T_s)
        limit = positive("duty_limit", duty_limit, "")
        if limit > 1.0:
            raise ValueError("duty_limit must be <= 1, got %r" % (limit,))
        self.duty_limit = float(limit)
        self.swing_up = bool(swing_up)
        self.telemetry["x_dot_f_m_s"] = 0.0
        self.telemetry["phi_dot_f_rad_s"] = 0.0
        self.reset()

    def reset(self):
        """The last counts at the calibration zero, the filtered velocities and duty at 0."""
        self._x = 0
        self._phi = 0
        self.x_dot = 0.0
        self.phi_dot = 0.0
        self.duty = 0.0
        self.telemetry["x_dot_f_m_s"] = 0.0
        self.telemetry["phi_dot_f_rad_s"] = 0.0

    def fallen(self, phi, limit_ticks):
        """A swing-up policy never has a fallen rod; a balancing one has the default."""
        if self.swing_up:
            return False
        return abs(phi) > limit_ticks

    def step(self, x, phi):
        """Counts [ticks] -> the environment's observation -> the network -> the duty."""
        m, r, T = self.m_per_tick, self.rad_per_tick, self.T_s
        v_x = (x - self._x) * m / T
        v_phi = (phi - self._phi) * r / T
        self._x = x
        self._phi = phi
        a, b = self._x_pole
        self.x_dot = a * self.x_dot + b * v_x
        a, b = self._phi_pole
        self.phi_dot = a * self.phi_dot + b * v_phi
        s = self.scale
        h = [x * m * s[0], phi * r * s[1], self.x_dot * s[2], self.phi_dot * s[3],
             0.0 * s[4], 0.0 * s[5]]
        last = len(self.layers) - 1
        for k, (W, bias) in enumerate(self.layers):
            out = []
            for i, row in enumerate(W):
                y = bias[i]
                for j, w in enumerate(row):
                    y = y + w * h[j]
                out.append(y if k == last or y > 0.0 else 0.0)
            h = out
        a, b = self._duty_pole
        u = a * self.duty + b * h[0]
        self.duty = u
        limit = self.duty_limit
        if u > limit:
            u = limit
        elif u < -limit:
            u = -limit
        self.telemetry["x_dot_f_m_s"] = self.x_dot
        self.telemetry["phi_dot_f_rad_s"] = self.phi_dot
        return u

    def __repr__(self):
        return ("PolicyLaw(layers=%d, inputs=%d, T_s=%r, tau_f=%r, duty_limit=%r)"
                % (len(self.layers), N_INPUTS, self.T_s, self.tau_f, self.duty_limit))
