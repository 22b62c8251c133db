"""The board's law table: a control law from a flat list of floats sent by the host.

The host sends a law as a name and a list of floats (the PARAMS and LAW commands,
docs/hardware.md); the board looks the name up in :data:`LAWS` and builds the law. Every
entry is a :class:`Entry`: the law's class, ``make(values, rig) -> law``,
``values(law) -> list``, its inverse, which the host uses to flatten a law it built from
a spec (``pendolo rig set --controller lqg``), and ``hanging(law)``, whether the law
starts from the rod hanging (a swing-up) rather than held upright. A new law is one entry.

``rig`` is the board's :class:`~pendolo.hardware.firmware.RigConfig`: the sample period
and the encoders' scales, which the board owns; the safety limits are the board's too
and never sent (the supervisor's options, :class:`~pendolo.hardware.firmware.Firmware`).
A design's ``T_s``, scales and half turn must be the board's (to 1e-6, the wire's f32): a
design is made for one rig, and the board builds the law with its own. Every other
number is what the wire carried: its f32 rounding is what the board runs.

The layouts (floats, in order):

``cascade`` (11)
    ``kp_phi, ki_phi, kd_phi, kp_x, ki_x, kd_x, scaling, phi_setpoint_limit_ticks,
    duty_limit, tau_f_phi, tau_f_x``; ``scaling`` is the index in
    :data:`pendolo.controllers.pid.SCALINGS` (0 continuous, 1 per-sample, 2 berk).
``lqg`` (6 + n + n n + n + 2 n + 2 n, n >= 4 states)
    ``n, T_s, m_per_tick, rad_per_tick, K_i, duty_limit``, then ``K`` (n), ``A`` (n x n,
    by rows), ``B`` (n), ``C`` (2 x n, by rows), ``M`` (n x 2, by rows).
``swingup`` (24 + k + the LQG's, k = 0 or 4)
    ``T_s, m_per_tick, rad_per_tick, half_rev_ticks, J, mgL, F_max, c, M_eff``, the 14
    tuning numbers in the order of :data:`SWINGUP_TUNING`, ``k`` (0: no catch gain, 4),
    ``catch_K`` (k), then the balancing LQG in ``lqg``'s layout.
``policy`` (15 + L + the sum of w_i (w_(i-1) + 1), w_0 = 6)
    ``T_s, m_per_tick, rad_per_tick, duty_limit, swing_up`` (0 or 1), ``scale`` (6),
    ``tau_f`` (3), ``L`` (the layers), their widths ``w_1 .. w_L`` (the last 1), then
    each layer's ``W`` (w_i x w_(i-1), by rows) and ``b`` (w_i).

This file must stay plain Python that MicroPython runs unchanged (see ``pid.py``).
"""

# ruff: noqa: UP031  (%-formatting: every MicroPython port has it; f-strings are a build option)

from pendolo.controllers.cascade import CascadeLaw
from pendolo.controllers.lqg import LQGLaw
from pendolo.controllers.pid import SCALINGS
from pendolo.controllers.policy import N_INPUTS, PolicyLaw
from pendolo.controllers.swingup import SwingUpLaw

__all__ = ["LAWS", "SWINGUP_TUNING", "Entry", "describe", "starts_hanging"]

SWINGUP_TUNING = ("a_max", "k_E", "w_s", "margin", "margin_low", "w_c", "z_c", "x_soft",
                  "a_brake", "kick", "catch_deg", "release_deg", "balance_s", "tau_v")
"""The swing-up's tuning keywords in the order they travel (its ``DEFAULTS``' keys)."""


def _never(law):
    return False


class Entry:
    """One law of the table: its class, how to build it, how to flatten it, where it
    starts (``hanging(law)``: True for a law that starts from the rod hanging)."""

    def __init__(self, law_class, make, values, hanging=_never):
        self.law_class = law_class
        self.make = make
        self.values = values
        self.hanging = hanging


def _count(name, values, n):
    if len(values) != n:
        raise ValueError("%s takes %d floats, got %d" % (name, n, len(values)))


