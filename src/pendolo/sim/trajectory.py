"""Results of a sampled-data run: the time series, the events, the metrics, CSV export."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["STEADY_AFTER_S", "Event", "Metrics", "Trajectory", "settling_time", "settling_times",
           "steady_duties", "steady_duty", "wrapped_phi"]

Array = NDArray[np.float64]

PHI_BAND_DEG = 0.5   # phi settled inside +-0.5 degree (thesis ch. 15 claim)
X_BAND_M = 0.005     # x settled inside +-5 mm
MIN_HOLD_S = 0.5     # and seen there for at least this long before the record ends
STEADY_AFTER_S = 3.0  # the duty's steady RMS and reversals are taken from this long after it


def steady_duty(t: Array, duty: Array, *, since: float,
                after: float = STEADY_AFTER_S) -> tuple[float | None, float | None]:
    """The duty's RMS and its sign changes per second from ``since + after`` to the end.

    What a motor feels once the disturbance is over: a duty that flips sign every
    sample reverses the armature current and hammers the gearbox's backlash even when
    the rod looks still. Zero samples are skipped in counting sign changes. Both are
    None when fewer than two samples lie in the span. One run's row of
    :func:`steady_duties`.

    Examples
    --------
    >>> t = np.arange(0.0, 5.0, 0.5)
    >>> steady_duty(t, np.array([0, 0, 0, 0, 0, 0, 0.1, -0.1, 0.1, 0.1]), since=0.0)
    (0.1, 1.3333333333333333)
    """
    rms, reversals = steady_duties(t, np.asarray(duty, dtype=float)[None], since=since,
                                   after=after)
    if math.isnan(rms[0]):
        return None, None
    return float(rms[0]), float(reversals[0])


def steady_duties(t: Array, duty: Array, *, since: float,
                  after: float = STEADY_AFTER_S) -> tuple[Array, Array]:
    """:func:`steady_duty` of each row of ``duty`` (runs sampled at the same ``t``).

    Returns the RMS and the reversals per second, one entry per row; NaN where fewer
    than two samples lie in the span. Each row's RMS is numpy's mean along the row, the
    same sum whether the row comes alone or with others.
    """
    t = np.asarray(t, dtype=float)
    window = t >= since + after - 1e-9
    d = np.ascontiguousarray(np.asarray(duty, dtype=float)[:, window])  # rows summed in order
    rows, n = d.shape
    if n < 2:
        return np.full(rows, np.nan), np.full(rows, np.nan)
    span = float(t[window][-1] - t[window][0])
    signs = np.sign(d)
    # the sign each sample continues: its own, or the last non-zero one before it
    last = np.where(signs != 0.0, np.arange(n), -1)
    np.maximum.accumulate(last, axis=1, out=last)
    held = np.where(last >= 0, np.take_along_axis(signs, np.maximum(last, 0), axis=1), 0.0)
    flips = (signs[:, 1:] != 0.0) & (held[:, :-1] != 0.0) & (signs[:, 1:] != held[:, :-1])
    rms: Array = np.sqrt(np.mean(d**2, axis=1))
    return rms, np.count_nonzero(flips, axis=1) / span


def wrapped_phi(theta: Array) -> Array:
    """The rod's angle from upright, wrapped to (-pi, pi] [rad], of the angle ``theta``
    from hanging (any shape)."""
    wrapped: Array = -np.remainder(np.pi - (np.asarray(theta) - np.pi), 2 * np.pi) + np.pi
    return wrapped


COUNT_NOUNS = {"end_stop": "contacts", "limit_switch": "presses", "saturation": "stretches"}
"""What :meth:`Event.describe` calls the parts of a merged event."""


@dataclass(frozen=True)
class Event:
    """Something that happened at one instant, or over an interval.

    Instants (a mode change, the release, a fault) have ``t_end = None``. What lasts (the
    cart at an end stop, a limit switch pressed, the duty saturated) spans ``[t, t_end)``:
    ``t`` the first sample it was seen at, ``t_end`` the first sample it was over (or the
    end of the record). Contacts that follow one another closely are one event; ``count``
    says how many (see :data:`pendolo.sim.engine.MERGE_GAP_S`).
    """

    kind: str
    t: float
    detail: str = ""
    t_end: float | None = None
    count: int = 1

    @property
    def duration(self) -> float:
        """``t_end - t`` [s]; 0 for an instant."""
        return 0.0 if self.t_end is None else self.t_end - self.t

    def describe(self) -> str:
        """The detail, with the interval and the count when there are any.

        Examples
        --------
        >>> Event("end_stop", 4.71, "right", t_end=5.5, count=3).describe()
        'right, until t = 5.500 s (3 contacts)'
        """
        if self.t_end is None:
            return self.detail
        text = f"{self.detail}, until t = {self.t_end:.3f} s"
        noun = COUNT_NOUNS.get(self.kind, "times")
        return text + (f" ({self.count} {noun})" if self.count > 1 else "")

    def as_dict(self) -> dict[str, Any]:
        """The event as JSON types; times rounded to the nanosecond (``k T_s`` as floats
        shows ``6.1450000000000005``)."""
        t_end = None if self.t_end is None else round(self.t_end, 9)
        return {"kind": self.kind, "t": round(self.t, 9), "t_end": t_end, "count": self.count,
                "detail": self.detail}


def settling_time(t: Array, y: Array, band: float, *, since: float = 0.0,
                  min_hold: float = 0.0) -> float | None:
    """Time after ``since`` from which ``|y| <= band`` holds to the end; None if never.

    A signal that enters the band less than ``min_hold`` seconds before the end of the
    record has not been seen to settle, and gives None too. One run's row of
    :func:`settling_times`.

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
    found = settling_times(t, np.asarray(y, dtype=float)[None], band, since=since,
                           min_hold=min_hold)[0]
    return None if math.isnan(found) else float(found)


