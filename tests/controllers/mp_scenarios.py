"""Deterministic runs of the board-side controllers, printed bit-exactly, for two interpreters.

``test_micropython.py`` runs this very file under CPython and under MicroPython and
requires the two outputs to be identical. It must stay plain Python both run: no f-strings,
no numpy, no transcendental functions (their last bit may differ between C libraries),
only ``+ - * /``, comparisons and ``int`` on floats, which IEEE 754 makes exact. Floats are
printed as the hex of their 8 bytes, so "identical" means every bit.
"""

# ruff: noqa: UP031
from mp_common import Lcg, show

from pendolo.controllers.base import Measurement
from pendolo.controllers.cascade import CascadeController
from pendolo.controllers.pid import AUTO, MANUAL, PID


def pid_runs():
    """Each scaling, with positive and negative gains, limits hit, mode switches."""
    rng = Lcg(12345)
    configs = [
        ("continuous", (0.167, 1.73, 0.003), {}),
        ("continuous", (-0.003, 0.0, -0.00004), {"output_limits": (-100.0, 100.0)}),
        ("per-sample", (0.16, 0.015, 0.0), {}),
        ("per-sample", (2.0, 0.4, 0.5), {"output_limits": (-3.0, 2.0)}),
        ("berk", (0.16, 3.0, 0.001), {"input_limits": (-1000.0, 1000.0), "bias": 0.0}),
        ("berk", (-0.003, 0.0, -0.00004),
         {"input_limits": (-19770.0, 19770.0), "output_limits": (-100.0, 100.0), "bias": 0.0}),
        ("berk", (2.0, 4.0, 0.1), {"input_limits": (0.0, 10.0), "output_limits": (0.0, 20.0)}),
        # the derivative filter (backward Euler, pole tau_f / (tau_f + T_s)) in each reading
        ("continuous", (0.01414, 0.0, 0.002493), {"tau_f": 0.01508}),
        ("continuous", (-0.0006743, -0.0001, -0.001416),
         {"output_limits": (-100.0, 100.0), "tau_f": 0.01021}),
        ("per-sample", (2.0, 0.4, 0.5), {"output_limits": (-3.0, 2.0), "tau_f": 0.003}),
        ("berk", (0.16, 3.0, 0.001), {"input_limits": (-1000.0, 1000.0), "bias": 0.0,
                                      "tau_f": 0.02}),
    ]
    for n, (scaling, gains, options) in enumerate(configs):
        pid = PID(gains[0], gains[1], gains[2], 0.005, scaling=scaling, **options)
        lo, hi = pid.output_limits
        for k in range(120):
            if k % 30 == 0:
                pid.set_setpoint(rng.uniform(-50.0, 50.0))
            out = pid.update(int(rng.uniform(-200.0, 200.0)))
            p, i, d = pid.components
            show("pid%d.%d" % (n, k), out, p, i, d, pid.integral)
            assert lo <= out <= hi
        pid.set_mode(MANUAL)
        pid.set_output(0.5 * (lo + hi))
        pid.set_process_value(17)
        show("pid%d.manual" % n, pid.compute())
        pid.set_mode(AUTO)
        show("pid%d.bumpless" % n, pid.update(17), pid.integral)
        pid.set_interval(0.01)
        pid.set_tunings(gains[0] * 2.0, gains[1] * 0.5, gains[2])
        pid.set_output_limits(lo * 0.5, hi * 0.5)
        for k in range(20):
            show("pid%d.after.%d" % (n, k), pid.update(int(rng.uniform(-100.0, 100.0))))
        pid.set_derivative_filter(0.0 if pid.tau_f > 0.0 else 0.01)   # off, or on
        for k in range(10):
            out = pid.update(int(rng.uniform(-100.0, 100.0)))
            show("pid%d.refilter.%d" % (n, k), out, pid.components[2])
        pid.reset()
        show("pid%d.reset" % n, pid.output, pid.integral, pid.update(3))


class ToyRig:
    """A linearised cart-pole in ticks (the signs of docs/model.md), Euler-stepped: only + - * /."""

    def __init__(self, phi0):
        self.x, self.v, self.phi, self.w = 0.0, 0.0, phi0, 0.0

    def step(self, duty, dt):
        force = 8.0 * duty - 10.0 * self.v                 # drive with back-emf damping
        x_dd = force / 0.674 + 0.2 * self.phi
        phi_dd = 33.5 * self.phi + 5.07 * force
        self.x += dt * self.v
        self.v += dt * x_dd
        self.phi += dt * self.w
        self.w += dt * phi_dd

    def measurement(self, **buttons):
        # rod 2000/(2 pi) ticks/rad ~ 318.31; cart 101385 ticks/m
        return Measurement(int(self.x * 101385.0), int(self.phi * 318.30988618379064),
                           **buttons)


def cascade_run(scaling, gains, rig_phi0, samples, tag, tau_f_phi=None, tau_f_x=None):
    c = CascadeController(gains[0], gains[1], gains[2], gains[3], gains[4], gains[5], 0.005,
                          scaling=scaling, stall_samples=15, tau_f_phi=tau_f_phi,
                          tau_f_x=tau_f_x)
    rig = ToyRig(rig_phi0)
    c.step(Measurement(0, 0, start=True))            # START
    c.step(rig.measurement())                        # CALIBRATE takes the zero
    rig.phi = rig_phi0 + 0.02                        # the rod placed with a small error
    for k in range(samples):
        m = rig.measurement()
        duty = c.step(m)
        show("%s.%d" % (tag, k), duty, c.phi_setpoint, c.pid_phi.integral)
        print("%s.%d mode %s %r %r" % (tag, k, c.mode, m.x_ticks, m.phi_ticks))
        if c.mode == "FAULT":
            print("%s fault %s" % (tag, c.fault_reason))
            break
        rig.step(duty, 0.005)


def supervisor_run():
    c = CascadeController(0.16, 3.0, 0.0, -0.003, 0.0, -0.00004, 0.005)
    seq = [
        Measurement(5, 7),                          # IDLE
        Measurement(5, 7, start=True),              # -> CALIBRATE
        Measurement(6, 8),                          # zero (6, 8) -> RUN
        Measurement(10, 20),
        Measurement(10, 20),
        Measurement(11, 20, right_switch=True),     # -> FAULT, duty 0 now
        Measurement(11, 20, start=True),            # START ignored in FAULT
        Measurement(11, 20, reset=True),            # -> IDLE
        Measurement(11, 20, start=True),            # -> CALIBRATE
        Measurement(12, 30),                        # new zero -> RUN
        Measurement(12, 200),                       # fall: 170 ticks > 166.7
        Measurement(12, 200, reset=True, start=True),
    ]
    for k, m in enumerate(seq):
        duty = c.step(m)
        show("sup.%d" % k, duty)
        print("sup.%d %s %r" % (k, c.mode, c.fault_reason))


pid_runs()
cascade_run("continuous", (0.16, 3.0, 0.0, -0.003, 0.0, -0.00004), 0.0, 300, "cont")
cascade_run("per-sample", (0.16, 0.015, 0.0, -0.003, 0.0, -0.0001), 0.0, 300, "ps")
cascade_run("berk", (0.167, 1.73, 0.001, -0.00014, 0.0, -0.00047), 0.0, 300, "berk")
cascade_run("continuous", (0.01414, 0.0, 0.002493, -0.0006743, 0.0, -0.001416), 0.0, 300,
            "filtered", tau_f_phi=0.01508, tau_f_x=0.01021)
supervisor_run()
print("done")
