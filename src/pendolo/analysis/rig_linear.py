"""The rig's linear model: PWM duty to encoder ticks (thesis ch. 10, 12, 15; docs/thesis.md).

The model is the linearisation of :func:`pendolo.physics.rig.rig_dynamics` about the
upright equilibrium, built from :func:`pendolo.analysis.linear.jacobians` (the
cart-pendulum with the rotor reflected onto the cart) and the motor's coupling, linear
in ``x_dot``, ``i_a`` and the duty::

    L_a = 0:  F = (K tau_m / (r R_a)) (V_max duty - K tau_m x_dot / r)           (docs/model.md)
    L_a > 0:  F = K tau_m i_a / r,  L_a di_a/dt = V_max duty - R_a i_a - K tau_m x_dot / r

and the encoders ``x_ticks = x rail_ticks / rail_length``, ``phi_ticks = phi
ticks_per_rev / (2 pi)`` (ch. 9). States ``x, x_dot, phi, phi_dot(, i_a)`` with
``phi = theta - pi`` (docs/model.md): the linear model has the current as a state only
when it is one, ``L_a > 0`` (:func:`linear_size`), whereas the rig's state always has
the five entries (:data:`pendolo.physics.layout.RIG_STATE`). The bridge's dead band is
left out: the model is that of the bridge in its linear range, ``dV_a / d duty = V_max``.

With the thesis preset (``R_a = 24.9 Ohm``, ``V_max = 24 V``, ``L_a = J_m = beta = 0``),
``L_Phi(s) = Phi_ticks / PWM`` has the poles -22.846, -5.3057, +5.4957 and the gain
28291 (the thesis' 27718 needs ``V_max ~ 23.5 V``; docs/thesis.md).
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pendolo.analysis.linear import jacobians, monic, siso_tf
from pendolo.params import RigParams
from pendolo.physics.layout import STATE_SIZE
from pendolo.physics.motor import bridge_gain, effective_cartpole, motor_speed
from pendolo.physics.rig import drive_force

if TYPE_CHECKING:
    import control

__all__ = [
    "RIG_TF_KEYS",
    "linear_size",
    "rig_jacobians",
    "rig_linearize",
    "rig_transfer_functions",
]

Array = NDArray[np.float64]

RIG_TF_KEYS = ("phi_ticks_over_pwm", "x_ticks_over_pwm")

_STATES = ["x", "x_dot", "phi", "phi_dot", "i_a"]


def linear_size(params: RigParams) -> int:
    """States of the rig's linear model: 4 when ``L_a == 0`` (the current algebraic), else 5."""
    return 4 if params.motor.L_a == 0.0 else 5


def rig_jacobians(state: ArrayLike, duty: ArrayLike, params: RigParams, *,
                  disturbance: ArrayLike = 0.0, bridge: str = "brake"
                  ) -> tuple[Array, Array]:
    """Analytic Jacobians ``A = df/dstate``, ``B = df/dduty`` of the rig's dynamics.

    The cart-pendulum's part comes from :func:`pendolo.analysis.linear.jacobians` (with
    the rotor reflected onto the cart), the motor's by the chain rule through the force
    ``F(x_dot, i_a, duty)`` of :func:`pendolo.physics.rig.rig_dynamics`.

    Parameters
    ----------
    state : array_like, shape (..., 5), or (..., 4) when ``L_a == 0``
        Rig state (:func:`pendolo.physics.rig.rig_dynamics`).
    duty : array_like
        PWM duty, broadcastable to ``state.shape[:-1]``.
    params : RigParams
    disturbance : array_like
        Extra force on the cart [N].
    bridge : {"brake", "coast"}

    Returns
    -------
    A : ndarray, shape (..., n, n)
    B : ndarray, shape (..., n, 1)
        Per unit duty; ``n = linear_size(params)``: 4 when ``L_a == 0``, whatever the
        state's width, else 5.
    """
    if not isinstance(params, RigParams):
        raise TypeError(f"params must be RigParams, got {type(params).__name__}")
    n = linear_size(params)
    s_ = np.asarray(state, dtype=float)
    mo, cp = params.motor, effective_cartpole(params)
    K, R_a, L_a = mo.K, mo.R_a, mo.L_a
    G = mo.tau_m / mo.r                                          # omega / x_dot [rad/m]
    F = drive_force(s_, duty, params, bridge=bridge) + np.asarray(disturbance, dtype=float)
    shape = F.shape
    s_ = np.broadcast_to(s_, shape + s_.shape[-1:])
    omega = motor_speed(s_[..., 1], mo)
    A4, B4 = jacobians(s_[..., :4], F, cp)
    dxdF = B4[..., 0]                                            # d f_cartpole / dF
    if bridge == "brake":                                        # V_a = bridge(duty)
        dV_dw = np.zeros(shape)
        dV_du = np.broadcast_to(bridge_gain(duty, mo), shape)
    else:                                                        # V_a = clip(K omega)
        dV_dw = np.where(np.abs(K * omega) < mo.V_max, K, 0.0)
        dV_du = np.zeros(shape)
    A = np.zeros(shape + (n, n))
    B = np.zeros(shape + (n, 1))
    A[..., :4, :4] = A4
    if n == 4:
        # F = K G (V_a - K omega) / R_a,  omega = G x_dot
        A[..., :4, 1] += dxdF * (K * G * (dV_dw - K) * G / R_a)[..., None]
        B[..., :4, 0] = dxdF * (K * G * dV_du / R_a)[..., None]
        return A, B
    # F = K G i_a;  L_a di_a/dt = V_a - R_a i_a - K omega
    A[..., :4, 4] = dxdF * (K * G)
    A[..., 4, 1] = (dV_dw - K) * G / L_a
    A[..., 4, 4] = -R_a / L_a
    B[..., 4, 0] = dV_du / L_a
    return A, B


