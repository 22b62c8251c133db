"""Swing-up from hanging, and the catch (Astrom and Furuta's energy control, thesis ch. 19).

On the thesis' rig the rod is lifted by hand and held upright while the board calibrates
(ch. 17). This law starts from the other rest: the rod hangs still while the supervisor
calibrates, so the zero it takes is the hanging rod's and the upright is half a turn of
the rod's encoder away (``half_rev_ticks``). Three modes, reported as the controller's
mode in RUN::

    SWING_UP --|phi| < catch_deg--> CATCH --|phi| < 1 deg for balance_s--> BALANCE
    CATCH, BALANCE --|phi| > release_deg--> SWING_UP      (the catch failed: pump again)

The energy. With ``phi`` from upright, ``J`` the rod's inertia about the pivot and
``m g L`` its weight times the distance to its centre of mass, the rod's energy relative
to upright at rest, and what the cart's acceleration ``a`` does to it, are::

    E     = J phi_dot^2 / 2 + m g L (cos phi - 1)      (0 upright at rest, -2 m g L hanging)
    dE/dt = m L a cos(phi) phi_dot

so an acceleration with the sign of ``cos(phi) phi_dot`` raises ``E`` and one against it
lowers it (Astrom and Furuta, "Swinging up a pendulum by energy control", Automatica 36,
2000). SWING_UP commands::

    d = sat(k_E (target - E / (2 m g L)))              the energy still missing, clamped
    a = a_max d sat(cos(phi) phi_dot / w_s)            the pump (bang-bang for w_s small)
        - w_c^2 x - 2 z_c w_c x_dot                    a soft pull to the rail's centre

with ``target = margin`` while the rod is above the horizontal and ``margin + margin_low``
below it. The rail, not the drive, limits this pump: the energy a swing gains grows with
the cart's stroke, and the rail is +-0.195 m, so the pump runs the cart close to
``x_soft`` on every swing. The split target shapes the last swing. A pump that is still
short of energy above the horizontal accelerates the cart towards the side the rod leans
to, and the cart reaches the catch moving that way: the catch then has to run further out
(below). With the higher target below the horizontal, the last swing arrives with a
little too much energy, and the pump takes the excess out above the horizontal by pushing
the cart the other way, which leaves it near the point where the catch can stop it.

The rail guard: once the cart could not stop before ``x_soft`` braking at ``a_brake``
(``x + x_dot |x_dot| / (2 a_brake) > x_soft``), the command is at least that braking
acceleration towards the centre; the end stops and their switches stay out of reach.
A rod hanging at rest gives the pump nothing to act on (``phi_dot = 0``), so the first
quarter swing gets a fixed ``kick``, its sign chosen once, at the first sample, as the
pump's for the rate a quarter swing later (``theta_dot - w_0 theta``, ``theta`` from
hanging; the rate estimate is still 0 there): a rod let go off centre has the cart
kicked towards the side its centre of mass is on, which is the way its own swing pumps.

The acceleration becomes a duty through the motor's own model inverted: the force
``F = F_max duty - c x_dot`` (``c`` the back-EMF damping and the cart's friction) must be
``M_eff a``, so ``duty = (M_eff a + c x_dot) / F_max``, clamped to +-1. The rates are
backward differences of the counts through a first-order filter (``tau_v``).

The catch. Near upright the rod and cart are the linear inverted pendulum: with
``l = J / (m L)``, the point ``x - l phi`` moves as ``z'' = w_u^2 (z - x)``
(``w_u^2 = m g L / J``), so ``zeta = z + z'/w_u`` runs away from the cart unless the cart
gets under it, and the cart has to travel to about ``zeta`` wherever it starts. With the
energy exact, ``zeta = x + x_dot / w_u`` at the hand-over: a cart moving towards the rail
at 0.4 m/s needs 0.07 m more rail than one at rest. Inside ``catch_deg`` the balancing
law (by default the built-in LQG, :class:`~pendolo.controllers.lqg.LQGLaw`) takes over
on ``phi`` wrapped to half a turn either side of upright, its estimate seeded with the
swing-up's own (position, rates, angle, last duty) so the filter does not start from a
rod at rest. In CATCH it feeds back ``catch_K`` (when given: a softer LQR, see
:data:`CATCH_BRYSON`), since the LQG's own gain asks for several times the full duty
from a swinging rod; BALANCE restores the LQG's gain once the rod has stayed within 1
degree of upright for ``balance_s``.

This file must stay plain Python that MicroPython runs unchanged (see ``pid.py``); the
cosine is a polynomial (``+ - *`` only), so the duty is the same to the last bit under
CPython and MicroPython.
"""

