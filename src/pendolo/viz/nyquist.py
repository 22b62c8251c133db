"""Nyquist plots of the cascade's loops: the whole curve and a zoom near -1 (ch. 14-15).

Every function returns its figure and axes and draws nothing else; new figures are built
outside pyplot on an Agg canvas (:mod:`pendolo.viz.canvas`), so the user's matplotlib
backend is left alone. Save one with :func:`pendolo.viz.canvas.figure_png`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from pendolo.viz.canvas import subplots

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from pendolo.design.nyquist import NyquistResult

__all__ = ["axis_labels", "plot_loops", "plot_nyquist"]

BRANCH_COLOR = "tab:blue"
CRITICAL_COLOR = "tab:red"


def _subplots(nrows: int, ncols: int, *, width: float, height: float) -> tuple[Figure, Any]:
    """A grid of axes, shape ``(nrows, ncols)``, on a new figure outside pyplot."""
    return subplots(nrows, ncols, width=width, height=height, squeeze=False)


def axis_labels(discrete: bool) -> tuple[str, str]:
    """The axis labels: ``Re L(jω)``, ``Im L(jω)`` (or in z)."""
    arg = r"$e^{j\omega T}$" if discrete else "jω"
    return f"Re L({arg})", f"Im L({arg})"


def _clip(curve: Any, radius: float) -> tuple[Any, Any]:
    """The curve with ``|L| > radius`` put on that circle; the mask."""
    mag = np.abs(curve)
    far = mag > radius
    shown = np.where(far, curve / np.where(far, mag, 1.0) * radius, curve)
    return shown, far


def _arrows(ax: Any, pts: Any, color: str, fractions: Sequence[float], *,
            window: tuple[float, float, float, float] | None = None) -> None:
    """Arrow heads along a branch, in the direction of the contour.

    They sit at ``fractions`` of the branch's length, counted over the part inside
    ``window`` (``xmin, xmax, ymin, ymax``) when given.
    """
    if pts.size < 3:
        return
    inside = np.isfinite(pts)
    if window is not None:
        x0, x1, y0, y1 = window
        inside &= (pts.real >= x0) & (pts.real <= x1) & (pts.imag >= y0) & (pts.imag <= y1)
    seg = np.where(inside[1:] & inside[:-1], np.abs(np.diff(pts)), 0.0)
    arc = np.concatenate([[0.0], np.cumsum(np.nan_to_num(seg))])
    if arc[-1] == 0:
        return
    span = float(np.ptp(pts[inside].real) + np.ptp(pts[inside].imag)) or 1.0
    for f in fractions:
        i = min(max(int(np.searchsorted(arc, f * arc[-1])), 1), pts.size - 2)
        step = pts[i + 1] - pts[i - 1]
        if not (inside[i] and np.isfinite(step)) or step == 0:
            continue
        tail = pts[i] - 1e-3 * span * step / abs(step)
        ax.annotate("", xy=(pts[i].real, pts[i].imag), xytext=(tail.real, tail.imag),
                    arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.0,
                                "mutation_scale": 14, "shrinkA": 0, "shrinkB": 0})


def _draw(ax: Any, result: NyquistResult, radius: float, *, legend: bool,
          window: tuple[float, float, float, float] | None = None) -> None:
    """Branch solid, mirror dashed, far parts dotted, -1 marked."""
    shown, far = _clip(result.curve, radius)
    mirror = np.conj(shown[::-1])
    near_pos = np.where(far, np.nan, shown)
    far_pos = np.where(far, shown, np.nan)
    ax.plot(near_pos.real, near_pos.imag, color=BRANCH_COLOR, lw=1.5,
            label="ω > 0" if legend else None)
    ax.plot(np.conj(near_pos[::-1]).real, np.conj(near_pos[::-1]).imag, color=BRANCH_COLOR,
            lw=1.2, ls="--", label="ω < 0 (mirror)" if legend else None)
    if np.any(far):
        ax.plot(far_pos.real, far_pos.imag, color=BRANCH_COLOR, lw=1.0, ls=":",
                label=f"|L| > {radius:g}, drawn at {radius:g}" if legend else None)
        ax.plot(np.conj(far_pos[::-1]).real, np.conj(far_pos[::-1]).imag,
                color=BRANCH_COLOR, lw=1.0, ls=":")
    _arrows(ax, shown, BRANCH_COLOR, (0.3, 0.7), window=window)
    _arrows(ax, mirror, BRANCH_COLOR, (0.3, 0.7), window=window)
    ax.plot([-1.0], [0.0], marker="+", ms=12, mew=2, color=CRITICAL_COLOR, ls="none",
            label="-1" if legend else None)
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.axvline(0.0, color="0.6", lw=0.6)
    ax.grid(True, alpha=0.3)


MAX_RADIUS = 200.0
"""Default radius beyond which the curve is drawn on a circle (a pole on the axis)."""


def _radius(result: NyquistResult, max_magnitude: float | None) -> float:
    """The radius the far parts of the curve are drawn at.

    The given one, else the curve's largest ``|L|`` (nothing clipped) up to
    :data:`MAX_RADIUS`.
    """
    if max_magnitude is not None:
        if not max_magnitude > 1.0:
            raise ValueError(f"max_magnitude must be > 1 (outside -1), got {max_magnitude!r}")
        return float(max_magnitude)
    mag = np.abs(result.curve)
    top = float(np.max(mag[np.isfinite(mag)], initial=1.0))
    return min(1.001 * top, MAX_RADIUS)


def plot_nyquist(result: NyquistResult, *, axes: Any = None, max_magnitude: float | None = None,
                 zoom: float = 2.0, title: str | None = None) -> tuple[Figure, Any]:
    """The Nyquist curve of one loop: whole, and zoomed around -1.

    Parameters
    ----------
    result : NyquistResult
        From :func:`pendolo.design.nyquist.nyquist_analysis`.
    axes : pair of Axes, or one Axes, optional
        Where to draw (whole curve, zoom). One Axes gets the zoom as an inset. Default:
        a new figure with two panels side by side.
    max_magnitude : float, optional
        Parts with ``|L|`` above it (> 1) are drawn dotted on the circle of that radius,
        with their phase: the circle lies outside -1, so the encirclements are unchanged.
        Default: nothing clipped, up to 200.
    zoom : float
        Half-width of the zoom window around -1.
    title : str, optional
        Title of the whole-curve panel; default the loop's label and ``N, P, Z``.

    Returns
    -------
    fig, axes
        The figure and the two axes (whole curve, zoom).
    """
    if not zoom > 0:
        raise ValueError(f"zoom must be > 0, got {zoom!r}")
    if axes is None:
        fig, grid = _subplots(1, 2, width=11.0, height=4.8)
        ax_full, ax_zoom = grid[0]
    elif isinstance(axes, Sequence | np.ndarray):
        ax_full, ax_zoom = axes
        fig = ax_full.figure
    else:
        ax_full = axes
        fig = ax_full.figure
        ax_zoom = ax_full.inset_axes((0.62, 0.62, 0.36, 0.36))
    radius = _radius(result, max_magnitude)
    xlabel, ylabel = axis_labels(result.loop.dt is not None)
    _draw(ax_full, result, radius, legend=True)
    ax_full.set_xlabel(xlabel)
    ax_full.set_ylabel(ylabel)
    ax_full.set_title(title or f"{result.label}\n{result.verdict}", fontsize=10)
    ax_full.legend(loc="best", fontsize=7)
    window = (-1.0 - zoom, -1.0 + zoom, -zoom, zoom)
    _draw(ax_zoom, result, max(radius, 10.0 * zoom), legend=False, window=window)
    theta = np.linspace(0.0, 2.0 * np.pi, 361)
    ax_zoom.plot(np.cos(theta), np.sin(theta), color="0.5", lw=0.8, ls="-.",
                 label="|L| = 1")
    ax_zoom.set_xlim(-1.0 - zoom, -1.0 + zoom)
    ax_zoom.set_ylim(-zoom, zoom)
    ax_zoom.set_aspect("equal", adjustable="box")
    ax_zoom.set_xlabel(xlabel)
    ax_zoom.set_ylabel(ylabel)
    ax_zoom.set_title(f"near -1 (±{zoom:g}), dash-dot: |L| = 1", fontsize=9)
    return fig, (ax_full, ax_zoom)


def plot_loops(results: Mapping[str, NyquistResult] | Sequence[NyquistResult], *,
               suptitle: str | None = None) -> tuple[Figure, Any]:
    """One row per loop: the whole curve and the zoom near -1.

    Parameters
    ----------
    results : mapping or sequence of NyquistResult
        The loops, in the order to draw them (:func:`pendolo.design.nyquist.loop_reports`).
    suptitle : str, optional
        Title of the figure.

    Returns
    -------
    fig, axes
        The figure and its axes, shape ``(n, 2)``.
    """
    items = list(results.values()) if isinstance(results, Mapping) else list(results)
    if not items:
        raise ValueError("results must hold at least one NyquistResult")
    fig, grid = _subplots(len(items), 2, width=11.0, height=4.4 * len(items))
    for row, result in zip(grid, items, strict=True):
        plot_nyquist(result, axes=row)
    if suptitle:
        fig.suptitle(suptitle)
    return fig, grid