def rig_linearize(params: RigParams, *, disturbance: bool = False) -> control.StateSpace:
    """The rig about upright as a named ``control.StateSpace``, duty to ticks.

    Parameters
    ----------
    params : RigParams
    disturbance : bool
        Add a second input ``F_d``, a force on the cart [N] (the thesis' impulse input).

    Returns
    -------
    control.StateSpace
        States ``x, x_dot, phi, phi_dot`` [m, m/s, rad, rad/s] (and ``i_a`` [A] when
        ``L_a > 0``); inputs ``duty`` [1] (and ``F_d`` [N]); outputs ``x_ticks`` and
        ``phi_ticks`` [ticks].
    """
    import control

    lin = replace(params, motor=replace(params.motor, dead_band=0.0))
    n = linear_size(lin)
    x0 = np.zeros(STATE_SIZE)
    x0[2] = np.pi
    A, B = rig_jacobians(x0, 0.0, lin)
    inputs = ["duty"]
    if disturbance:
        _, BF = jacobians(x0[:4], 0.0, effective_cartpole(lin))
        B = np.hstack([B, np.vstack([BF, np.zeros((n - 4, 1))])])
        inputs.append("F_d")
    s = lin.sensors
    C = np.zeros((2, n))
    C[0, 0] = s.ticks_per_m                   # x_ticks = x 39540 / 0.39       (ch. 9)
    C[1, 2] = s.ticks_per_rad                 # phi_ticks = phi 2000 / (2 pi)  (ch. 9)
    D = np.zeros((2, len(inputs)))
    return control.ss(A, B, C, D, states=_STATES[:n], inputs=inputs,
                      outputs=["x_ticks", "phi_ticks"], name="rig_up")


def _roots(values: Any) -> list[list[float]]:
    """Roots sorted by decreasing real part, each ``[re, im]`` (as ``pendolo model``)."""
    roots = sorted(np.atleast_1d(np.asarray(values, dtype=complex)),
                   key=lambda z: (-z.real, -z.imag))
    return [[float(z.real), float(z.imag)] for z in roots]


def _describe(tf: control.TransferFunction, unit: str) -> dict[str, Any]:
    num, den = monic(tf)
    return {
        "num": [float(c) for c in num],
        "den": [float(c) for c in den],
        "zeros": _roots(tf.zeros()),
        "poles": _roots(tf.poles()),
        "gain": float(num[0] / den[0]),
        "unit": unit,
        "tf": tf,
    }


def rig_transfer_functions(params: RigParams) -> dict[str, dict[str, Any]]:
    """The thesis' complete-plant transfer functions, PWM to ticks (ch. 12, 15).

    Returns
    -------
    dict
        ``phi_ticks_over_pwm`` (``L_Phi(s) = Phi_ticks / PWM``) and ``x_ticks_over_pwm``
        (``X_ticks / PWM``), each a dict with ``num`` and ``den`` (monic, highest power
        first), ``zeros`` and ``poles`` (decreasing real part, each ``[re, im]`` as in
        ``pendolo model --json``), ``gain`` (``num[0] / den[0]``, the thesis' 27718),
        ``unit`` and ``tf``, the minimal ``control.TransferFunction``. All but ``tf``
        are plain JSON types.

    Examples
    --------
    >>> from pendolo.params import preset
    >>> L = rig_transfer_functions(preset())["phi_ticks_over_pwm"]
    >>> [round(re, 3) for re, im in L["poles"]], round(L["gain"])
    ([5.496, -5.306, -22.846], 28291)
    """
    import control

    sys = rig_linearize(params)
    out = {}
    for key, row in (("phi_ticks_over_pwm", 1), ("x_ticks_over_pwm", 0)):
        tf = siso_tf(sys, row)
        tf = control.tf(tf.num[0][0], tf.den[0][0], inputs=["duty"],
                        outputs=[sys.output_labels[row]], name=key)
        out[key] = _describe(tf, "ticks per unit duty")
    return out
