"""The linear-quadratic regulator of the rig (thesis ch. 19, 21): gains, poles, margins.

``u = -K x`` on the states ``x, x_dot, phi, phi_dot`` [m, m/s, rad, rad/s] (pendolo's
signs: ``phi`` positive with the rod's top to the left, ``u`` positive pushing right),
minimising ``int x'Qx + u'Ru dt`` (continuous) or the sum over samples of the ZOH model at
``T_s`` (discrete) with python-control's ``lqr``/``dlqr``. The input is the force on the
cart [N], the armature voltage [V] or the PWM duty [1]; the force model is the
cart-pendulum without the motor's back-EMF damping, which the duty and voltage models hold
(:mod:`pendolo.analysis.lq`, docs/control.md). Every design also gives ``K_duty``, the
same law as the duty gain the board applies.

The weights are a diagonal ``Q`` and a scalar ``R``, or Bryson's rule from the largest
acceptable state and input (``Q = diag(1/x_max^2)``, ``R = 1/u_max^2``). Without either,
the built-in ``lqg`` limits (:data:`pendolo.controllers.lqg_file.BUILTIN_BRYSON`), with
the duty limit 1 in the input's unit (``V_max`` volts, the stall force ``a`` newtons).

Margins
-------
With the loop broken at the plant input, ``L = K (sI - A)^-1 B`` (or in ``z``), closed by
``1 + L = 0``. :func:`loop_margins` reads them off the frequency response evaluated from
the state space (accurate in ``z`` at a few ms, where polynomials are not):
the real-axis crossings give the critical gains, the stable range of a gain factor on the
loop around 1 (``gain_low``, ``gain_high``); the unit-circle crossings give the phase
margin and the delay margin (``pm / omega_c``, the smallest over the crossings). A
continuous LQR keeps ``gain_low <= 1/2`` and a phase margin of at least 60 degrees.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pendolo.analysis.lq import (
    INPUT_UNITS,
    bryson,
    check_input,
    force_law,
    input_model,
    lqr_gain,
    to_duty,
    with_integrator,
    zoh,
)
from pendolo.controllers.lqg_file import BUILTIN_BRYSON
from pendolo.errors import InputError
from pendolo.params import RigParams

__all__ = ["LQRDesign", "Margins", "bryson_weights", "design_lqr", "loop_margins",
           "pole_list"]

Array = NDArray[np.float64]

bryson_weights = bryson
"""Bryson's rule (:func:`pendolo.analysis.lq.bryson`)."""


def pole_list(poles: ArrayLike) -> list[list[float]]:
    """Roots as ``[re, im]`` pairs, by decreasing real part (as ``pendolo model --json``)."""
    roots = sorted(np.atleast_1d(np.asarray(poles, dtype=complex)),
                   key=lambda z: (-z.real, -z.imag))
    return [[float(z.real), float(z.imag)] for z in roots]


# ---------------------------------------------------------------------------- margins

@dataclass(frozen=True)
class Margins:
    """Stability margins of a SISO loop ``L`` closed by ``1 + L = 0``.

    Attributes
    ----------
    stable : bool
        Whether the loop is stable as it is (gain factor 1).
    gain_low, gain_high : float or None
        The loop stays stable for gain factors in ``(gain_low, gain_high)``; ``None``:
        no limit found on that side (down to 0, up to infinity).
    phase_margin_deg : float or None
        The smallest phase margin over the gain crossovers; ``None`` without crossover.
    crossover_rad_s : float or None
        The crossover frequency of that margin [rad/s].
    delay_margin_s : float or None
        The smallest extra delay that destabilises the loop [s], ``min pm / omega_c``.
    dt : float or None
        Sample period of a loop in ``z`` [s].
    """

    stable: bool
    gain_low: float | None
    gain_high: float | None
    phase_margin_deg: float | None
    crossover_rad_s: float | None
    delay_margin_s: float | None
    dt: float | None = None

    def as_dict(self) -> dict[str, Any]:
        def db(k: float | None) -> float | None:
            return None if k is None else 20.0 * math.log10(k)

        out = {"stable": self.stable, "gain_margin_low": self.gain_low,
               "gain_margin_low_db": db(self.gain_low), "gain_margin_high": self.gain_high,
               "gain_margin_high_db": db(self.gain_high),
               "phase_margin_deg": self.phase_margin_deg,
               "crossover_rad_s": self.crossover_rad_s, "delay_margin_s": self.delay_margin_s}
        if self.dt is not None:
            out["delay_margin_samples"] = (None if self.delay_margin_s is None
                                           else self.delay_margin_s / self.dt)
        return out


def _response(A: Array, B: Array, C: Array, D: float, dt: float | None,
              w: Array) -> NDArray[np.complex128]:
    """``L`` at the frequencies ``w`` [rad/s], from the state space."""
    s = np.exp(1j * w * dt) if dt is not None else 1j * w
    n = A.shape[0]
    lhs = s[:, None, None] * np.eye(n) - A[None, :, :]
    x = np.linalg.solve(lhs, np.broadcast_to(B, (w.size, n, 1)))
    return np.asarray((C[None, :, :] @ x)[:, 0, 0] + D, dtype=complex)


