"""The electromechanical rig: H-bridge, motor, gearbox, cart and rod (thesis ch. 9-10).

Conventions, stated once for the composed plant:

- input: the PWM duty in [-1, 1] (thesis ch. 9-10), plus an optional disturbance force
  [N] at the cart (the thesis' "impulse at the force input", ch. 12);
- state ``[x, x_dot, theta, theta_dot, i_a]`` [m, m/s, rad, rad/s, A], with or without
  the armature inductance (:data:`pendolo.physics.layout.RIG_STATE`): with ``L_a == 0``
  the current is algebraic and the fifth entry a placeholder carried along unchanged (0
  from :func:`rest_state`; the current is :func:`rig_current`). With ``L_a == 0`` the
  functions here also take the cart-pendulum's 4-entry state, and return what they take;
- constants: the equations read the rig's packed constants by name
  (:func:`pendolo.physics.layout.pack`, ``c[RC.M]``), the one parameter layout of the
  numpy code, the compiled simulator and the identification;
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

import functools
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pendolo.params import RigParams
from pendolo.physics.cartpole import accelerations_of, tap
from pendolo.physics.layout import RC, RIG_STATE, RS, STATE_SIZE, pack
from pendolo.physics.motor import (
    armature_current,
    armature_of,
    armature_voltage,
    armature_voltage_of,
    back_emf_damping,
    cart_force,
    cart_force_of,
    effective_cartpole,
    force_per_volt,
    motor_speed,
    motor_speed_of,
)

__all__ = [
    "H_MAX",
    "MAX_ADAPTIVE_STEPS",
    "MAX_SUBSTEPS",
    "STATE_NAMES",
    "STATE_SIZE",
    "STIFF_STEP",
    "check_simulable",
    "coulomb_step",
    "decay_rates",
    "drive_force",
    "dry_friction",
    "dry_friction_of",
    "fastest_rate",
    "rest_state",
    "rig_current",
    "rig_derivative_of",
    "rig_dynamics",
    "rig_tap",
    "stable_step",
    "state_size",
]

Array = NDArray[np.float64]

STATE_NAMES = tuple(e.name for e in RIG_STATE)
"""``("x", "x_dot", "theta", "theta_dot", "i_a")``: the rig's state, always 5 long."""


def _rig(params: RigParams) -> RigParams:
    if not isinstance(params, RigParams):
        raise TypeError(f"params must be RigParams, got {type(params).__name__}")
    return params


def state_size(params: RigParams) -> int:
    """:data:`STATE_SIZE`, 5, for every rig: the state's layout does not depend on ``L_a``.

    (The linear model's size does: :func:`pendolo.analysis.rig_linear.rig_linearize`
    has 4 states when ``L_a == 0``.)
    """
    _rig(params)
    return STATE_SIZE


def _state(state: ArrayLike, params: RigParams) -> Array:
    """``state`` as floats, shape (..., 5), or (..., 4) when ``L_a == 0``."""
    s_ = np.asarray(state, dtype=float)
    width = s_.shape[-1:]
    if width == (STATE_SIZE,) or (width == (4,) and params.motor.L_a == 0.0):
        return s_
    raise ValueError(f"rig state must have shape (..., {STATE_SIZE}) (or (..., 4) with "
                     f"L_a = 0), got {s_.shape} for L_a = {params.motor.L_a!r} H")


def rest_state(params: RigParams, theta: float = np.pi, x: float = 0.0) -> Array:
    """The rig at rest: ``[x, 0, theta, 0, 0]``; default upright, centred."""
    _rig(params)
    out = np.zeros(STATE_SIZE)
    out[RS.x], out[RS.theta] = x, theta
    return out


def rig_current(state: ArrayLike, duty: ArrayLike, params: RigParams, *,
                bridge: str = "brake") -> Array:
    """Armature current [A]: algebraic when ``L_a == 0``, else the state's ``i_a``."""
    s_ = _state(state, _rig(params))
    mo = params.motor
    if mo.L_a > 0.0:
        return np.broadcast_to(s_[..., RS.i_a], np.broadcast_shapes(s_.shape[:-1],
                                                                    np.shape(duty))).copy()
    omega = motor_speed(s_[..., RS.x_dot], mo)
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
                      c: Any) -> tuple[Any, Any, Any]:
    """The rig's equations on plain numbers or arrays: ``(x_dd, theta_dd, di_a/dt)``.

    The one copy of the composed plant (module docstring), built on the motor's laws
    (:func:`~pendolo.physics.motor.motor_speed_of`,
    :func:`~pendolo.physics.motor.armature_voltage_of`,
    :func:`~pendolo.physics.motor.armature_of`,
    :func:`~pendolo.physics.motor.cart_force_of`) and the cart-pendulum's
    (:func:`~pendolo.physics.cartpole.accelerations_of`). ``c`` is the rig's row of packed
    constants (:func:`~pendolo.physics.layout.pack`), read by name: ``M`` and ``b`` are
    the effective ones (rotor reflected). With ``L_a == 0`` the current is algebraic,
    ``i_a`` is ignored and ``di_a/dt`` is 0. Arithmetic and ufuncs only, so a JIT compiler
    takes it as is (numba compiles ``c[RC.M]`` to a load at a constant offset). With
    ``F_c == 0`` the dry friction subtracts an exact 0.0 (:func:`dry_friction_of`): the
    trajectories are those of the viscous-only model to the last bit.
    """
    K, tau_m, r = c[RC.K], c[RC.tau_m], c[RC.r]
    omega = motor_speed_of(x_d, tau_m, r)                                  # x_d tau_m / r
    V_a = armature_voltage_of(duty, omega, K, c[RC.V_max], c[RC.dead_band],
                              c[RC.coast] != 0.0)                          # H-bridge (ch. 9)
    i_a, di_a = armature_of(V_a, omega, i_a, K, c[RC.R_a], c[RC.L_a])     # armature (ch. 8)
    # F = C_m tau_m / r + F_ext - F_c tanh(x_d / v_c): drive, push, dry friction
    F = cart_force_of(K * i_a, tau_m, r) + F_ext - dry_friction_of(x_d, c[RC.F_c], c[RC.v_c])
    x_dd, th_dd = accelerations_of(x_d, th, th_d, F, c[RC.M], c[RC.m], c[RC.L], c[RC.J],
                                   c[RC.g], c[RC.b], c[RC.eta])
    return x_dd, th_dd, di_a


