"""One picture of the rig as an RGB array: what a Gymnasium ``render()`` returns.

:class:`RigFrame` draws the rig to scale with the animation's own artist
(:class:`pendolo.viz.animation.RigScene`: rail, end stops, limit switches, cart, rod of
its true length) on an Agg canvas made once; each :meth:`RigFrame.render` moves the cart
and the rod and returns the pixels.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pendolo.params import RigParams, preset

__all__ = ["RigFrame"]


class RigFrame:
    """The rig drawn to scale, re-posed and rendered on demand.

    Parameters
    ----------
    params : RigParams, optional
        Whose geometry is drawn (default: the thesis preset).
    width, height : float
        Figure size [in]; with ``dpi`` the image is ``(height dpi, width dpi, 3)``.
    dpi : float

    Examples
    --------
    >>> frame = RigFrame(width=3.0, height=2.0, dpi=50)
    >>> image = frame.render(0.05, 0.2)
    >>> image.shape, image.dtype.name
    ((100, 150, 3), 'uint8')
    >>> frame.close()
    """

    def __init__(self, params: RigParams | None = None, *, width: float = 6.0,
                 height: float = 4.0, dpi: float = 100.0) -> None:
        from pendolo.sim.trajectory import Trajectory
        from pendolo.viz.animation import RigScene
        from pendolo.viz.canvas import figure

        params = params if params is not None else preset()
        self.fig = fig = figure(width, height)
        fig.set_dpi(dpi)
        ax = fig.add_subplot(1, 1, 1)
        one: Any = np.zeros(1)
        self._traj = Trajectory(t=one.copy(), x=one.copy(), x_dot=one.copy(),
                                theta=np.full(1, math.pi), theta_dot=one.copy(),
                                duty=one.copy(), x_ticks=one.copy(), phi_ticks=one.copy(),
                                telemetry={}, mode=["RUN"], events=[], disturbance_t=0.0,
                                meta={"ticks_per_rev": params.sensors.ticks_per_rev})
        self.scene = RigScene(ax, self._traj, params, legend=False, annotate=False)
        self.scene.ghost.set_visible(False)
        ax.set_title("pendolo rig", fontsize=9)

    def render(self, x: float, phi: float, title: str | None = None) -> NDArray[np.uint8]:
        """The rig with the cart at ``x`` [m] and the rod at ``phi`` [rad] from upright
        (positive: top to the left), as RGB pixels ``(height, width, 3)``; ``title`` above
        it (default: as before)."""
        if title is not None:
            self.scene.ax.set_title(title, fontsize=9)
        self._traj.x[0] = x
        self.scene.phi = np.array([phi])
        self.scene.update(0)
        canvas: Any = self.fig.canvas
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()

    def close(self) -> None:
        """Let the figure go."""
        self.fig.clear()
