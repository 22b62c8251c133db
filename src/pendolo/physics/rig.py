"""The electromechanical rig: H-bridge, motor, gearbox, cart and rod (thesis ch. 9-10).

Conventions, stated once for the composed plant:

- input: the PWM duty in [-1, 1] (thesis ch. 9-10), plus an optional disturbance force
  [N] at the cart (the thesis' "impulse at the force input", ch. 12);
- state ``[x, x_dot, theta, theta_dot]`` (as :mod:`pendolo.physics.cartpole`) when
  ``L_a == 0``, the armature current being algebraic; ``[x, x_dot, theta, theta_dot,
  i_a]`` [.., A] when ``L_a > 0``;
- outputs: encoder ticks and limit-switch states, read by
  :class:`pendolo.physics.sensors.RigSensors`; the end stops act between integration
  steps (:func:`pendolo.physics.sensors.apply_end_stops`).

The cart-pendulum equations are not retyped here: the rig computes the motor's force
on the cart and calls :func:`pendolo.physics.cartpole.dynamics` with the rotor's
inertia and friction reflected onto the cart
(:func:`pendolo.physics.motor.effective_cartpole`)::

    omega = x_dot tau_m / r                                   (ch. 9)
    V_a   = bridge(duty)                       [brake]  or  clip(K omega, +-V_max) [coast]
    i_a   = (V_a - K omega) / R_a                                  (L_a = 0, ch. 8)
    L_a di_a/dt = V_a - R_a i_a - K omega                          (L_a > 0, ch. 8)
    F     = K i_a tau_m / r + F_disturbance                   (ch. 9)
    (M + J_m (tau_m/r)^2 + m) x_dd + (b + beta (tau_m/r)^2) x_dot + ... = F   (ch. 6)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pendolo.params import RigParams
from pendolo.physics.cartpole import accelerations_of, tap
from pendolo.physics.motor import (
    armature_current,
    armature_voltage,
    armature_voltage_of,
    cart_force,
    check_bridge,
    effective_cartpole,
    motor_speed,
)

__all__ = [
    "STATE_NAMES",
    "drive_force",
    "rest_state",
    "rig_constants",
    "rig_current",
    "rig_derivative_of",
    "rig_dynamics",
    "rig_tap",
    "state_size",
]

Array = NDArray[np.float64]

STATE_NAMES = ("x", "x_dot", "theta", "theta_dot", "i_a")


def _rig(params: RigParams) -> RigParams:
    if not isinstance(params, RigParams):
        raise TypeError(f"params must be RigParams, got {type(params).__name__}")
    return params


def state_size(params: RigParams) -> int:
    """4 when ``L_a == 0`` (current algebraic), 5 when the current is a state."""
    return 4 if _rig(params).motor.L_a == 0.0 else 5


def _state(state: ArrayLike, params: RigParams) -> Array:
    s_ = np.asarray(state, dtype=float)
    n = state_size(params)
    if s_.shape[-1:] != (n,):
        raise ValueError(f"rig state must have shape (..., {n}) for L_a = "
                         f"{params.motor.L_a!r} H, got {s_.shape}")
    return s_


def rest_state(params: RigParams, theta: float = np.pi, x: float = 0.0) -> Array:
    """The rig at rest: ``[x, 0, theta, 0]`` (and ``i_a = 0``); default upright, centred."""
    out = np.zeros(state_size(params))
    out[0], out[2] = x, theta
    return out


def rig_current(state: ArrayLike, duty: ArrayLike, params: RigParams, *,
                bridge: str = "brake") -> Array:
    """Armature current [A]: algebraic when ``L_a == 0``, else the state's fifth entry."""
    s_ = _state(state, params)
    mo = params.motor
    if s_.shape[-1] == 5:
        return np.broadcast_to(s_[..., 4], np.broadcast_shapes(s_.shape[:-1],
                                                               np.shape(duty))).copy()
    omega = motor_speed(s_[..., 1], mo)
    return armature_current(armature_voltage(duty, omega, mo, bridge=bridge), omega, mo)


def drive_force(state: ArrayLike, duty: ArrayLike, params: RigParams, *,
                bridge: str = "brake") -> Array:
    """The motor's electromagnetic force on the cart, ``K i_a tau_m / r`` [N].

    The rotor's inertia and friction are not in it: they are in
    :func:`~pendolo.physics.motor.effective_cartpole`.
    """
    i_a = rig_current(state, duty, params, bridge=bridge)
    return cart_force(params.motor.K * i_a, params.motor)