def settling_times(t: Array, y: Array, band: float, *, since: float = 0.0,
                   min_hold: float = 0.0) -> Array:
    """:func:`settling_time` of each row of ``y`` (runs sampled at the same ``t``).

    Returns one time per row [s from ``since``], NaN where the row never settles.
    """
    t = np.asarray(t, dtype=float)
    after = t >= since
    t, y = t[after], np.asarray(y, dtype=float)[:, after]
    found = np.full(y.shape[0], np.nan)
    if t.size == 0:
        return found
    outside = np.abs(y) > band
    # the first sample of each row's last stay inside the band (0: inside throughout)
    inside_from = np.where(outside.any(axis=1),
                           t.size - np.argmax(outside[:, ::-1], axis=1), 0)
    ends_inside = ~outside[:, -1]
    entered = t[np.minimum(inside_from, t.size - 1)]
    held = ~(t[-1] - entered < min_hold - 1e-12)
    for row in np.flatnonzero(ends_inside & held):
        found[row] = round(float(entered[row] - since), 9)   # k T_s: no round-off digits
    return found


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
    duty_rms_steady: float | None = None
    """RMS of the duty from :data:`STEADY_AFTER_S` after the disturbance to the end;
    None when the run is shorter than that."""
    duty_reversals_per_s: float | None = None
    """Sign changes of the duty per second over the same span (zero samples skipped):
    how often the motor's current reverses once the rod is up."""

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
    mode: list[str]
    telemetry: dict[str, Array] = field(default_factory=dict)
    """The controller's telemetry, one array per name (``status.telemetry``)."""
    i_a: Array | None = None
    """The armature current at each sample [A], a state of the rig when its motor has an
    inductance (``L_a > 0``); None when ``L_a = 0``, where the current follows the
    voltage and the back EMF at once (:func:`pendolo.physics.rig.rig_current`)."""
    events: list[Event] = field(default_factory=list)
    disturbance_t: float = 0.0
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def phi_setpoint_ticks(self) -> Array:
        """The cascade's rod setpoint [ticks] (telemetry ``phi_setpoint_ticks``); zeros
        for a controller without one."""
        sp = self.telemetry.get("phi_setpoint_ticks")
        return np.zeros_like(self.t) if sp is None else sp

    @property
    def phi(self) -> Array:
        """Rod angle from upright, wrapped to (-pi, pi] [rad] (:func:`wrapped_phi`)."""
        return wrapped_phi(self.theta)

    @property
    def phi_unwrapped(self) -> Array:
        """Rod angle from upright, ``theta - pi``, continuous through turns [rad].

        A rod that falls reads +-pi once hanging and keeps counting if it swings over.
        """
        unwrapped: Array = np.unwrap(np.asarray(self.theta, dtype=float)) - np.pi
        return unwrapped

    def motion_span(self, *, max_s: float | None = None) -> tuple[float, float]:
        """The part of the run where the motion is [s, on the run's clock].

        What a filmstrip shows (``pendolo animate --filmstrip``). It starts one sample
        before the release (the rod still held upright) and ends where the story does:

        - the supervisor stopped the loop: when the rod, let go, first hangs (``|phi| =
          180`` degrees), the end of the fall; the end of the record if it never does;
        - the run settles (phi within 0.5 degree and x within 5 mm to the end, see
          :meth:`metrics`): the later of the two;
        - otherwise the whole record.

        Parameters
        ----------
        max_s : float, optional
            Longest span [s]; the span is cut to it.

        Returns
        -------
        (t0, t1) : (float, float)
            ``t0 < t1`` unless the record has a single sample.

        Examples
        --------
        >>> from pendolo.sim import simulate
        >>> t0, t1 = simulate(gains="theory", scenario="tap", duration=10.0).motion_span()
        >>> t0, 0.4 < t1 < 2.0            # the cart hits the stop at 0.37 s, the rod falls
        (0.0, True)
        """
        t = np.asarray(self.t, dtype=float)
        k0 = max(0, int(np.searchsorted(t, self.disturbance_t - 1e-9)) - 1)
        t0, t1 = float(t[k0]), float(t[-1])
        fault = next((e.t for e in self.events if e.kind == "mode"
                      and e.detail.endswith("FAULT") and e.t >= self.disturbance_t), None)
        if fault is not None:
            hanging = np.flatnonzero((t >= fault) & (np.abs(self.phi_unwrapped) >= np.pi))
            if hanging.size:
                t1 = float(t[hanging[0]])
        else:
            m = self.metrics()
            if m.phi_settle_s is not None and m.x_settle_s is not None:
                t1 = self.disturbance_t + max(m.phi_settle_s, m.x_settle_s)
        if max_s is not None:
            t1 = min(t1, t0 + float(max_s))
        if not t1 > t0:
            t1 = float(t[-1])
        return t0, t1

    def metrics(self) -> Metrics:
        """Settling times, peaks and effort after the disturbance (docs/simulation.md)."""
        after = self.t >= self.disturbance_t
        duty = self.duty[after]
        dt = float(self.t[1] - self.t[0]) if self.t.size > 1 else 0.0
        phi_deg = np.degrees(self.phi)
        rms_steady, reversals = steady_duty(self.t, self.duty, since=self.disturbance_t)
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
            duty_rms_steady=rms_steady,
            duty_reversals_per_s=reversals,
        )

    COLUMNS = ("t", "x", "x_dot", "theta", "theta_dot", "phi", "duty", "x_ticks", "phi_ticks")
    """The CSV's first columns; the telemetry's names and ``mode`` follow."""

    @property
    def columns(self) -> tuple[str, ...]:
        """The CSV's columns: :data:`COLUMNS`, the telemetry's names, ``mode``."""
        return (*self.COLUMNS, *self.telemetry, "mode")

    def to_csv(self) -> str:
        """The time series as CSV text, SI units, one row per sample."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.columns)
        phi = self.phi
        tel = list(self.telemetry.values())
        for k in range(self.t.size):
            w.writerow([f"{self.t[k]:.6f}", repr(float(self.x[k])), repr(float(self.x_dot[k])),
                        repr(float(self.theta[k])), repr(float(self.theta_dot[k])),
                        repr(float(phi[k])), repr(float(self.duty[k])), int(self.x_ticks[k]),
                        int(self.phi_ticks[k]), *[repr(float(v[k])) for v in tel],
                        self.mode[k]])
        return buf.getvalue()