def _at_least(name, values, n, layout):
    if len(values) < n:
        raise ValueError("%s takes %s floats, got %d" % (name, layout, len(values)))


def _integer(name, value, lo, hi):
    """``value`` as an int in [lo, hi]; NaN and infinities fail the range, not ``int``."""
    if not lo <= value <= hi or int(value) != value:
        raise ValueError("%s must be an integer >= %d and <= %d, got %r" % (name, lo, hi, value))
    return int(value)


def _same(name, mine, boards):
    if not abs(mine - boards) <= 1e-6 * abs(boards):
        raise ValueError("the design's %s = %.7g but the board's is %.7g: redesign for this "
                         "rig" % (name, mine, boards))           # f32 on the wire: 7 digits


def _same_rig(values, rig):
    """``values[0:3]`` are a design's ``T_s, m_per_tick, rad_per_tick``: the board's?"""
    _same("T_s", values[0], rig.T_s)
    _same("m_per_tick", values[1], rig.m_per_tick)
    _same("rad_per_tick", values[2], rig.rad_per_tick)


# ---------------------------------------------------------------- the double loop

def _cascade(values, rig):
    _count("cascade", values, 11)
    scaling = values[6]
    if not 0 <= scaling < len(SCALINGS) or int(scaling) != scaling:
        raise ValueError("cascade: scaling must be 0, 1 or 2 (%s), got %r"
                         % (", ".join(SCALINGS), scaling))
    code = int(scaling)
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


def _lqg_size(name, values, at):
    """The floats of an LQG layout starting at ``values[at]`` (its ``n``)."""
    _at_least(name, values, at + 6, "%d + 6 + 6 n + n n" % at if at else "6 + 6 n + n n")
    n = _integer("%s: n" % name, values[at], 4, 64)
    return 6 + 6 * n + n * n


def _lqg_law(values, rig):
    """An LQG from a list holding exactly its layout."""
    n = int(values[0])
    _same_rig(values[1:4], rig)
    K_i, duty_limit = values[4], values[5]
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


def _lqg(values, rig):
    size = _lqg_size("lqg", values, 0)
    _count("lqg with n = %d" % int(values[0]), values, size)
    return _lqg_law(values, rig)


def _lqg_values(law, K=None):
    out = [float(law.n), law.T_s, law.m_per_tick, law.rad_per_tick, law.K_i, law.duty_limit]
    out += law.K if K is None else K
    for row in law.A:
        out += row
    out += law.B
    for row in law.C:
        out += row
    for row in law.M:
        out += row
    return out


# ---------------------------------------------------------------- the swing-up

_SWINGUP_HEAD = 9 + len(SWINGUP_TUNING) + 1          # the rig's numbers, tuning, k


def _swingup(values, rig):
    _at_least("swingup", values, _SWINGUP_HEAD, "24 + k + 6 + 6 n + n n")
    k = values[_SWINGUP_HEAD - 1]
    if k != 0.0 and k != 4.0:                  # NaN too
        raise ValueError("swingup: the catch gain's size k must be 0 or 4, got %r" % (k,))
    k = int(k)
    at = _SWINGUP_HEAD + k
    size = _lqg_size("swingup", values, at)
    _count("swingup with k = %d and n = %d" % (k, int(values[at])), values, at + size)
    _same_rig(values[0:3], rig)
    half = rig.ticks_per_rev // 2
    if rig.ticks_per_rev % 2 or values[3] != half:
        raise ValueError("the design's half_rev_ticks = %r but the board's half turn is "
                         "%r ticks: redesign for this rig" % (values[3], rig.ticks_per_rev / 2))
    balance = _lqg_law(values[at:], rig)
    tuning = {}
    for i in range(len(SWINGUP_TUNING)):
        tuning[SWINGUP_TUNING[i]] = values[9 + i]
    catch_K = list(values[_SWINGUP_HEAD:at]) if k else None
    return SwingUpLaw(balance, rig.T_s, rig.m_per_tick, rig.rad_per_tick, half, values[4],
                      values[5], values[6], values[7], values[8], catch_K=catch_K, **tuning)


