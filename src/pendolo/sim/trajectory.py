"""Results of a sampled-data run: the time series, the events, the metrics, CSV export."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["Event", "Metrics", "Trajectory", "settling_time"]

Array = NDArray[np.float64]

PHI_BAND_DEG = 0.5   # phi settled inside +-0.5 degree (issue 4, thesis ch. 15 claim)
X_BAND_M = 0.005     # x settled inside +-5 mm
MIN_HOLD_S = 0.5     # and seen there for at least this long before the record ends


@dataclass(frozen=True)
class Event:
    """Something that happened at one instant: a limit switch, a fault, a mode change."""

    kind: str
    t: float
    detail: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "t": self.t, "detail": self.detail}


def settling_time(t: Array, y: Array, band: float, *, since: float = 0.0,
                  min_hold: float = 0.0) -> float | None:
    """Time after ``since`` from which ``|y| <= band`` holds to the end; None if never.

    A signal that enters the band less than ``min_hold`` seconds before the end of the
    record has not been seen to settle, and gives None too.

    Parameters
    ----------
    t, y : ndarray, shape (n,)
        Sample times [s] and the signal.
    band : float
        Half-width of the band, in the units of ``y``.
    since : float
        The instant the disturbance hit [s]; the result is measured from it.
    min_hold : float
        How long the signal must be seen inside the band [s].

    Examples
    --------
    >>> import numpy as np
    >>> settling_time(np.arange(5.0), np.array([3, 2, 0.5, 0.1, 0.0]), 1.0)
    2.0
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    after = t >= since
    t, y = t[after], y[after]
    if t.size == 0 or abs(y[-1]) > band:
        return None
    outside = np.flatnonzero(np.abs(y) > band)
    entered = t[0] if outside.size == 0 else t[outside[-1] + 1]
    if t[-1] - entered < min_hold - 1e-12:
        return None
    return float(entered - since)


@dataclass(frozen=True)
class Metrics:
    """What a run achieved after its disturbance (all times from the disturbance) [SI].

    Settling: phi inside +-0.5 degree and x inside +-5 mm from then to the end of the run,
    seen there for at least 0.5 s; None when the run never settles.
    """

    phi_settle_s: float | None
    x_settle_s: float | None
    peak_phi_deg: float
    peak_x_m: float
    peak_duty: float
    rms_duty: float
    time_saturated_s: float

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass
class Trajectory:
    """The time series of one run, sampled once per controller period.

    Arrays have one entry per sample ``t_k = k T_s``: the plant state at the sample
    instant, what the controller measured, what it commanded for the next period.
    """

    t: Array
    x: Array
    x_dot: Array
    theta: Array
    theta_dot: Array
    duty: Array
    x_ticks: NDArray[np.int64]
    phi_ticks: NDArray[np.int64]
    phi_setpoint_ticks: Array
    mode: list[str]
    events: list[Event] = field(default_factory=list)
    disturbance_t: float = 0.0
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def phi(self) -> Array:
        """Rod angle from upright, wrapped to (-pi, pi] [rad]."""
        wrapped: Array = -np.remainder(np.pi - (self.theta - np.pi), 2 * np.pi) + np.pi
        return wrapped

    def metrics(self) -> Metrics:
        """Settling times, peaks and effort after the disturbance (issue 4)."""
        after = self.t >= self.disturbance_t
        duty = self.duty[after]
        dt = float(self.t[1] - self.t[0]) if self.t.size > 1 else 0.0
        phi_deg = np.degrees(self.phi)
        return Metrics(
            phi_settle_s=settling_time(self.t, phi_deg, PHI_BAND_DEG, since=self.disturbance_t,
                                       min_hold=MIN_HOLD_S),
            x_settle_s=settling_time(self.t, self.x, X_BAND_M, since=self.disturbance_t,
                                     min_hold=MIN_HOLD_S),
            peak_phi_deg=float(np.max(np.abs(phi_deg[after]), initial=0.0)),
            peak_x_m=float(np.max(np.abs(self.x[after]), initial=0.0)),
            peak_duty=float(np.max(np.abs(duty), initial=0.0)),
            rms_duty=float(math.sqrt(np.mean(duty**2))) if duty.size else 0.0,
            time_saturated_s=float(np.sum(np.abs(duty) >= 1.0 - 1e-12) * dt),
        )

    COLUMNS = ("t", "x", "x_dot", "theta", "theta_dot", "phi", "duty", "x_ticks", "phi_ticks",
               "phi_setpoint_ticks", "mode")

    def to_csv(self) -> str:
        """The time series as CSV text, SI units, one row per sample."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.COLUMNS)
        phi = self.phi
        for k in range(self.t.size):
            w.writerow([f"{self.t[k]:.6f}", repr(float(self.x[k])), repr(float(self.x_dot[k])),
                        repr(float(self.theta[k])), repr(float(self.theta_dot[k])),
                        repr(float(phi[k])), repr(float(self.duty[k])), int(self.x_ticks[k]),
                        int(self.phi_ticks[k]), repr(float(self.phi_setpoint_ticks[k])),
                        self.mode[k]])
        return buf.getvalue()
