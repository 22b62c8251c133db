"""The region of attraction: which initial states of the rod a controller recovers.

The cart at rest in the rail's centre, the rod let go at ``phi0`` from upright turning at
``phi_dot0`` (scenario ``tilt:DEG:RAD_S``): does the controller bring it back and hold it
(:data:`~pendolo.robustness.sweep.BALANCED_DEG` at the end, no fault)? :func:`roa` answers
on a grid and, on its own, for the rod let go at rest: the largest tilt recovered with
every smaller one, found by bisection (docs/robustness.md). The tap of the thesis (1 N s,
ch. 12) puts the rod at ``phi_dot`` = 5.07 rad/s: far outside what a linear design's
region holds at rest, which is why the cart's motion matters as much as the rod's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pendolo.errors import InputError
from pendolo.params import RigParams
from pendolo.robustness.sweep import JOB_RIGS, Job, Outcome, run_job, run_jobs

__all__ = ["MAX_GRID", "RegionOfAttraction", "largest_tilt", "parse_grid", "roa",
           "tilt_words"]

MAX_GRID = 201
"""Largest number of points along each axis."""


@dataclass(frozen=True)
class RegionOfAttraction:
    """The grid and what was recovered on it."""

    controller: str
    phi0_deg: NDArray[np.float64]
    """The tilts [deg], ``N`` of them, along the grid's columns."""
    phi_dot0: NDArray[np.float64]
    """The rates [rad/s], ``M`` of them, along its rows."""
    recovered: NDArray[np.bool_]
    """``(M, N)``: True where the controller recovered the rod."""
    largest_tilt_deg: float | None
    """The largest tilt at rest recovered with every smaller one, either side [deg]; None
    when not even upright at rest is recovered."""
    duration: float

    def as_dict(self) -> dict[str, Any]:
        return {"controller": self.controller, "duration_s": self.duration,
                "phi0_deg": self.phi0_deg.tolist(), "phi_dot0_rad_s": self.phi_dot0.tolist(),
                "recovered": self.recovered.astype(int).tolist(),
                "recovered_fraction": round(float(self.recovered.mean()), 9),
                "largest_tilt_deg": self.largest_tilt_deg}


def parse_grid(text: str) -> tuple[int, int]:
    """``"NxM"`` -> (N tilts, M rates); both odd (the axes pass through 0), 3 to 201.

    >>> parse_grid("21x15")
    (21, 15)
    """
    parts = text.lower().split("x")
    try:
        n, m = (int(p) for p in parts) if len(parts) == 2 else (0, 0)
    except ValueError:
        n = m = 0
    if not (3 <= n <= MAX_GRID and 3 <= m <= MAX_GRID and n % 2 and m % 2):
        raise InputError(f"--grid must be NxM with N and M odd, between 3 and {MAX_GRID} "
                         f"(the axes pass through 0), got {text!r}")
    return n, m


def _job(spec: str, params: RigParams, tilts: Any, rates: Any, duration: float) -> Job:
    scenarios = tuple(f"tilt:{float(a)!r}:{float(w)!r}" for a, w in zip(tilts, rates,
                                                                           strict=True))
    return Job(spec, params, (params,) * len(scenarios), scenarios, duration, 0.0, False,
               (0,) * len(scenarios))


def tilt_words(deg: float | None) -> str:
    """The largest tilt recovered, in words: ``11.25 deg``, or why there is none.

    >>> tilt_words(11.25), tilt_words(None)
    ('11.25 deg', 'none (not even the rod let go upright at rest)')
    """
    return "none (not even the rod let go upright at rest)" if deg is None else f"{deg:.2f} deg"


def largest_tilt(params: RigParams, spec: str, *, duration: float = 10.0,
                 limit_deg: float = 60.0, tol_deg: float = 0.25) -> float | None:
    """The largest tilt at rest recovered on both sides with every smaller one [deg].

    Bisection between 0 and ``limit_deg``, both sides at once, to ``tol_deg``;
    ``limit_deg`` when even that is recovered; None when not even the rod let go upright
    at rest is (a swing-up that starts from hanging, say).
    """
    def both(deg: float) -> bool:
        outs: list[Outcome] = run_job(_job(spec, params, [deg, -deg], [0.0, 0.0], duration))
        return all(o.success for o in outs)

    if not both(0.0):
        return None
    if both(limit_deg):
        return limit_deg
    lo, hi = 0.0, limit_deg
    while hi - lo > tol_deg:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if both(mid) else (lo, mid)
    return round(lo, 6)


def roa(params: RigParams, spec: str, *, grid: tuple[int, int] = (21, 21),
        phi_max_deg: float = 30.0, rate_max: float = 3.0, duration: float = 10.0,
        scheduler: str | None = None, progress: bool = False) -> RegionOfAttraction:
    """Recovered initial states on the grid, and the largest tilt at rest (above)."""
    from pendolo.controllers.build import build

    build(spec, params)
    n, m = grid
    tilts = np.linspace(-phi_max_deg, phi_max_deg, n)
    rates = np.linspace(-rate_max, rate_max, m)
    T, W = np.meshgrid(tilts, rates)              # (m, n)
    flat_t, flat_w = T.ravel(), W.ravel()
    jobs = [_job(spec, params, flat_t[k:k + JOB_RIGS], flat_w[k:k + JOB_RIGS], duration)
            for k in range(0, flat_t.size, JOB_RIGS)]
    done = run_jobs(jobs, scheduler=scheduler, progress=progress)
    ok = np.array([o.success for outs in done for o in outs], dtype=bool).reshape(m, n)
    return RegionOfAttraction(spec, tilts, rates, ok,
                              largest_tilt(params, spec, duration=duration), duration)
