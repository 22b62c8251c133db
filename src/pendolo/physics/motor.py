"""The DC motor, the gearbox and pulley, and the H-bridge (thesis ch. 7-9).

Conventions, stated once for the motor and the drive:

- ``omega`` is the rotor's speed [rad/s], ``i_a`` the armature current [A], ``V_a`` the
  voltage across the armature [V], positive when it drives the cart to the right;
- the gearbox (reduction ``tau_m``) and the pulley (radius ``r``) tie the rotor to the
  cart (thesis ch. 9)::

      omega = x_dot tau_m / r,        F = C_m tau_m / r

- the permanent-magnet motor (thesis ch. 8, "il modello complessivo")::

      V_a = R_a i_a + L_a di_a/dt + K omega
      J_m omega_dot = K i_a - beta omega - C_r

  so, seen from the cart, the rotor adds the mass ``J_m (tau_m / r)^2`` and the viscous
  damping ``beta (tau_m / r)^2`` (:func:`effective_cartpole`); with ``L_a = 0`` the
  back-EMF adds the damping ``K^2 tau_m^2 / (r^2 R_a)`` (docs/model.md);
- the H-bridge (thesis ch. 9, ``V_a = V_max PWM / PWM_max``) maps the duty in [-1, 1] to
  ``V_a = V_max duty``, saturated at +-1, with an optional dead band. Duty 0 means 0 V:
  the bridge shorts the armature and the back-EMF still brakes ("brake" mode). A
  disabled bridge ("coast") leaves the armature to its freewheel diodes
  (:func:`armature_voltage`).
"""

from __future__ import annotations

import functools
from dataclasses import replace
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pendolo.params import CartPoleParams, MotorParams, RigParams, at_cart_of

if TYPE_CHECKING:
    import control

__all__ = [
    "BRIDGE_MODES",
    "MotorSteadyState",
    "MotorTimeConstants",
    "armature_current",
    "armature_current_of",
    "armature_of",
    "armature_voltage",
    "armature_voltage_of",
    "back_emf_damping",
    "bridge_gain",
    "bridge_voltage",
    "bridge_voltage_of",
    "cart_force",
    "cart_force_of",
    "check_bridge",
    "effective_cartpole",
    "force_per_volt",
    "motor_dynamics",
    "motor_speed",
    "motor_speed_of",
    "reflected_damping",
    "reflected_mass",
    "speed_over_voltage",
    "steady_state",
    "steady_state_speed",
    "time_constants",
]

Array = NDArray[np.float64]

BRIDGE_MODES = ("brake", "coast")


def check_bridge(bridge: str) -> None:
    if bridge not in BRIDGE_MODES:
        raise ValueError(f"unknown bridge {bridge!r}; expected one of 'brake', 'coast'")


# --- gearbox and pulley (thesis ch. 9) ------------------------------------------------
#
# The ``*_of`` functions of this module are the one copy of each law, on plain numbers
# or arrays (arithmetic and ufuncs only, so numba compiles them unchanged); the functions
# that take MotorParams unpack it and call them.

def motor_speed_of(x_dot: Any, tau_m: Any, r: Any) -> Any:
    """:func:`motor_speed` on plain numbers or arrays: ``omega = x_dot tau_m / r``."""
    return x_dot * tau_m / r


def cart_force_of(torque: Any, tau_m: Any, r: Any) -> Any:
    """:func:`cart_force` on plain numbers or arrays: ``F = C_m tau_m / r``."""
    return torque * tau_m / r


def motor_speed(x_dot: ArrayLike, motor: MotorParams) -> Array:
    """Rotor speed ``omega = x_dot tau_m / r`` [rad/s] of a cart speed [m/s]."""
    result: Array = motor_speed_of(np.asarray(x_dot, dtype=float), motor.tau_m, motor.r)
    return result


def cart_force(torque: ArrayLike, motor: MotorParams) -> Array:
    """Force on the cart ``F = C_m tau_m / r`` [N] of a motor torque [N m]."""
    result: Array = cart_force_of(np.asarray(torque, dtype=float), motor.tau_m, motor.r)
    return result


def reflected_mass(motor: MotorParams) -> float:
    """The rotor's inertia seen at the cart, ``J_m (tau_m / r)^2`` [kg]."""
    return float(at_cart_of(motor.J_m, motor.tau_m, motor.r))


def reflected_damping(motor: MotorParams) -> float:
    """The rotor's friction seen at the cart, ``beta (tau_m / r)^2`` [N s/m]."""
    return float(at_cart_of(motor.beta, motor.tau_m, motor.r))


def back_emf_damping(motor: MotorParams) -> float:
    """Cart damping of the shorted armature with ``L_a = 0``: ``K^2 tau_m^2 / (r^2 R_a)``.

    In N s/m (docs/model.md): with the thesis' numbers 13.30 N s/m, 133 times the cart's own
    friction ``b``.
    """
    return motor.K**2 * motor.tau_m**2 / (motor.r**2 * motor.R_a)


