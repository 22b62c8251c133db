"""Animations of a run: the rig to scale, phi(t) and x(t) beside.

The scene is drawn in metres, with equal axis scales:

- the rail: the cart's travel ``+-rail_length / 2`` (0.39 m in the thesis, ch. 11), with
  the end stops where the cart's side meets them and the limit switches (ch. 16);
- the cart: a box centred on ``x`` (the thesis gives no dimensions; the box is
  :data:`CART_WIDTH` by :data:`CART_HEIGHT`), the pivot at its centre;
- the rod: a line of its true length ``2 L`` from the pivot (the thesis' rod is a
  uniform rod of length 2L = 0.5 m, its centre of mass at L; docs/model.md), at
  ``phi = theta - pi`` from upright, positive with its top to the left (docs/model.md):
  the tip is at ``(x - 2 L sin(phi), 2 L cos(phi))``;
- the angle setpoint from PID_X, ``phi_setpoint_ticks`` converted to radians, as a
  translucent "ghost" rod.

:func:`save_animation` writes a GIF (Pillow, always available with matplotlib) or an
MP4 (ffmpeg, when installed) atomically; :func:`filmstrip` draws ``n`` instants side by
side in one figure. The figures are built outside pyplot on an Agg canvas
(:mod:`pendolo.viz.canvas`): the user's matplotlib backend is left alone.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from pendolo.errors import InputError
from pendolo.viz.canvas import figure
from pendolo.viz.plots import controller_label

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from pendolo.params import RigParams
    from pendolo.sim.trajectory import Trajectory

__all__ = [
    "ANIMATION_FORMATS",
    "CART_HEIGHT",
    "CART_WIDTH",
    "AnimationResult",
    "RigScene",
    "check_animation_path",
    "filmstrip",
    "frame_indices",
    "parse_span",
    "rod_tip",
    "save_animation",
]

ANIMATION_FORMATS = (".gif", ".mp4")
"""File types :func:`save_animation` writes: GIF through Pillow, MP4 through ffmpeg."""

CART_WIDTH = 0.06
"""Width of the cart's box in the drawing [m] (illustrative: not given by the thesis)."""

CART_HEIGHT = 0.035
"""Height of the cart's box in the drawing [m] (illustrative)."""

MAX_FPS = 100
"""A GIF's frame delay is counted in 1/100 s: 100 frames per second at most."""

ROD_COLOR, GHOST_COLOR, SWITCH_COLOR = "tab:blue", "tab:orange", "tab:red"


def rod_tip(x: Any, phi: Any, length: float) -> tuple[Any, Any]:
    """Where the rod's free end is, the pivot at ``(x, 0)`` [m].

    Parameters
    ----------
    x : float or ndarray
        Cart (pivot) position [m].
    phi : float or ndarray
        Rod angle from upright [rad], positive with the top to the left (docs/model.md).
    length : float
        Rod length [m] (``2 L`` for the thesis' uniform rod).

    Returns
    -------
    x_tip, y_tip : float or ndarray
        [m], ``y`` up from the pivot's height.

    Examples
    --------
    >>> [round(float(v), 6) for v in rod_tip(0.1, math.pi / 2, 0.5)]
    [-0.4, 0.0]
    """
    return x - length * np.sin(phi), length * np.cos(phi)


def frame_indices(t: NDArray[np.float64], fps: float, *,
                  t_range: tuple[float, float] | None = None) -> NDArray[np.intp]:
    """Indices of the samples shown at ``fps`` frames per second.

    Frames are at ``t0 + k / fps`` for ``k = 0, 1, ...`` up to the end of the range; each
    shows the last sample at or before its instant.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s], increasing.
    fps : float
        Frames per second, > 0.
    t_range : (float, float), optional
        First and last instant [s]; default the whole record.

    Returns
    -------
    ndarray of int
        ``floor((t1 - t0) fps) + 1`` indices into ``t``.

    Examples
    --------
    >>> frame_indices(np.arange(0, 1.0001, 0.005), 10).tolist()
    [0, 20, 40, 60, 80, 100, 120, 140, 160, 180, 200]
    """
    t = np.asarray(t, dtype=float)
    if t.size == 0:
        raise InputError("the trajectory has no samples to animate")
    if not (math.isfinite(fps) and fps > 0):
        raise InputError(f"fps must be > 0, got {fps!r}")
    t0, t1 = (float(t[0]), float(t[-1])) if t_range is None else map(float, t_range)
    if not t1 >= t0:
        raise InputError(f"t_range must run forwards, got ({t0!r}, {t1!r})")
    n = math.floor((t1 - t0) * fps + 1e-9) + 1
    times = t0 + np.arange(n) / fps
    idx = np.searchsorted(t, times + 1e-9, side="right") - 1
    return np.clip(idx, 0, t.size - 1)


