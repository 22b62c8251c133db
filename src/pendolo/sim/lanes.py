"""The RK4 step of many rigs in SIMD lanes: four rigs per AVX2 instruction.

The batch kernel (:mod:`pendolo.sim.batch`) steps one rig at a time: its RK4 calls the
physics cores (:data:`pendolo.sim.kernel.CORES`), the libm sine and cosine, and the dry
friction's ``tanh``, and a compiled loop over rigs cannot be vectorised across a call
(this llvmlite has no vector libm). This module gives the environments
(:mod:`pendolo.gym`) an RK4 the compiler vectorises over the rigs, built from the same
cores, unchanged:

- **The cores inlined.** :data:`INLINED` holds copies of the cores and of the kernel's RK4
  parts (:func:`inlined_copies`: the same code objects, with their calls to each other
  bound to the copies), registered with numba to be inlined into their callers, so a
  stage of the RK4 is one stretch of arithmetic without calls.
- **The sine and cosine by polynomial.** :func:`sincos`: argument reduction by pi/2 in
  three parts (Cody and Waite) and fdlibm's minimax polynomials on [-pi/4, pi/4], with
  the quadrant chosen by arithmetic instead of branches; within 2 ulp of libm's (tested).
- **The branches on the rig's kind folded away.** The cores branch on three of a rig's
  constants: the dry friction ``F_c`` (a ``tanh``, a libm call, when it is not zero), the
  armature's inductance ``L_a`` (an extra state) and the bridge's coast mode. A lane reads
  its constants as the tuple :func:`lane_row`, in which those three are the literal 0.0,
  so the compiler drops the branches. The lanes therefore step only *plain* rigs
  (:func:`plain`: viscous friction only, an algebraic armature current, a braking
  bridge), which every preset and its randomisations are; other rigs take the scalar
  kernel.
- **The state by field.** The lanes read the state, and write the next one, as
  ``S[j, i]`` (entry ``j`` of rig ``i``), so four rigs' entries are one aligned load.

A step of a lane equals :func:`pendolo.sim.kernel.rk4_step` to a few ulp (its sines
differ from libm's in the last bit; the kernels compile it with :data:`FASTMATH`), not to
the bit: it is the environments' step (their
observations are whole ticks; tests/gym holds them equal to the simulator's), never the
simulator's, whose runs are pinned to the bit.
"""

from __future__ import annotations

import types as _types
from typing import Any

import numpy as np

from pendolo.physics.layout import RC
from pendolo.sim import kernel as _kernel
from pendolo.sim.kernel import Turn

__all__ = ["FASTMATH", "FIXED", "INLINED", "inlined_copies", "lane_row", "plain", "rk4_lanes",
           "sincos"]

FIXED = (RC.F_c, RC.L_a, RC.coast)
"""The constants a lane takes as 0.0: the ones the cores branch on."""

FASTMATH = frozenset({"arcp", "contract"})
"""The float liberties a kernel of lanes is compiled with (numba's ``fastmath``): a
division by a rig's constant becomes one reciprocal per step and a multiplication per
stage (``arcp``), and a product and a sum one fused multiply-add (``contract``). Nothing
reassociates; a step moves by an ulp or two, and runs 1.5 times as fast."""


def plain(C: Any) -> bool:
    """Whether every row of packed constants ``C`` (shape ``(N, N_CONSTANTS)``) is a rig
    the lanes step: no dry friction, no inductance, a braking bridge (:data:`FIXED`)."""
    rows = np.asarray(C, dtype=float)
    return bool(np.all(rows[:, list(FIXED)] == 0.0))


def lane_row(CT: Any, i: int) -> Any:
    """Rig ``i``'s packed constants as a tuple, read from the constants by field
    ``CT[j, i]``, in the order of :class:`~pendolo.physics.layout.RC`, with the
    :data:`FIXED` entries the literal 0.0 (tests/sim holds the order to the layout)."""
    return (CT[RC.M, i], CT[RC.m, i], CT[RC.L, i], CT[RC.J, i], CT[RC.g, i], CT[RC.b, i],
            CT[RC.eta, i], 0.0, CT[RC.v_c, i], CT[RC.K, i], CT[RC.R_a, i], 0.0,
            CT[RC.tau_m, i], CT[RC.r, i], CT[RC.V_max, i], CT[RC.dead_band, i], 0.0)