def force_per_volt(motor: MotorParams) -> float:
    """Stall force per armature volt with ``L_a = 0``, ``K tau_m / (r R_a)`` [N/V]."""
    return motor.K * motor.tau_m / (motor.r * motor.R_a)


EFFECTIVE_CACHE = 2048
"""Rigs whose rotor-reflected cart-pendulum is kept: more than a sweep's batch, whose
passes (constants, sub-steps, currents) each ask for every rig of it in turn."""


@functools.lru_cache(maxsize=EFFECTIVE_CACHE)
def _effective(cartpole: CartPoleParams, motor: MotorParams) -> CartPoleParams:
    return replace(cartpole, M=cartpole.M + reflected_mass(motor),
                   b=cartpole.b + reflected_damping(motor))


def effective_cartpole(params: RigParams) -> CartPoleParams:
    """The cart-pendulum with the rotor reflected onto the cart (thesis ch. 9).

    The rotor turns with the cart, ``omega = x_dot tau_m / r``, so its equation
    ``J_m omega_dot = K i_a - beta omega - C_load`` makes the force on the cart
    ``F = (tau_m / r) K i_a - beta (tau_m / r)^2 x_dot - J_m (tau_m / r)^2 x_dd``: the
    rotor adds ``J_m (tau_m / r)^2`` to ``M`` and ``beta (tau_m / r)^2`` to ``b``. The
    result is cached, so the one copy of the equations in
    :mod:`pendolo.physics.cartpole` serves the rig at no cost.

    Parameters
    ----------
    params : RigParams

    Returns
    -------
    CartPoleParams
        With ``M + J_m (tau_m/r)^2`` and ``b + beta (tau_m/r)^2``.
    """
    if not isinstance(params, RigParams):
        raise TypeError(f"params must be RigParams, got {type(params).__name__}")
    return _effective(params.cartpole, params.motor)


# --- H-bridge (thesis ch. 9) ----------------------------------------------------------

def bridge_voltage_of(duty: Any, V_max: Any, dead_band: Any) -> Any:
    """:func:`bridge_voltage` on plain numbers or arrays: the one copy of the H-bridge law.

    Uses ufuncs only, so numpy arrays, floats and a JIT compiler all take it unchanged.
    """
    d = np.minimum(np.maximum(duty, -1.0), 1.0)
    frac = np.minimum(np.maximum((np.abs(d) - dead_band) / (1.0 - dead_band), 0.0), 1.0)
    return V_max * np.sign(d) * frac            # never past full scale


def armature_voltage_of(duty: Any, omega: Any, K: Any, V_max: Any, dead_band: Any,
                        coast: bool) -> Any:
    """:func:`armature_voltage` on plain numbers or arrays (``coast``: bridge disabled)."""
    if coast:
        # floating terminals, clamped to the supply by the freewheel diodes
        return np.minimum(np.maximum(K * omega, -V_max), V_max) + 0.0 * duty
    return bridge_voltage_of(duty, V_max, dead_band)


def bridge_voltage(duty: ArrayLike, motor: MotorParams) -> Array:
    """Armature voltage [V] the H-bridge applies for a PWM duty.

    ``V_a = V_max sign(d) max(|d| - d_0, 0) / (1 - d_0)`` with ``d = clip(duty, -1, 1)``
    and the dead band ``d_0 = motor.dead_band``: 0 V inside the band, full scale at
    +-1, continuous in between (thesis ch. 9: ``V_a = V_max PWM / PWM_max``, with
    ``d_0 = 0``). Duty 0 is 0 V across a shorted armature.

    Parameters
    ----------
    duty : array_like
        PWM duty, nominally in [-1, 1] (values beyond saturate).
    motor : MotorParams

    Examples
    --------
    >>> from pendolo.params import MotorParams
    >>> bridge_voltage([-2.0, 0.5], MotorParams()).tolist()
    [-24.0, 12.0]
    """
    result: Array = bridge_voltage_of(np.asarray(duty, dtype=float), motor.V_max,
                                      motor.dead_band)
    return result


def bridge_gain(duty: ArrayLike, motor: MotorParams) -> Array:
    """Slope ``dV_a/d duty`` [V] of :func:`bridge_voltage`.

    ``V_max / (1 - d_0)`` outside the dead band and inside the saturation, else 0; at
    duty 0 with no dead band, ``V_max``.
    """
    a = np.abs(np.asarray(duty, dtype=float))
    d0 = motor.dead_band
    active = (a <= 1.0) & ((a > d0) | (d0 == 0.0))
    result: Array = np.where(active, motor.V_max / (1.0 - d0), 0.0)
    return result


