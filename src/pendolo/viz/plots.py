"""Plots of simulated runs; each returns its figure and axes and draws nothing else.

The figures are built outside pyplot on an Agg canvas (:mod:`pendolo.viz.canvas`), so
importing this module or drawing leaves the user's matplotlib backend alone and needs no
display; :func:`figure_png` is the package's one PNG writer.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from pendolo.viz.canvas import figure, figure_png, subplots

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from pendolo.sim.trajectory import Trajectory

__all__ = ["EVENT_LEGEND", "SPAN_LEGEND", "controller_label", "figure_png", "new_figure",
           "plot_trajectory", "render_png"]

# how each kind of instant is marked on a time axis: a vertical line
EVENT_LEGEND = {
    "release": ("tab:green", "release"),
    "fall": ("tab:purple", "fault: fall"),
    "stall": ("tab:brown", "fault: stall"),
    "limit_switch": ("tab:red", "fault: limit switch"),
    "fault": ("tab:red", "fault"),
}

# how each kind of interval is shaded, all sides and contacts under one legend entry:
# colour, opacity, label, and the band of the axes' height it covers (the switch is a strip
# along the top so that it never mixes with the end stop's grey)
SPAN_LEGEND = {
    "end_stop": ("0.25", 0.30, "cart at an end stop", (0.0, 1.0)),
    "limit_switch": ("tab:red", 0.45, "limit switch pressed", (0.9, 1.0)),
}


def new_figure(nrows: int, *, height: float = 2.2, width: float = 8.0) -> tuple[Figure, Any]:
    """A figure with ``nrows`` stacked axes sharing the time axis (outside pyplot, Agg)."""
    fig, axes = subplots(nrows, 1, sharex=True, width=width, height=height * nrows + 0.8)
    for ax in np.atleast_1d(axes):
        ax.grid(True, alpha=0.3)
    return fig, axes


def render_png(result: Any, *, size: tuple[float, float] = (8.0, 6.0), dpi: int = 120) -> bytes:
    """PNG bytes of ``result.plot(fig)`` drawn into a fresh figure (:func:`figure_png`).

    For results that draw into a figure they are given, such as
    :meth:`pendolo.experiments.OpenLoopResult.plot`.
    """
    fig = figure(*size)
    result.plot(fig)
    return figure_png(fig, dpi=dpi)


def _mark_events(axes: Any, traj: Trajectory) -> tuple[list[Any], list[str]]:
    """Shade the intervals (end stops, switches) and draw a line at each instant.

    The artists on the first axes carry the labels; returns one handle per label.
    """
    seen: dict[str, Any] = {}
    for ev in traj.events:
        if ev.t_end is not None and ev.kind in SPAN_LEGEND:
            color, alpha, label, (y0, y1) = SPAN_LEGEND[ev.kind]
            # at least a sample, and wide enough to be seen: 0.4 % of the record
            visible = 0.004 * float(traj.t[-1] - traj.t[0]) if len(traj.t) > 1 else 0.0
            t_end = max(ev.t_end, ev.t + max(float(traj.meta.get("T_s", 0.0)), visible))
            for i, ax in enumerate(axes):
                span = ax.axvspan(ev.t, t_end, ymin=y0, ymax=y1, color=color, alpha=alpha,
                                  lw=0, label=label if i == 0 and label not in seen else None)
                seen.setdefault(label, span)
        elif ev.t_end is None and ev.kind in EVENT_LEGEND:
            color, label = EVENT_LEGEND[ev.kind]
            for i, ax in enumerate(axes):
                line = ax.axvline(ev.t, color=color, ls="--", lw=1.0, alpha=0.8,
                                  label=label if i == 0 and label not in seen else None)
                seen.setdefault(label, line)
    return list(seen.values()), list(seen)


def _hanging_lines(ax: Any, phi_deg: Any) -> None:
    """Dotted lines at the odd multiples of 180 degrees the unwrapped angle reaches."""
    lo, hi = float(np.min(phi_deg, initial=0.0)), float(np.max(phi_deg, initial=0.0))
    first = True
    for k in range(int(np.floor((lo - 90.0) / 360.0)), int(np.ceil((hi + 90.0) / 360.0)) + 1):
        level = 180.0 + 360.0 * k
        if lo - 30.0 <= level <= hi + 30.0:
            ax.axhline(level, color="0.5", ls=":", lw=1.0, label="hanging" if first else None)
            first = False


def controller_label(meta: dict[str, Any]) -> str:
    """The controller of a run as its metadata names it (``cascade:tuned``, ``lqg``)."""
    return str(meta.get("controller") or (f"cascade:{meta['gains']}" if meta.get("gains")
                                          else "?"))


def plot_trajectory(traj: Trajectory, *, title: str | None = None) -> tuple[Figure, Any]:
    """Rod angle and its setpoint, cart position, and duty against time, events marked.

    The rod angle is ``theta - pi`` unwrapped (as ``pendolo openloop`` plots it): a rod
    that falls reads +-180 degrees hanging and keeps counting if it swings over, with a
    dotted line at each hanging level it reaches. What lasts is shaded (the cart at an
    end stop, a limit switch pressed: one band per merged event); instants (the release,
    a fault) are dashed lines.

    Parameters
    ----------
    traj : Trajectory
        A run of :func:`pendolo.simulate`.
    title : str, optional
        Figure title; default names the scenario, the gains and the sample period.

    Returns
    -------
    fig, axes
        The figure and its three axes (phi, x, duty).
    """
    fig, axes = new_figure(3)
    t = traj.t
    ticks_per_deg = float(traj.meta.get("ticks_per_rev", 2000)) / 360.0
    a_phi, a_x, a_u = axes
    phi_deg = np.degrees(traj.phi_unwrapped)
    a_phi.plot(t, phi_deg, color="tab:blue", zorder=3, label="rod angle phi")
    if "phi_setpoint_ticks" in traj.telemetry:           # the cascade's outer loop
        a_phi.plot(t, traj.phi_setpoint_ticks / ticks_per_deg, color="tab:orange", ls="-",
                   lw=0.8, alpha=0.7, zorder=1, label="rod setpoint (from PID_X)")
    if np.max(np.abs(phi_deg), initial=0.0) > 90.0:
        _hanging_lines(a_phi, phi_deg)
    a_phi.set_ylabel("phi [deg]")
    a_phi.set_title("rod angle from upright (unwrapped), positive leaning left", fontsize=9)
    a_x.plot(t, 100.0 * traj.x, color="tab:blue", label="cart position x")
    x_stop = traj.meta.get("x_stop")
    if x_stop is not None:
        for sign in (-1, 1):
            a_x.axhline(100.0 * sign * float(x_stop), color="black", ls="--", lw=0.8,
                        label="end stops" if sign > 0 else None)
    a_x.set_ylabel("x [cm]")
    a_x.set_title("cart position from the rail's centre, positive to the right", fontsize=9)
    a_u.plot(t, traj.duty, color="tab:red", lw=1.0, label="PWM duty")
    a_u.set_ylabel("duty [-]")
    a_u.set_ylim(-1.1, 1.1)
    a_u.set_title("duty commanded by the controller (+-1: saturated)", fontsize=9)
    a_u.set_xlabel("time t [s]")
    curves = [ax.get_legend_handles_labels() for ax in axes]
    handles, labels = _mark_events(axes, traj)
    for ax, (h, lab) in zip(axes, curves, strict=True):
        ax.legend(h, lab, loc="best", fontsize=7, framealpha=0.8)
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8,
                   frameon=False)
    meta = traj.meta
    fig.suptitle(title or (f"Closed loop, scenario {meta.get('scenario', '?')}, controller "
                           f"{controller_label(meta)}, T_s = {1e3 * meta.get('T_s', 0):g} ms"))
    return fig, axes
