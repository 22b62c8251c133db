"""Linearisation of the cart-pendulum: analytic Jacobians, state space, transfer functions.

Thesis ch. 6 (Jacobian, linearised model) and ch. 12 (transfer functions). The Jacobians
come from the mass-matrix form of :mod:`pendolo.physics.cartpole`: with
``Mq(theta) a = h(state, F)`` and ``a = [x_dd, theta_dd]``,

    da/dz = Mq^-1 (dh/dz - dMq/dz a),   z in {x_dot, theta, theta_dot, F},

so no equation is typed twice. About upright the linear model uses ``phi = theta - pi``,
which has the same derivatives as theta: A and B are those of the nonlinear model at
theta = pi (docs/model.md).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pendolo.params import CartPoleParams, RigParams, q_of
from pendolo.physics.cartpole import accelerations, cartpole_of

if TYPE_CHECKING:
    import control

__all__ = [
    "jacobians",
    "linearize",
    "minimal",
    "monic",
    "open_loop_poles",
    "siso_tf",
    "transfer_functions",
]

Array = NDArray[np.float64]

STATE_NAMES = {"up": ["x", "x_dot", "phi", "phi_dot"],
               "down": ["x", "x_dot", "theta", "theta_dot"]}


def jacobians(state: ArrayLike, u: ArrayLike,
              params: CartPoleParams | RigParams) -> tuple[Array, Array]:
    """Analytic Jacobians ``A = df/dstate`` and ``B = df/du`` of :func:`~pendolo.dynamics`.

    Parameters
    ----------
    state : array_like, shape (..., 4)
        ``[x, x_dot, theta, theta_dot]`` [m, m/s, rad, rad/s].
    u : array_like
        Force on the cart [N], broadcastable to ``state.shape[:-1]``.
    params : CartPoleParams or RigParams

    Returns
    -------
    A : ndarray, shape (..., 4, 4)
    B : ndarray, shape (..., 4, 1)

    Examples
    --------
    >>> import numpy as np
    >>> from pendolo import CartPoleParams
    >>> A, B = jacobians([0, 0, np.pi, 0], 0.0, CartPoleParams())
    >>> round(float(B[1, 0]), 5)  # J / q (docs/thesis.md)
    1.6904
    """
    p = cartpole_of(params)
    s_ = np.asarray(state, dtype=float)
    F = np.asarray(u, dtype=float)
    shape = np.broadcast_shapes(s_.shape[:-1], F.shape)
    s_ = np.broadcast_to(s_, shape + (4,))
    th, th_d = s_[..., 2], s_[..., 3]
    M, m, L, J, g, b, eta = p.M, p.m, p.L, p.J, p.g, p.b, p.eta
    sin, cos = np.sin(th), np.cos(th)
    mL = m * L
    x_dd, th_dd = accelerations(s_, F, p)
    q = q_of(cos, M, m, L, J)                             # (M + m) J - m^2 L^2 cos^2
    # Mq^-1 = [[J, -m L cos], [-m L cos, M + m]] / q
    inv = np.empty(shape + (2, 2))
    inv[..., 0, 0], inv[..., 1, 1] = J / q, (M + m) / q
    inv[..., 0, 1] = inv[..., 1, 0] = -mL * cos / q
    zero, one = np.zeros(shape), np.ones(shape)
    # dh/dz for h = [F - b x_d + m L th_d^2 sin, -m g L sin - eta th_d]
    dh = {
        "x_dot": (-b * one, zero),
        "theta": (mL * th_d**2 * cos, -mL * g * cos),
        "theta_dot": (2 * mL * th_d * sin, -eta * one),
        "F": (one, zero),
    }
    # dMq/dtheta = [[0, -m L sin], [-m L sin, 0]], so -dMq/dtheta a = m L sin [th_dd, x_dd]
    dh["theta"] = (dh["theta"][0] + mL * sin * th_dd, dh["theta"][1] + mL * sin * x_dd)

    def da(z: str) -> Array:
        vec = np.stack(dh[z], axis=-1)[..., None]
        out: Array = (inv @ vec)[..., 0]
        return out

    A = np.zeros(shape + (4, 4))
    A[..., 0, 1] = 1.0
    A[..., 2, 3] = 1.0
    for col, z in ((1, "x_dot"), (2, "theta"), (3, "theta_dot")):
        A[..., [1, 3], col] = da(z)
    B = np.zeros(shape + (4, 1))
    B[..., [1, 3], 0] = da("F")
    return A, B


def _equilibrium_theta(where: str) -> float:
    if where == "up":
        return float(np.pi)
    if where == "down":
        return 0.0
    raise ValueError(f"unknown equilibrium {where!r}; expected one of 'up', 'down'")


def linearize(params: CartPoleParams | RigParams, where: str = "up") -> control.StateSpace:
    """The linear model about an equilibrium as a named ``control.StateSpace``.

    Parameters
    ----------
    params : CartPoleParams or RigParams
    where : {"up", "down"}
        Upright (states ``x, x_dot, phi, phi_dot`` with ``phi = theta - pi``, docs/model.md) or
        hanging (states ``x, x_dot, theta, theta_dot``).

    Returns
    -------
    control.StateSpace
        Input ``F`` [N]; outputs ``x`` [m] and the angle [rad].
    """
    import control

    theta0 = _equilibrium_theta(where)
    A, B = jacobians([0.0, 0.0, theta0, 0.0], 0.0, params)
    names = STATE_NAMES[where]
    C = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0]])
    D = np.zeros((2, 1))
    return control.ss(A, B, C, D, states=names, inputs=["F"], outputs=[names[0], names[2]],
                      name=f"cartpole_{where}")


def monic(tf: control.TransferFunction) -> tuple[Array, Array]:
    """Numerator and denominator of a SISO transfer function, scaled so ``den[0] == 1``."""
    num, den = _clean(tf.num[0][0], 0.0), _clean(tf.den[0][0], 0.0)
    return num / den[0], den / den[0]


def _clean(coeffs: ArrayLike, rtol: float = 1e-10) -> Array:
    """Drop round-off: coefficients below ``rtol`` times the largest become 0, leading 0s go."""
    c = np.atleast_1d(np.squeeze(np.asarray(coeffs, dtype=float))).copy()
    c[np.abs(c) < rtol * np.max(np.abs(c), initial=0.0)] = 0.0
    return np.trim_zeros(c, "f") if np.any(c) else np.zeros(1)


def minimal(tf: control.TransferFunction) -> control.TransferFunction:
    """Clean the coefficients, cancel common pole-zero pairs, clean again."""
    import control

    tf = control.tf(_clean(tf.num[0][0]), _clean(tf.den[0][0]))
    tf = control.minreal(tf, tol=1e-7, verbose=False)
    return control.tf(_clean(tf.num[0][0]), _clean(tf.den[0][0]))


NUM_ROUNDOFF = 1e-12
"""A numerator coefficient of a state space's transfer function below this times the
characteristic polynomial's coefficient of the same power is round-off (:func:`siso_tf`)."""


