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
    F     = K i_a tau_m / r + F_disturbance - F_c tanh(x_dot / v_c)   (ch. 9; F_c below)
    (M + J_m (tau_m/r)^2 + m) x_dd + (b + beta (tau_m/r)^2) x_dot + ... = F   (ch. 6)

The cart's Coulomb (dry) friction ``F_c`` is not in the thesis (default 0). It enters as
a force against the motion, smoothed by ``tanh`` over the speed ``v_c`` so that the
fixed-step RK4 integrates it (a ``sign`` would jump within a step). The smooth law does
not stick: a force ``|F| < F_c`` on a cart at rest makes it creep at about
``v_c F / F_c`` instead. Its slope at rest, ``F_c / v_c`` (10 N s/m with 0.1 N over
0.01 m/s), is a damping the RK4 step must resolve (:func:`coulomb_step`). The linear
models leave it out: dry friction has no linearisation at zero speed, only a describing
function (docs/model.md).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pendolo.params import RigParams
from pendolo.physics.cartpole import accelerations_of, tap
from pendolo.physics.motor import (
    armature_current,
    armature_voltage,
    armature_voltage_of,
    back_emf_damping,
    cart_force,
    check_bridge,
    effective_cartpole,
    motor_speed,
)

__all__ = [
    "H_MAX",
    "STATE_NAMES",
    "STIFF_STEP",
    "coulomb_step",
    "drive_force",
    "dry_friction",
    "fastest_rate",
    "rest_state",
    "rig_constants",
    "rig_current",
    "rig_derivative_of",
    "rig_dynamics",
    "rig_tap",
    "stable_step",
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
                      F_c: float, v_c: float, K: float, R_a: float, L_a: float, tau_m: float,
                      r: float, V_max: float, dead_band: float, coast: bool
                      ) -> tuple[Any, Any, Any]:
    """The rig's equations on plain numbers or arrays: ``(x_dd, theta_dd, di_a/dt)``.

    The one copy of the composed plant (module docstring), built on
    :func:`~pendolo.physics.cartpole.accelerations_of` and
    :func:`~pendolo.physics.motor.armature_voltage_of`; ``M`` and ``b`` are the effective
    ones (rotor reflected). With ``L_a == 0`` the current is algebraic, ``i_a`` is ignored
    and ``di_a/dt`` is 0. Arithmetic and ufuncs only, so a JIT compiler takes it as is.
    With ``F_c == 0`` the dry friction subtracts an exact 0.0: the trajectories are those
    of the viscous-only model to the last bit.
    """
    omega = x_d * tau_m / r                                     # omega = x_d tau_m / r
    V_a = armature_voltage_of(duty, omega, K, V_max, dead_band, coast)   # H-bridge (ch. 9)
    if L_a == 0.0:
        i_a = (V_a - K * omega) / R_a                           # (V_a - K omega) / R_a
        di_a = 0.0 * i_a
    else:
        di_a = (V_a - R_a * i_a - K * omega) / L_a              # L_a di/dt = V - R i - K w
    # F = C_m tau_m / r + F_ext - F_c tanh(x_d / v_c): drive, push, dry friction
    F = K * i_a * tau_m / r + F_ext - F_c * np.tanh(x_d / v_c)
    x_dd, th_dd = accelerations_of(x_d, th, th_d, F, M, m, L, J, g, b, eta)
    return x_dd, th_dd, di_a


def rig_constants(params: RigParams, *, bridge: str = "brake") -> tuple[Any, ...]:
    """The constant arguments of :func:`rig_derivative_of`, from ``M`` to ``coast``."""
    p = _rig(params)
    check_bridge(bridge)
    cp, mo = effective_cartpole(p), p.motor
    return (cp.M, cp.m, cp.L, cp.J, cp.g, cp.b, cp.eta, cp.F_c, cp.v_c, mo.K, mo.R_a,
            mo.L_a, mo.tau_m, mo.r, mo.V_max, mo.dead_band, bridge == "coast")


