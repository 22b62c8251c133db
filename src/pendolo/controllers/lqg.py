"""The LQG law (thesis ch. 19, 21): a Kalman filter on the encoders, then state feedback.

Every sample in RUN, with the counts relative to the calibration zero (docs/control.md)::

    x_pred = A x_hat + B u                       # the model, from the last applied duty
    e      = [x m_per_tick, phi rad_per_tick]    # innovation: the counts in SI units
             - C x_pred                          #   less what the model expected
    x_hat  = x_pred + M e                        # current estimate x, x_dot, phi, phi_dot(, ..)
    v      = -K x_hat - K_i z                    # state feedback (+ integral of x)
    u      = v clamped to +-duty_limit           # the duty applied, used by the next x_pred
    z      = z + T_s x_hat[0]   only while v is not clamped (no wind-up)

``A``, ``B`` are the rig's zero-order-hold model at ``T_s`` (duty in, SI states), ``C``
what the encoders read of its states (``x`` and ``phi``, by default), ``M`` the
steady-state Kalman gain in current-estimate form and ``K`` the LQR gain in duty per SI
state, all computed on CPython (:mod:`pendolo.controllers.lqg_file`, ``pendolo lqr``)
and handed to the law as plain lists. The estimator replaces the backward differences of
the quantised counts (1 rod tick = 0.18 deg every 5 ms is 36 deg/s) with velocities the
model makes consistent with the whole history of counts and duties: that is what removes
the chatter of the double loop. The model may carry more states than the four of the
rig, e.g. the error of the rod's calibration zero (read by the rod's row of ``C``, given
no feedback in ``K``), which the filter then learns instead of the cart settling off
centre.

Signs are pendolo's (``base.py``): ``x`` to the right, ``phi`` positive with the rod's top
to the left, a positive duty pushes the cart to the right.

This file must stay plain Python that MicroPython runs unchanged (see ``pid.py``); the
per-sample arithmetic is ``+ - *`` and comparisons only, so the duty is the same to the
last bit under CPython and MicroPython.
"""

# ruff: noqa: UP031  (%-formatting: every MicroPython port has it; f-strings are a build option)


from .base import Law
from .base import matrix as _matrix
from .base import number as _number
from .base import vector as _vector
from .supervisor import positive

__all__ = ["LQGLaw"]