def armature_voltage(duty: ArrayLike, omega: ArrayLike, motor: MotorParams, *,
                     bridge: str = "brake") -> Array:
    """Voltage [V] across the armature for a bridge mode.

    Parameters
    ----------
    duty : array_like
        PWM duty in [-1, 1]; ignored when the bridge is disabled.
    omega : array_like
        Rotor speed [rad/s].
    motor : MotorParams
    bridge : {"brake", "coast"}
        ``"brake"``: the bridge drives, ``V_a = bridge_voltage(duty)`` (0 V, a shorted
        armature, at duty 0, as the thesis' model has it). ``"coast"``: the bridge is
        disabled and the terminals float; the freewheel diodes clamp them to the supply,
        ``V_a = clip(K omega, -V_max, V_max)``, so no current flows unless the back-EMF
        exceeds the supply.

    Notes
    -----
    The coast model is a simple one: with ``L_a > 0`` a current flowing when the bridge
    opens decays through ``R_a`` with ``L_a / R_a``, where real diodes would force it down
    faster (``L_a di/dt = -V_max``). Both agree for ``L_a -> 0``.
    """
    check_bridge(bridge)
    result: Array = armature_voltage_of(np.asarray(duty, dtype=float),
                                        np.asarray(omega, dtype=float), motor.K, motor.V_max,
                                        motor.dead_band, bridge == "coast")
    return np.broadcast_to(result, np.broadcast_shapes(np.shape(result), np.shape(duty),
                                                       np.shape(omega))).copy()


def armature_current_of(V_a: Any, omega: Any, K: Any, R_a: Any) -> Any:
    """:func:`armature_current` on plain numbers or arrays: ``(V_a - K omega) / R_a``."""
    return (V_a - K * omega) / R_a


def armature_of(V_a: Any, omega: Any, i_a: Any, K: Any, R_a: Any, L_a: Any
                ) -> tuple[Any, Any]:
    """The armature's law on plain numbers or arrays: ``(i_a, di_a/dt)`` (thesis ch. 8).

    ``V_a = R_a i_a + L_a di_a/dt + K omega``. With ``L_a == 0`` the current is
    algebraic, ``i_a = (V_a - K omega) / R_a``: the ``i_a`` given is ignored and
    ``di_a/dt`` is 0 (of the current's shape). Else ``i_a`` is returned as given with
    ``di_a/dt = (V_a - R_a i_a - K omega) / L_a``. The one copy of the law: the motor
    alone (:func:`motor_dynamics`) and the rig (:func:`pendolo.physics.rig.rig_derivative_of`)
    call it.
    """
    if L_a == 0.0:
        i_alg = armature_current_of(V_a, omega, K, R_a)
        return i_alg, 0.0 * i_alg
    return i_a, (V_a - R_a * i_a - K * omega) / L_a


def armature_current(V_a: ArrayLike, omega: ArrayLike, motor: MotorParams) -> Array:
    """Algebraic armature current ``i_a = (V_a - K omega) / R_a`` [A] (``L_a = 0``)."""
    result: Array = armature_current_of(np.asarray(V_a, dtype=float),
                                        np.asarray(omega, dtype=float), motor.K, motor.R_a)
    return result


# --- the motor alone (thesis ch. 8) ---------------------------------------------------

def motor_dynamics(state: ArrayLike, V_a: ArrayLike, motor: MotorParams, *,
                   load_torque: ArrayLike = 0.0) -> Array:
    """State derivative of the motor alone, turning a load torque ``C_r``.

    Parameters
    ----------
    state : array_like, shape (..., 1) or (..., 2)
        ``[omega]`` [rad/s] when ``L_a == 0`` (the current is algebraic), else
        ``[omega, i_a]`` [rad/s, A].
    V_a : array_like
        Armature voltage [V].
    motor : MotorParams
        Needs ``J_m > 0``.
    load_torque : array_like
        ``C_r`` [N m], opposing positive speed.

    Returns
    -------
    ndarray, same shape as ``state``
        ``[omega_dot]`` or ``[omega_dot, di_a/dt]``.
    """
    if motor.J_m <= 0.0:
        raise ValueError(f"motor_dynamics needs J_m > 0 kg m^2, got {motor.J_m!r}")
    s_ = np.asarray(state, dtype=float)
    n = 1 if motor.L_a == 0.0 else 2
    if s_.shape[-1:] != (n,):
        raise ValueError(f"state must have shape (..., {n}) for L_a = {motor.L_a!r} H, "
                         f"got {s_.shape}")
    K, beta = motor.K, motor.beta
    omega = s_[..., 0]
    # V_a = R_a i_a + L_a di_a/dt + K omega                                      (ch. 8)
    i_state = s_[..., 1] if n == 2 else 0.0                 # ignored with L_a = 0
    i_a, i_d = armature_of(np.asarray(V_a, dtype=float), omega, i_state, K, motor.R_a,
                           motor.L_a)
    # J_m omega_dot = K i_a - beta omega - C_r                                   (ch. 8)
    w_d = (K * i_a - beta * omega - np.asarray(load_torque, dtype=float)) / motor.J_m
    if n == 1:
        return w_d[..., None]
    return np.stack(np.broadcast_arrays(w_d, i_d), axis=-1)


