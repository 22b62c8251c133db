"""The steady-state Kalman filter for the quantised encoders, and the LQG it makes (ch. 21).

The board's model is the rig's ZOH model at ``T_s`` with the duty as input, and the
measurement the two encoder counts in SI units::

    x[k+1] = A x[k] + B (u[k] + w[k]),    var(w) = sigma_u^2          (process noise)
    y[k]   = [x, phi][k] + v[k],          var(v) = Delta^2 / 12 each   (quantisation)

with ``Delta`` one count (``1/ticks_per_m`` m, ``1/ticks_per_rad`` rad): rounding to a
whole count is an error uniform over one count. With ``sigma_zero > 0`` the model has a
fifth state, the error ``b`` of the rod's calibration zero (the rod held upright by hand,
ch. 17), a random walk ``b[k+1] = b[k] + w_b[k]`` read with the rod,
``y_phi = phi + b + v``: without it a zero error of one count (0.18 deg) leaves the cart
11 mm off centre for good, 55 mm per degree. The filter runs in current-estimate form,
correcting with this sample's counts before the duty is computed::

    x_pred = A x_hat[k-1] + B u[k-1]          (u: the applied, clamped duty)
    x_hat  = x_pred + M (y[k] - C x_pred)

``M = P C' (C P C' + R_v)^-1`` from the prior covariance ``P`` of python-control's
``dlqe`` (whose predictor gain is ``A M``). :func:`design_lqg` puts an
:class:`~pendolo.design.lqr.LQRDesign` behind it and gives the board's matrices
(:class:`~pendolo.controllers.lqg_file.LQGMatrices`), their closed-loop poles and the
margins with the loop broken at the plant input, estimator included.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pendolo.analysis.lq import estimator_model, kalman_gain
from pendolo.controllers.lqg_file import (
    BUILTIN_SIGMA_U,
    BUILTIN_SIGMA_ZERO,
    LQGMatrices,
    lqg_matrices,
)
from pendolo.design.lqr import LQRDesign, Margins, check_T_s, loop_margins, pole_list
from pendolo.errors import InputError
from pendolo.params import RigParams

__all__ = ["KalmanDesign", "LQGDesign", "design_kalman", "design_lqg", "lqg_loop"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class KalmanDesign:
    """The steady-state filter (module docstring).

    Attributes
    ----------
    T_s : float
        Sample period [s].
    A, B, C : ndarray
        The ZOH model (duty in) and the measurement matrix (x and phi); with the rod's
        zero error as a fifth state when ``sigma_zero > 0``.
    G, QN : ndarray
        Process-noise inputs and covariance.
    sigma_u : float
        Standard deviation of the process noise on the duty.
    sigma_zero : float
        Of the random walk of the rod's zero error per sample [rad]; 0: not modelled.
    measurement_std : ndarray, shape (2,)
        Of the cart and rod measurements [m, rad].
    M : ndarray, shape (n, 2)
        Current-estimate gain (``L`` in ``pendolo lqr --json``).
    L_predictor : ndarray, shape (n, 2)
        ``A M``, the gain of the predictor form (python-control's ``dlqe``).
    P, Z : ndarray, shape (n, n)
        Prior and posterior error covariances, ``Z = (I - M C) P``.
    poles : ndarray of complex
        The estimator's poles, eigenvalues of ``A (I - M C)``.
    """

    T_s: float
    A: Array
    B: Array
    C: Array
    G: Array
    QN: Array
    sigma_u: float
    sigma_zero: float
    measurement_std: Array
    M: Array
    L_predictor: Array
    P: Array
    Z: Array
    poles: NDArray[np.complex128]

    def as_dict(self) -> dict[str, Any]:
        return {"T_s": self.T_s, "sigma_u": self.sigma_u, "sigma_zero": self.sigma_zero,
                "measurement_std": self.measurement_std.tolist(), "L": self.M.tolist(),
                "L_predictor": self.L_predictor.tolist(),
                "estimate_std": np.sqrt(np.diag(self.Z)).tolist(),
                "poles": pole_list(self.poles)}


def design_kalman(params: RigParams, *, T_s: float | None = None,
                  sigma_u: float = BUILTIN_SIGMA_U, sigma_zero: float = BUILTIN_SIGMA_ZERO,
                  measurement_std: ArrayLike | None = None) -> KalmanDesign:
    """The steady-state Kalman filter of the rig's encoders (module docstring).

    Parameters
    ----------
    params : RigParams
        A rig with ``motor.L_a = 0``.
    T_s : float, optional
        Sample period [s]; default ``params.timing.T_s``.
    sigma_u : float
        Standard deviation of the process noise on the duty, > 0.
    sigma_zero : float
        Standard deviation per sample of the random walk of the rod's zero error [rad];
        > 0 adds that state to the model (:func:`pendolo.analysis.lq.with_rod_zero`),
        0 leaves the four states of the rig. Default: the built-in ``lqg``'s, 5e-6.
    measurement_std : array_like of 2 floats, optional
        Of the cart [m] and rod [rad] measurements; default one count over ``sqrt(12)``.

    Examples
    --------
    >>> from pendolo.params import preset
    >>> f = design_kalman(preset())
    >>> bool(np.all(np.abs(f.poles) < 1))
    True
    """
    T = check_T_s(params.timing.T_s if T_s is None else T_s)
    A, B, C, G, QN, RN = estimator_model(params, T, sigma_u=sigma_u, sigma_zero=sigma_zero,
                                         measurement_std=measurement_std)
    M, P, poles = kalman_gain(A, G, C, QN, RN)
    Z = (np.eye(A.shape[0]) - M @ C) @ P
    return KalmanDesign(T_s=T, A=A, B=B, C=C, G=G, QN=QN, sigma_u=float(sigma_u),
                        sigma_zero=float(sigma_zero), measurement_std=np.sqrt(np.diag(RN)),
                        M=M, L_predictor=A @ M, P=P, Z=Z, poles=poles)


def lqg_loop(A: ArrayLike, B: ArrayLike, C: ArrayLike, K: ArrayLike, M: ArrayLike,
             K_i: float = 0.0, T_s: float = 0.005, *,
             plant: tuple[ArrayLike, ArrayLike, ArrayLike] | None = None
             ) -> tuple[Array, Array, Array]:
    """The board's loop broken at the plant input, ``L(z)`` for ``1 + L = 0``.

    The law of :class:`~pendolo.controllers.lqg.LQGLaw` with the model ``A, B, C`` (which
    predicts from the law's own duty), on the plant ``xp[k+1] = A_p xp + B_p u_in``,
    ``y = C_p xp`` (``plant = (A_p, B_p, C_p)``; default the model's first four states,
    the rig without a rod zero error). With ``x_hat = H p + M y``, ``H = I - M C`` and
    ``p`` the prediction::

        u      = -K x_hat - K_i z
        p[k+1] = A x_hat + B u,     z[k+1] = z + T_s x_hat[0]

    ``L`` is ``-u`` as a function of ``u_in``; states ``(xp, p, z)``. ``K`` shorter than
    the model's state gets zeros for the remaining states.

    Returns
    -------
    A_l, B_l, C_l : ndarray
        The loop's state space (no feedthrough).
    """
    A, B, C, M = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (A, B, C, M))
    B = B.reshape(-1, 1)
    n = A.shape[0]
    K = np.asarray(K, dtype=float).ravel()
    K = np.concatenate([K, np.zeros(n - K.size)]).reshape(1, -1)
    if plant is None:
        plant = (A[:4, :4], B[:4], C[:, :4])
    A_p, B_p, C_p = (np.atleast_2d(np.asarray(v, dtype=float)) for v in plant)
    B_p = B_p.reshape(-1, 1)
    m = A_p.shape[0]
    H = np.eye(n) - M @ C
    e1 = np.zeros((1, n))
    e1[0, 0] = 1.0
    # x_hat = H p + (M C_p) xp;  u = -K x_hat - K_i z
    xhat_xp, xhat_p = M @ C_p, H
    u_xp, u_p, u_z = -K @ xhat_xp, -K @ xhat_p, np.array([[-K_i]])
    Al = np.zeros((m + n + 1, m + n + 1))
    Al[:m, :m] = A_p
    Al[m:m + n, :m] = A @ xhat_xp + B @ u_xp
    Al[m:m + n, m:m + n] = A @ xhat_p + B @ u_p
    Al[m:m + n, m + n:] = B @ u_z
    Al[m + n:, :m] = T_s * e1 @ xhat_xp
    Al[m + n:, m:m + n] = T_s * e1 @ xhat_p
    Al[m + n, m + n] = 1.0
    Bl = np.vstack([B_p, np.zeros((n + 1, 1))])
    Cl = -np.hstack([u_xp, u_p, u_z])
    if not K_i:                                   # drop the unused integrator
        Al, Bl, Cl = Al[:-1, :-1], Bl[:-1], Cl[:, :-1]
    return Al, Bl, Cl


@dataclass(frozen=True)
class LQGDesign:
    """An LQR carried to the board with the Kalman filter in front of it.

    Attributes
    ----------
    lqr : LQRDesign
    kalman : KalmanDesign
    matrices : LQGMatrices
        What the board runs (``pendolo lqr -o`` writes them).
    closed_loop_poles : ndarray of complex
        Of the sampled loop with the model as plant (state feedback and estimator).
    margins : Margins
        At the plant input, estimator included.
    """

    lqr: LQRDesign
    kalman: KalmanDesign
    matrices: LQGMatrices
    closed_loop_poles: NDArray[np.complex128]
    margins: Margins

    def as_dict(self) -> dict[str, Any]:
        return {"L": self.kalman.M.tolist(), "estimator": self.kalman.as_dict(),
                "closed_loop_poles_with_estimator": pole_list(self.closed_loop_poles),
                "margins_with_estimator": self.margins.as_dict()}


def design_lqg(params: RigParams, lqr: LQRDesign, kalman: KalmanDesign) -> LQGDesign:
    """The board's LQG from a state-feedback design and a filter (module docstring).

    A continuous ``lqr`` is run as it is at the filter's ``T_s`` (emulation); a discrete
    one must have been designed for the same ``T_s``.
    """
    if lqr.T_s is not None and abs(lqr.T_s - kalman.T_s) > 1e-12:
        raise InputError(f"the LQR was designed for T_s = {lqr.T_s!r} s and the filter for "
                         f"{kalman.T_s!r} s")
    design = {"input": lqr.input, "discrete": lqr.discrete, "Q": np.diag(lqr.Q).tolist(),
              "R": float(lqr.R[0, 0]), "K_input": lqr.K.tolist(),
              "K_i_input": lqr.K_i, "sigma_u": kalman.sigma_u,
              "sigma_zero": kalman.sigma_zero,
              "measurement_std": kalman.measurement_std.tolist()}
    matrices = lqg_matrices(params, lqr.K_duty, K_i=lqr.K_i_duty or 0.0, T_s=kalman.T_s,
                            sigma_u=kalman.sigma_u, sigma_zero=kalman.sigma_zero,
                            measurement_std=kalman.measurement_std, design=design)
    poles = matrices.closed_loop_poles()
    matrices.design["closed_loop_poles"] = pole_list(poles)
    Al, Bl, Cl = lqg_loop(kalman.A, kalman.B, kalman.C, lqr.K_duty, kalman.M,
                          lqr.K_i_duty or 0.0, kalman.T_s)
    margins = loop_margins(Al, Bl, Cl, dt=kalman.T_s)
    return LQGDesign(lqr=lqr, kalman=kalman, matrices=matrices, closed_loop_poles=poles,
                     margins=margins)
