"""The swing-up law in closed loop, printed bit-exactly, for CPython and MicroPython alike.

``test_swingup.py`` writes ``NUMBERS = {...}`` (every double as the hex of its 8 bytes, so
that no decimal literal has to be parsed alike by the two interpreters) in front of this
file, runs the result under both, and requires identical outputs. Plain Python both run,
with ``+ - * /``, comparisons and ``int`` on floats only.

The plant is the cart-pendulum driven by the motor through its force law (the thesis'
equations of motion, ch. 6, with the rod's angle from hanging), integrated by RK4 in
plain floats; the encoders are whole counts of it, the rod's from the hanging zero. The
law runs inside the supervisor from START with the rod hanging, through the swing-up,
the catch and the balance, and then through RESET.
"""

# ruff: noqa: UP031

from mp_common import decode, floor, show

from pendolo.controllers.base import Measurement
from pendolo.controllers.lqg import LQGLaw
from pendolo.controllers.supervisor import Supervisor
from pendolo.controllers.swingup import SwingUpLaw, cosine, sine


def wrap(a, pi):
    while a > pi:
        a = a - 2.0 * pi
    while a <= -pi:
        a = a + 2.0 * pi
    return a


class Rig:
    """x, x_dot, theta (0 hanging), theta_dot; force F_max u - c x_dot on mass M_eff."""

    def __init__(self, r, theta0, rate):
        self.r = r
        self.s = [0.0, 0.0, theta0, rate]

    def deriv(self, s, u):
        # (M + m) x_dd + m L (theta_dd cos - theta_d^2 sin) = F_max u - c x_d
        # J theta_dd + m L x_dd cos + m g L sin = 0          (J about the pivot)
        r = self.r
        th = wrap(s[2], r["pi"])
        cos_t, sin_t = cosine(th), sine(th)
        a12 = r["mL"] * cos_t
        b1 = r["F_max"] * u - r["c"] * s[1] + r["mL"] * s[3] * s[3] * sin_t
        b2 = 0.0 - r["mgL"] * sin_t
        det = r["M_eff"] * r["J"] - a12 * a12
        return [s[1], (b1 * r["J"] - a12 * b2) / det, s[3], (r["M_eff"] * b2 - a12 * b1) / det]

    def step(self, u, h, n):
        for _ in range(n):
            s = self.s
            k1 = self.deriv(s, u)
            k2 = self.deriv([s[i] + 0.5 * h * k1[i] for i in range(4)], u)
            k3 = self.deriv([s[i] + 0.5 * h * k2[i] for i in range(4)], u)
            k4 = self.deriv([s[i] + h * k3[i] for i in range(4)], u)
            self.s = [s[i] + h * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0
                      for i in range(4)]

    def counts(self):
        r = self.r
        return (floor(self.s[0] / r["m_per_tick"] + 0.5),
                floor(self.s[2] / r["rad_per_tick"] + 0.5))


def law_of(d, r, tuning):
    lqg = LQGLaw(d["A"], d["B"], d["M"], d["K"], d["T_s"], m_per_tick=d["m_per_tick"],
                 rad_per_tick=d["rad_per_tick"], C=d["C"], K_i=d["K_i"])
    return SwingUpLaw(lqg, r["T_s"], r["m_per_tick"], r["rad_per_tick"], 1000, r["J"],
                      r["mgL"], r["F_max"], r["c"], r["M_eff"], catch_K=r["catch_K"],
                      **tuning)


def run(tag, d, r, tuning, samples, theta0, rate):
    law = law_of(d, r, tuning)
    c = Supervisor(law, ticks_per_rev=2000)
    rig = Rig(r, 0.0, 0.0)
    c.step(Measurement(0, 0, start=True))            # START -> CALIBRATE, hanging at rest
    c.step(Measurement(0, 0))                        # the zero -> RUN
    rig.s[2], rig.s[3] = theta0, rate                # set swinging at the release
    modes = []
    for k in range(samples):
        x, phi = rig.counts()
        duty = c.step(Measurement(x, phi))
        show("%s.%d" % (tag, k), duty, *[law.telemetry[n] for n in sorted(law.telemetry)])
        if not modes or modes[-1] != c.status.mode:
            modes.append(c.status.mode)
            print("%s.%d mode %s" % (tag, k, c.status.mode))
        rig.step(duty, r["T_s"] / 5.0, 5)
    c.step(Measurement(0, 0, reset=True))
    print("%s reset %s %s" % (tag, c.mode, c.status.fault))


def main(numbers):
    d, r = decode(numbers["lqg"]), decode(numbers["rig"])
    r["catch_K"] = None if numbers["catch_K"] is None else decode(numbers["catch_K"])
    tuning = decode(numbers["tuning"])
    run("rest", d, r, tuning, 1600, 0.0, 0.0)
    run("nudged", d, r, tuning, 1600, r["offset"], r["rate"])
    print("done")


main(globals()["NUMBERS"])
