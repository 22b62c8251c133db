"""The simulator's compiled inner loop: RK4 over one sample period, with numba.

The physics is not retyped here. The scalar-or-array cores of the physics modules
(:func:`~pendolo.physics.cartpole.accelerations_of`,
:func:`~pendolo.physics.motor.bridge_voltage_of`,
:func:`~pendolo.physics.motor.armature_voltage_of`,
:func:`~pendolo.physics.rig.rig_derivative_of`) are registered with numba as
"jitable", so the compiled RK4 below calls exactly the functions the numpy code calls.
Without numba the same RK4 runs as plain Python on the same cores.
"""

from __future__ import annotations

import hashlib
import inspect
import types
from typing import Any

import numpy as np

from pendolo.physics.cartpole import accelerations_of
from pendolo.physics.motor import armature_voltage_of, bridge_voltage_of
from pendolo.physics.rig import rig_constants, rig_derivative_of

__all__ = ["COMPILED", "advance", "constants"]


def constants(params: Any, *, bridge: str = "brake") -> Any:
    """:func:`~pendolo.physics.rig.rig_constants` as the float array :func:`advance` takes."""
    return np.array(rig_constants(params, bridge=bridge), dtype=float)


def _advance(y: Any, duty: float, F_ext: float, h: float, n: int, c: Any) -> Any:
    """``n`` RK4 steps of size ``h`` of the rig from ``y`` (length 4 or 5), duty held.

    Raises FloatingPointError when the result is not finite.

    ``c`` holds :func:`~pendolo.physics.rig.rig_constants` as a float array (``coast``
    as 0 or 1): one array crosses into compiled code faster than a tuple.
    """
    has_current = y.shape[0] == 5
    y = y.copy()
    k = np.empty((4, y.shape[0]))
    tmp = np.empty(y.shape[0])
    for _ in range(n):
        for stage in range(4):
            if stage == 0:
                tmp[:] = y
            elif stage == 3:
                tmp[:] = y + h * k[2]
            else:
                tmp[:] = y + 0.5 * h * k[stage - 1]
            i_a = tmp[4] if has_current else 0.0
            x_dd, th_dd, di_a = rig_derivative_of(
                tmp[1], tmp[2], tmp[3], i_a, duty, F_ext, c[0], c[1], c[2], c[3], c[4], c[5],
                c[6], c[7], c[8], c[9], c[10], c[11], c[12], c[13], c[14], c[15],
                c[16] != 0.0)
            k[stage, 0] = tmp[1]
            k[stage, 1] = x_dd
            k[stage, 2] = tmp[3]
            k[stage, 3] = th_dd
            if has_current:
                k[stage, 4] = di_a
        y += (h / 6.0) * (k[0] + 2.0 * k[1] + 2.0 * k[2] + k[3])
    for v in y:
        if not np.isfinite(v):
            raise FloatingPointError("non-finite rig state")
    return y


_CORES = (accelerations_of, bridge_voltage_of, armature_voltage_of, rig_derivative_of)


def _cache_safe(fn: Any) -> Any:
    """A copy of ``fn`` whose name carries a hash of the physics cores' source.

    numba's on-disk cache only notices changes to the file that defines the compiled
    function, not to the functions it calls; naming the kernel after the cores' source
    makes an edited core compile afresh instead of running a stale cached kernel.
    """
    digest = hashlib.sha256()
    for core in (fn, *_CORES):
        digest.update(inspect.getsource(core).encode())
    name = f"{fn.__name__}_{digest.hexdigest()[:12]}"
    copy = types.FunctionType(fn.__code__, fn.__globals__, name, fn.__defaults__)
    copy.__qualname__ = name
    return copy


try:
    import numba
    from numba.extending import register_jitable
except ImportError:  # pragma: no cover - numba is a dependency; this keeps a fallback
    COMPILED = False
    advance = _advance
else:
    for _core in _CORES:
        register_jitable(_core)
    COMPILED = True
    advance = numba.njit(cache=True)(_cache_safe(_advance))
