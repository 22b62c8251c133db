"""Linear-quadratic kernels on the rig's linear model: LQR and Kalman gains (thesis ch. 19, 21).

The rig about upright, states ``x, x_dot, phi, phi_dot`` [m, m/s, rad, rad/s] in pendolo's
sign convention (``phi = theta - pi``, positive: the rod's top to the left), with one
input chosen among three (:data:`INPUTS`)::

    duty     u = PWM duty [1]:    x_dot' = ... + b_u u     (the rig as the board drives it)
    voltage  u = V_max duty [V]:  the duty model's B divided by V_max
    force    u = F [N], the motor's force on the cart: the cart-pendulum alone

With ``L_a = 0`` the motor's force is ``F = a duty - c x_dot`` (docs/model.md)::

    a = K tau_m V_max / (r R_a)  [N],   c = (K tau_m / r)^2 / R_a  [N s/m]

so the force model lacks the back-EMF damping ``c`` that the duty and voltage models hold
in ``A``. A force law ``F = -K_F x`` is carried to the board exactly by
``duty = (F + c x_dot) / a``, i.e. ``K_duty = (K_F - c e_2) / a`` (:func:`to_duty`): the
closed loop ``A_F - B_F K_F = A - B K_duty`` is the same matrix. That holds in continuous
time; a discrete force design assumes the force held over a sample, the duty law holds
the duty, so there the conversion is exact at the samples only.

The kernels are python-control's ``lqr``/``dlqr`` and ``dlqe`` (scipy's Riccati solvers);
:mod:`pendolo.design.lqr` and :mod:`pendolo.design.kalman` build the user-facing designs on
them and :mod:`pendolo.controllers.lqg_file` the board's matrices.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pendolo.analysis.linear import jacobians
from pendolo.analysis.rig_linear import rig_jacobians
from pendolo.errors import InputError
from pendolo.params import RigParams
from pendolo.physics.motor import back_emf_damping, effective_cartpole, force_per_volt

__all__ = [
    "INPUTS",
    "INPUT_UNITS",
    "STATES",
    "bryson",
    "check_input",
    "estimator_model",
    "force_law",
    "input_model",
    "kalman_gain",
    "lqr_gain",
    "measurement",
    "to_duty",
    "with_integrator",
    "with_rod_zero",
    "zoh",
]

Array = NDArray[np.float64]

INPUTS = ("force", "voltage", "duty")
"""The inputs a design can be made for."""
INPUT_UNITS = {"force": "N", "voltage": "V", "duty": "1"}
STATES = ("x", "x_dot", "phi", "phi_dot")
"""The states, in order, SI units: m, m/s, rad, rad/s."""


def check_input(value: Any) -> str:
    """``value`` if it names an input of :data:`INPUTS`, else an InputError."""
    if value not in INPUTS:
        raise InputError(f"input must be one of {', '.join(INPUTS)}, got {value!r}")
    return str(value)


def _four_states(params: RigParams) -> None:
    if not isinstance(params, RigParams):
        raise TypeError(f"params must be RigParams, got {type(params).__name__}")
    if params.motor.L_a != 0.0:
        raise InputError(f"motor.L_a: the LQR/LQG design needs the 4-state rig model "
                         f"(L_a = 0), got L_a = {params.motor.L_a!r} H")


def force_law(params: RigParams) -> tuple[float, float]:
    """``(a, c)`` of the motor's force on the cart, ``F = a duty - c x_dot`` (``L_a = 0``).

    ``a = K tau_m V_max / (r R_a)`` [N] is the stall force at duty 1 and
    ``c = (K tau_m / r)^2 / R_a`` [N s/m] the back-EMF damping of the shorted bridge.
    """
    _four_states(params)
    mo = params.motor
    return force_per_volt(mo) * mo.V_max, back_emf_damping(mo)      # physics.motor


def input_model(params: RigParams, input: str = "duty") -> tuple[Array, Array]:
    """The continuous linear model ``(A, B)`` about upright for one input (module doc).

    Parameters
    ----------
    params : RigParams
        A rig with ``motor.L_a = 0`` (the 4-state model).
    input : {"force", "voltage", "duty"}

    Returns
    -------
    A : ndarray, shape (4, 4)
    B : ndarray, shape (4, 1)
        Per unit of the input (N, V or duty).

    Examples
    --------
    >>> from pendolo.params import preset
    >>> A, B = input_model(preset(), "duty")
    >>> round(float(A[1, 1]), 3), round(float(B[1, 0]), 3)
    (-22.656, 29.653)
    """
    check_input(input)
    _four_states(params)
    lin = replace(params, motor=replace(params.motor, dead_band=0.0))
    up = np.array([0.0, 0.0, math.pi, 0.0])
    if input == "force":
        A, B = jacobians(up, 0.0, effective_cartpole(lin))
        return np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    A, B = rig_jacobians(up, 0.0, lin)
    if input == "voltage":
        B = B / params.motor.V_max
    return np.asarray(A, dtype=float), np.asarray(B, dtype=float)


def to_duty(K: ArrayLike, input: str, params: RigParams) -> Array:
    """A state-feedback gain for ``input`` as the duty gain the board applies.

    ``u = -K x`` in the input's units becomes ``duty = -K_duty x``: the same for a duty
    design, ``K V_max`` for a voltage design and ``(K - c e_2) / a`` for a force design
    (module doc). Extra entries after the four states (an integrator's) scale like the
    states'.
    """
    check_input(input)
    K = np.asarray(K, dtype=float).ravel().copy()
    if input == "voltage":
        return K * params.motor.V_max
    if input == "force":
        a, c = force_law(params)
        K[1] -= c
        return K / a
    return K


def bryson(limits: Sequence[float]) -> tuple[Array, Array]:
    """Bryson's rule: ``Q = diag(1 / x_max^2)``, ``R = 1 / u_max^2``.

    Parameters
    ----------
    limits : sequence of 5 floats
        The largest acceptable ``x`` [m], ``x_dot`` [m/s], ``phi`` [rad], ``phi_dot``
        [rad/s] and input (in the input's unit); ``inf`` leaves a state unweighted.

    Returns
    -------
    Q : ndarray, shape (4, 4)
    R : ndarray, shape (1, 1)

    Examples
    --------
    >>> Q, R = bryson([0.1, 1.0, 0.5, float("inf"), 2.0])
    >>> np.diag(Q).tolist(), R.tolist()
    ([100.0, 1.0, 4.0, 0.0], [[0.25]])
    """
    values = [float(v) for v in limits]
    if len(values) != 5:
        raise InputError(f"Bryson's rule needs 5 limits (x, x_dot, phi, phi_dot, input), "
                         f"got {len(values)}")
    names = (*STATES, "input")
    for name, v in zip(names, values, strict=True):
        if math.isnan(v) or not v > 0:
            raise InputError(f"Bryson limit of {name} must be > 0 (inf: unweighted), got {v!r}")
    if math.isinf(values[4]):
        raise InputError("Bryson limit of the input must be finite, got inf")
    q = [(1.0 / v) ** 2 for v in values[:4]]
    return np.diag(q), np.array([[(1.0 / values[4]) ** 2]])


def zoh(A: ArrayLike, B: ArrayLike, T_s: float) -> tuple[Array, Array]:
    """The zero-order-hold equivalent ``(A_d, B_d)`` at ``T_s`` [s] (the board holds its
    output over a sample): the matrix exponential of ``[[A, B], [0, 0]] T_s``."""
    import scipy.linalg

    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = A, B
    e = scipy.linalg.expm(big * T_s)
    return e[:n, :n], e[:n, n:]


def with_integrator(A: ArrayLike, B: ArrayLike, T_s: float | None = None
                    ) -> tuple[Array, Array]:
    """The model with one more state, the integral of the cart's position ``z`` [m s].

    Continuous (``T_s`` None): ``z' = x``. Discrete (``A``, ``B`` the ZOH model at
    ``T_s``): ``z[k+1] = z[k] + T_s x[k]``, the board's forward sum.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n = A.shape[0]
    Aa = np.zeros((n + 1, n + 1))
    Aa[:n, :n] = A
    if T_s is None:
        Aa[n, 0] = 1.0
    else:
        Aa[n, 0], Aa[n, n] = T_s, 1.0
    return Aa, np.vstack([B, np.zeros((1, B.shape[1]))])


def with_rod_zero(A: ArrayLike, B: ArrayLike, C: ArrayLike
                  ) -> tuple[Array, Array, Array, Array]:
    """The estimator's model with one more state: the error of the rod's zero [rad].

    The rod's calibration zero is the count read with the rod held upright by hand
    (ch. 17); an error ``b`` of it makes the encoder read ``phi + b``. As a state, a
    random walk ``b[k+1] = b[k] + w_b[k]`` read by the rod's row of ``C`` and not driven
    by the duty, it is observable (a rod truly at ``b`` would fall) and the filter learns
    it.

    Returns
    -------
    A_a, B_a, C_a : ndarray
        The model with ``b`` last.
    G : ndarray, shape (n + 1, 2)
        Process-noise inputs: the duty's column and ``w_b``'s.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float).reshape(-1, 1)
    C = np.asarray(C, dtype=float)
    n = A.shape[0]
    Aa = np.eye(n + 1)
    Aa[:n, :n] = A
    Ba = np.vstack([B, [[0.0]]])
    Ca = np.hstack([C, [[0.0], [1.0]]])
    G = np.zeros((n + 1, 2))
    G[:n, 0] = B[:, 0]
    G[n, 1] = 1.0
    return Aa, Ba, Ca, G


def lqr_gain(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike, *,
             discrete: bool = False) -> tuple[Array, NDArray[np.complex128]]:
    """The LQR gain ``K`` (``u = -K x``) and its closed-loop poles.

    Continuous: python-control's ``lqr`` minimising ``int x'Qx + u'Ru dt``; discrete
    (``A``, ``B`` of ``x[k+1] = A x[k] + B u[k]``): ``dlqr`` minimising the sum.

    Returns
    -------
    K : ndarray, shape (1, n)
    poles : ndarray of complex, shape (n,)
        Eigenvalues of ``A - B K`` (in ``s`` or in ``z``).
    """
    import control

    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    solve = control.dlqr if discrete else control.lqr
    try:
        K, _S, _E = solve(A, B, np.asarray(Q, dtype=float), np.atleast_2d(R).astype(float))
    except (ValueError, np.linalg.LinAlgError, control.ControlArgument) as exc:
        raise InputError(f"the LQR has no solution for these weights ({exc})") from None
    K = np.asarray(K, dtype=float)
    poles = np.linalg.eigvals(A - B @ K).astype(complex)
    # an LQR of a stabilisable plant is stabilising: a pole that is not means the Riccati
    # solve lost its accuracy (weights many decades apart), not a design to run
    worst = poles[np.argmax(np.abs(poles) if discrete else poles.real)]
    if not np.all(np.isfinite(K)) or (abs(worst) >= 1.0 if discrete else worst.real >= 0.0):
        raise InputError(f"the LQR for these weights is not stabilising (a closed-loop pole "
                         f"at {complex(worst):.4g}): the weights span too many decades for "
                         "the Riccati solve; bring Q and R closer")
    return K, poles


def measurement(params: RigParams) -> tuple[Array, Array]:
    """The encoders in SI units: ``C`` (``y = [x, phi] = C state``) and the quantisation.

    Returns
    -------
    C : ndarray, shape (2, 4)
    step : ndarray, shape (2,)
        One count of each encoder, ``Delta`` [m, rad]: ``1 / ticks_per_m`` and
        ``1 / ticks_per_rad`` (ch. 9); rounding to whole counts adds an error of variance
        ``Delta^2 / 12`` in each channel.
    """
    s = params.sensors
    C = np.zeros((2, 4))
    C[0, 0] = C[1, 2] = 1.0
    return C, np.array([1.0 / s.ticks_per_m, 1.0 / s.ticks_per_rad])


def kalman_gain(A: ArrayLike, G: ArrayLike, C: ArrayLike, QN: ArrayLike, RN: ArrayLike
                ) -> tuple[Array, Array, NDArray[np.complex128]]:
    """The steady-state Kalman filter in current-estimate form.

    For ``x[k+1] = A x[k] + B u[k] + G w[k]``, ``y[k] = C x[k] + v[k]`` with
    ``cov(w) = QN``, ``cov(v) = RN``, python-control's ``dlqe`` gives the predictor gain
    ``L_p`` and the prior covariance ``P`` (of ``x[k]`` given ``y`` up to ``k - 1``). The
    board's filter corrects with this sample's measurement::

        x_pred  = A x_hat[k-1] + B u[k-1]
        x_hat   = x_pred + M (y[k] - C x_pred),    M = P C' (C P C' + RN)^-1

    so that ``L_p = A M``.

    Returns
    -------
    M : ndarray, shape (n, p)
        The current-estimate (innovation) gain.
    P : ndarray, shape (n, n)
        Prior error covariance.
    poles : ndarray of complex, shape (n,)
        The estimator's poles, eigenvalues of ``A - L_p C = A (I - M C)``.
    """
    import control

    A, G, C = (np.asarray(v, dtype=float) for v in (A, G, C))
    RN = np.atleast_2d(np.asarray(RN, dtype=float))
    try:
        _Lp, P, _E = control.dlqe(A, G, C, np.atleast_2d(np.asarray(QN, dtype=float)), RN)
    except (ValueError, np.linalg.LinAlgError, control.ControlArgument) as exc:
        P = np.full_like(A, np.nan)
        cause = f"python-control: {exc}"
    else:
        P = np.asarray(P, dtype=float)
        cause = "its covariance is not finite"
    if not np.all(np.isfinite(P)):
        fastest = float(np.max(np.abs(np.linalg.eigvals(A))))
        raise InputError(f"the Kalman filter has no steady state for this model ({cause}): "
                         f"its fastest sampled pole is at |z| = {fastest:.4g}; a pole that far "
                         "outside the unit circle needs a shorter sample period (timing.T_s) "
                         "or a slower plant")
    M = np.linalg.solve(C @ P @ C.T + RN, C @ P).T
    return M, P, np.linalg.eigvals(A @ (np.eye(A.shape[0]) - M @ C)).astype(complex)


def estimator_model(params: RigParams, T_s: float, *, sigma_u: float, sigma_zero: float = 0.0,
                    measurement_std: ArrayLike | None = None
                    ) -> tuple[Array, Array, Array, Array, Array, Array]:
    """The Kalman filter's model: the ZOH duty model, its noises, the encoders in SI.

    ``x[k+1] = A x + B u + G w``, ``y = C x + v`` with ``cov(w) = QN``, ``cov(v) = RN``:
    ``w`` the process noise on the duty (std ``sigma_u``) and, with ``sigma_zero > 0``,
    the random walk of the rod's zero error (std ``sigma_zero`` [rad] per sample,
    :func:`with_rod_zero`); ``v`` the measurement noise, by default the quantisation's
    ``Delta / sqrt(12)`` in each channel (:func:`measurement`).

    Returns
    -------
    A, B, C, G, QN, RN : ndarray
    """
    for name, value, low in (("sigma_u", sigma_u, 0.0), ("sigma_zero", sigma_zero, None)):
        ok = not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(
            value) and (value > 0.0 if low is not None else value >= 0.0)
        if not ok:
            rule = "> 0 (duty)" if low is not None else ">= 0 (rad per sample)"
            raise InputError(f"{name} must be a finite number {rule}, got {value!r}")
    A, B = zoh(*input_model(params, "duty"), T_s)
    C, step = measurement(params)
    std = step / math.sqrt(12.0) if measurement_std is None else np.asarray(
        measurement_std, dtype=float).ravel()
    if std.shape != (2,) or not np.all(np.isfinite(std)) or not np.all(std > 0):
        raise InputError(f"measurement_std must be 2 finite numbers > 0 (m, rad), got "
                         f"{measurement_std!r}")
    if sigma_zero > 0.0:
        A, B, C, G = with_rod_zero(A, B, C)
        QN = np.diag([float(sigma_u) ** 2, float(sigma_zero) ** 2])
    else:
        G, QN = B, np.array([[float(sigma_u) ** 2]])
    return A, B, C, G, QN, np.diag(std**2)
