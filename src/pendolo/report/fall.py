"""The mass-distribution argument of ch. 15: how fast a rod falls.

A rod of length ``d`` hinged at its lower end on a fixed pivot, let go at rest at
``alpha_0`` from upright, obeys ``alpha_dd = w2(d) sin(alpha)`` with

- a uniform rod: torque ``m g (d/2) sin(alpha)``, inertia about the end ``m d^2 / 3``,
  so ``w2 = 3 g / (2 d)``;
- all the mass at the tip: torque ``m g d sin(alpha)``, inertia ``m d^2``, ``w2 = g / d``;
- the thesis' formula mixes the two (tip torque, rod inertia), ``w2 = 3 g / d``
  (an erratum, docs/thesis.md; its conclusion holds).

The fall time, from ``alpha_0`` to ``alpha_end``, is found by integrating the equation
with ``scipy.integrate.solve_ivp`` and a terminal event at ``alpha = alpha_end``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pendolo.errors import InputError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["MODELS", "FallTimes", "fall_time", "fall_times", "plot_fall_times"]

Array = NDArray[np.float64]

MODELS: dict[str, tuple[float, str]] = {
    "uniform": (1.5, "uniform rod: alpha_dd = (3 g / (2 d)) sin(alpha)"),
    "tip": (1.0, "mass at the tip: alpha_dd = (g / d) sin(alpha)"),
    "thesis": (3.0, "the thesis' formula: alpha_dd = 3 (g / d) sin(alpha)"),
}
"""Each model's ``w2 d / g`` and its equation."""


def fall_time(w2: float, alpha0: float, alpha_end: float) -> float:
    """Fall time of ``alpha_dd = w2 sin(alpha)`` between two angles.

    The rod starts at rest at ``alpha0``; the time is when it reaches ``alpha_end``.

    Parameters
    ----------
    w2 : float
        The coefficient [1/s^2], > 0.
    alpha0, alpha_end : float
        Start and end angles from upright [rad], ``0 < alpha0 < alpha_end < pi``.

    Returns
    -------
    float
        [s], from ``solve_ivp`` (DOP853, rtol 1e-10) stopped by a terminal event.

    Examples
    --------
    >>> round(fall_time(9.81 / 0.5, math.radians(1), math.radians(30)), 3)
    0.926
    """
    from scipy.integrate import solve_ivp

    if not (math.isfinite(w2) and w2 > 0):
        raise InputError(f"w2 must be > 0 1/s^2, got {w2!r}")
    if not 0.0 < alpha0 < alpha_end < math.pi:
        raise InputError(f"angles must satisfy 0 < alpha0 < alpha_end < pi rad, got "
                         f"alpha0 = {alpha0!r}, alpha_end = {alpha_end!r}")

    def rhs(t: float, y: Array) -> list[float]:
        return [y[1], w2 * math.sin(y[0])]

    def reached(t: float, y: Array) -> float:
        return float(y[0] - alpha_end)

    reached.terminal = True  # type: ignore[attr-defined]
    reached.direction = 1.0  # type: ignore[attr-defined]
    # the fall is slower than the linear one, which takes acosh(alpha_end/alpha0)/sqrt(w2)
    horizon = 10.0 * (math.acosh(alpha_end / alpha0) + 10.0) / math.sqrt(w2)
    sol = solve_ivp(rhs, (0.0, horizon), [alpha0, 0.0], method="DOP853", rtol=1e-10,
                    atol=1e-12, events=reached)
    if not sol.t_events[0].size:
        raise RuntimeError(f"the rod did not reach {alpha_end!r} rad within {horizon:g} s")
    return float(sol.t_events[0][0])


@dataclass(frozen=True)
class FallTimes:
    """Fall times against rod length for each model of :data:`MODELS`."""

    lengths: Array
    """Rod lengths d [m]."""
    times: dict[str, Array]
    """Fall time [s] per model, one per length."""
    alpha0_deg: float
    alpha_end_deg: float
    g: float

    def plot(self, *, mark_length: float | None = None) -> tuple[Figure, Axes]:
        """Fall time against length; see :func:`plot_fall_times`."""
        return plot_fall_times(self, mark_length=mark_length)


def fall_times(lengths: ArrayLike, *, g: float = 9.81, alpha0_deg: float = 1.0,
               alpha_end_deg: float = 30.0,
               models: tuple[str, ...] = ("uniform", "tip", "thesis")) -> FallTimes:
    """Fall times over rod lengths, for each model.

    Parameters
    ----------
    lengths : array_like
        Rod lengths d [m], > 0.
    g : float
        Gravity [m/s^2].
    alpha0_deg, alpha_end_deg : float
        Start and end tilt from upright [deg].
    models : tuple of str
        Keys of :data:`MODELS`.

    Returns
    -------
    FallTimes
    """
    d = np.atleast_1d(np.asarray(lengths, dtype=float))
    if not np.all(np.isfinite(d) & (d > 0)):
        raise InputError(f"lengths must be > 0 m, got {d.tolist()!r}")
    unknown = [k for k in models if k not in MODELS]
    if unknown:
        raise InputError(f"unknown model {unknown[0]!r}; expected one of {', '.join(MODELS)}")
    a0, a1 = math.radians(alpha0_deg), math.radians(alpha_end_deg)
    times = {k: np.array([fall_time(MODELS[k][0] * g / di, a0, a1) for di in d])
             for k in models}
    return FallTimes(d, times, alpha0_deg, alpha_end_deg, g)


def plot_fall_times(result: FallTimes, *, mark_length: float | None = None
                    ) -> tuple[Figure, Axes]:
    """Fall time against rod length: uniform rod and tip mass.

    Parameters
    ----------
    result : FallTimes
    mark_length : float, optional
        A rod length to mark with a vertical line (the rig's 2L).

    Returns
    -------
    fig, ax
    """
    from pendolo.viz.plots import new_figure

    fig, ax = new_figure(1, height=3.4, width=8.0)
    styles = {"uniform": ("tab:blue", "-"), "tip": ("tab:red", "-")}
    for key, (color, ls) in styles.items():
        if key in result.times:
            ax.plot(result.lengths, result.times[key], color=color, ls=ls,
                    label=MODELS[key][1])
    if mark_length is not None:
        ax.axvline(mark_length, color="0.4", ls=":", label=f"this rig's rod, {mark_length:g} m")
    ax.set_xlabel("rod length d [m]")
    ax.set_ylabel("fall time [s]")
    ax.set_xlim(0.0, float(result.lengths.max()) * 1.02)
    ax.set_ylim(0.0, None)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(f"Time to fall from {result.alpha0_deg:g} to {result.alpha_end_deg:g} degrees "
                 f"from upright, pivot fixed (g = {result.g:g} m/s^2)")
    return fig, ax