def closed_loop_stable(A: ArrayLike, B: ArrayLike, C: ArrayLike, D: float = 0.0, *,
                       gain: float = 1.0, dt: float | None = None) -> bool:
    """Whether ``1 + gain L = 0`` is stable (eigenvalues of the closed loop)."""
    A, B, C = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (A, B, C))
    Acl = A - gain * B @ C / (1.0 + gain * D)
    eig = np.linalg.eigvals(Acl)
    return bool(np.all(np.abs(eig) < 1.0) if dt is not None else np.all(eig.real < 0.0))


def loop_margins(A: ArrayLike, B: ArrayLike, C: ArrayLike, D: float = 0.0, *,
                 dt: float | None = None, w_min: float = 1e-3,
                 points: int = 4000) -> Margins:
    """Gain, phase and delay margins of ``L = C (sI - A)^-1 B + D`` (module docstring).

    Parameters
    ----------
    A, B, C, D : array_like
        A SISO state space of the loop, ``B`` one column, ``C`` one row.
    dt : float, optional
        Sample period of a loop in ``z`` [s]; the response is then evaluated up to
        ``pi / dt``.
    w_min : float
        Lowest frequency looked at [rad/s] (``omega = 0`` is looked at too when finite).
    points : int
        Log-spaced grid points; every crossing is refined by Brent's method.
    """
    from scipy.optimize import brentq

    A, B, C = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (A, B, C))
    D = float(D)
    eig = np.linalg.eigvals(A)
    w_max = math.pi / dt if dt is not None else 100.0 * max(1.0, float(np.max(np.abs(eig))))
    w = np.logspace(math.log10(w_min), math.log10(w_max), points)

    def L(x: float) -> complex:
        return complex(_response(A, B, C, D, dt, np.array([x]))[0])

    resp = _response(A, B, C, D, dt, w)
    critical: list[float] = []
    real_points = []
    for k in np.flatnonzero(np.sign(resp.imag[:-1]) * np.sign(resp.imag[1:]) < 0):
        real_points.append(L(brentq(lambda x: L(x).imag, w[k], w[k + 1], xtol=1e-12)).real)
    origin = 1.0 if dt is not None else 0.0                   # omega = 0: z = 1 or s = 0
    if np.all(np.abs(eig - origin) > 1e-9):
        real_points.append(L(0.0).real)
    if dt is not None:
        real_points.append(L(w_max).real)                     # z = -1
    critical = sorted(-1.0 / re for re in real_points if re < 0.0)
    below = [k for k in critical if k < 1.0]
    above = [k for k in critical if k > 1.0]
    mag = np.log(np.abs(resp))
    best: tuple[float, float] | None = None
    delay: float | None = None
    for k in np.flatnonzero(np.sign(mag[:-1]) * np.sign(mag[1:]) < 0):
        wc = brentq(lambda x: math.log(abs(L(x))), w[k], w[k + 1], xtol=1e-12)
        pm = (math.degrees(np.angle(L(wc))) + 360.0) % 360.0 - 180.0
        if best is None or pm < best[0]:
            best = (pm, wc)
        if pm > 0.0:
            delay = min(delay or math.inf, math.radians(pm) / wc)
    return Margins(stable=closed_loop_stable(A, B, C, D, dt=dt),
                   gain_low=max(below) if below else None,
                   gain_high=min(above) if above else None,
                   phase_margin_deg=None if best is None else best[0],
                   crossover_rad_s=None if best is None else best[1],
                   delay_margin_s=delay, dt=dt)


# ---------------------------------------------------------------------------- the LQR

