"""The simulator's compiled inner loop: RK4 over one sample period, with numba.

The physics is not retyped here. The scalar-or-array cores of the physics modules
(:data:`CORES`: :func:`~pendolo.physics.rig.rig_derivative_of` and the motor's,
the cart-pendulum's and ``q``'s laws it calls) are registered with numba as "jitable",
so the compiled RK4 below calls exactly the functions the numpy code calls. Without
numba the same RK4 runs as plain Python on the same cores.

The rig's constants cross into compiled code as one float64 row, packed by name
(:mod:`pendolo.physics.layout`: ``c[RC.M]``), and its state is the fixed 5-entry one
(a 4-entry state is taken when ``L_a == 0``): the layouts a kernel over many rigs
indexes the same way, one row per rig.
"""

from __future__ import annotations

import hashlib
import inspect
import sys
import types
from typing import Any, NamedTuple

import numpy as np

from pendolo import params as _params
from pendolo.physics import cartpole as _cartpole
from pendolo.physics import layout as _layout
from pendolo.physics import motor as _motor
from pendolo.physics import rig as _rig
from pendolo.physics import sensors as _sensors
from pendolo.physics.layout import RC, RS, STATE_SIZE, pack
from pendolo.physics.rig import rig_derivative_of

__all__ = ["COMPILED", "CORES", "INLINED", "TURN_MAX", "Turn", "advance", "advance_into",
           "constants", "rk4_step", "rk4_step_turned"]


def constants(params: Any, *, bridge: str = "brake") -> Any:
    """The rig's packed constants, the row :func:`advance` takes
    (:func:`pendolo.physics.layout.pack`)."""
    return pack(params, bridge=bridge)


def _derivative(s: Any, duty: float, F_ext: float, c: Any) -> Any:
    """The rig's state derivative at the state ``s``, a tuple of 5 floats."""
    _, x_d, th, th_d, i_a = s
    x_dd, th_dd, di_a = rig_derivative_of(x_d, th, th_d, i_a, duty, F_ext, c)
    return (x_d, x_dd, th_d, th_dd, di_a)


def _along(s: Any, a: float, k: Any) -> Any:
    """``s + a k`` on tuples of 5 floats."""
    return (s[0] + a * k[0], s[1] + a * k[1], s[2] + a * k[2], s[3] + a * k[3],
            s[4] + a * k[4])


def _combine(s: Any, h: float, k1: Any, k2: Any, k3: Any, k4: Any) -> Any:
    """RK4's weighted step from ``s`` with the four stage derivatives."""
    w = h / 6.0
    return (s[0] + w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            s[1] + w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            s[2] + w * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
            s[3] + w * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]),
            s[4] + w * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4]))


def rk4_step(s: Any, duty: float, F_ext: float, h: float, c: Any) -> Any:
    """One classic RK4 step of size ``h`` of the rig's state ``s`` (a tuple of 5 floats).

    ``c`` is the rig's packed constants (:func:`constants`). On scalars, so the compiled
    loop allocates nothing; the kernel of one rig and one of many rigs both step with it.
    """
    k1 = _derivative(s, duty, F_ext, c)
    k2 = _derivative(_along(s, 0.5 * h, k1), duty, F_ext, c)
    k3 = _derivative(_along(s, 0.5 * h, k2), duty, F_ext, c)
    k4 = _derivative(_along(s, h, k3), duty, F_ext, c)
    return _combine(s, h, k1, k2, k3, k4)


class Turn(NamedTuple):
    """An angle given by its sine and cosine. In compiled code ``np.sin`` and ``np.cos``
    of a Turn read them, so the rig's equations take one where they take an angle (they
    use it only through its sine and cosine) and run unchanged."""

    sin: float
    cos: float


TURN_MAX = 0.1
"""Largest angle increment [rad] :func:`_turned` adds by formula; beyond it, libm."""

# Taylor coefficients of sin(d) / d and cos(d) in d^2: the first left-out terms,
# d^10 / 11! and d^12 / 12!, are below 1e-18 at |d| = TURN_MAX
_S3, _S5, _S7, _S9 = -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362880.0
_C2, _C4, _C6, _C8, _C10 = -0.5, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0, -1.0 / 3628800.0