def dry_friction_of(x_d: Any, F_c: float, v_c: float) -> Any:
    """The Coulomb friction ``F_c tanh(x_d / v_c)`` on plain numbers or arrays.

    With ``F_c == 0`` (the default rig) it is ``0.0 * x_d`` without the ``tanh``: the
    same zero, sign included, for every finite speed, at a fraction of the cost (the
    ``tanh`` is a third of an RK4 step's time on many rigs).
    """
    if F_c == 0.0:
        return 0.0 * x_d
    return F_c * np.tanh(x_d / v_c)


@functools.lru_cache(maxsize=64)
def _packed(params: RigParams, bridge: str) -> Array:
    """:func:`~pendolo.physics.layout.pack`, cached and read-only (for :func:`rig_dynamics`)."""
    c = pack(params, bridge=bridge)
    c.setflags(write=False)
    return c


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
    F_stall = force_per_volt(mo) * mo.V_max
    a_max = (F_stall * duty_max + cp.F_c) * inv_mass
    rate = cp.F_c / cp.v_c * inv_mass
    return float(min(cp.v_c / a_max, 0.3 / rate))


H_MAX = 1e-3
"""Largest RK4 step [s] of the simulators (docs/simulation.md)."""

STIFF_STEP = 0.3
"""RK4 step times the fastest decay rate: RK4's error there is 3e-6 of exp(-0.3)."""


def decay_rates(params: RigParams) -> dict[str, float]:
    """The rig's fast viscous decay rates [1/s], by what causes them.

    ``cart``: the cart's ``(b_eff + D_emf) J / q``, with ``D_emf = K^2 tau_m^2 / (r^2 R_a)``
    the back-EMF damping of the shorted motor and ``J / q`` the cart's largest inverse mass;
    ``rod``: the pivot friction's ``eta (M + m) / q``; ``armature``: ``R_a / L_a`` when
    ``L_a > 0``. The thesis' rig: cart 22.6 1/s, rod 0.
    """
    cp, mo = effective_cartpole(_rig(params)), params.motor
    rates = {"cart": (cp.b + back_emf_damping(mo)) * cp.J / cp.q,
             "rod": cp.eta * (cp.M + cp.m) / cp.q}
    if mo.L_a > 0.0:
        rates["armature"] = mo.R_a / mo.L_a
    return {k: float(v) for k, v in rates.items()}


def fastest_rate(params: RigParams) -> float:
    """The largest of :func:`decay_rates` [1/s]; 22.6 1/s for the thesis' rig."""
    return max(decay_rates(params).values())


def stable_step(params: RigParams, *, duty_max: float = 1.0, h_max: float = H_MAX) -> float:
    """The fixed RK4 step [s] the rig needs: ``min(h_max, STIFF_STEP / rate, coulomb)``.

    ``rate`` is :func:`fastest_rate` (a stiff drive, a large gear ratio, a small ``R_a``
    or a strong pivot friction on a light rod shortens the step; the thesis' rig keeps
    ``h_max``) and ``coulomb`` :func:`coulomb_step` at ``duty_max``. The simulator and the
    identification both take their step from here.

    Examples
    --------
    >>> from pendolo.params import preset
    >>> stable_step(preset())                  # the thesis' rig: 0.3 / 22.6 > 1 ms
    0.001
    """
    return min(h_max, STIFF_STEP / fastest_rate(params),
               coulomb_step(params, duty_max=duty_max))


MAX_SUBSTEPS = 1000
"""Most fixed RK4 sub-steps per sample: a rig that needs more is refused (about 1 ms of
compute per sample, an hour for an hour of rig time)."""

MAX_ADAPTIVE_STEPS = 1_000_000
"""Most steps an adaptive integrator (the open-loop experiments) may need for a run."""