def _params(params: RigParams | None) -> RigParams:
    if params is None:
        from pendolo.params import preset

        return preset()
    return params


class RigScene:
    """The rig drawn to scale on one axes, updated sample by sample.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw; its limits and aspect are set here.
    traj : Trajectory
        The run shown.
    params : RigParams
        The rig whose geometry is drawn (rail, stops, switches, rod length).
    legend : bool
        Add a legend naming the parts, below the axes.
    annotate : bool
        Label the cart's travel under the rail.

    Attributes
    ----------
    rod, ghost : matplotlib.lines.Line2D
        The rod (label ``"rod"``) and the angle setpoint (label ``"setpoint"``).
    cart : matplotlib.patches.Rectangle
    """

    def __init__(self, ax: Axes, traj: Trajectory, params: RigParams, *,
                 legend: bool = True, annotate: bool = True) -> None:
        self.ax, self.traj = ax, traj
        self.length = 2.0 * params.cartpole.L
        self.x_stop = params.sensors.x_stop
        self.phi = traj.phi
        ticks_per_rev = float(traj.meta.get("ticks_per_rev", params.sensors.ticks_per_rev))
        self.phi_sp = np.asarray(traj.phi_setpoint_ticks, dtype=float) * (
            2.0 * math.pi / ticks_per_rev)
        self.has_setpoint = "phi_setpoint_ticks" in traj.telemetry
        """Whether the law has an angle setpoint to draw (the cascade's; not the LQG's)."""
        self._static(params, annotate)
        self._moving()
        if legend:
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=7, ncol=3,
                      frameon=False, handlelength=1.5)

    def _static(self, params: RigParams, annotate: bool) -> None:
        """Rail, end stops, limit switches, the travel, the limits."""
        ax, w, h, xs = self.ax, CART_WIDTH, CART_HEIGHT, self.x_stop
        edge = xs + w / 2                         # the cart's side at a stop
        y_rail = -h / 2
        ax.plot([-edge, edge], [y_rail, y_rail], color="0.45", lw=3, solid_capstyle="butt",
                zorder=1, label="rail")
        for s in (-1, 1):
            ax.plot([s * edge] * 2, [y_rail - 0.02, y_rail + h + 0.01], color="black",
                    lw=2.5, zorder=2, label="end stop" if s > 0 else None)
            x_sw = s * (params.sensors.switch_x + w / 2)
            ax.plot([x_sw], [y_rail + 0.012], marker="s", ms=4, color=SWITCH_COLOR,
                    ls="none", zorder=3, label="limit switch" if s > 0 else None)
        if annotate:
            y_dim = y_rail - 0.05
            ax.annotate("", xy=(-xs, y_dim), xytext=(xs, y_dim),
                        arrowprops={"arrowstyle": "<->", "color": "0.3", "lw": 0.8})
            ax.text(0.0, y_dim - 0.012, f"cart travel {params.sensors.rail_length:g} m",
                    ha="center", va="top", fontsize=7, color="0.3")
        reach = self.length + 0.04
        ax.set_xlim(-edge - reach, edge + reach)
        ax.set_ylim(-reach, reach)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("height [m]")
        ax.grid(True, alpha=0.3)

    def _moving(self) -> None:
        """The cart, the ghost rod, the rod and the pivot, at sample 0."""
        from matplotlib.patches import Rectangle

        ax = self.ax
        self.cart = Rectangle((0.0, 0.0), CART_WIDTH, CART_HEIGHT, facecolor="0.85",
                              edgecolor="0.2", lw=1.0, zorder=4, label="cart")
        ax.add_patch(self.cart)
        (self.ghost,) = ax.plot([], [], color=GHOST_COLOR, lw=4, alpha=0.35,
                                solid_capstyle="round", zorder=5,
                                label="setpoint" if self.has_setpoint else None)
        self.ghost.set_visible(self.has_setpoint)
        (self.rod,) = ax.plot([], [], color=ROD_COLOR, lw=3, solid_capstyle="round",
                              zorder=6, label=f"rod, 2L = {self.length:g} m")
        self.rod.set_gid("rod")
        (self.pivot,) = ax.plot([], [], "o", color="black", ms=3, zorder=7)
        self.update(0)

    def update(self, k: int) -> None:
        """Show sample ``k`` of the run."""
        x = float(self.traj.x[k])
        self.cart.set_xy((x - CART_WIDTH / 2, -CART_HEIGHT / 2))
        for line, phi in ((self.rod, self.phi[k]), (self.ghost, self.phi_sp[k])):
            x_tip, y_tip = rod_tip(x, float(phi), self.length)
            line.set_data([x, x_tip], [0.0, y_tip])
        self.pivot.set_data([x], [0.0])