def _turned(base: Any, theta0: float, theta: float) -> Any:
    """The :class:`Turn` of ``theta`` from ``base``, the Turn of ``theta0``.

    The angle-addition formulas with the sine and cosine of ``d = theta - theta0`` by
    their Taylor polynomials, a few multiplications in place of two libm calls; within
    4e-16 of ``sin(theta), cos(theta)`` for ``|d| <= TURN_MAX`` (tested), libm beyond.
    """
    d = theta - theta0
    if abs(d) > TURN_MAX:
        return Turn(np.sin(theta), np.cos(theta))
    d2 = d * d
    sin_d = d + d * d2 * (_S3 + d2 * (_S5 + d2 * (_S7 + d2 * _S9)))
    cos_d = 1.0 + d2 * (_C2 + d2 * (_C4 + d2 * (_C6 + d2 * (_C8 + d2 * _C10))))
    return Turn(base.sin * cos_d + base.cos * sin_d, base.cos * cos_d - base.sin * sin_d)


def _derivative_turned(s: Any, turn: Any, duty: float, F_ext: float, c: Any) -> Any:
    """:func:`_derivative` with the angle ``s[2]`` given as its :class:`Turn`."""
    _, x_d, _, th_d, i_a = s
    x_dd, th_dd, di_a = rig_derivative_of(x_d, turn, th_d, i_a, duty, F_ext, c)
    return (x_d, x_dd, th_d, th_dd, di_a)


def rk4_step_turned(s: Any, duty: float, F_ext: float, h: float, c: Any) -> Any:
    """:func:`rk4_step` with one libm sine and cosine per step instead of four each.

    The stages' angles are turned from the step's first (:func:`_turned`), so a stage's
    sine or cosine may differ from libm's in the last bit or two: not the simulator's
    step (its runs are pinned to the bit), the environments' (their observations are
    whole ticks; tests/gym holds them equal to :func:`rk4_step`'s over 10^4 steps).
    """
    th = s[2]
    base = Turn(np.sin(th), np.cos(th))
    k1 = _derivative_turned(s, base, duty, F_ext, c)
    s2 = _along(s, 0.5 * h, k1)
    k2 = _derivative_turned(s2, _turned(base, th, s2[2]), duty, F_ext, c)
    s3 = _along(s, 0.5 * h, k2)
    k3 = _derivative_turned(s3, _turned(base, th, s3[2]), duty, F_ext, c)
    s4 = _along(s, h, k3)
    k4 = _derivative_turned(s4, _turned(base, th, s4[2]), duty, F_ext, c)
    return _combine(s, h, k1, k2, k3, k4)


def _integrate(s: Any, duty: float, F_ext: float, h: float, n: int, c: Any) -> Any:
    """``n`` :func:`rk4_step` steps from the tuple ``s``, the duty held."""
    for _ in range(n):
        s = rk4_step(s, duty, F_ext, h, c)
    return s


def _advance(y: Any, duty: float, F_ext: float, h: float, n: int, c: Any) -> Any:
    """``n`` RK4 steps of size ``h`` of the rig from ``y``, duty held (:func:`rk4_step`).

    ``y`` is the rig's state, length 5 (or 4 when ``L_a == 0``: ValueError otherwise);
    ``c`` its packed constants (:func:`constants`). Returns a new array of ``y``'s
    length. Raises FloatingPointError when the result is not finite.
    """
    size = y.shape[0]
    if size != STATE_SIZE and (size != 4 or c[RC.L_a] != 0.0):
        raise ValueError("rig state must have 5 entries (or 4 with L_a = 0)")
    s = _integrate((y[RS.x], y[RS.x_dot], y[RS.theta], y[RS.theta_dot],
                    y[RS.i_a] if size == STATE_SIZE else 0.0), duty, F_ext, h, n, c)
    out = np.empty(size)
    for i in range(size):
        if not np.isfinite(s[i]):
            raise FloatingPointError("non-finite rig state")
        out[i] = s[i]
    return out


