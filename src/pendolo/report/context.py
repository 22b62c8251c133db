"""What a report section is given and what it returns.

A section is a function ``section(ctx: Context) -> Section``: it reads the parameters,
the options and the shared results from :class:`Context` and returns its parts (HTML
text, :class:`~pendolo.report.html.Table`, :class:`~pendolo.report.html.Plot`). The
sections and the builder both import these types and nothing of each other; the list of
sections is :data:`pendolo.report.registry.SECTIONS` (docs/architecture.md).

Examples
--------
>>> def hello(ctx: Context) -> Section:
...     return Section("Hello", [f"<p>M = {ctx.params.cartpole.M:g} kg</p>"])
>>> from pendolo.params import preset
>>> section = hello(Context(preset()))
>>> section.key, section.parts
('hello', ['<p>M = 0.564 kg</p>'])
"""

from __future__ import annotations

import re
import shlex
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from pendolo.params import RigParams, preset
from pendolo.report.html import Plot, Table

__all__ = ["Context", "Part", "ReportOptions", "Section", "SectionFunction"]

Part = str | Table | Plot
"""What a section is made of: raw HTML, a table, or a figure."""


@dataclass(frozen=True)
class ReportOptions:
    """How long the report's runs are, and the figures' resolution.

    Attributes
    ----------
    openloop_s : float
        Length of the open-loop tap [s] (the thesis' plot: 60 s).
    closedloop_s : float
        Simulated time after the release in the closed-loop runs [s].
    filmstrip_s : float
        Part of the closed-loop run the filmstrip shows, from the release [s].
    filmstrip_frames : int
        Instants in the filmstrip.
    fall_lengths : int
        Rod lengths in the mass-distribution sweep, 0.1 to 1.5 m.
    dpi : int
        Resolution of the embedded figures.
    investigation_sample_times : tuple of float
        Sample periods [s] of the gain investigation (``pendolo gains --investigate``
        tries 1, 2, 5 and 10 ms).
    robustness_rigs : int
        Random rigs of the controllers' comparison.
    roa_grid : tuple of int
        Tilts by rates of the regions of attraction (both odd).
    """

    openloop_s: float = 60.0
    closedloop_s: float = 10.0
    filmstrip_s: float = 1.5
    filmstrip_frames: int = 6
    fall_lengths: int = 57
    dpi: int = 100
    investigation_sample_times: tuple[float, ...] = (0.001, 0.002, 0.005, 0.010)
    robustness_rigs: int = 50
    roa_grid: tuple[int, int] = (11, 9)

    @classmethod
    def quick(cls) -> ReportOptions:
        """Short runs and coarse sweeps: a draft (``pendolo report --quick``)."""
        return cls(openloop_s=8.0, closedloop_s=2.0, filmstrip_s=1.0, fall_lengths=8, dpi=60,
                   investigation_sample_times=(0.005,), robustness_rigs=8, roa_grid=(5, 3))


@dataclass
class Context:
    """What every section sees: parameters, options, a cache.

    Attributes
    ----------
    params : RigParams
    options : ReportOptions
    params_file : str or None
        The ``--params`` file, for the commands the report prints.
    cache : dict
        Results computed once and shared by sections (see :meth:`cached`).
    commands : list of str
        Every command the sections have printed so far, in order.
    """

    params: RigParams
    options: ReportOptions = field(default_factory=ReportOptions)
    params_file: str | None = None
    cache: dict[str, Any] = field(default_factory=dict)
    commands: list[str] = field(default_factory=list)

    @property
    def thesis(self) -> bool:
        """Whether the parameters are the thesis preset."""
        return self.params == preset("thesis")

    @property
    def source(self) -> str:
        """Where the parameters come from, in words."""
        return f"parameter file {self.params_file}" if self.params_file else "preset thesis"

    def cached(self, key: str, compute: Callable[[], Any]) -> Any:
        """The result of ``compute()``, computed once per ``key``."""
        if key not in self.cache:
            self.cache[key] = compute()
        return self.cache[key]

    def command(self, name: str, *args: str) -> str:
        """A command line with this report's ``--params``."""
        words = ["pendolo", name]
        if self.params_file:
            words += ["--params", self.params_file]
        return " ".join([*(shlex.quote(w) for w in words), *args])


@dataclass
class Section:
    """One chapter of the report.

    Attributes
    ----------
    title : str
    parts : sequence of str, Table or Plot
        In reading order; strings are HTML (use the helpers of :mod:`pendolo.report.html`).
    chapter : str
        The thesis chapters it follows, e.g. ``"ch. 6"``.
    commands : list of str
        Command lines that regenerate its numbers and figures.
    data : dict
        JSON-ready results for the sidecar (e.g. the whole ``pendolo model --json``).
    key : str
        Anchor and sidecar key; default: from the title.
    """

    title: str
    parts: Sequence[Part]
    chapter: str = ""
    commands: list[str] = field(default_factory=list)
    data: dict[str, Any] = field(default_factory=dict)
    key: str = ""

    def __post_init__(self) -> None:
        if not self.key:
            self.key = re.sub(r"[^a-z0-9]+", "-", self.title.lower()).strip("-")

    @property
    def tables(self) -> list[Table]:
        return [p for p in self.parts if isinstance(p, Table)]

    @property
    def plots(self) -> list[Plot]:
        return [p for p in self.parts if isinstance(p, Plot)]


SectionFunction = Callable[[Context], Section]
