"""The motor constant from steady-state speed samples (thesis ch. 9).

The thesis measures ``K = K_e = K_m`` from 60 samples of the no-load speed at 1 s
intervals with ``V_a = 23.7 V``: mean 41.253 rev/s, ``Omega_0 = 259.201 rad/s``,
``K_e = V_a / Omega_0 = 0.091 V s/rad`` (0.09143). The final-value theorem on
``Omega/V_a`` gives the steady state (:func:`pendolo.physics.motor.steady_state_speed`)::

    Omega_0 = K V_a / (K^2 + R_a beta)

so with known ``R_a`` and rotor friction ``beta`` the constant solves::

    K^2 - rho K + R_a beta = 0,      rho = V_a / Omega_0
    K = (rho + sqrt(rho^2 - 4 R_a beta)) / 2

the root that tends to ``rho`` as ``beta -> 0`` (the other, ``R_a beta / rho``, is a
motor whose friction absorbs almost all its torque). With ``beta = 0``, ``K = rho``.

Since ``rho / 2 <= K <= rho``, a sample with ``V_a / Omega`` above twice the largest
motor constant of :class:`~pendolo.params.MotorParams` (:data:`MAX_RATIO`) has no motor
constant in range: a speed column in the wrong unit, or a motor that did not turn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pendolo.errors import InputError
from pendolo.identify.estimate import Estimate, t_quantile
from pendolo.params import MotorParams

__all__ = ["K_MAX", "MAX_RATIO", "MAX_SPEED", "MAX_VOLTAGE", "MotorFit", "k_from_ratio",
           "motor_constant"]

MAX_SPEED = 1e6
"""Largest speed magnitude [rad/s] of a sample (a log's ``omega``, :mod:`~.logs`)."""

MAX_VOLTAGE = 1e4
"""Largest armature voltage magnitude [V]: a log's ``V_a`` and ``--voltage``."""

K_MAX: float = next(f.metadata["hi"] for f in fields(MotorParams) if f.name == "K")
"""Largest motor constant [V s/rad] of :class:`~pendolo.params.MotorParams`: 10."""

MAX_RATIO = 2.0 * K_MAX
"""Largest ``V_a / Omega`` [V s/rad] a motor constant in range gives (``K >= rho / 2``)."""


def k_from_ratio(rho: float, R_a: float, beta: float) -> float:
    """The motor constant [V s/rad] of ``rho = V_a / Omega_0``.

    The larger root of ``K^2 - rho K + R_a beta = 0``.

    Examples
    --------
    >>> round(k_from_ratio(23.7 / 259.201, 24.9, 0.0), 5)        # thesis ch. 9
    0.09143
    """
    disc = rho * rho - 4.0 * R_a * beta                 # no OverflowError, unlike rho**2
    if not (math.isfinite(rho) and rho > 0.0 and math.isfinite(disc)):
        raise InputError(f"V_a/Omega_0 must be a finite number > 0 V s/rad with a finite "
                         f"square, got {rho!r}")
    if disc < 0.0:
        raise InputError(f"V_a/Omega_0 = {rho:.6g} V s/rad must be >= 2 sqrt(R_a beta) = "
                         f"{2.0 * math.sqrt(R_a * beta):.6g} V s/rad for a motor constant to "
                         f"exist (R_a = {R_a:g} Ohm, beta = {beta:g} N m s/rad)")
    return (rho + math.sqrt(disc)) / 2.0


@dataclass(frozen=True)
class MotorFit:
    """The motor constant estimated from steady-state speeds."""

    K: Estimate
    """Motor constant ``K = K_e = K_m`` [V s/rad]."""
    ratio: Estimate
    """``V_a / Omega_0`` [V s/rad], the mean of the per-sample ratios."""
    n: int
    """Number of samples."""
    mean_omega: float
    """Mean speed ``Omega_0`` [rad/s]."""
    sd_omega: float
    """Sample standard deviation of the speed [rad/s]."""
    mean_V_a: float
    """Mean armature voltage [V]."""
    R_a: float
    """Armature resistance assumed known [Ohm]."""
    beta: float
    """Rotor friction assumed known [N m s/rad]."""

    def summary(self) -> dict[str, Any]:
        """The fit as plain JSON types."""
        return {
            "method": "motor",
            "estimates": {"K": self.K.as_dict()},
            "ratio_V_a_over_omega": self.ratio.as_dict(),
            "n_samples": self.n,
            "dof": self.n - 1,
            "mean_omega_rad_s": self.mean_omega,
            "mean_rev_per_s": self.mean_omega / (2.0 * math.pi),
            "sd_omega_rad_s": self.sd_omega,
            "mean_V_a_V": self.mean_V_a,
            "assumed": {"R_a": self.R_a, "beta": self.beta},
        }


def motor_constant(omega: ArrayLike, V_a: ArrayLike, *, R_a: float,
                   beta: float = 0.0) -> MotorFit:
    """Estimate K from steady-state speed samples (ch. 9).

    Parameters
    ----------
    omega : array_like, shape (n,)
        Steady-state rotor speeds [rad/s], n >= 2, of the sign of ``V_a``.
    V_a : array_like, shape (n,) or scalar
        Armature voltage of each sample [V].
    R_a : float
        Armature resistance [Ohm], assumed known (only ``R_a beta`` matters).
    beta : float
        Rotor viscous friction [N m s/rad], assumed known; 0 reproduces the thesis.

    Returns
    -------
    MotorFit

    Notes
    -----
    Each sample gives a ratio ``rho_i = V_a,i / omega_i``; their mean ``rho`` has the
    standard error ``s_rho / sqrt(n)`` and the t interval with ``n - 1`` degrees of
    freedom. ``K(rho)`` is increasing, so the interval of ``K`` is the interval of
    ``rho`` mapped through it, and ``se(K) = se(rho) dK/drho`` with
    ``dK/drho = K / sqrt(rho^2 - 4 R_a beta)`` (at the double root ``rho^2 = 4 R_a beta``,
    where it is infinite, the one-sided ``K(rho + se) - K``). A constant voltage error ``dV/V``
    (the voltmeter's) shifts ``K`` by the same fraction and is not in the interval.

    Examples
    --------
    >>> import numpy as np
    >>> fit = motor_constant(np.full(60, 259.201), 23.7, R_a=24.9)
    >>> round(fit.K.value, 5), round(fit.K.se, 12)
    (0.09143, 0.0)
    """
    w = np.asarray(omega, dtype=float)
    V = np.broadcast_to(np.asarray(V_a, dtype=float), w.shape)
    if w.ndim != 1 or w.size < 2:
        raise InputError(f"omega must hold >= 2 samples, got shape {w.shape}")
    w_max, V_max = MAX_SPEED, MAX_VOLTAGE
    if not (np.all(np.abs(w) <= w_max) and np.all(np.abs(V) <= V_max)):   # nan fails too
        raise InputError(f"omega must be finite and within +-{w_max:g} rad/s, V_a within "
                         f"+-{V_max:g} V")
    opposite = (w == 0.0) | (V == 0.0) | (np.signbit(w) != np.signbit(V))
    if np.any(opposite):
        i = int(np.argmax(opposite))
        raise InputError(f"sample {i}: omega must be nonzero and of the sign of V_a, got "
                         f"omega = {w[i]!r} rad/s at V_a = {V[i]!r} V")
    slow = np.abs(V) > MAX_RATIO * np.abs(w)            # V_a / omega, without overflow
    if np.any(slow):
        i = int(np.argmax(slow))
        raise InputError(f"sample {i}: V_a/omega must be <= {MAX_RATIO:g} V s/rad (twice "
                         f"the largest motor.K, {K_MAX:g} V s/rad), got omega = {w[i]!r} "
                         f"rad/s at V_a = {V[i]!r} V")
    for name, value in (("R_a", R_a), ("beta", beta)):
        if not (math.isfinite(value) and value >= 0.0):
            raise InputError(f"{name} must be >= 0, got {value!r}")
    n = w.size
    rho_i = V / w                                            # V_a / Omega per sample
    rho = float(np.mean(rho_i))
    se_rho = float(np.std(rho_i, ddof=1) / math.sqrt(n))
    half = t_quantile(n - 1) * se_rho
    K = k_from_ratio(rho, R_a, beta)
    root = math.sqrt(rho * rho - 4.0 * R_a * beta)
    if se_rho == 0.0:                                        # identical samples
        se_K = 0.0
    elif root > 0.0:
        se_K = K / root * se_rho                             # dK/drho se(rho)
    else:                                                    # the double root: dK/drho = inf
        se_K = k_from_ratio(rho + se_rho, R_a, beta) - K
    lo = k_from_ratio(max(rho - half, 2.0 * math.sqrt(R_a * beta)), R_a, beta)
    K_est = Estimate("K", K, se_K, (lo, k_from_ratio(rho + half, R_a, beta)), "V s/rad")
    return MotorFit(K=K_est,
                    ratio=Estimate("V_a/Omega", rho, se_rho, (rho - half, rho + half),
                                   "V s/rad"),
                    n=n, mean_omega=float(np.mean(w)), sd_omega=float(np.std(w, ddof=1)),
                    mean_V_a=float(np.mean(V)), R_a=float(R_a), beta=float(beta))