class MotorSteadyState(NamedTuple):
    """Constant speed, current and torque of the motor at a constant voltage."""

    omega: float
    """Speed [rad/s]."""
    i_a: float
    """Armature current [A]."""
    torque: float
    """Motor torque ``K i_a`` [N m]."""


def steady_state(V_a: float, motor: MotorParams, *, load_torque: float = 0.0
                 ) -> MotorSteadyState:
    """Speed, current and torque of the motor alone at a constant voltage.

    From ``0 = V_a - R_a i_a - K omega`` and ``0 = K i_a - beta omega - C_r`` (ch. 8)::

        omega = (K V_a - R_a C_r) / (K^2 + R_a beta),   i_a = (V_a - K omega) / R_a
    """
    K, R_a, beta = motor.K, motor.R_a, motor.beta
    omega = (K * V_a - R_a * load_torque) / (K**2 + R_a * beta)
    i_a = (V_a - K * omega) / R_a
    return MotorSteadyState(float(omega), float(i_a), float(K * i_a))


def steady_state_speed(V_a: ArrayLike, motor: MotorParams) -> Array:
    """No-load speed ``Omega_0 = K V_a / (K^2 + R_a beta)`` [rad/s] (thesis ch. 9).

    The thesis measures ``K`` from it: ``Omega_0 ~ V_a / K`` when ``R_a beta << K^2``.

    Examples
    --------
    >>> from pendolo.params import MotorParams
    >>> round(float(steady_state_speed(23.7, MotorParams())), 1)  # ch. 9: 259.2 rad/s
    260.4
    """
    K = motor.K
    result: Array = K * np.asarray(V_a, dtype=float) / (K**2 + motor.R_a * motor.beta)
    return result


def speed_over_voltage(motor: MotorParams) -> control.TransferFunction:
    """The motor's ``Omega / V_a`` [rad/s per V] at no load (thesis ch. 8).

    ``Omega/V_a = K / (L_a J_m s^2 + (R_a J_m + L_a beta) s + K^2 + R_a beta)``; with the
    thesis' ``L_a = J_m = 0`` a constant, ``1/K`` when ``beta = 0``.
    """
    import control

    K, R_a, L_a, J_m, beta = motor.K, motor.R_a, motor.L_a, motor.J_m, motor.beta
    den = np.trim_zeros(np.array([L_a * J_m, R_a * J_m + L_a * beta, K**2 + R_a * beta]), "f")
    return control.tf([K], den)


class MotorTimeConstants(NamedTuple):
    """The motor's electrical and mechanical time constants [s]."""

    electrical: float
    """``L_a / R_a`` (thesis ch. 8 prints ``R_a / L_a``, an erratum)."""
    mechanical: float
    """``R_a J / (K^2 + R_a beta)``, with the load's inertia and friction in ``J``, ``beta``."""


def time_constants(motor: MotorParams, *, J_load: float = 0.0, beta_load: float = 0.0
                   ) -> MotorTimeConstants:
    """Electrical and mechanical time constants of the motor and a load.

    Parameters
    ----------
    motor : MotorParams
    J_load : float
        Load inertia at the rotor [kg m^2], e.g. the cart's ``(M + m) (r / tau_m)^2``.
    beta_load : float
        Load friction at the rotor [N m s/rad], e.g. ``b (r / tau_m)^2``.

    Notes
    -----
    ``tau_e = L_a / R_a`` (the thesis' ch. 8 prints the reciprocal) and
    ``tau_mech = R_a J / (K^2 + R_a beta)`` with ``J = J_m + J_load``,
    ``beta = beta_m + beta_load``: the time constant of the speed with the current
    algebraic. When ``tau_e << tau_mech`` the poles of :func:`speed_over_voltage` are
    near ``-1/tau_e`` and ``-1/tau_mech``.

    Examples
    --------
    >>> from pendolo.params import MotorParams
    >>> tc = time_constants(MotorParams(L_a=2e-3), J_load=0.674 * (0.015 / 3) ** 2)
    >>> round(tc.electrical * 1e6), round(tc.mechanical * 1e3, 1)   # us, ms
    (80, 50.7)
    """
    J = motor.J_m + J_load
    beta = motor.beta + beta_load
    return MotorTimeConstants(electrical=motor.L_a / motor.R_a,
                              mechanical=motor.R_a * J / (motor.K**2 + motor.R_a * beta))