def _swingup_values(law):
    balance = law.balance
    if type(balance) is not LQGLaw:
        raise ValueError("swingup: the board's table carries a swing-up whose balance law "
                         "is an LQGLaw, got %s" % type(balance).__name__)
    out = [law.T_s, law.m_per_tick, law.rad_per_tick, float(law.half_rev_ticks), law.J,
           law.mgL, law.F_max, law.c, law.M_eff]
    out += [getattr(law, name) for name in SWINGUP_TUNING]
    catch = law.catch_K or []
    out += [float(len(catch))] + list(catch)
    # the balance law's own gain: balance.K holds the catch gain while in CATCH
    return out + _lqg_values(balance, law._balance_K)


def _always(law):
    return True


# ---------------------------------------------------------------- the learned policy

def _policy(values, rig):
    _at_least("policy", values, 16, "15 + L + the layers'")
    L = _integer("policy: the layers L", values[14], 1, 16)
    _at_least("policy with L = %d" % L, values, 15 + L, "15 + L + the layers'")
    widths = [N_INPUTS]
    size = 15 + L
    for i in range(L):
        w = _integer("policy: layer %d's width" % (i + 1), values[15 + i], 1, 1024)
        size += w * (widths[-1] + 1)
        widths.append(w)
    _count("policy with widths %s" % "x".join(str(w) for w in widths), values, size)
    _same_rig(values[0:3], rig)
    swing_up = _integer("policy: swing_up", values[4], 0, 1)
    at = 15 + L
    layers = []
    for i in range(L):
        rows, cols = widths[i + 1], widths[i]
        W = _rows(values, at, rows, cols)
        at += rows * cols
        layers.append((W, list(values[at:at + rows])))
        at += rows
    return PolicyLaw(layers, rig.T_s, m_per_tick=rig.m_per_tick,
                     rad_per_tick=rig.rad_per_tick, scale=list(values[5:11]),
                     tau_f=list(values[11:14]), duty_limit=values[3], swing_up=swing_up == 1)


def _policy_values(law):
    out = [law.T_s, law.m_per_tick, law.rad_per_tick, law.duty_limit,
           1.0 if law.swing_up else 0.0]
    out += law.scale
    out += law.tau_f
    out += [float(len(law.layers))] + [float(len(b)) for _, b in law.layers]
    for W, b in law.layers:
        for row in W:
            out += row
        out += b
    return out


def _policy_hanging(law):
    return law.swing_up


LAWS = {
    "cascade": Entry(CascadeLaw, _cascade, _cascade_values),
    "lqg": Entry(LQGLaw, _lqg, _lqg_values),
    "swingup": Entry(SwingUpLaw, _swingup, _swingup_values, _always),
    "policy": Entry(PolicyLaw, _policy, _policy_values, _policy_hanging),
}
"""The laws the board can run, by name."""


def _entry(law, table):
    for name in sorted(table):
        entry = table[name]
        if type(law) is entry.law_class:
            return name, entry
    raise ValueError("the board's law table (%s) has no entry for %s"
                     % (", ".join(sorted(table)), type(law).__name__))


def describe(law, laws=None):
    """``(name, values)`` of a law the table knows: what the host sends to build it.

    >>> from pendolo.controllers.cascade import CascadeLaw
    >>> describe(CascadeLaw(0.16, 3.0, 0.0, -0.003, 0.0, -0.00004, 0.005))[0]
    'cascade'
    """
    name, entry = _entry(law, LAWS if laws is None else laws)
    return name, [float(v) for v in entry.values(law)]


def starts_hanging(law, laws=None):
    """Whether ``law`` starts from the rod hanging at rest (a swing-up), not upright.

    >>> from pendolo.controllers.cascade import CascadeLaw
    >>> starts_hanging(CascadeLaw(0.16, 3.0, 0.0, -0.003, 0.0, -0.00004, 0.005))
    False
    """
    return bool(_entry(law, LAWS if laws is None else laws)[1].hanging(law))