def siso_tf(sys: control.StateSpace, output: int) -> control.TransferFunction:
    """The minimal transfer function from the first input to ``output``.

    ``ss2tf`` takes the numerator as a difference of two characteristic polynomials, so a
    coefficient that should be 0 comes out as round-off of the size of the characteristic
    polynomial's coefficient of that power, which can dwarf a small true numerator (a weak
    motor): those are dropped (:data:`NUM_ROUNDOFF`) before :func:`minimal`, and scipy's
    warning about them is not passed on. ss2tf keeps the pole at 0 of the x integrator in
    phi's channel, where a zero cancels it: :func:`minimal` cancels the pair.
    """
    import warnings

    import control
    from scipy.signal import BadCoefficients

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BadCoefficients)
        tf = control.ss2tf(sys[output, 0])
    num, den = np.atleast_1d(tf.num[0][0]).copy(), np.atleast_1d(tf.den[0][0])
    width = min(num.size, den.size)                     # powers align from the constant
    tail, scale = num[num.size - width:], np.abs(den[den.size - width:])
    tail[np.abs(tail) <= NUM_ROUNDOFF * scale] = 0.0
    return minimal(control.tf(num if np.any(num) else [0.0], den))


def transfer_functions(params: CartPoleParams | RigParams,
                       where: str = "up") -> dict[str, control.TransferFunction]:
    """The thesis' three transfer functions about an equilibrium (ch. 12).

    Returns
    -------
    dict
        ``phi_over_force`` (Phi/U [rad/N]), ``x_over_force`` (X/U [m/N]) and
        ``x_over_phi`` (X/Phi [m/rad]), each a minimal ``control.TransferFunction``.
        About ``"down"`` the angle is theta, the keys stay the same.
    """
    sys = linearize(params, where)
    phi_u = siso_tf(sys, 1)
    x_u = siso_tf(sys, 0)
    x_phi = minimal(x_u / phi_u)
    return {"phi_over_force": phi_u, "x_over_force": x_u, "x_over_phi": x_phi}


def open_loop_poles(params: CartPoleParams | RigParams, where: str = "up") -> Array:
    """Poles of Phi/U about an equilibrium, sorted by decreasing real part."""
    tf = transfer_functions(params, where)["phi_over_force"]
    poles: Any = np.asarray(tf.poles())
    return np.asarray(sorted(poles, key=lambda z: (-z.real, -z.imag)))
