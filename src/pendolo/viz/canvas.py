"""Figures outside pyplot, drawn by Agg, and the one PNG writer.

Every figure pendolo draws is a :class:`matplotlib.figure.Figure` built directly and
given its own Agg canvas (``Figure()`` + ``FigureCanvasAgg(fig)``): pyplot is never
imported, no figure is registered with it, and the backend is never chosen: a user who
picked one (an interactive one, say) keeps it, and drawing needs no display. matplotlib
is imported inside the functions, so importing this module is cheap.

Examples
--------
>>> fig, ax = subplots(1, 1, width=3.0, height=2.0)
>>> _ = ax.plot([0.0, 1.0], [0.0, 1.0])
>>> figure_png(fig, dpi=50)[:8]
b'\\x89PNG\\r\\n\\x1a\\n'
"""

from __future__ import annotations

import io
from typing import TYPE_CHECKING, Any, Literal

if TYPE_CHECKING:
    from matplotlib.figure import Figure

Layout = Literal["constrained", "compressed", "tight"] | None

__all__ = ["figure", "figure_png", "subplots"]


def figure(width: float, height: float, *, layout: Layout = "constrained") -> Figure:
    """A new figure of ``width`` by ``height`` inches on an Agg canvas, outside pyplot.

    Parameters
    ----------
    width, height : float
        Size [in].
    layout : {"constrained", "compressed", "tight"} or None
        matplotlib's layout engine; ``None`` for none.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout=layout)
    FigureCanvasAgg(fig)
    return fig


def subplots(nrows: int, ncols: int = 1, *, width: float, height: float,
             **options: Any) -> tuple[Figure, Any]:
    """A new figure (:func:`figure`) with a grid of axes: ``Figure.subplots(nrows, ncols)``.

    ``options`` go to :meth:`matplotlib.figure.Figure.subplots` (``sharex``, ``squeeze``, ...).
    """
    fig = figure(width, height)
    return fig, fig.subplots(nrows, ncols, **options)


def figure_png(fig: Figure, *, dpi: float = 110) -> bytes:
    """The figure as PNG bytes, without the matplotlib version in them.

    The one PNG writer of the package: every command's ``--plot``, the report's embedded
    figures and its ``--figures`` files go through it. The figure is left as it was (a
    pyplot figure stays open, on its own canvas).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    dpi : float
        Resolution [dots per inch].

    Returns
    -------
    bytes
    """
    buf = io.BytesIO()
    # "Software": None leaves out the version, so the same figure gives the same bytes
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return buf.getvalue()