# ruff: noqa: UP031  (%-formatting: every MicroPython port has it; f-strings are a build option)

import math

from .base import Law
from .supervisor import positive

__all__ = ["BALANCE", "CATCH", "CATCH_BRYSON", "DEFAULTS", "SWING_UP", "SWING_UP_MODES",
           "SwingUpLaw", "cosine", "sine"]

SWING_UP = "SWING_UP"
CATCH = "CATCH"
BALANCE = "BALANCE"
SWING_UP_MODES = (SWING_UP, CATCH, BALANCE)

DEFAULTS = {
    "a_max": 5.0, "k_E": 30.0, "w_s": 1.0, "margin": 0.015, "margin_low": 0.02,
    "w_c": 1.0, "z_c": 0.7, "x_soft": 0.135, "a_brake": 6.0, "kick": 1.5,
    "catch_deg": 20.0, "release_deg": 45.0, "balance_s": 0.5, "tau_v": 0.02,
}
"""The built-in tuning of :class:`SwingUpLaw` (its keyword defaults), by name."""

CATCH_BRYSON = (0.15, 1.0, 0.5, 5.0, 1.0)
"""Bryson's limits (x [m], x_dot [m/s], phi [rad], phi_dot [rad/s], duty) of the CATCH gain.

A discrete LQR on the duty model with these weights gives about ``K = [-6.1, -4.4, 10.1,
1.8]`` duty per SI state on the thesis' rig, a quarter of the balancing LQG's.
"""

_PI = 3.141592653589793
_HALF_PI = 1.5707963267948966
_DEG = _PI / 180.0


def cosine(a):
    """cos(a) for a in [-pi, pi], to 1e-15, with ``+ - *`` only (bit for bit everywhere).

    The angle is folded into [0, pi/2] by symmetry, and a Taylor polynomial of degree 22
    (terms up to a^22 / 22!, remainder below 2e-17 at pi/2) is evaluated by Horner's rule.

    >>> cosine(0.0), cosine(_PI), abs(cosine(1.0) - 0.5403023058681398) < 1e-15
    (1.0, -1.0, True)
    """
    if a < 0.0:
        a = -a
    sign = 1.0
    if a > _HALF_PI:
        a = _PI - a
        sign = -1.0
    s = a * a
    c = 1.0
    for k in (22, 20, 18, 16, 14, 12, 10, 8, 6, 4, 2):     # 1 - s/2! (1 - s/(3*4) (...))
        c = 1.0 - s * c / (k * (k - 1))
    return sign * c


def sine(a):
    """sin(a) for a in [-pi, pi], as :func:`cosine` of ``pi/2 - a``.

    >>> sine(0.0), sine(_HALF_PI), abs(sine(-1.0) + 0.8414709848078965) < 1e-15
    (0.0, 1.0, True)
    """
    b = _HALF_PI - a
    if b > _PI:
        b = b - 2.0 * _PI
    return cosine(b)


def _clamp(v):
    if v > 1.0:
        return 1.0
    if v < -1.0:
        return -1.0
    return v