def rig_derivative_of(x_d: Any, th: Any, th_d: Any, i_a: Any, duty: Any, F_ext: Any,
                      M: float, m: float, L: float, J: float, g: float, b: float, eta: float,
                      K: float, R_a: float, L_a: float, tau_m: float, r: float, V_max: float,
                      dead_band: float, coast: bool) -> tuple[Any, Any, Any]:
    """The rig's equations on plain numbers or arrays: ``(x_dd, theta_dd, di_a/dt)``.

    The one copy of the composed plant (module docstring), built on
    :func:`~pendolo.physics.cartpole.accelerations_of` and
    :func:`~pendolo.physics.motor.armature_voltage_of`; ``M`` and ``b`` are the effective
    ones (rotor reflected). With ``L_a == 0`` the current is algebraic, ``i_a`` is ignored
    and ``di_a/dt`` is 0. Arithmetic and ufuncs only, so a JIT compiler takes it as is.
    """
    omega = x_d * tau_m / r                                     # omega = x_d tau_m / r
    V_a = armature_voltage_of(duty, omega, K, V_max, dead_band, coast)   # H-bridge (ch. 9)
    if L_a == 0.0:
        i_a = (V_a - K * omega) / R_a                           # (V_a - K omega) / R_a
        di_a = 0.0 * i_a
    else:
        di_a = (V_a - R_a * i_a - K * omega) / L_a              # L_a di/dt = V - R i - K w
    F = K * i_a * tau_m / r + F_ext                             # F = C_m tau_m / r
    x_dd, th_dd = accelerations_of(x_d, th, th_d, F, M, m, L, J, g, b, eta)
    return x_dd, th_dd, di_a


def rig_constants(params: RigParams, *, bridge: str = "brake") -> tuple[Any, ...]:
    """The constant arguments of :func:`rig_derivative_of`, from ``M`` to ``coast``."""
    p = _rig(params)
    check_bridge(bridge)
    cp, mo = effective_cartpole(p), p.motor
    return (cp.M, cp.m, cp.L, cp.J, cp.g, cp.b, cp.eta, mo.K, mo.R_a, mo.L_a, mo.tau_m,
            mo.r, mo.V_max, mo.dead_band, bridge == "coast")


def rig_dynamics(state: ArrayLike, duty: ArrayLike, params: RigParams, *,
                 disturbance: ArrayLike = 0.0, bridge: str = "brake") -> Array:
    """State derivative of the whole rig for a PWM duty (thesis ch. 10).

    Parameters
    ----------
    state : array_like, shape (..., 4) or (..., 5)
        ``[x, x_dot, theta, theta_dot]`` [m, m/s, rad, rad/s], plus ``i_a`` [A] when
        ``params.motor.L_a > 0``.
    duty : array_like
        PWM duty in [-1, 1] (saturated beyond), broadcastable to ``state.shape[:-1]``.
    params : RigParams
    disturbance : array_like
        Extra force on the cart [N], e.g. a push or a constraint force.
    bridge : {"brake", "coast"}
        H-bridge driving (duty 0 shorts the armature) or disabled
        (:func:`~pendolo.physics.motor.armature_voltage`).

    Returns
    -------
    ndarray, shape ``broadcast(state.shape[:-1], duty.shape) + (n,)``
        ``[x_dot, x_dd, theta_dot, theta_dd(, di_a/dt)]``.

    Examples
    --------
    >>> from pendolo.params import preset
    >>> d = rig_dynamics([0.0, 0.0, np.pi, 0.0], 1.0, preset())
    >>> round(float(d[1]), 3)              # stall force 17.54 N times J/q
    29.653
    """
    p = _rig(params)
    s_ = _state(state, p)
    i_a = s_[..., 4] if s_.shape[-1] == 5 else 0.0
    x_dd, th_dd, di_a = rig_derivative_of(
        s_[..., 1], s_[..., 2], s_[..., 3], i_a, np.asarray(duty, dtype=float),
        np.asarray(disturbance, dtype=float), *rig_constants(p, bridge=bridge))
    parts = [s_[..., 1], x_dd, s_[..., 3], th_dd] + ([di_a] if s_.shape[-1] == 5 else [])
    return np.stack(np.broadcast_arrays(*parts), axis=-1)


def rig_tap(state: ArrayLike, impulse: ArrayLike, params: RigParams) -> Array:
    """The rig's state just after an impulse [N s] on the cart (thesis ch. 12).

    :func:`pendolo.physics.cartpole.tap` with the rotor reflected onto the cart (it
    turns with it); the armature current, if a state, does not jump.
    """
    p = _rig(params)
    s_ = _state(state, p)
    P = np.asarray(impulse, dtype=float)
    out = np.array(np.broadcast_to(s_, np.broadcast_shapes(s_.shape, P.shape + (1,))))
    out[..., :4] = tap(out[..., :4], P, effective_cartpole(p))
    return out
