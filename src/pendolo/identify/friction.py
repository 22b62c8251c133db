"""The cart's viscous friction from a coast-down log (thesis ch. 6, 11).

The cart is pushed and let go with the motor's bridge disabled (or the belt off), so no
motor current flows and only friction decelerates it. The horizontal momentum of cart,
rotor and rod, ``p = (M_eff + m) x_dot + m L cos(theta) theta_dot``, then obeys
``dp/dt = -b_eff x_dot`` exactly (thesis ch. 6; the pivot friction is internal), with the
rotor reflected onto the cart (:func:`pendolo.physics.motor.effective_cartpole`)::

    M_tot = M + m + J_m (tau_m / r)^2,      b_eff = b + beta (tau_m / r)^2

``p = M_tot dx_c/dt`` with the centre of mass ``x_c = x + (m L / M_tot) sin(theta)``;
integrating twice from the first sample::

    x_c(t) - x_c(0) = v0 t - lambda * integral_0^t (x(s) - x(0)) ds,   lambda = b_eff / M_tot

linear in ``x_c(0), v0, lambda``: a linear least-squares fit, exact whatever the rod
does. With the rod hanging and still, ``x_c = x`` and this is the exponential
coast-down ``x(t) = x0 + v0 tau (1 - exp(-t / tau))``, ``tau = 1 / lambda``
(:func:`coast_position`): the rod is just the mass ``m`` on the cart. A push makes the
rod swing, and then fitting the exponential to ``x`` is wrong: a 9 degree swing of the
thesis' rod moves the cart by 6 mm and biases ``b`` by 30 to 80 % over a 1 s log (8 %
when the exponential is fitted to ``x_c``, since friction acts on ``x_dot``, not on
``dx_c/dt``). The log's ``phi_ticks`` give ``theta`` up to its zero; the fit takes the
midpoint of the swing as hanging.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pendolo.errors import InputError
from pendolo.identify.estimate import Estimate, covariance
from pendolo.params import RigParams
from pendolo.physics.motor import effective_cartpole, reflected_damping

__all__ = ["FrictionFit", "coast_down", "coast_position"]

Array = NDArray[np.float64]

MAX_TIME = 1e9
"""Largest time magnitude [s] :func:`coast_down` takes: above any log's
(:data:`pendolo.identify.logs.LIMITS`), far below where its sums of squares overflow."""

MAX_POSITION = 1e9
"""Largest position magnitude [m] :func:`coast_down` takes (a log's ``x_ticks`` reach
1e12 ticks, 1e7 m)."""


def coast_position(s: ArrayLike, x0: float, v0: float, lam: float) -> Array:
    """The exponential coast-down position [m].

    ``x0 + v0 (1 - exp(-lam s)) / lam``, and ``x0 + v0 s`` at ``lam = 0``.

    Parameters
    ----------
    s : array_like
        Time since the first sample [s].
    x0, v0 : float
        Position [m] and speed [m/s] at ``s = 0``.
    lam : float
        Decay rate ``b_eff / M_tot`` [1/s].
    """
    s_ = np.asarray(s, dtype=float)
    z = lam * s_
    # (1 - e^-z) / lam = s (1 - e^-z) / z, with its limit s at z = 0
    small = np.abs(z) < 1e-8
    g = np.where(small, s_ * (1.0 - z / 2.0), -np.expm1(-z) / np.where(small, 1.0, lam))
    result: Array = x0 + v0 * g
    return result


@dataclass(frozen=True)
class FrictionFit:
    """The cart's viscous friction from a coast-down."""

    b: Estimate
    """Cart viscous friction ``b`` [N s/m], the rotor's share removed."""
    tau: Estimate
    """Decay time ``M_tot / b_eff`` [s]."""
    v0: Estimate
    """Speed of the centre of mass at the first sample [m/s] (the cart's, rod still)."""
    M_total: float
    """Moving mass ``M + m + J_m (tau_m/r)^2`` assumed known [kg]."""
    b_rotor: float
    """Rotor friction seen at the cart, ``beta (tau_m/r)^2``, assumed known [N s/m]."""
    centre_of_mass: bool
    """Whether the fit used ``x_c`` (the log had the rod's angle)."""
    n: int
    """Number of samples."""
    dof: int
    """Residual degrees of freedom, ``n - 3``."""
    residual_rms: float
    """Root mean square of the fit's residuals [m]."""
    duration: float
    """Time spanned by the log [s]."""

    @property
    def warnings(self) -> list[str]:
        """What makes the estimate doubtful, in words."""
        out = []
        if self.b.value <= 0.0:
            out.append(f"no deceleration found (b = {self.b.value:.3g} N s/m): is the cart "
                       "still pushed in the log, or the rail tilted?")
        if self.duration < 0.05 * self.tau.value:
            out.append(f"the log spans {self.duration:.3g} s, under 5 % of tau = "
                       f"{self.tau.value:.3g} s: b rests on a small curvature; a tilt of "
                       "the rail would bias it (push both ways, compare)")
        return out

    def summary(self) -> dict[str, Any]:
        """The fit as plain JSON types."""
        return {
            "method": "friction",
            "estimates": {"b": self.b.as_dict()},
            "tau": self.tau.as_dict(),
            "v0": self.v0.as_dict(),
            "n_samples": self.n,
            "dof": self.dof,
            "duration_s": self.duration,
            "residual_rms_m": self.residual_rms,
            "centre_of_mass": self.centre_of_mass,
            "assumed": {"M_total": self.M_total, "b_rotor": self.b_rotor},
            "warnings": self.warnings,
        }