class _Traces:
    """phi(t) and x(t) on two small axes, traced with a cursor."""

    def __init__(self, ax_phi: Axes, ax_x: Axes, traj: Trajectory, scene: RigScene):
        self.t = traj.t
        self.series = ((ax_phi, np.degrees(traj.phi_unwrapped), ROD_COLOR),
                       (ax_x, 100.0 * np.asarray(traj.x), "tab:green"))
        self.lines, self.dots = [], []
        if scene.has_setpoint:
            ax_phi.plot(self.t, np.degrees(scene.phi_sp), color=GHOST_COLOR, lw=0.8,
                        alpha=0.6, label="setpoint")
        for ax, y, color in self.series:
            ax.plot(self.t, y, color="0.8", lw=0.8)
            (line,) = ax.plot([], [], color=color, lw=1.2)
            (dot,) = ax.plot([], [], "o", color=color, ms=3)
            self.lines.append(line)
            self.dots.append(dot)
            ax.set_xlim(float(self.t[0]), float(self.t[-1]))
            ax.grid(True, alpha=0.3)
            ax.tick_params(labelsize=7)
        self.lines[0].set_label("rod angle")
        peak = max(5.0, float(np.max(np.abs(self.series[0][1]))) * 1.1)
        ax_phi.set_ylim(-peak, peak)
        ax_phi.set_ylabel("phi [deg]", fontsize=8)
        ax_phi.set_title("rod angle from upright (unwrapped)", fontsize=8)
        ax_phi.legend(loc="upper right", fontsize=6)
        xs = 100.0 * scene.x_stop
        for s in (-1, 1):
            ax_x.axhline(s * xs, color="black", ls="--", lw=0.8)
        ax_x.set_ylim(-1.15 * xs, 1.15 * xs)
        ax_x.set_ylabel("x [cm]", fontsize=8)
        ax_x.set_xlabel("time t [s]", fontsize=8)
        ax_x.set_title("cart position (end stops dashed)", fontsize=8)

    def update(self, k: int) -> None:
        """Trace up to sample ``k`` and put the cursor on it."""
        for (_, y, _), line, dot in zip(self.series, self.lines, self.dots, strict=True):
            line.set_data(self.t[: k + 1], y[: k + 1])
            dot.set_data([self.t[k]], [y[k]])


def _title(traj: Trajectory) -> str:
    meta = traj.meta
    return (f"Scenario {meta.get('scenario', '?')}, controller {controller_label(meta)}, "
            f"T_s = {1e3 * float(meta.get('T_s', 0.0)):g} ms")


class _Animator:
    """The animation's figure, drawn frame by frame by blitting.

    Everything that does not move is drawn once; each frame restores that background
    and draws only the moving artists, so a frame costs a few milliseconds.
    """

    def __init__(self, traj: Trajectory, params: RigParams, title: str | None) -> None:
        self.traj = traj
        self.fig = fig = figure(8.0, 4.0)
        grid = fig.add_gridspec(2, 2, width_ratios=(1.55, 1.0))
        self.scene = RigScene(fig.add_subplot(grid[:, 0]), traj, params, legend=False)
        self.traces = _Traces(fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1]),
                              traj, self.scene)
        ax = self.scene.ax
        self.clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, ha="left", va="top",
                             fontsize=9, family="monospace")
        ax.set_title("the rig to scale", fontsize=9)
        handles, labels = ax.get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=7,
                   frameon=False, handlelength=1.5)
        fig.suptitle(title or _title(traj), fontsize=10)
        s = self.scene
        self.moving: list[Any] = [s.cart, s.ghost, s.rod, s.pivot, self.clock,
                                  *self.traces.lines, *self.traces.dots]
        self._background: Any = None

    def prepare(self, dpi: float) -> None:
        """Lay out once at ``dpi`` and draw the still background."""
        fig = self.fig
        fig.set_dpi(dpi)
        for artist in self.moving:
            artist.set_animated(True)
        fig.canvas.draw()
        fig.set_layout_engine("none")     # every frame keeps the same geometry
        fig.canvas.draw()
        self._background = fig.canvas.copy_from_bbox(fig.bbox)  # type: ignore[attr-defined]

    def render(self, k: int) -> NDArray[np.uint8]:
        """Sample ``k`` as an RGBA image, shape (height, width, 4)."""
        canvas = self.fig.canvas
        self.scene.update(k)
        self.traces.update(k)
        self.clock.set_text(f"t = {self.traj.t[k]:5.2f} s  {self.traj.mode[k]}")
        canvas.restore_region(self._background)  # type: ignore[attr-defined]
        for artist in self.moving:
            artist.axes.draw_artist(artist)
        return np.asarray(canvas.buffer_rgba())  # type: ignore[attr-defined]


