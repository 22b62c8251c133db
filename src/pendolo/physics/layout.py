"""The rig's two fixed layouts: its state vector and the packed constants of its equations.

Both are described here once, by name, unit and meaning; everything else is generated
from the descriptions.

**The state**, :data:`RIG_STATE`: always ``[x, x_dot, theta, theta_dot, i_a]``, with or
without the armature inductance, so that the states of many rigs stack into one array
of shape ``(N, STATE_SIZE)``. With ``L_a > 0`` the current ``i_a`` is a state; with
``L_a == 0`` it is algebraic and its entry is a placeholder, carried along unchanged
(its derivative is 0; :func:`~pendolo.physics.rig.rest_state` sets it to 0): the current
is :func:`~pendolo.physics.rig.rig_current`. :class:`RS` names the indices
(``state[RS.theta]``).

**The packed constants**, :data:`RIG_CONSTANTS`: what the rig's equations
(:func:`~pendolo.physics.rig.rig_derivative_of`) read, as one float64 row ``c``, read by
name as ``c[RC.M]``. :func:`pack` builds the row of one rig, :func:`pack_many` the rows
of many, shape ``(N, N_CONSTANTS)``; :class:`RC` (an ``IntEnum``, whose members numba
compiles as constant indices) gives the index of each name. Adding a constant is one
entry of :data:`RIG_CONSTANTS` and its use in the equations.

The mass and the damping of the cart are the rotor-reflected ones
(:func:`~pendolo.physics.motor.effective_cartpole`): the constants are what the
equations use, not the parameter file's fields.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from enum import IntEnum
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from pendolo.params import CartPoleParams, MotorParams, RigParams
from pendolo.physics.motor import check_bridge, effective_cartpole

__all__ = [
    "N_CONSTANTS",
    "RC",
    "RIG_CONSTANTS",
    "RIG_STATE",
    "RS",
    "STATE_SIZE",
    "Constant",
    "StateEntry",
    "layout_table",
    "pack",
    "pack_many",
    "unpack",
]

Array = NDArray[np.float64]


class StateEntry(NamedTuple):
    """One entry of the rig's state vector."""

    name: str
    unit: str
    meaning: str


class Constant(NamedTuple):
    """One packed constant of the rig's equations."""

    name: str
    unit: str
    meaning: str
    value: Callable[[CartPoleParams, MotorParams, bool], float]
    """Its value from the rotor-reflected cart-pendulum, the motor and ``coast`` (the
    bridge disabled)."""


RIG_STATE = (
    StateEntry("x", "m", "cart position, 0 at the rail's centre, positive to the right"),
    StateEntry("x_dot", "m/s", "cart speed"),
    StateEntry("theta", "rad", "rod angle from the downward vertical: 0 hanging, pi upright"),
    StateEntry("theta_dot", "rad/s", "rod angular speed"),
    StateEntry("i_a", "A", "armature current; with L_a = 0 a placeholder carried unchanged "
               "(0 at rest), the current being algebraic"),
)
"""The rig's state vector, in order."""

RIG_CONSTANTS = (
    Constant("M", "kg", "cart mass with the rotor reflected, M + J_m (tau_m/r)^2",
             lambda cp, mo, coast: cp.M),
    Constant("m", "kg", "rod mass", lambda cp, mo, coast: cp.m),
    Constant("L", "m", "pivot to the rod's centre of mass", lambda cp, mo, coast: cp.L),
    Constant("J", "kg m^2", "rod inertia about the pivot, I + m L^2",
             lambda cp, mo, coast: cp.J),
    Constant("g", "m/s^2", "gravity", lambda cp, mo, coast: cp.g),
    Constant("b", "N s/m", "cart viscous friction with the rotor's, b + beta (tau_m/r)^2",
             lambda cp, mo, coast: cp.b),
    Constant("eta", "N m s/rad", "pivot viscous friction", lambda cp, mo, coast: cp.eta),
    Constant("F_c", "N", "cart Coulomb friction", lambda cp, mo, coast: cp.F_c),
    Constant("v_c", "m/s", "smoothing speed of the Coulomb friction's tanh",
             lambda cp, mo, coast: cp.v_c),
    Constant("K", "V s/rad", "motor constant", lambda cp, mo, coast: mo.K),
    Constant("R_a", "Ohm", "armature resistance", lambda cp, mo, coast: mo.R_a),
    Constant("L_a", "H", "armature inductance (0: the current is algebraic)",
             lambda cp, mo, coast: mo.L_a),
    Constant("tau_m", "1", "gear reduction", lambda cp, mo, coast: mo.tau_m),
    Constant("r", "m", "pulley radius", lambda cp, mo, coast: mo.r),
    Constant("V_max", "V", "H-bridge full-scale voltage", lambda cp, mo, coast: mo.V_max),
    Constant("dead_band", "1", "H-bridge dead band", lambda cp, mo, coast: mo.dead_band),
    Constant("coast", "1", "1 with the H-bridge disabled (coast), 0 driving (brake)",
             lambda cp, mo, coast: 1.0 if coast else 0.0),
)
"""The packed constants of the rig's equations, in order."""