def _stiffest(params: RigParams) -> str:
    """What sets the step, in words, for the messages."""
    rates = decay_rates(params)
    name = max(rates, key=lambda k: rates[k])
    h_visc = STIFF_STEP / rates[name]
    if coulomb_step(params) < h_visc:
        return ("the dry friction (cartpole.F_c over cartpole.v_c: its tanh needs steps of "
                f"{coulomb_step(params):.2g} s)")
    where = {"cart": "the cart's damping by the motor's back-EMF and b (motor.K, tau_m, r, "
                     "R_a; cartpole.b, M)",
             "rod": "the pivot friction on the rod (cartpole.eta against I, m, L)",
             "armature": "the armature's electrical time constant (motor.L_a / R_a)"}[name]
    return f"{where}: a decay rate of {rates[name]:.3g} 1/s"


def check_simulable(params: RigParams, *, T_s: float | None = None,
                    duration: float | None = None) -> None:
    """Refuse, before any work, a rig too stiff for pendolo's integrators.

    With ``T_s`` (the fixed-step RK4 of the sampled-data simulator): at most
    :data:`MAX_SUBSTEPS` steps of :func:`stable_step` per sample. With ``duration`` (an
    adaptive integrator over a run, as in the open-loop experiments): at most
    :data:`MAX_ADAPTIVE_STEPS` steps of the stability limit ``STIFF_STEP / rate``.

    Raises
    ------
    InputError
        One line: the step needed, the limit, and which parameters make the rig stiff.

    Examples
    --------
    >>> from pendolo.params import preset
    >>> check_simulable(preset(), T_s=0.005, duration=60.0)     # the thesis' rig is fine
    """
    from pendolo.errors import InputError

    p = _rig(params)
    if T_s is not None:
        h = stable_step(p)
        n = math.ceil(T_s / h - 1e-9)
        if n > MAX_SUBSTEPS:
            raise InputError(
                f"the rig is too stiff for the fixed-step simulator: it needs RK4 steps of "
                f"{h:.2g} s, {n if n < 10**6 else format(n, '.3g')} per sample of {T_s:g} s "
                f"(at most {MAX_SUBSTEPS}); what sets "
                f"the step: {_stiffest(p)}")
    if duration is not None:
        h = min(STIFF_STEP / fastest_rate(p), coulomb_step(p))
        n = math.ceil(duration / h)
        if n > MAX_ADAPTIVE_STEPS:
            raise InputError(
                f"the rig is too stiff to integrate over {duration:g} s: it needs steps of "
                f"{h:.2g} s, about {n:.3g} (at most {MAX_ADAPTIVE_STEPS}); what sets the "
                f"step: {_stiffest(p)}")


def rig_dynamics(state: ArrayLike, duty: ArrayLike, params: RigParams, *,
                 disturbance: ArrayLike = 0.0, bridge: str = "brake") -> Array:
    """State derivative of the whole rig for a PWM duty (thesis ch. 10).

    Parameters
    ----------
    state : array_like, shape (..., 5), or (..., 4) when ``L_a == 0``
        ``[x, x_dot, theta, theta_dot, i_a]`` [m, m/s, rad, rad/s, A]; with ``L_a == 0``
        ``i_a`` is not read (the current is algebraic) and may be left out.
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
        ``[x_dot, x_dd, theta_dot, theta_dd, di_a/dt]``, ``n`` as the state's; ``di_a/dt``
        is 0 when ``L_a == 0``.

    Examples
    --------
    >>> from pendolo.params import preset
    >>> d = rig_dynamics([0.0, 0.0, np.pi, 0.0], 1.0, preset())
    >>> round(float(d[1]), 3)              # stall force 17.54 N times J/q
    29.653
    """
    p = _rig(params)
    s_ = _state(state, p)
    full = s_.shape[-1] == STATE_SIZE
    x_d, th_d = s_[..., RS.x_dot], s_[..., RS.theta_dot]
    x_dd, th_dd, di_a = rig_derivative_of(
        x_d, s_[..., RS.theta], th_d, s_[..., RS.i_a] if full else 0.0,
        np.asarray(duty, dtype=float), np.asarray(disturbance, dtype=float),
        _packed(p, bridge))
    parts = [x_d, x_dd, th_d, th_dd] + ([di_a] if full else [])
    return np.stack(np.broadcast_arrays(*parts), axis=-1)


def rig_tap(state: ArrayLike, impulse: ArrayLike, params: RigParams) -> Array:
    """The rig's state just after an impulse [N s] on the cart (thesis ch. 12).

    :func:`pendolo.physics.cartpole.tap` with the rotor reflected onto the cart (it
    turns with it); the armature current does not jump. Returns the state's width.
    """
    p = _rig(params)
    s_ = _state(state, p)
    P = np.asarray(impulse, dtype=float)
    out = np.array(np.broadcast_to(s_, np.broadcast_shapes(s_.shape, P.shape + (1,))))
    out[..., :4] = tap(out[..., :4], P, effective_cartpole(p))
    return out
