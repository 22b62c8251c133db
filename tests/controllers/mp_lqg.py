"""The LQG law in closed loop, printed bit-exactly, for CPython and MicroPython alike.

``test_lqg.py`` writes ``NUMBERS = {...}`` (the designs' doubles as the hex of their
8 bytes, so that no decimal literal has to be parsed alike by the two interpreters) in
front of this file, runs the result under both, and requires identical outputs. Like
``mp_scenarios.py`` it must stay plain Python both run, with only ``+ - * /``,
comparisons and ``int`` on floats.

The plant is the design's own ZOH model (optionally with its input column scaled, a rig
the design was not made for), the encoders whole counts of it; the law runs inside the
supervisor from START, through a tap, saturation, an integral wind-up guard, a rod zero
error, RESET and a fall.
"""

# ruff: noqa: UP031

from mp_common import Lcg, decode, floor, show

from pendolo.controllers.base import Measurement
from pendolo.controllers.lqg import LQGLaw
from pendolo.controllers.supervisor import Supervisor


class Rig:
    """``x[k+1] = A x[k] + b_scale B u[k]`` and a steady force, read as whole counts."""

    def __init__(self, d, b_scale, x_dot0, phi_dot0):
        self.A, self.B, self.n = d["A"], d["B"], len(d["B"])
        self.b_scale = b_scale
        self.state = [0.0] * self.n
        self.state[1] = x_dot0
        self.state[3] = phi_dot0
        self.m_per_tick, self.rad_per_tick = d["m_per_tick"], d["rad_per_tick"]

    def step(self, u, push):
        A, B, s = self.A, self.B, self.state
        new = []
        for i in range(self.n):
            acc = self.b_scale * B[i] * u
            for j in range(self.n):
                acc = acc + A[i][j] * s[j]
            new.append(acc)
        new[1] = new[1] + 1.69 * push          # a steady force of push [N]: 1 N s gives
        new[3] = new[3] + 5.07 * push          #   1.69 m/s and 5.07 rad/s (the tap's)
        self.state = new

    def counts(self, jitter):
        return (floor(self.state[0] / self.m_per_tick + 0.5) + jitter,
                floor(self.state[2] / self.rad_per_tick + 0.5))


def law_of(d, duty_limit=1.0):
    return LQGLaw(d["A"], d["B"], d["M"], d["K"], d["T_s"], m_per_tick=d["m_per_tick"],
                  rad_per_tick=d["rad_per_tick"], C=d["C"], K_i=d["K_i"],
                  duty_limit=duty_limit)


def closed_loop(tag, d, samples, b_scale=1.0, delay=False, noise=False, push=0.0,
                duty_limit=1.0, x_dot0=1.69, phi_dot0=5.07, zero_error=0):
    law = law_of(d, duty_limit)
    c = Supervisor(law, ticks_per_rev=2000)
    rig = Rig(d, b_scale, 0.0, 0.0)
    rng = Lcg(2024)
    c.step(Measurement(0, 0, start=True))            # START -> CALIBRATE
    c.step(Measurement(0, 0))                        # the zero -> RUN
    rig.state[1], rig.state[3] = x_dot0, phi_dot0    # the tap at the release
    applied = 0.0
    for k in range(samples):
        jitter = 0
        if noise:
            r = rng.next() % 10
            jitter = 1 if r == 0 else (-1 if r == 1 else 0)
        x, phi = rig.counts(jitter)
        duty = c.step(Measurement(x, phi + zero_error))     # calibrated without the error
        show("%s.%d" % (tag, k), duty, law.z, *law.x_hat)
        if c.mode != "RUN":
            print("%s.%d %s %s" % (tag, k, c.mode, c.status.fault))
            break
        rig.step(applied if delay else duty, push)
        applied = duty


def reset_and_fall(d):
    law = law_of(d)
    c = Supervisor(law, ticks_per_rev=2000, fall_limit_deg=10.0)
    seq = [Measurement(3, 4, start=True), Measurement(3, 4), Measurement(40, -2),
           Measurement(90, -5), Measurement(90, -5, reset=True), Measurement(9, 1, start=True),
           Measurement(9, 1), Measurement(9, 3), Measurement(12, 30), Measurement(12, 60)]
    for k, m in enumerate(seq):
        duty = c.step(m)
        show("rf.%d" % k, duty, law.x_hat[2], law.duty)
        print("rf.%d %s %s" % (k, c.mode, c.status.fault))
    t = law.telemetry
    show("rf.telemetry", t["x_hat_m"], t["x_dot_hat_m_s"], t["phi_hat_rad"],
         t["phi_dot_hat_rad_s"])


def main(designs):
    builtin, integral = decode(designs["builtin"]), decode(designs["integral"])
    closed_loop("nominal", builtin, 800)
    closed_loop("rig", builtin, 600, b_scale=1.2, delay=True, noise=True)
    closed_loop("weak", builtin, 400, b_scale=0.8, x_dot0=-0.4, phi_dot0=-1.2)
    closed_loop("integral", integral, 800, push=0.002, duty_limit=0.6)
    closed_loop("zero", builtin, 800, zero_error=5, x_dot0=0.0, phi_dot0=0.0)
    closed_loop("fall", builtin, 200, b_scale=0.2)
    reset_and_fall(builtin)
    print("done")


main(globals()["NUMBERS"])
