"""What a rig log must hold for :func:`pendolo.identify.rig.fit_rig`, checked before it runs.

A log the fit cannot use is refused up front, in one line naming the file, the rule and
the value (docs/identification.md):

- :func:`check_identifiable`: the rows that tell the parameters apart (coast rows for
  ``b``, driven rows for the motor, two duty levels for a dead band with ``V_max``, a
  rest for the offsets), and a cart that moves at all;
- :func:`check_budget`: the RK4 steps one simulation of the log takes, since the fit runs
  it some tens of times (the sample intervals themselves are bounded when the log is
  read, :data:`pendolo.identify.logs.MAX_RIG_INTERVAL`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from pendolo.errors import InputError
from pendolo.identify.logs import RigLog
from pendolo.identify.rigmodel import FITTABLE, noise_floor
from pendolo.params import RigParams

__all__ = ["MAX_FIT_STEPS", "MIN_REST_ROWS", "MIN_SEGMENT_ROWS", "OFFSET",
           "check_budget", "check_identifiable", "values_text"]

MIN_SEGMENT_ROWS = 10
"""Least number of coast rows (for ``b``) and of driven rows (for ``V_max``)."""

MIN_REST_ROWS = 5
"""Least number of rest rows to take the offsets from them, or to estimate the noise."""

OFFSET = "offset"
"""The name, in a fit set, of the counts' two offsets."""

MAX_FIT_STEPS = 500_000
"""Most RK4 steps of one simulation of the log: about 0.2 s of compute, 200 s of rig time
at the thesis' 1 ms step (an open-loop run on the rail lasts seconds)."""

B_RANGE = (0.0, 100.0)
"""The range of a known ``b`` [N s/m]: that of ``cartpole.b`` (:mod:`pendolo.params`)."""


def values_text(params: RigParams, names: Sequence[str]) -> str:
    """``"R_a = 24.9 Ohm, b = 0.1 N s/m"``: the fitted fields' values, for messages."""
    parts = []
    for name in names:
        spec = FITTABLE[name]
        unit = "" if spec.unit == "1" else f" {spec.unit}"
        parts.append(f"{name} = {getattr(getattr(params, spec.section), name):.4g}{unit}")
    return ", ".join(parts)


def check_identifiable(log: RigLog, names: Sequence[str], known_b: float | None) -> None:
    """Refuse a log (or a known ``b``) that cannot determine the fit set ``names``.

    Raises
    ------
    InputError
        One line: the file, the column, the rule and what the log has.
    """
    lo_b, hi_b = B_RANGE
    if known_b is not None and not (math.isfinite(known_b) and lo_b <= known_b <= hi_b):
        raise InputError(f"known b must be >= {lo_b:g} N s/m and <= {hi_b:g} N s/m, got "
                         f"{known_b!r}")
    intervals = slice(0, len(log) - 1)                 # row k holds for [t_k, t_k+1)
    coast = log.coast[intervals]
    driven = ~coast & (log.duty[intervals] != 0.0)
    if "b" in names and np.count_nonzero(coast) < MIN_SEGMENT_ROWS:
        raise InputError(
            f"{log.source}: column 'bridge' must have >= {MIN_SEGMENT_ROWS} 'coast' rows to "
            f"fit b, got {np.count_nonzero(coast)}: with the bridge driving, b and R_a enter "
            "only as b + K^2 tau_m^2/(r^2 R_a); log a coast segment or give b (--known-b)")
    if np.count_nonzero(driven) < MIN_SEGMENT_ROWS:
        raise InputError(
            f"{log.source}: column 'duty' must be nonzero on >= {MIN_SEGMENT_ROWS} 'brake' "
            f"rows to fit the motor, got {np.count_nonzero(driven)}")
    levels = np.unique(np.abs(log.duty[intervals][driven]))
    if "dead_band" in names and "V_max" in names and levels.size < 2:
        raise InputError(
            f"{log.source}: column 'duty' must take >= 2 magnitudes on driven rows to fit "
            f"dead_band with V_max, got {levels.size} ({', '.join(f'{v:g}' for v in levels)})"
            ": at one level the force shows only V_max (|d| - dead_band)/(1 - dead_band); "
            "step to two amplitudes or leave dead_band out of --fit")
    rest = noise_floor(log).rest_rows
    if OFFSET not in names and rest < MIN_REST_ROWS:
        raise InputError(
            f"{log.source}: the log must start with >= {MIN_REST_ROWS} rows at rest (duty 0, "
            f"brake) to take the counts' offsets from them, got {rest}; fit them instead "
            f"(--fit ...,{OFFSET})")
    if np.ptp(log.x_ticks) == 0.0:
        raise InputError(
            f"{log.source}: column 'x_ticks' must change for the cart to be identified, got "
            f"{log.x_ticks[0]:g} in all {len(log)} rows: the cart never moved (is the belt "
            "on, the encoder connected, the bridge powered?)")


def steps_of(log: RigLog, h: float) -> int:
    """RK4 steps of one simulation of ``log`` with steps no longer than ``h`` [s]."""
    dts = np.diff(log.t)
    return int(np.sum(np.maximum(1, np.ceil(dts / h - 1e-9))))


def check_budget(log: RigLog, h: float, reached: str | None = None) -> None:
    """Refuse a fit whose simulations would take more than :data:`MAX_FIT_STEPS` steps.

    Parameters
    ----------
    log : RigLog
    h : float
        The RK4 step [s] of the pass (:func:`pendolo.identify.rigmodel.step_for`).
    reached : str, optional
        Where the search got to (:func:`values_text`), for a pass after the first: the
        fit then failed there, rather than the log being too long.
    """
    n = steps_of(log, h)
    if n <= MAX_FIT_STEPS:
        return
    need = (f"RK4 steps of {h:.2g} s, {n} for one simulation of the log (at most "
            f"{MAX_FIT_STEPS}; the fit runs it tens of times)")
    if reached is None:
        raise InputError(f"{log.source}: the log is too long to fit: it lasts "
                         f"{log.t[-1] - log.t[0]:.4g} s and needs {need}; fit a shorter part")
    raise InputError(f"{log.source}: the rig fit failed: the search reached {reached}, a rig "
                     f"that needs {need}; start from other values (--params) or fit fewer "
                     "parameters")