def _finite(name, value):
    """``value`` if it is a finite number, else an error naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError("%s must be a number, got %r" % (name, value))
    if not math.isfinite(value):
        raise ValueError("%s must be a finite number, got %r" % (name, value))
    return value


class SwingUpLaw(Law):
    """Energy swing-up with a rail guard, the catch, and the hand-over to ``balance``.

    Parameters
    ----------
    balance : Law
        The stabilising law run in CATCH and BALANCE (an :class:`LQGLaw`, whose estimate
        ``x_hat``, last ``duty`` and gain ``K`` are used at the hand-over), same ``T_s``.
    T_s : float
        Sample period [s].
    m_per_tick, rad_per_tick : float
        One count of the cart's and the rod's encoder [m, rad].
    half_rev_ticks : int
        Rod counts in half a turn: from the hanging zero to upright.
    J : float
        The rod's inertia about the pivot [kg m^2].
    mgL : float
        ``m g L``, the rod's weight times pivot to centre of mass [N m].
    F_max : float
        Force on the cart at duty 1 and standstill [N].
    c : float
        Damping the drive and the rail put on the cart [N s/m].
    M_eff : float
        Mass the force accelerates [kg] (cart, rod and the drive's reflected inertia).
    catch_K : list of 4 floats, keyword-only
        Gain fed back in CATCH [duty per m, m/s, rad, rad/s], with the balance law's
        estimator; ``None`` (default): the balance law's own gain catches too.

    The tuning, keyword-only, defaults in :data:`DEFAULTS`:

    a_max : float
        Largest pumping acceleration [m/s^2] (5).
    k_E : float
        Gain on the missing energy, a fraction of ``2 m g L`` [1] (30: full pumping until
        3 % is missing).
    w_s : float
        Swing rate [rad/s] at which ``cos(phi) phi_dot`` saturates the pump (1).
    margin, margin_low : float
        Energy targets, fractions of ``2 m g L`` [1]: ``margin`` above the horizontal,
        ``margin + margin_low`` below it (0.015 and 0.02; module docstring).
    w_c, z_c : float
        Natural frequency [rad/s] and damping [1] of the pull to the centre (1, 0.7).
    x_soft : float
        The rail guard's limit [m] (0.135).
    a_brake : float
        The rail guard's braking acceleration [m/s^2] (6).
    kick : float
        Acceleration [m/s^2] for the first quarter swing of a rod near rest (1.5).
    catch_deg, release_deg : float
        Hand over to ``balance`` inside ``catch_deg`` of upright [deg], back to pumping
        outside ``release_deg`` [deg] (20, 45).
    balance_s : float
        Time within 1 degree of upright after which CATCH becomes BALANCE [s] (0.5).
    tau_v : float
        Time constant of the rate filter [s] (0.02).

    Attributes
    ----------
    mode : str
        ``SWING_UP``, ``CATCH`` or ``BALANCE``.
    telemetry : dict
        ``energy_J`` (``E`` above), ``x_dot_est_m_s``, ``phi_dot_est_rad_s``,
        ``accel_cmd_m_s2`` and the balance law's own entries.
    """

    def __init__(self, balance, T_s, m_per_tick, rad_per_tick, half_rev_ticks, J, mgL,
                 F_max, c, M_eff, *, catch_K=None, **tuning):
        Law.__init__(self)
        for name in tuning:
            if name not in DEFAULTS:
                raise TypeError("unknown tuning keyword %r; SwingUpLaw takes %s"
                                % (name, ", ".join(sorted(DEFAULTS))))
        t = dict(DEFAULTS)
        t.update(tuning)
        self.balance = balance
        self.T_s = positive("T_s", T_s, " s")
        if abs(balance.T_s - self.T_s) > 1e-12 * self.T_s:
            raise ValueError("the balance law's T_s %r s differs from %r s"
                             % (balance.T_s, self.T_s))
        self.m_per_tick = positive("m_per_tick", m_per_tick, " m")
        self.rad_per_tick = positive("rad_per_tick", rad_per_tick, " rad")
        if isinstance(half_rev_ticks, bool) or not isinstance(half_rev_ticks, int) \
                or half_rev_ticks < 2:
            raise ValueError("half_rev_ticks must be an integer >= 2, got %r"
                             % (half_rev_ticks,))
        self.half_rev_ticks = half_rev_ticks
        self.J = positive("J", J, " kg m^2")
        self.mgL = positive("mgL", mgL, " N m")
        self.F_max = positive("F_max", F_max, " N")
        self.c = positive("c", c, " N s/m")
        self.M_eff = positive("M_eff", M_eff, " kg")
        self.a_max = positive("a_max", t["a_max"], " m/s^2")
        self.k_E = positive("k_E", t["k_E"], "")
        self.w_s = positive("w_s", t["w_s"], " rad/s")
        self.margin = _finite("margin", t["margin"])
        self.margin_low = _finite("margin_low", t["margin_low"])
        self.w_c = positive("w_c", t["w_c"], " rad/s")
        self.z_c = positive("z_c", t["z_c"], "")
        self.x_soft = positive("x_soft", t["x_soft"], " m")
        self.a_brake = positive("a_brake", t["a_brake"], " m/s^2")
        self.kick = positive("kick", t["kick"], " m/s^2")
        self.catch_deg = positive("catch_deg", t["catch_deg"], " deg")
        self.release_deg = positive("release_deg", t["release_deg"], " deg")
        if not self.release_deg > self.catch_deg or self.release_deg > 180.0:
            raise ValueError("release_deg must be > catch_deg and <= 180, got %r and %r"
                             % (self.release_deg, self.catch_deg))
        self.balance_s = positive("balance_s", t["balance_s"], " s")
        self.tau_v = positive("tau_v", t["tau_v"], " s")
        self._balance_K = list(balance.K) if hasattr(balance, "K") else None
        self.catch_K = None
        if catch_K is not None:
            if self._balance_K is None or len(catch_K) != 4:
                raise ValueError("catch_K must be 4 gains for a balance law with a gain K,"
                                 " got %r" % (catch_K,))
            self.catch_K = [float(_finite("catch_K[%d]" % i, k))
                            for i, k in enumerate(catch_K)]
        self._catch = self.catch_deg * _DEG
        self._release = self.release_deg * _DEG
        self._w0 = (mgL / J) ** 0.5                   # the hanging rod's natural frequency
        self._alpha = T_s / (self.tau_v + T_s)        # the rate filter's weight
        self._settle = int(self.balance_s / T_s + 0.5)
        self._kick_samples = int(0.5 * _PI / self._w0 / T_s + 0.5)   # a quarter swing
        for name in ("energy_J", "x_dot_est_m_s", "phi_dot_est_rad_s", "accel_cmd_m_s2"):
            self.telemetry[name] = 0.0
        for name in balance.telemetry:
            self.telemetry[name] = 0.0
        self.reset()

    def reset(self):
        """SWING_UP, rates zero, the balance law reset: the rod taken as hanging at rest."""
        self.mode = SWING_UP
        self.balance.reset()
        if self._balance_K is not None:
            self.balance.K = list(self._balance_K)
        self._last = None
        self._ang = _PI
        self._kick_sign = 1.0
        self.v = 0.0
        self.w = 0.0
        self._near_for = 0
        self._kick_for = self._kick_samples
        self.duty = 0.0
        self._publish(0.0, 0.0)

    def fallen(self, phi, limit_ticks):
        """Never: hanging is where this law starts, and it swings up again."""
        return False

    def step(self, x, phi):
        """Counts from the hanging zero [ticks] -> the duty of the mode the rod is in."""
        half = self.half_rev_ticks
        # from upright, wrapped to (-half, half] ticks: upright is half a turn from hanging
        p = (phi + half) % (2 * half)
        if p > half:
            p = p - 2 * half
        xm = x * self.m_per_tick
        ang = p * self.rad_per_tick
        last = self._last
        if last is None:
            dx = 0.0
            dp = 0.0
        else:
            dx = (x - last[0]) * self.m_per_tick
            dp = p - last[1]                     # rod ticks, the wrap taken out
            if dp > half:
                dp = dp - 2 * half
            elif dp < -half:
                dp = dp + 2 * half
            dp = dp * self.rad_per_tick
        self._last = (x, p)
        alpha, T = self._alpha, self.T_s
        self.v = self.v + alpha * (dx / T - self.v)
        self.w = self.w + alpha * (dp / T - self.w)
        v, w = self.v, self.w
        cos_p = cosine(ang)
        energy = 0.5 * self.J * w * w + self.mgL * (cos_p - 1.0)
        mag = ang if ang >= 0.0 else -ang
        self._ang = ang
        if self.mode == SWING_UP:
            if mag < self._catch:
                self._hand_over(xm, v, ang, w)
        elif mag > self._release:
            self.mode = SWING_UP
        a = 0.0
        if self.mode == SWING_UP:
            a = self._accel(xm, v, w, cos_p, energy)
            u = _clamp((self.M_eff * a + self.c * v) / self.F_max)
        else:
            u = self.balance.step(x, p)
            if mag < _DEG:
                self._near_for = self._near_for + 1
                if self.mode == CATCH and self._near_for >= self._settle:
                    self.mode = BALANCE
                    if self.catch_K is not None:
                        self.balance.K = list(self._balance_K)
            else:
                self._near_for = 0
        self.duty = u
        self._publish(energy, a)
        return u

    def _accel(self, x, v, w, cos_p, energy):
        """The commanded acceleration in SWING_UP [m/s^2] (module docstring)."""
        target = self.margin
        if cos_p < 0.0:                          # below the horizontal
            target = target + self.margin_low
        d = _clamp(self.k_E * (target - energy / (2.0 * self.mgL)))
        a = self.a_max * d * _clamp(cos_p * w / self.w_s)
        if self._kick_for > 0:                   # a rod at rest: the pump is zero
            self._kick_for = self._kick_for - 1
            if energy < -1.9 * self.mgL:
                # the pump's sign for the rate a quarter swing ahead, theta_dot - w_0
                # theta ~ phi_dot + w_0 sin(phi); straight down at rest: +kick
                if self._kick_for == self._kick_samples - 1:
                    self._kick_sign = 1.0
                    if w + self._w0 * sine(self._ang) > 1e-9:
                        self._kick_sign = -1.0
                a = self._kick_sign * self.kick
        w_c = self.w_c
        a = a - w_c * w_c * x - 2.0 * self.z_c * w_c * v
        # the rail guard: brake at a_brake once the cart could not stop before x_soft
        b = self.a_brake
        stop = x + v * (v if v > 0.0 else -v) / (2.0 * b)
        if stop > self.x_soft and a > -b:
            a = -b
        elif stop < -self.x_soft and a < b:
            a = b
        return a

    def _hand_over(self, x, v, ang, w):
        """CATCH: the balance law takes over, its estimate seeded with ours."""
        b = self.balance
        b.reset()
        est = getattr(b, "x_hat", None)
        if est is not None:
            est[0] = x
            est[1] = v
            est[2] = ang
            est[3] = w
            b.duty = self.duty
        if self.catch_K is not None:
            b.K = list(self.catch_K) + [0.0] * (len(self._balance_K) - 4)
        self.mode = CATCH
        self._near_for = 0

    def _publish(self, energy, a):
        t = self.telemetry
        t["energy_J"] = energy
        t["x_dot_est_m_s"] = self.v
        t["phi_dot_est_rad_s"] = self.w
        t["accel_cmd_m_s2"] = a
        for name, value in self.balance.telemetry.items():
            t[name] = value

    def __repr__(self):
        return ("SwingUpLaw(mode=%r, a_max=%r, k_E=%r, catch_deg=%r, balance=%r)"
                % (self.mode, self.a_max, self.k_E, self.catch_deg, self.balance))
