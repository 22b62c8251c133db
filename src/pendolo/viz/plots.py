"""Plots of simulated runs; each returns its figure and axes and draws nothing else.

matplotlib is imported inside the functions, with the Agg backend when none is chosen,
so importing this module is cheap and works without a display.
"""

from __future__ import annotations

import io
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from pendolo.sim.trajectory import Trajectory

__all__ = ["EVENT_STYLE", "figure_png", "new_figure", "plot_trajectory", "render_png"]

# how each kind of event is marked on a time axis
EVENT_STYLE = {
    "release": ("tab:green", "release"),
    "limit_switch": ("tab:red", "limit switch"),
    "end_stop": ("black", "end stop"),
    "fall": ("tab:purple", "fall"),
    "stall": ("tab:brown", "stall"),
    "fault": ("tab:red", "fault"),
}


def new_figure(nrows: int, *, height: float = 2.2, width: float = 8.0) -> tuple[Figure, Any]:
    """A figure with ``nrows`` stacked axes sharing the time axis."""
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, 1, sharex=True, figsize=(width, height * nrows + 0.8),
                             constrained_layout=True)
    for ax in np.atleast_1d(axes):
        ax.grid(True, alpha=0.3)
    return fig, axes


def figure_png(fig: Figure, *, dpi: int = 110) -> bytes:
    """The figure as PNG bytes (then closed)."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return buf.getvalue()


def render_png(result: Any, *, size: tuple[float, float] = (8.0, 6.0), dpi: int = 120) -> bytes:
    """PNG bytes of ``result.plot(fig)`` drawn into a fresh Agg figure (no pyplot state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    result.plot(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def _mark_events(axes: Any, traj: Trajectory) -> None:
    seen: set[str] = set()
    for ev in traj.events:
        if ev.kind not in EVENT_STYLE:
            continue
        color, label = EVENT_STYLE[ev.kind]
        for i, ax in enumerate(axes):
            show = i == 0 and ev.kind not in seen
            ax.axvline(ev.t, color=color, ls="--", lw=1.0, alpha=0.8,
                       label=f"{label}" if show else None)
        seen.add(ev.kind)


def plot_trajectory(traj: Trajectory, *, title: str | None = None) -> tuple[Figure, Any]:
    """Rod angle and its setpoint, cart position, and duty against time, events marked.

    Parameters
    ----------
    traj : Trajectory
        A run of :func:`pendolo.simulate`.
    title : str, optional
        Figure title; default names the scenario and the sample period.

    Returns
    -------
    fig, axes
        The figure and its three axes (phi, x, duty).
    """
    fig, axes = new_figure(3)
    t = traj.t
    ticks_per_deg = float(traj.meta.get("ticks_per_rev", 2000)) / 360.0
    a_phi, a_x, a_u = axes
    a_phi.plot(t, np.degrees(traj.phi), color="tab:blue", label="rod angle phi")
    a_phi.plot(t, traj.phi_setpoint_ticks / ticks_per_deg, color="tab:orange", ls="-",
               lw=1.0, label="rod setpoint (from PID_X)")
    a_phi.set_ylabel("phi [deg]")
    a_x.plot(t, 100.0 * traj.x, color="tab:blue", label="cart position x")
    a_x.set_ylabel("x [cm]")
    a_u.plot(t, traj.duty, color="tab:red", lw=1.0, label="PWM duty")
    a_u.set_ylabel("duty [-]")
    a_u.set_ylim(-1.1, 1.1)
    a_u.set_xlabel("time t [s]")
    _mark_events(axes, traj)
    for ax in axes:
        ax.legend(loc="upper right", fontsize=8)
    meta = traj.meta
    fig.suptitle(title or (f"Closed loop, scenario {meta.get('scenario', '?')}, gains "
                           f"{meta.get('gains', '?')}, T_s = {1e3 * meta.get('T_s', 0):g} ms"))
    return fig, axes