def check_animation_path(path: str | Path) -> str:
    """The file type of an animation output, checked early.

    Returns
    -------
    str
        ``".gif"`` or ``".mp4"``.

    Raises
    ------
    InputError
        Another suffix, or ``.mp4`` without ffmpeg on the ``PATH``.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in ANIMATION_FORMATS:
        raise InputError(f"output must end in {' or '.join(ANIMATION_FORMATS)}, "
                         f"got {str(path)!r}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise InputError(f"output {str(path)!r}: writing .mp4 needs ffmpeg, which is not "
                         "installed (not found on PATH); write a .gif instead")
    return suffix


def _writer(suffix: str, fps: int) -> Any:
    """A matplotlib movie writer for the frames of `_Animator`."""
    from matplotlib import animation
    from PIL import Image

    class _Gif(animation.PillowWriter):
        def grab_rgba(self, rgba: NDArray[np.uint8]) -> None:
            self._frames.append(  # type: ignore[attr-defined]
                Image.fromarray(rgba[..., :3].copy(), "RGB"))

    class _Mp4(animation.FFMpegWriter):
        def grab_rgba(self, rgba: NDArray[np.uint8]) -> None:
            self._proc.stdin.write(  # type: ignore[attr-defined]
                np.ascontiguousarray(rgba).tobytes())

    if suffix == ".gif":
        return _Gif(fps=fps)
    return _Mp4(fps=fps, codec="h264", extra_args=["-pix_fmt", "yuv420p"])


def _write_frames(writer: Any, anim: _Animator, frames: NDArray[np.intp], path: Path,
                  dpi: int) -> None:
    """Render every frame into the writer; on an error stop ffmpeg."""
    writer.setup(anim.fig, str(path), dpi)
    try:
        anim.prepare(writer.dpi)
        for k in frames:
            writer.grab_rgba(anim.render(int(k)))
    except BaseException:
        proc = getattr(writer, "_proc", None)
        if proc is not None:
            proc.kill()
            proc.communicate()
        raise
    writer.finish()


@contextmanager
def _ffmpeg_path() -> Iterator[None]:
    """Point matplotlib at the ffmpeg found on the PATH, if any."""
    import matplotlib

    found = shutil.which("ffmpeg")
    with matplotlib.rc_context({"animation.ffmpeg_path": found} if found else {}):
        yield


@contextmanager
def _atomic_target(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path``, renamed onto it on success."""
    if not path.parent.exists():
        raise InputError(f"output directory {str(path.parent)!r} does not exist")
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)      # as an ordinary new file, not mkstemp's 0600
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@dataclass(frozen=True)
class AnimationResult:
    """What :func:`save_animation` wrote."""

    path: Path
    frames: int
    fps: int
    size_bytes: int
    format: str

    def as_dict(self) -> dict[str, Any]:
        return {"path": str(self.path), "frames": self.frames, "fps": self.fps,
                "size_bytes": self.size_bytes, "format": self.format}


def save_animation(traj: Trajectory, path: str | Path, *, params: RigParams | None = None,
                   fps: int = 25, dpi: int = 80, title: str | None = None,
                   t_range: tuple[float, float] | None = None) -> AnimationResult:
    """Animate a run into a GIF or MP4 file, written atomically.

    Parameters
    ----------
    traj : Trajectory
        A run of :func:`pendolo.simulate`.
    path : str or Path
        Output file, ``.gif`` (Pillow) or ``.mp4`` (ffmpeg); its directory must exist.
    params : RigParams, optional
        The rig the run was simulated with (default: the thesis preset).
    fps : int
        Frames per second, 1 to 100; the run is subsampled to it (a 10 s run at 25 fps
        gives about 250 frames).
    dpi : int
        Pixels per inch of the 8 x 4 inch figure (80: 640 x 320 pixels).
    title : str, optional
        Figure title; default names the scenario, the gains and the sample period.
    t_range : (float, float), optional
        Part of the run to show [s]; default all of it.

    Returns
    -------
    AnimationResult

    Raises
    ------
    InputError
        Bad suffix, ``.mp4`` without ffmpeg, a missing directory, a bad ``fps``.
    """
    path = Path(path)
    suffix = check_animation_path(path)
    if isinstance(fps, bool) or not isinstance(fps, int) or not 1 <= fps <= MAX_FPS:
        raise InputError(f"fps must be an integer from 1 to {MAX_FPS}, got {fps!r}")
    frames = frame_indices(traj.t, fps, t_range=t_range)
    anim = _Animator(traj, _params(params), title)
    writer = _writer(suffix, fps)
    with _atomic_target(path) as tmp, _ffmpeg_path():
        _write_frames(writer, anim, frames, tmp, dpi)
    return AnimationResult(path, int(frames.size), fps, path.stat().st_size, suffix[1:])


