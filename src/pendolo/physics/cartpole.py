"""The cart and the rod: equations of motion, energy and the impulsive tap (thesis ch. 6).

Conventions, stated once for the whole package:

- state ``[x, x_dot, theta, theta_dot]`` in m, m/s, rad, rad/s, last axis of any array;
- ``theta`` from the downward vertical: 0 hanging, pi upright (thesis ch. 6);
- ``x`` positive to the right, 0 at the rail centre; ``u`` the force on the cart in N,
  positive to the right;
- near upright ``phi = theta - pi``; a positive force makes ``phi_dd`` positive (docs/model.md).

With ``J = I + m L^2`` the thesis' Newton form (ch. 6, eq. (4)-(5)) is::

    J theta_dd = -m g L sin(theta) - m L x_dd cos(theta) - eta theta_d
    (M + m) x_dd + b x_d - m L theta_d^2 sin(theta) + m L theta_dd cos(theta) = F

i.e. ``Mq(theta) [x_dd, theta_dd] = h``, with the mass matrix
``Mq = [[M + m, m L cos], [m L cos, J]]`` and
``h = [F - b x_d + m L theta_d^2 sin, -m g L sin - eta theta_d]``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pendolo.params import CartPoleParams, RigParams, q_of

__all__ = [
    "accelerations",
    "accelerations_of",
    "cartpole_of",
    "dynamics",
    "energy",
    "mass_matrix",
    "tap",
]

Array = NDArray[np.float64]


def cartpole_of(params: CartPoleParams | RigParams) -> CartPoleParams:
    """The cart-pendulum part of a parameter set (whole-rig parameters are accepted)."""
    if isinstance(params, RigParams):
        return params.cartpole
    if isinstance(params, CartPoleParams):
        return params
    raise TypeError(f"params must be CartPoleParams or RigParams, got {type(params).__name__}")


def mass_matrix(theta: ArrayLike, params: CartPoleParams | RigParams) -> Array:
    """The mass matrix ``Mq(theta)`` of ``[x, theta]``, shape ``theta.shape + (2, 2)``."""
    p = cartpole_of(params)
    mLc = p.m * p.L * np.cos(np.asarray(theta, dtype=float))
    out = np.empty(mLc.shape + (2, 2))
    out[..., 0, 0] = p.M + p.m
    out[..., 0, 1] = out[..., 1, 0] = mLc
    out[..., 1, 1] = p.J
    return out


def accelerations_of(x_d: Any, th: Any, th_d: Any, F: Any, M: float, m: float, L: float,
                     J: float, g: float, b: float, eta: float) -> tuple[Any, Any]:
    """The equations of motion solved for ``(x_dd, theta_dd)``, on scalars or arrays.

    The single copy of the cart-pendulum's equations (thesis ch. 6, eq. (7)-(8)). It uses
    only arithmetic and ``np.sin``/``np.cos``, so it serves numpy arrays of any shape and
    plain floats alike, and a JIT compiler can compile it unchanged.
    """
    sin, cos = np.sin(th), np.cos(th)
    mL = m * L
    q = q_of(cos, M, m, L, J)                             # (M + m) J - m^2 L^2 cos^2
    # x_dd = [J (F - b x_d + m L th_d^2 sin) + m^2 L^2 g sin cos + m L eta th_d cos] / q
    x_dd = (J * (F - b * x_d + mL * th_d**2 * sin) + mL**2 * g * sin * cos
            + mL * eta * th_d * cos) / q
    # J th_dd = -m g L sin - m L x_dd cos - eta th_d
    th_dd = (-mL * g * sin - mL * x_dd * cos - eta * th_d) / J
    return x_dd, th_dd


def accelerations(state: ArrayLike, u: ArrayLike,
                  params: CartPoleParams | RigParams) -> tuple[Array, Array]:
    """Cart and rod accelerations ``(x_dd, theta_dd)`` for force ``u`` (thesis ch. 6).

    Parameters
    ----------
    state : array_like, shape (..., 4)
        ``[x, x_dot, theta, theta_dot]`` in m, m/s, rad, rad/s.
    u : array_like, broadcastable to ``state.shape[:-1]``
        Force on the cart [N].
    params : CartPoleParams or RigParams

    Returns
    -------
    x_dd, theta_dd : ndarray
        In m/s^2 and rad/s^2, shape ``broadcast(state.shape[:-1], u.shape)``.
    """
    p = cartpole_of(params)
    s_ = np.asarray(state, dtype=float)
    F = np.asarray(u, dtype=float)
    return accelerations_of(s_[..., 1], s_[..., 2], s_[..., 3], F,
                            p.M, p.m, p.L, p.J, p.g, p.b, p.eta)


def dynamics(state: ArrayLike, u: ArrayLike, params: CartPoleParams | RigParams) -> Array:
    """State derivative of the cart-pendulum for a force ``u`` on the cart.

    The one source of the cart-pendulum's physics: the simulator, the linearisation and
    the environments all call it (thesis ch. 6).

    Parameters
    ----------
    state : array_like, shape (..., 4)
        ``[x, x_dot, theta, theta_dot]`` [m, m/s, rad, rad/s]; theta = 0 hanging.
    u : array_like
        Force on the cart [N], broadcastable to ``state.shape[:-1]``.
    params : CartPoleParams or RigParams

    Returns
    -------
    ndarray, shape ``broadcast(state.shape[:-1], u.shape) + (4,)``
        ``[x_dot, x_dd, theta_dot, theta_dd]``.

    Examples
    --------
    >>> import numpy as np
    >>> from pendolo import CartPoleParams, dynamics
    >>> (dynamics([0.0, 0.0, np.pi, 0.0], 0.0, CartPoleParams()).round(12) + 0.0).tolist()
    [0.0, 0.0, 0.0, 0.0]
    """
    s_ = np.asarray(state, dtype=float)
    x_dd, th_dd = accelerations(s_, u, params)
    x_d, th_d = np.broadcast_arrays(s_[..., 1], s_[..., 3], x_dd)[:2]
    return np.stack([x_d, x_dd, th_d, th_dd], axis=-1)


def energy(state: ArrayLike, params: CartPoleParams | RigParams) -> Array:
    """Total mechanical energy [J], zero with everything at rest and the rod horizontal.

    ``T = (M + m) x_d^2 / 2 + m L cos(theta) x_d theta_d + J theta_d^2 / 2`` and
    ``V = -m g L cos(theta)``.
    """
    p = cartpole_of(params)
    s_ = np.asarray(state, dtype=float)
    x_d, th, th_d = s_[..., 1], s_[..., 2], s_[..., 3]
    T = 0.5 * (p.M + p.m) * x_d**2 + p.m * p.L * np.cos(th) * x_d * th_d + 0.5 * p.J * th_d**2
    V = -p.m * p.g * p.L * np.cos(th)
    result: Array = T + V
    return result


def tap(state: ArrayLike, impulse: ArrayLike, params: CartPoleParams | RigParams) -> Array:
    """The state just after an impulsive force on the cart (the thesis' "impulse", ch. 12).

    An impulse ``P`` [N s] at the cart's force input changes the velocities by
    ``Mq(theta)^-1 [P, 0]``: positions do not move, friction has no time to act.

    Parameters
    ----------
    state : array_like, shape (..., 4)
    impulse : array_like
        Impulse on the cart [N s], broadcastable to ``state.shape[:-1]``.

    Returns
    -------
    ndarray, shape (..., 4)
        ``[x, x_dot + J P / q, theta, theta_dot - m L cos(theta) P / q]``.
    """
    p = cartpole_of(params)
    s_ = np.asarray(state, dtype=float)
    P = np.asarray(impulse, dtype=float)
    th = s_[..., 2]
    q = p.q_at(th)
    out: Any = np.array(np.broadcast_to(s_, np.broadcast_shapes(s_.shape, P.shape + (4,))))
    out[..., 1] += p.J * P / q
    out[..., 3] -= p.m * p.L * np.cos(th) * P / q
    result: Array = out
    return result