class LQGLaw(Law):
    """Steady-state Kalman filter and LQR state feedback, as a law for the supervisor.

    Parameters
    ----------
    A : list of n lists of n floats
        The discrete model's state matrix (ZOH at ``T_s``), states ``x, x_dot, phi,
        phi_dot`` [m, m/s, rad, rad/s] and any further states of the model; ``n >= 4``.
    B : list of n floats
        Its input column, per unit duty.
    M : list of n lists of 2 floats
        Current-estimate Kalman gain, per metre of cart and per radian of rod innovation.
    K : list of n floats
        State-feedback gain, duty per SI state: ``u = -K x_hat``.
    T_s : float
        Sample period [s] the matrices were made for.
    m_per_tick, rad_per_tick : float, keyword-only
        One count of the cart's and the rod's encoder [m, rad].
    C : list of 2 lists of n floats, keyword-only
        The model's cart and rod measurements [m, rad]; default states 0 and 2.
    K_i : float, keyword-only
        Gain on the integral of the cart's position [duty per m s]; 0 (default) for none.
    duty_limit : float, keyword-only
        Clamp of the duty, in (0, 1]; default 1.

    Attributes
    ----------
    x_hat : list of float
        The current estimate after the last sample [SI].
    z : float
        The integral of the estimated cart position [m s].
    duty : float
        The duty of the last sample (the one the next prediction uses).
    telemetry : dict
        ``x_hat_m``, ``x_dot_hat_m_s``, ``phi_hat_rad``, ``phi_dot_hat_rad_s``, then
        ``x_hat_4``, ... for further states, and ``integral_m_s`` when ``K_i`` is not 0.

    Examples
    --------
    A toy model that holds still; the filter takes half of each innovation.

    >>> I = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0],
    ...      [0.0, 0.0, 0.0, 1.0]]
    >>> law = LQGLaw(I, [0.0] * 4, [[0.5, 0.0], [0.0, 0.0], [0.0, 0.5], [0.0, 0.0]],
    ...              [0.0, 0.0, 2.0, 0.0], 0.005, m_per_tick=0.001, rad_per_tick=0.01)
    >>> law.step(0, 4), law.x_hat
    (-0.04, [0.0, 0.0, 0.02, 0.0])
    """

    def __init__(self, A, B, M, K, T_s, *, m_per_tick, rad_per_tick, C=None, K_i=0.0,
                 duty_limit=1.0):
        Law.__init__(self)
        n = len(K) if isinstance(K, (list, tuple)) else -1
        if n < 4:
            raise ValueError("K must be a list of >= 4 gains (x, x_dot, phi, phi_dot, ...),"
                             " got %r" % (K,))
        self.n = n
        self.K = _vector("K", K, n)
        self.A = _matrix("A", A, n, n)
        self.B = _vector("B", B, n)
        self.M = _matrix("M", M, n, 2)
        if C is None:
            C = [[0.0] * n, [0.0] * n]
            C[0][0] = 1.0
            C[1][2] = 1.0
        self.C = _matrix("C", C, 2, n)
        self.T_s = positive("T_s", T_s, " s")
        self.m_per_tick = positive("m_per_tick", m_per_tick, " m")
        self.rad_per_tick = positive("rad_per_tick", rad_per_tick, " rad")
        self.K_i = _number("K_i", K_i)
        limit = positive("duty_limit", duty_limit, "")
        if limit > 1.0:
            raise ValueError("duty_limit must be <= 1, got %r" % (limit,))
        self.duty_limit = float(limit)
        self._pred = [0.0] * n
        names = ["x_hat_m", "x_dot_hat_m_s", "phi_hat_rad", "phi_dot_hat_rad_s"]
        names += ["x_hat_%d" % i for i in range(4, n)]
        self._names = list(names)
        if self.K_i != 0.0:
            names.append("integral_m_s")
        for name in names:
            self.telemetry[name] = 0.0
        self.reset()

    def reset(self):
        """Estimate, integral and last duty back to zero (the rod upright, cart centred)."""
        self.x_hat = [0.0] * self.n
        self.z = 0.0
        self.duty = 0.0
        self._publish()

    def step(self, x, phi):
        """Counts [ticks] -> predict, correct, feed back; return the duty."""
        n = self.n
        A, B, M, K = self.A, self.B, self.M, self.K
        x_hat, pred, u = self.x_hat, self._pred, self.duty
        for i in range(n):                      # x_pred = A x_hat + B u
            row = A[i]
            s = B[i] * u
            for j in range(n):
                s = s + row[j] * x_hat[j]
            pred[i] = s
        c_x, c_phi = self.C
        e_x = x * self.m_per_tick               # innovations [m], [rad]
        e_phi = phi * self.rad_per_tick
        for j in range(n):
            e_x = e_x - c_x[j] * pred[j]
            e_phi = e_phi - c_phi[j] * pred[j]
        v = 0.0 - self.K_i * self.z
        for i in range(n):                      # x_hat = x_pred + M e;  v = -K x_hat - K_i z
            gain = M[i]
            value = pred[i] + gain[0] * e_x + gain[1] * e_phi
            x_hat[i] = value
            v = v - K[i] * value
        limit = self.duty_limit
        if v > limit:
            u = limit
        elif v < -limit:
            u = -limit
        else:
            u = v
            if self.K_i != 0.0:                 # conditional integration: no wind-up
                self.z = self.z + self.T_s * x_hat[0]
        self.duty = u
        self._publish()
        return u

    def _publish(self):
        t, x_hat = self.telemetry, self.x_hat
        for i, name in enumerate(self._names):
            t[name] = x_hat[i]
        if "integral_m_s" in t:
            t["integral_m_s"] = self.z

    def __repr__(self):
        return ("LQGLaw(n=%d, K=%r, K_i=%r, T_s=%r, duty_limit=%r)"
                % (self.n, self.K, self.K_i, self.T_s, self.duty_limit))