# pi / 2 in three parts (fdlibm's pio2_1, pio2_2, pio2_2t), the first two with 33 bits
# so that k * part is exact for |k| < 2^20 (angles within about 1.6e6 rad); fdlibm's
# kernel coefficients on [-pi/4, pi/4]
_TWO_OVER_PI = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e+00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624879595063154e-21
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


def sincos(x: float) -> Any:
    """The :class:`~pendolo.sim.kernel.Turn` of ``x``: its sine and cosine, without a
    branch or a call (module docstring); within 2 ulp of libm's (tested over
    ``|x| <= 1600``, far past a rod's turns in an episode; the reduction stays exact up to
    about 1.6e6)."""
    k = np.rint(x * _TWO_OVER_PI)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    z = r * r
    s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    c = 1.0 - 0.5 * z + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    q = np.int64(k) & 3
    odd = float(q & 1)                        # quadrants 1 and 3 swap sine and cosine
    sin_sign = 1.0 - 2.0 * float((q >> 1) & 1)
    cos_sign = 1.0 - 2.0 * float(((q + 1) >> 1) & 1)
    # a select by arithmetic: one of the two products is exactly 0, the other exact
    return Turn(sin_sign * (odd * c + (1.0 - odd) * s),
                cos_sign * (odd * s + (1.0 - odd) * c))


def inlined_copies(functions: Any) -> dict[str, Any]:
    """Copies of ``functions`` that call each other's copies, by name.

    Each copy is the original's code object with a copy of its module's globals in which
    the names of the other ``functions`` point at their copies; the originals, and every
    kernel compiled from them, are untouched.
    """
    copies = {}
    for fn in functions:
        copy = _types.FunctionType(fn.__code__, dict(fn.__globals__), fn.__name__,
                                   fn.__defaults__)
        copy.__qualname__ = fn.__qualname__
        copy.__doc__ = fn.__doc__
        copies[fn.__name__] = copy
    for copy in copies.values():
        for name in copy.__globals__.keys() & copies.keys():
            copy.__globals__[name] = copies[name]
    return copies


INLINED = inlined_copies((*_kernel.CORES, *_kernel._PARTS))
"""The cores and the kernel's RK4 parts, copied to be inlined into the lanes (by name)."""

_derivative_turned = INLINED["_derivative_turned"]
_along = INLINED["_along"]
_combine = INLINED["_combine"]


def rk4_lanes(s: Any, duty: float, h: float, c: Any) -> Any:
    """One RK4 step of size ``h`` of a plain rig's state ``s`` (a tuple of 5 floats), its
    constants ``c`` a :func:`lane_row`: :func:`pendolo.sim.kernel.rk4_step` with every
    stage's sine and cosine by :func:`sincos`, all of it inlined (module docstring)."""
    k1 = _derivative_turned(s, sincos(s[2]), duty, 0.0, c)
    s2 = _along(s, 0.5 * h, k1)
    k2 = _derivative_turned(s2, sincos(s2[2]), duty, 0.0, c)
    s3 = _along(s, 0.5 * h, k2)
    k3 = _derivative_turned(s3, sincos(s3[2]), duty, 0.0, c)
    s4 = _along(s, h, k3)
    k4 = _derivative_turned(s4, sincos(s4[2]), duty, 0.0, c)
    return _combine(s, h, k1, k2, k3, k4)


if _kernel.COMPILED:
    from numba.core import types as _nbtypes
    from numba.core.imputils import lower_builtin
    from numba.cpython.tupleobj import static_getitem_tuple
    from numba.extending import register_jitable

    # numba types a tuple indexed by an IntEnum member (the cores' c[RC.M] on a lane's
    # row) but has no lowering for it; the integer-literal one does the job
    lower_builtin("static_getitem", _nbtypes.BaseTuple, _nbtypes.Omitted)(static_getitem_tuple)
    for _part in (*INLINED.values(), sincos, lane_row, rk4_lanes):
        register_jitable(inline="always")(_part)