@dataclass(frozen=True)
class LQRDesign:
    """One LQR design (module docstring).

    Attributes
    ----------
    input : str
        ``force``, ``voltage`` or ``duty``.
    discrete : bool
    T_s : float or None
        Sample period of a discrete design [s]; ``None`` for a continuous one.
    Q, R : ndarray
        The weights (``Q`` 4 x 4, or 5 x 5 with the integral of ``x`` last).
    K : ndarray, shape (4,)
        ``u = -K x - K_i z`` in the input's unit per SI state.
    K_i : float or None
        Gain on ``z``, the integral of ``x`` [unit per m s]; ``None`` without integral.
    K_duty : ndarray, shape (4,)
        The same law as a duty gain (what the board applies); ``K_i_duty`` likewise.
    K_i_duty : float or None
    A, B : ndarray
        The design model (continuous, or ZOH at ``T_s``; with the integrator if any).
    closed_loop_poles : ndarray of complex
        Eigenvalues of ``A - B K`` (in ``s`` or ``z``).
    margins : Margins
        At the plant input.
    """

    input: str
    discrete: bool
    T_s: float | None
    Q: Array
    R: Array
    K: Array
    K_i: float | None
    K_duty: Array
    K_i_duty: float | None
    A: Array
    B: Array
    closed_loop_poles: NDArray[np.complex128]
    margins: Margins

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON types: the gains, the poles as ``[re, im]``, the margins."""
        return {"input": self.input, "unit": INPUT_UNITS[self.input],
                "discrete": self.discrete, "T_s": self.T_s,
                "Q": np.diag(self.Q).tolist(), "R": float(self.R[0, 0]),
                "K": self.K.tolist(), "K_i": self.K_i, "K_duty": self.K_duty.tolist(),
                "K_i_duty": self.K_i_duty,
                "closed_loop_poles": pole_list(self.closed_loop_poles),
                "margins": self.margins.as_dict()}


def _weights(input: str, params: RigParams, q: Sequence[float] | None, r: float | None,
             bryson_limits: Sequence[float] | None) -> tuple[Array, Array]:
    if bryson_limits is not None:
        if q is not None or r is not None:
            raise InputError("give the weights either as q (and r) or by Bryson's rule, "
                             "not both")
        return bryson(bryson_limits)
    if q is None:
        if r is not None:
            raise InputError("r needs q (the state weights) too")
        unit = {"duty": 1.0, "voltage": params.motor.V_max}.get(input)
        u_max = force_law(params)[0] if unit is None else unit
        return bryson([*BUILTIN_BRYSON[:4], BUILTIN_BRYSON[4] * u_max])
    values = [float(v) for v in q]
    if len(values) != 4 or not all(math.isfinite(v) and v >= 0.0 for v in values):
        raise InputError(f"q must be 4 finite numbers >= 0 (x, x_dot, phi, phi_dot), "
                         f"got {list(q)!r}")
    r = 1.0 if r is None else float(r)
    if not (math.isfinite(r) and r > 0.0):
        raise InputError(f"r must be a finite number > 0, got {r!r}")
    return np.diag(values), np.array([[r]])


def check_T_s(T_s: Any) -> float:
    """A sample period in (0, 1] s, else an InputError."""
    if isinstance(T_s, bool) or not isinstance(T_s, (int, float)) or not (
            math.isfinite(T_s) and 0.0 < T_s <= 1.0):
        raise InputError(f"T_s must be a number in (0, 1] s, got {T_s!r}")
    return float(T_s)


def design_lqr(params: RigParams, *, input: str = "duty", q: Sequence[float] | None = None,
               r: float | None = None, bryson: Sequence[float] | None = None,
               discrete: bool = False, T_s: float | None = None,
               integral: float = 0.0) -> LQRDesign:
    """The LQR of the rig about upright for one input (module docstring).

    Parameters
    ----------
    params : RigParams
        A rig with ``motor.L_a = 0``.
    input : {"force", "voltage", "duty"}
    q : sequence of 4 floats, optional
        Diagonal of ``Q`` (x, x_dot, phi, phi_dot) [1/m^2, s^2/m^2, 1/rad^2, s^2/rad^2].
    r : float, optional
        ``R`` [1/unit^2]; default 1 with ``q``.
    bryson : sequence of 5 floats, optional
        Largest acceptable x, x_dot, phi, phi_dot and input, instead of ``q`` and ``r``.
    discrete : bool
        Design on the ZOH model at ``T_s`` (``dlqr``) instead of in continuous time.
    T_s : float, optional
        Sample period of a discrete design [s]; default ``params.timing.T_s``.
    integral : float
        Weight on ``z``, the integral of ``x`` [1/(m s)^2]; 0 (default) for no integral
        action.

    Returns
    -------
    LQRDesign

    Examples
    --------
    >>> from pendolo.params import preset
    >>> d = design_lqr(preset(), input="force", q=[1, 0, 1, 0], r=1)
    >>> [round(float(k), 3) for k in d.K]
    [-1.0, -1.619, 17.874, 3.138]
    """
    input = check_input(input)
    Q, R = _weights(input, params, q, r, bryson)
    if T_s is not None and not discrete:
        raise InputError("T_s is the sample period of a discrete design: give discrete too")
    T = check_T_s(params.timing.T_s if T_s is None else T_s) if discrete else None
    if not (math.isfinite(integral) and integral >= 0.0):
        raise InputError(f"integral must be a finite weight >= 0, got {integral!r}")
    A, B = input_model(params, input)
    if T is not None:
        A, B = zoh(A, B, T)
    if integral > 0.0:
        A, B = with_integrator(A, B, T)
        Q = np.diag([*np.diag(Q), integral])
    K, poles = lqr_gain(A, B, Q, R, discrete=discrete)
    margins = loop_margins(A, B, K, dt=T)
    K = K.ravel()
    K_duty = to_duty(K, input, params)
    with_z = integral > 0.0
    return LQRDesign(input=input, discrete=discrete, T_s=T, Q=Q, R=R, K=K[:4],
                     K_i=float(K[4]) if with_z else None, K_duty=K_duty[:4],
                     K_i_duty=float(K_duty[4]) if with_z else None, A=A, B=B,
                     closed_loop_poles=poles, margins=margins)