def _hanging(theta: Array) -> Array:
    """The rod's angle [rad] from the midpoint of its swing."""
    result: Array = theta - 0.5 * (np.max(theta) + np.min(theta))
    return result


def coast_down(t: ArrayLike, x: ArrayLike, params: RigParams, *,
               theta: ArrayLike | None = None) -> FrictionFit:
    """Estimate the cart's viscous friction ``b`` from a coast-down.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], increasing, n >= 4.
    x : array_like, shape (n,)
        Cart position [m], any zero.
    params : RigParams
        Known: ``M``, ``m``, ``L`` and the rotor's ``J_m``, ``beta``, ``tau_m``, ``r``.
    theta : array_like, shape (n,), optional
        Rod angle [rad], any zero, hanging; without it the rod is taken as still.

    Returns
    -------
    FrictionFit

    Raises
    ------
    InputError
        For a log that does not determine ``b``: a cart that never moves, or samples
        whose times or positions leave the decay rate undetermined.

    Notes
    -----
    The momentum balance of the module docstring, ``x_c = a + v0 s - lambda I(s)`` with
    ``I`` the running trapezoid integral of ``x - x(0)``, is solved by linear least
    squares; ``b = lambda M_tot - beta (tau_m/r)^2`` and ``se(b) = M_tot se(lambda)``.
    An error in ``M_tot`` scales ``b`` by the same fraction and is not in the interval.

    Examples
    --------
    >>> import numpy as np
    >>> from pendolo.params import preset
    >>> t = np.linspace(0.0, 1.0, 201)
    >>> x = coast_position(t, -0.1, 0.3, 0.1 / 0.674)      # thesis: b = 0.1, M + m
    >>> round(coast_down(t, x, preset()).b.value, 4)
    0.1
    """
    from scipy.integrate import cumulative_trapezoid

    t_ = np.asarray(t, dtype=float)
    x_ = np.asarray(x, dtype=float)
    if t_.ndim != 1 or t_.shape != x_.shape or t_.size < 4:
        raise InputError(f"t and x must have the same shape (n,) with n >= 4, got "
                         f"{t_.shape} and {x_.shape}")
    # bounded so that no sum of squares below overflows
    if not (np.all(np.abs(t_) <= MAX_TIME) and np.all(np.abs(x_) <= MAX_POSITION)):
        raise InputError(f"t must be within +-{MAX_TIME:g} s and x within "
                         f"+-{MAX_POSITION:g} m, every one finite")
    if np.any(np.diff(t_) <= 0.0):
        raise InputError("t must increase strictly")
    if np.ptp(x_) == 0.0:
        raise InputError(f"the cart must move in a coast-down, got x = {x_[0]:.6g} m in all "
                         f"{x_.size} samples: is the encoder connected, the push in the log?")
    cp = effective_cartpole(params)
    M_tot = cp.M + cp.m
    xc = x_
    if theta is not None:
        th = np.asarray(theta, dtype=float)
        if th.shape != t_.shape:
            raise InputError(f"theta must have the shape of t, {t_.shape}, got {th.shape}")
        xc = x_ + cp.m * cp.L / M_tot * np.sin(_hanging(th))    # x_c, the centre of mass
    s = t_ - t_[0]
    I = cumulative_trapezoid(x_ - x_[0], s, initial=0.0)       # integral of x - x(0)
    A = np.column_stack([np.ones_like(s), s, -I])               # x_c = a + v0 s - lam I
    coef, *_ = np.linalg.lstsq(A, xc, rcond=None)
    r = A @ coef - xc
    cov, dof = covariance(A, r)
    v0, lam = float(coef[1]), float(coef[2])
    se = np.sqrt(np.diag(cov))
    if not np.all(np.isfinite(se)):
        raise InputError(f"the log does not determine b: the decay rate's standard error is "
                         f"infinite ({x_.size} samples over {s[-1]:.3g} s, the cart moving "
                         f"{np.ptp(x_):.3g} m); log the coasting cart over more samples")
    b_rotor = reflected_damping(params.motor)
    # tau = 1/lambda, se(tau) = se(lambda)/lambda^2: Python floats give inf, not a warning
    tau = 1.0 / lam if lam != 0.0 else math.inf
    se_tau = float(se[2]) / lam / lam if lam != 0.0 else math.inf
    return FrictionFit(
        b=Estimate.linear("b", lam * M_tot - b_rotor, M_tot * se[2], dof, "N s/m"),
        tau=Estimate.linear("tau", tau, se_tau, dof, "s"),
        v0=Estimate.linear("v0", v0, se[1], dof, "m/s"),
        M_total=M_tot, b_rotor=b_rotor, centre_of_mass=theta is not None, n=t_.size,
        dof=dof, residual_rms=float(np.sqrt(np.mean(r**2))), duration=float(s[-1]))