def dry_friction(x_dot: ArrayLike, params: RigParams) -> Array:
    """The cart's Coulomb friction force [N], ``F_c tanh(x_dot / v_c)``, against the motion.

    The force the rig's equations subtract from the drive (module docstring); 0 with the
    default ``F_c = 0``.
    """
    cp = _rig(params).cartpole
    result: Array = cp.F_c * np.tanh(np.asarray(x_dot, dtype=float) / cp.v_c)
    return result


def coulomb_step(params: RigParams, *, duty_max: float = 1.0) -> float:
    """Largest fixed RK4 step [s] that resolves the dry friction's ``tanh``; inf if ``F_c = 0``.

    Two limits. The ``tanh`` turns over within ``+-v_c`` of rest: at the largest
    acceleration the drive gives, ``a_max = (F_stall duty_max + F_c) J / q`` with the
    stall force ``F_stall = K tau_m V_max / (r R_a)``, the speed crosses it in
    ``2 v_c / a_max``, so a step ``h <= v_c / a_max`` samples the turn at least twice.
    And its slope at rest, the damping ``F_c / v_c``, is a decay rate
    ``(F_c / v_c) J / q`` that needs ``h rate <= 0.3`` (RK4's error there is 3e-6 of
    ``exp(-0.3)``). ``J / q`` is the cart's largest inverse mass (rod hanging or upright).

    Parameters
    ----------
    params : RigParams
    duty_max : float
        Largest ``|duty|`` that will be applied, in [0, 1].

    Examples
    --------
    >>> from dataclasses import replace
    >>> from pendolo.params import preset
    >>> p = preset()
    >>> p = replace(p, cartpole=replace(p.cartpole, F_c=0.1))
    >>> round(coulomb_step(p) * 1e3, 3)          # ms: 0.01 m/s over 29.8 m/s^2
    0.335
    """
    p = _rig(params)
    cp, mo = effective_cartpole(p), p.motor
    if cp.F_c == 0.0:
        return math.inf
    inv_mass = cp.J / cp.q
    F_stall = mo.K * mo.tau_m * mo.V_max / (mo.r * mo.R_a)
    a_max = (F_stall * duty_max + cp.F_c) * inv_mass
    rate = cp.F_c / cp.v_c * inv_mass
    return min(cp.v_c / a_max, 0.3 / rate)


H_MAX = 1e-3
"""Largest RK4 step [s] of the simulators (docs/simulation.md)."""

STIFF_STEP = 0.3
"""RK4 step times the fastest decay rate: RK4's error there is 3e-6 of exp(-0.3)."""


def fastest_rate(params: RigParams) -> float:
    """Fastest decay rate [1/s] of the rig, viscous terms only.

    The cart's ``(b_eff + D_emf) J / q``, with ``D_emf = K^2 tau_m^2 / (r^2 R_a)`` the
    back-EMF damping of the shorted motor and ``J / q`` the cart's largest inverse mass,
    and, with ``L_a > 0``, the armature's ``R_a / L_a``. 22.6 1/s for the thesis' rig.
    """
    cp, mo = effective_cartpole(_rig(params)), params.motor
    rate = (cp.b + back_emf_damping(mo)) * cp.J / cp.q
    if mo.L_a > 0.0:
        rate = max(rate, mo.R_a / mo.L_a)
    return float(rate)


def stable_step(params: RigParams, *, duty_max: float = 1.0, h_max: float = H_MAX) -> float:
    """The fixed RK4 step [s] the rig needs: ``min(h_max, STIFF_STEP / rate, coulomb)``.

    ``rate`` is :func:`fastest_rate` (a stiff drive, a large gear ratio or a small
    ``R_a``, shortens the step; the thesis' rig keeps ``h_max``) and ``coulomb``
    :func:`coulomb_step` at ``duty_max``. The simulator and the identification both
    take their step from here.

    Examples
    --------
    >>> from pendolo.params import preset
    >>> stable_step(preset())                  # the thesis' rig: 0.3 / 22.6 > 1 ms
    0.001
    """
    return min(h_max, STIFF_STEP / fastest_rate(params),
               coulomb_step(params, duty_max=duty_max))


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