def _indices(name: str, entries: Sequence[StateEntry | Constant]) -> Any:
    """An ``IntEnum`` called ``name`` with one member per entry, valued by its position."""
    return IntEnum(name, [(e.name, i) for i, e in enumerate(entries)])


RS = _indices("RS", RIG_STATE)
"""Index of each state entry by name: ``state[RS.x_dot]``."""

RC = _indices("RC", RIG_CONSTANTS)
"""Index of each packed constant by name: ``c[RC.M]`` (numba: a compile-time constant)."""

STATE_SIZE = len(RIG_STATE)
"""Length of the rig's state, 5."""

N_CONSTANTS = len(RIG_CONSTANTS)
"""Length of a row of packed constants."""


def pack(params: RigParams, *, bridge: str = "brake") -> Array:
    """The packed constants of one rig: a 1-D float64 array, read as ``c[RC.name]``.

    Parameters
    ----------
    params : RigParams
    bridge : {"brake", "coast"}
        H-bridge driving or disabled (:func:`pendolo.physics.motor.armature_voltage`).

    Returns
    -------
    ndarray, shape (N_CONSTANTS,)

    Examples
    --------
    >>> from pendolo.params import preset
    >>> c = pack(preset(), bridge="coast")
    >>> round(float(c[RC.J]), 9), float(c[RC.coast])    # I + m L^2 (ch. 11)
    (0.009175, 1.0)
    """
    if not isinstance(params, RigParams):
        raise TypeError(f"params must be RigParams, got {type(params).__name__}")
    check_bridge(bridge)
    cp, mo, coast = effective_cartpole(params), params.motor, bridge == "coast"
    return np.array([k.value(cp, mo, coast) for k in RIG_CONSTANTS], dtype=np.float64)


def pack_many(params: Sequence[RigParams], *, bridge: str | Sequence[str] = "brake"
              ) -> Array:
    """The packed constants of many rigs, one row each: shape ``(N, N_CONSTANTS)``.

    Parameters
    ----------
    params : sequence of RigParams
    bridge : str or sequence of str
        One bridge mode for all the rigs, or one per rig.
    """
    rigs = list(params)
    modes = [bridge] * len(rigs) if isinstance(bridge, str) else list(bridge)
    if len(modes) != len(rigs):
        raise ValueError(f"bridge must be one mode or one per rig ({len(rigs)}), got "
                         f"{len(modes)}")
    out = np.empty((len(rigs), N_CONSTANTS))
    for row, (p, mode) in enumerate(zip(rigs, modes, strict=True)):
        out[row] = pack(p, bridge=mode)
    return out


def unpack(c: Any) -> dict[str, float]:
    """A row of packed constants as ``{name: value}`` (for messages and checks)."""
    row = np.asarray(c, dtype=float)
    if row.shape != (N_CONSTANTS,):
        raise ValueError(f"packed constants must have shape ({N_CONSTANTS},), got {row.shape}")
    return {k.name: float(row[i]) for i, k in enumerate(RIG_CONSTANTS)}


def layout_table() -> str:
    """Both layouts as Markdown tables (index, name, unit, meaning), as in docs/model.md."""
    tables: tuple[tuple[str, Sequence[StateEntry | Constant]], ...] = (
        ("state", RIG_STATE), ("constant", RIG_CONSTANTS))
    lines = []
    for title, entries in tables:
        lines += [f"| index | {title} | unit | meaning |", "|---|---|---|---|"]
        lines += [f"| {i} | `{e.name}` | {e.unit} | {e.meaning} |"
                  for i, e in enumerate(entries)]
        lines.append("")
    return "\n".join(lines[:-1])