def _advance_into(y: Any, out: Any, duty: float, F_ext: float, h: float, n: int,
                  c: Any) -> bool:
    """:func:`_advance` writing the result into ``out`` (5 entries) instead of a new array.

    ``y`` must have 5 entries. Returns False, leaving ``out`` undefined, when the result
    is not finite. Nothing is allocated: the simulator's per-sample path.
    """
    s = _integrate((y[RS.x], y[RS.x_dot], y[RS.theta], y[RS.theta_dot], y[RS.i_a]),
                   duty, F_ext, h, n, c)
    for i in range(STATE_SIZE):
        if not np.isfinite(s[i]):
            return False
        out[i] = s[i]
    return True


CORES = (
    _params.q_of,
    _cartpole.accelerations_of,
    _motor.motor_speed_of,
    _motor.cart_force_of,
    _motor.armature_current_of,
    _motor.armature_of,
    _motor.bridge_voltage_of,
    _motor.armature_voltage_of,
    _rig.dry_friction_of,
    _rig.rig_derivative_of,
    _sensors.end_stop_of,
)
"""The physics functions the kernel calls, registered with numba as jitable."""

_PARTS = (_derivative, _along, _combine, rk4_step, _turned, _derivative_turned,
          rk4_step_turned, _integrate)
"""The kernel's own steps, jitable as the cores."""

INLINED = (_derivative, _derivative_turned, _rig.rig_derivative_of)
"""The parts numba copies into their callers instead of calling: the rig's derivative, four
times in every RK4 step. A call passes the packed constants as an array, with its
reference count taken and given back; inlined, the step reads them in place, and an RK4
step costs a quarter less (docs/simulation.md). Inlining the cores too saves a little
more for several times the compile time."""

_SOURCES = (_params, _cartpole, _motor, _rig, _layout, _sensors)
"""The modules whose source the cached kernel depends on: the cores' and the layouts'."""


def _cache_safe(fn: Any, *also: types.ModuleType, tag: str = "") -> Any:
    """A copy of ``fn`` whose name carries a hash of its source and the physics'.

    numba's on-disk cache only notices changes to the file that defines the compiled
    function, not to the functions it calls nor to the globals it freezes as constants
    (the layout's indices ``RC.M``, ``RS.x``); naming the kernel after the source of
    every module in :data:`_SOURCES`, this one, ``fn``'s and the modules ``also`` (the
    other modules whose parts ``fn`` calls) makes an edited core, step or layout compile
    afresh instead of running a stale cached kernel.

    A function compiled twice with other options (parallel and serial) needs a ``tag``
    for each copy: the cache knows a kernel by its name and argument types, not by its
    options, so two untagged copies would each run whichever was compiled first.
    """
    digest = hashlib.sha256()
    for part in (fn, *_PARTS):
        digest.update(inspect.getsource(part).encode())
    here, home = sys.modules[__name__], sys.modules[fn.__module__]
    for module in (*_SOURCES, here, home, *also):
        digest.update(inspect.getsource(module).encode())
    name = f"{fn.__name__}{tag}_{digest.hexdigest()[:12]}"
    copy = types.FunctionType(fn.__code__, fn.__globals__, name, fn.__defaults__)
    copy.__qualname__ = name
    return copy


try:
    import numba
    from numba.extending import register_jitable
except ImportError:  # pragma: no cover - numba is a dependency; this keeps a fallback
    COMPILED = False
    advance = _advance
    advance_into = _advance_into
else:
    from numba.core.types import BaseNamedTuple
    from numba.extending import overload

    def _sin_of(angle: Any) -> Any:
        return angle.sin

    def _cos_of(angle: Any) -> Any:
        return angle.cos

    def _on_turns(read: Any) -> Any:
        """``np.sin`` or ``np.cos`` of a :class:`Turn`, for numba: ``read`` it."""
        def typer(angle: Any) -> Any:
            if isinstance(angle, BaseNamedTuple) and getattr(angle, "instance_class", None) is Turn:
                return read
            return None
        return typer

    overload(np.sin)(_on_turns(_sin_of))
    overload(np.cos)(_on_turns(_cos_of))
    for _core in (*CORES, *_PARTS):
        register_jitable(inline="always" if _core in INLINED else "never")(_core)
    COMPILED = True
    advance = numba.njit(cache=True)(_cache_safe(_advance))
    advance_into = numba.njit(cache=True)(_cache_safe(_advance_into))