def parse_span(text: str, option: str = "--filmstrip-span") -> tuple[float, float]:
    """``"T0:T1"`` as two times [s], ``0 <= T0 < T1``; InputError naming ``option`` if not.

    Examples
    --------
    >>> parse_span("0.5:2")
    (0.5, 2.0)
    """
    parts = str(text).split(":")
    try:
        t0, t1 = (float(v) for v in parts) if len(parts) == 2 else (math.nan, math.nan)
    except ValueError:
        t0 = t1 = math.nan
    if not (math.isfinite(t0) and math.isfinite(t1) and 0.0 <= t0 < t1):
        raise InputError(f"{option} must be T0:T1, two times [s] with 0 <= T0 < T1, "
                         f"got {text!r}")
    return t0, t1


def filmstrip(traj: Trajectory, n: int = 6, *, params: RigParams | None = None,
              t_range: tuple[float, float] | None = None, ncols: int | None = None,
              title: str | None = None) -> tuple[Figure, list[Axes]]:
    """``n`` instants of a run side by side: the rig to scale at each.

    Parameters
    ----------
    traj : Trajectory
        A run of :func:`pendolo.simulate`.
    n : int
        Number of instants, 1 to 24, evenly spaced over ``t_range``.
    params : RigParams, optional
        The rig the run was simulated with (default: the thesis preset).
    t_range : (float, float), optional
        First and last instant [s]; default the whole run.
        :meth:`~pendolo.sim.trajectory.Trajectory.motion_span` gives where the motion
        is, what ``pendolo animate --filmstrip`` shows.
    ncols : int, optional
        Panels per row; default ``n`` (one row).
    title : str, optional
        Figure title; default names the scenario, the gains and the sample period.

    Returns
    -------
    fig, axes
        The figure and its ``n`` axes, in time order; each has the rod as the line with
        gid ``"rod"``.

    Examples
    --------
    >>> from pendolo.sim import simulate
    >>> fig, axes = filmstrip(simulate(scenario="tilt:3", duration=0.5), n=3)
    >>> len(axes)
    3
    """
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 24:
        raise InputError(f"n must be an integer from 1 to 24, got {n!r}")
    cols = n if ncols is None else ncols
    if isinstance(cols, bool) or not isinstance(cols, int) or not 1 <= cols <= n:
        raise InputError(f"ncols must be an integer from 1 to n = {n}, got {ncols!r}")
    rows = math.ceil(n / cols)
    p = _params(params)
    t = np.asarray(traj.t, dtype=float)
    t0, t1 = (float(t[0]), float(t[-1])) if t_range is None else map(float, t_range)
    times = np.linspace(t0, t1, n)
    idx = np.clip(np.searchsorted(t, times + 1e-9, side="right") - 1, 0, t.size - 1)
    fig = figure(2.3 * cols + 0.3, 2.1 * rows + 0.7)
    grid = np.atleast_1d(fig.subplots(rows, cols, sharex=True, sharey=True)).ravel()
    axes = list(grid[:n])
    for ax in grid[n:]:
        ax.set_visible(False)
    for i, (ax, k) in enumerate(zip(axes, idx, strict=True)):
        scene = RigScene(ax, traj, p, legend=False, annotate=i == 0)
        scene.update(int(k))
        ax.set_title(f"t = {t[k]:.2f} s ({traj.mode[k]})", fontsize=8)
        ax.tick_params(labelsize=6)
        ax.xaxis.label.set_size(7)
        ax.yaxis.label.set_size(7)
        if i % cols:
            ax.set_ylabel("")
        if i < n - cols:
            ax.set_xlabel("")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=7,
               frameon=False)
    fig.suptitle(title or _title(traj), fontsize=9)
    return fig, axes
