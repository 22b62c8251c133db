"""The board's law table: a control law from a flat list of floats sent by the host.

The host sends a law as a name and a list of floats (the PARAMS and LAW commands,
docs/hardware.md); the board looks the name up in :data:`LAWS` and builds the law. Every
entry is a :class:`Entry`: the law's class, ``make(values, rig) -> law`` and
``values(law) -> list``, its inverse, which the host uses to flatten a law it built from
a spec (``pendolo rig set --controller lqg``). A new law is one entry.

``rig`` is the board's :class:`~pendolo.hardware.firmware.RigConfig`: the sample period
and the encoders' scales, which the board owns; the safety limits are the board's too
and never sent (the supervisor's options, :class:`~pendolo.hardware.firmware.Firmware`).

The layouts (floats, in order):

``cascade`` (11)
    ``kp_phi, ki_phi, kd_phi, kp_x, ki_x, kd_x, scaling, phi_setpoint_limit_ticks,
    duty_limit, tau_f_phi, tau_f_x``; ``scaling`` is the index in
    :data:`pendolo.controllers.pid.SCALINGS` (0 continuous, 1 per-sample, 2 berk).
``lqg`` (6 + n + n n + n + 2 n + 2 n, n >= 4 states)
    ``n, T_s, m_per_tick, rad_per_tick, K_i, duty_limit``, then ``K`` (n), ``A`` (n x n,
    by rows), ``B`` (n), ``C`` (2 x n, by rows), ``M`` (n x 2, by rows). ``T_s`` and the
    scales must be the board's (to 1e-6, the wire's f32): a design is made for one rig.

This file must stay plain Python that MicroPython runs unchanged (see ``pid.py``).
"""

# ruff: noqa: UP031  (%-formatting: every MicroPython port has it; f-strings are a build option)

from pendolo.controllers.cascade import CascadeLaw
from pendolo.controllers.lqg import LQGLaw
from pendolo.controllers.pid import SCALINGS

__all__ = ["LAWS", "Entry", "describe"]


class Entry:
    """One law of the table: its class, how to build it, how to flatten it."""

    def __init__(self, law_class, make, values):
        self.law_class = law_class
        self.make = make
        self.values = values


def _count(name, values, n):
    if len(values) != n:
        raise ValueError("%s takes %d floats, got %d" % (name, n, len(values)))


def _same(name, mine, boards):
    if abs(mine - boards) > 1e-6 * abs(boards):
        raise ValueError("the design's %s = %r but the board's is %r: redesign for this rig"
                         % (name, mine, boards))


# ---------------------------------------------------------------- the double loop

def _cascade(values, rig):
    _count("cascade", values, 11)
    code = int(values[6])
    if code != values[6] or not 0 <= code < len(SCALINGS):
        raise ValueError("cascade: scaling must be 0, 1 or 2 (%s), got %r"
                         % (", ".join(SCALINGS), values[6]))
    tau_phi, tau_x = values[9], values[10]
    return CascadeLaw(values[0], values[1], values[2], values[3], values[4], values[5],
                      rig.T_s, scaling=SCALINGS[code], phi_setpoint_limit_ticks=values[7],
                      duty_limit=values[8], ticks_per_rev=rig.ticks_per_rev,
                      rail_ticks=rig.rail_ticks, tau_f_phi=tau_phi or None,
                      tau_f_x=tau_x or None)


def _cascade_values(law):
    phi, x = law.pid_phi, law.pid_x
    return (list(phi.gains) + list(x.gains)
            + [float(SCALINGS.index(law.scaling)), x.output_limits[1], phi.output_limits[1],
               phi.tau_f, x.tau_f])


# ---------------------------------------------------------------- the LQG

def _rows(values, at, rows, cols):
    return [list(values[at + r * cols:at + (r + 1) * cols]) for r in range(rows)]


def _lqg(values, rig):
    if len(values) < 6:
        raise ValueError("lqg takes 6 + 6 n + n n floats, got %d" % len(values))
    n = int(values[0])
    if n != values[0] or n < 4:
        raise ValueError("lqg: n must be an integer >= 4, got %r" % (values[0],))
    _count("lqg with n = %d" % n, values, 6 + 6 * n + n * n)
    T_s, m_per_tick, rad_per_tick, K_i, duty_limit = values[1:6]
    _same("T_s", T_s, rig.T_s)
    _same("m_per_tick", m_per_tick, rig.m_per_tick)
    _same("rad_per_tick", rad_per_tick, rig.rad_per_tick)
    at = 6
    K = list(values[at:at + n])
    at += n
    A = _rows(values, at, n, n)
    at += n * n
    B = list(values[at:at + n])
    at += n
    C = _rows(values, at, 2, n)
    at += 2 * n
    M = _rows(values, at, n, 2)
    return LQGLaw(A, B, M, K, rig.T_s, m_per_tick=rig.m_per_tick,
                  rad_per_tick=rig.rad_per_tick, C=C, K_i=K_i, duty_limit=duty_limit)


def _lqg_values(law):
    out = [float(law.n), law.T_s, law.m_per_tick, law.rad_per_tick, law.K_i, law.duty_limit]
    out += law.K
    for row in law.A:
        out += row
    out += law.B
    for row in law.C:
        out += row
    for row in law.M:
        out += row
    return out


LAWS = {
    "cascade": Entry(CascadeLaw, _cascade, _cascade_values),
    "lqg": Entry(LQGLaw, _lqg, _lqg_values),
}
"""The laws the board can run, by name."""


def describe(law, laws=None):
    """``(name, values)`` of a law the table knows: what the host sends to build it.

    >>> from pendolo.controllers.cascade import CascadeLaw
    >>> describe(CascadeLaw(0.16, 3.0, 0.0, -0.003, 0.0, -0.00004, 0.005))[0]
    'cascade'
    """
    table = LAWS if laws is None else laws
    for name in sorted(table):
        entry = table[name]
        if type(law) is entry.law_class:
            return name, [float(v) for v in entry.values(law)]
    raise ValueError("the board's law table (%s) has no entry for %s"
                     % (", ".join(sorted(table)), type(law).__name__))
