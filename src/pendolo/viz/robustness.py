"""Figures of robustness sweeps: box plots per controller, a region of attraction.

Plain data in (numbers per controller, a boolean grid), figures out; the sweeps
themselves are :mod:`pendolo.robustness`'s.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from pendolo.viz.canvas import subplots

__all__ = ["BOXES", "plot_comparison", "plot_region"]

BOXES = (("phi_settle_s", "phi settles [s]"), ("x_settle_s", "x settles [s]"),
         ("peak_x_m", "peak |x| [m]"), ("duty_rms_steady", "steady RMS duty [of full scale]"),
         ("energy_J", "energy from the supply [J]"))
"""The quantities drawn, with their axis labels."""


def plot_comparison(values: Mapping[str, Mapping[str, Sequence[float | None]]],
                    success: Mapping[str, float], *, title: str) -> tuple[Figure, list[Axes]]:
    """One box plot per quantity of :data:`BOXES`, one box per controller.

    ``values[controller][quantity]`` are the runs' values (``None``: that run never settled,
    or faulted; left out of its box, and a box with no run is marked so);
    ``success[controller]`` its success rate, written under its box.
    """
    names = list(values)
    fig, axes = subplots(1, len(BOXES), width=3.2 * len(BOXES), height=4.0, squeeze=False)
    axes = axes[0]
    for ax, (key, label) in zip(axes, BOXES, strict=True):
        data = [np.array([v for v in values[n][key] if v is not None], dtype=float)
                for n in names]
        ax.boxplot([d if d.size else np.array([np.nan]) for d in data], showfliers=True)
        for k, d in enumerate(data, 1):
            if not d.size:                 # no run settled, or every one faulted
                ax.text(k, 0.5, "no run\nto show", transform=ax.get_xaxis_transform(),
                        ha="center", va="center", fontsize=8, color="0.4")
        ax.set_xticks(range(1, len(names) + 1))
        ax.set_xticklabels([f"{n}\n{100 * success[n]:.0f} % ok" for n in names],
                           rotation=30, ha="right", fontsize=8)
        ax.set_ylabel(label)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle(title)
    return fig, list(axes)


def plot_region(phi0_deg: ArrayLike, phi_dot0: ArrayLike, recovered: ArrayLike, *,
                title: str) -> tuple[Figure, Axes]:
    """The recovered initial states (light) and the rest (dark), with the boundary."""
    tilt = np.asarray(phi0_deg, dtype=float)
    rate = np.asarray(phi_dot0, dtype=float)
    ok = np.asarray(recovered, dtype=bool)
    fig, ax = subplots(1, 1, width=6.4, height=4.8)
    cmap = ListedColormap(["#5b3a3a", "#cfe8cf"])
    ax.pcolormesh(tilt, rate, ok.astype(float), cmap=cmap, vmin=0.0, vmax=1.0,
                  shading="nearest")
    if ok.any() and not ok.all():
        ax.contour(tilt, rate, ok.astype(float), levels=[0.5], colors="k", linewidths=1.2)
    ax.axhline(0.0, color="0.4", lw=0.6)
    ax.axvline(0.0, color="0.4", lw=0.6)
    ax.set_xlabel("phi0, rod from upright at the release [deg]")
    ax.set_ylabel("phi_dot0, its rate [rad/s]")
    ax.set_title(title)
    ax.text(0.01, 0.01, f"recovered: light ({100 * ok.mean():.0f} % of the grid); "
            "black line: the boundary", transform=ax.transAxes, fontsize=8, va="bottom")
    return fig, ax
