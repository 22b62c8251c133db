"""Experiments on the nonlinear rig: continuous-time runs with end stops, the open-loop tap.

:func:`integrate_rig` integrates :func:`pendolo.physics.rig.rig_dynamics` at a constant
duty with scipy's ``solve_ivp`` and handles the end stops exactly, as a hybrid system:

- free motion until the cart reaches a stop (a terminal event on ``x = +-x_stop``);
- there the inelastic stop (:func:`pendolo.physics.sensors.end_stop`) clamps ``x``,
  brings ``x_dot`` to 0 and gives the rod the matching velocity change;
- if the forces still push the cart outwards it stays in contact: the stop supplies the
  force ``N = -x_dd q(theta) / J`` that keeps ``x_dd = 0`` (so the rod swings about a
  fixed pivot, with no equation retyped) until the free ``x_dd`` turns inwards.

:func:`open_loop_tap` is the thesis' open-loop experiment (ch. 12): the rig at rest
upright, duty 0, hit at ``t = 0`` by an impulse at the cart's force input. The rod falls
and ends hanging; the cart, braked by the shorted motor, stops after about 7.5 cm.
With duty 0 and no end stop, the cart's momentum balance
``d/dt [(M+m) x_dot + m L cos(theta) theta_dot] = -b_total x_dot`` gives the exact final
displacement ``P / b_total``, ``b_total = b + beta (tau_m/r)^2 + K^2 tau_m^2 / (r^2 R_a)``
(7.46 cm for the thesis preset), whatever the rod does.

Experiments live here, above :mod:`pendolo.physics`, because they compose the physics
with an integrator; the sampled-data simulator with a controller is :mod:`pendolo.sim`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pendolo.errors import InputError, SimulationError
from pendolo.params import RigParams
from pendolo.physics.layout import STATE_SIZE
from pendolo.physics.motor import BRIDGE_MODES, effective_cartpole
from pendolo.physics.rig import check_simulable, rest_state, rig_dynamics, rig_tap
from pendolo.physics.sensors import end_stop

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["OpenLoopResult", "RigRun", "StopEvent", "integrate_rig", "open_loop_tap",
           "wrap_angle"]

Array = NDArray[np.float64]

MAX_SEGMENTS = 10_000
"""Most end-stop events one run may have before it is declared chattering."""

STOP_SLACK = 1e-12
"""How far past a stop [m] the cart must get for the stop's event to fire."""


def wrap_angle(angle: ArrayLike) -> Array:
    """Wrap angles [rad] to (-pi, pi]."""
    result: Array = np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi)
    return result


@dataclass(frozen=True)
class StopEvent:
    """The cart reaching (``"hit"``) or leaving (``"release"``) an end stop."""

    t: float
    """Time [s]."""
    side: str
    """``"left"`` or ``"right"``."""
    kind: str
    """``"hit"`` or ``"release"``."""
    x_dot: float
    """Cart speed just before the event [m/s]."""


@dataclass(frozen=True)
class RigRun:
    """A continuous-time run of the rig, sampled on a uniform grid."""

    t: Array
    """Sample times [s], shape (n,), from 0 to the duration."""
    states: Array
    """States at ``t``, shape (n, 5) (or (n, 4), as the initial state); theta is not
    wrapped."""
    stop_events: tuple[StopEvent, ...]
    """End-stop hits and releases, in time order."""
    nfev: int
    """Right-hand-side evaluations of the integrator."""
    max_abs_x: float
    """Largest ``|x|`` over the continuous run [m]: at the integrator's steps, between them
    (its dense output, :data:`PEAK_POINTS` per step) and at a stop contact, which the
    samples ``states`` can miss."""


def _check_finite(sol: Any) -> None:
    if sol.status == -1:
        raise SimulationError(f"integration failed at t = {sol.t[-1]:.6g} s ({sol.message}); "
                              f"state {np.array2string(sol.y[:, -1], precision=6)}")
    bad = ~np.all(np.isfinite(sol.y), axis=0)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise SimulationError(f"non-finite state at t = {sol.t[k]:.6g} s: "
                              f"{np.array2string(sol.y[:, k], precision=6)}")


class _Hybrid:
    """Right-hand sides and events of the free and the in-contact rig."""

    def __init__(self, params: RigParams, duty: float, disturbance: float, bridge: str):
        self.params, self.duty, self.disturbance, self.bridge = params, duty, disturbance, bridge
        self.cp = effective_cartpole(params)
        self.x_stop = params.sensors.x_stop

    def free(self, t: float, y: Array) -> Array:
        d = rig_dynamics(y, self.duty, self.params, disturbance=self.disturbance,
                         bridge=self.bridge)
        if not np.all(np.isfinite(d)):
            raise SimulationError(f"non-finite state derivative at t = {t:.6g} s, state "
                                  f"{np.array2string(np.asarray(y), precision=6)}")
        return d

    def outward_acceleration(self, y: Array, side: int) -> float:
        """``side * x_dd`` of the free rig with the cart held still."""
        held = y.copy()
        held[1] = 0.0
        return float(side * self.free(0.0, held)[1])

    def contact(self, side: int) -> Callable[[float, Array], Array]:
        def rhs(t: float, y: Array) -> Array:
            held = y.copy()
            held[1] = 0.0
            x_dd = self.free(t, held)[1]
            # the stop's force N makes x_dd = 0: x_dd is affine in F with slope J / q
            N = -x_dd * float(self.cp.q_at(held[2])) / self.cp.J
            d = rig_dynamics(held, self.duty, self.params,
                             disturbance=self.disturbance + N, bridge=self.bridge)
            d[0] = d[1] = 0.0
            return d
        return rhs

    def free_events(self) -> list[Callable[[float, Array], float]]:
        # the events sit STOP_SLACK beyond the stops, so that a cart resting at a stop
        # (x == x_stop, clamped) does not fire them again at the start of a segment
        def right(t: float, y: Array) -> float:
            return float(y[0] - (self.x_stop + STOP_SLACK))

        def left(t: float, y: Array) -> float:
            return float(y[0] + (self.x_stop + STOP_SLACK))

        for ev, direction in ((right, 1.0), (left, -1.0)):
            ev.terminal, ev.direction = True, direction  # type: ignore[attr-defined]
        return [right, left]

    def contact_events(self, side: int) -> list[Callable[[float, Array], float]]:
        def release(t: float, y: Array) -> float:
            return self.outward_acceleration(y, side)

        release.terminal, release.direction = True, -1.0  # type: ignore[attr-defined]
        return [release]


PEAK_POINTS = 8
"""Points per integrator step at which the dense output is searched for the largest |x|."""


def _peak_x(sol: Any) -> float:
    """The largest ``|x|`` of a solution: at its steps and where the cart turns.

    The dense output's ``x_dot`` is evaluated :data:`PEAK_POINTS` times per step; each sign
    change brackets a turning point, found by Brent's method on the same dense output.
    """
    from scipy.optimize import brentq

    ts = np.asarray(sol.t, dtype=float)
    peak = float(np.max(np.abs(sol.y[0]), initial=0.0))
    if ts.size < 2:
        return peak
    frac = np.arange(PEAK_POINTS) / PEAK_POINTS
    grid = np.append((ts[:-1, None] + np.diff(ts)[:, None] * frac).ravel(), ts[-1])
    v = sol.sol(grid)[1]
    for i in np.flatnonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0):
        turn = brentq(lambda t: float(sol.sol(t)[1]), grid[i], grid[i + 1], xtol=1e-12)
        peak = max(peak, abs(float(sol.sol(turn)[0])))
    return peak


def _grid(duration: float, sample: float) -> Array:
    n = max(1, math.ceil(duration / sample - 1e-9))
    return np.append(np.arange(n) * sample, duration)


def integrate_rig(params: RigParams, state0: ArrayLike, duration: float, *,
                  duty: float = 0.0, disturbance: float = 0.0, bridge: str = "brake",
                  end_stops: bool = True, sample: float = 0.01, method: str = "DOP853",
                  rtol: float = 1e-9, atol: float = 1e-11) -> RigRun:
    """Integrate the rig at a constant duty, with exact end stops.

    Parameters
    ----------
    params : RigParams
    state0 : array_like, shape (5,), or (4,) when ``L_a == 0``
        Initial state (:func:`pendolo.physics.rig.rest_state`); with ``L_a == 0`` the
        current's entry is carried along unchanged and the integrator's error control
        sees only the four mechanical states.
    duration : float
        Length of the run [s], > 0.
    duty : float
        Constant PWM duty in [-1, 1].
    disturbance : float
        Constant force on the cart [N].
    bridge : {"brake", "coast"}
    end_stops : bool
        Stop the cart at ``+-rail_length / 2`` (else the rail is endless).
    sample : float
        Output sample period [s]; the integrator chooses its own steps.
    method, rtol, atol
        Passed to ``scipy.integrate.solve_ivp``.

    Returns
    -------
    RigRun

    Raises
    ------
    SimulationError
        On a non-finite state or a failed integration, with the time and the state.
    """
    from scipy.integrate import solve_ivp

    if not (math.isfinite(duration) and duration > 0.0):
        raise InputError(f"duration must be > 0 s, got {duration!r}")
    if not (math.isfinite(sample) and sample > 0.0):
        raise InputError(f"sample must be > 0 s, got {sample!r}")
    check_simulable(params, duration=duration)          # an up-front refusal, not a hang
    if bridge not in BRIDGE_MODES:
        raise InputError(f"bridge must be one of {', '.join(BRIDGE_MODES)}, got {bridge!r}")
    y = np.array(state0, dtype=float)
    widths = (4, STATE_SIZE) if params.motor.L_a == 0.0 else (STATE_SIZE,)
    if y.ndim != 1 or y.size not in widths:
        raise InputError(f"state0 must have shape ({STATE_SIZE},)"
                         f"{' or (4,)' if len(widths) == 2 else ''} for L_a = "
                         f"{params.motor.L_a!r} H, got {y.shape}")
    if not np.all(np.isfinite(y)):
        raise InputError(f"state0 must be finite, got {np.array2string(y)}")
    hyb = _Hybrid(params, duty, disturbance, bridge)
    grid = _grid(duration, sample)
    out = np.empty((grid.size, y.size))
    n = STATE_SIZE if params.motor.L_a > 0.0 else 4      # the entries that evolve
    out[:, n:] = y[n:]
    y = y[:n]
    events: list[StopEvent] = []
    t, mode, nfev = 0.0, 0, 0                 # mode 0 free, +1 / -1 in contact right / left
    if end_stops:
        y, mode = _stop(hyb, y, t, events)
    peak = abs(float(y[0]))                   # the largest |x| so far
    for _ in range(MAX_SEGMENTS):
        rhs = hyb.free if mode == 0 else hyb.contact(mode)
        evs = (hyb.free_events() if end_stops else []) if mode == 0 else hyb.contact_events(mode)
        with np.errstate(over="ignore", invalid="ignore"):    # non-finite is checked
            sol = solve_ivp(rhs, (t, duration), y, method=method, rtol=rtol, atol=atol,
                            events=evs or None, dense_output=True)
        nfev += sol.nfev
        _check_finite(sol)
        peak = max(peak, _peak_x(sol))
        t_end, y_end = float(sol.t[-1]), sol.y[:, -1].copy()
        done = sol.status == 0
        take = (grid >= t) & ((grid < t_end) | (done & (grid <= t_end)))
        if np.any(take):
            out[take, :n] = sol.sol(grid[take]).T
        if done:
            out[-1, :n] = y_end
            peak = max(peak, abs(float(y_end[0])))
            if end_stops:                      # an event lands within round-off of a stop
                peak = min(peak, hyb.x_stop)
            return RigRun(grid, out, tuple(events), nfev, peak)
        t, y = t_end, y_end
        if mode == 0:                          # free_events() is [right, left]
            y[0] = hyb.x_stop if len(sol.t_events[0]) else -hyb.x_stop
            y, mode = _stop(hyb, y, t, events)
            peak = max(peak, abs(float(y[0])))          # at the stop
        else:
            events.append(StopEvent(t, "right" if mode > 0 else "left", "release", 0.0))
            mode = 0
    raise SimulationError(f"more than {MAX_SEGMENTS} end-stop events by t = {t:.6g} s: "
                          f"the cart chatters at a stop; state {np.array2string(y)}")


def _stop(hyb: _Hybrid, y: Array, t: float, events: list[StopEvent]) -> tuple[Array, int]:
    """Apply the end stops (the cart at or beyond one); return the state and the new mode."""
    x_stop = hyb.x_stop
    new, hit = end_stop(y, hyb.params, x_min=-x_stop, x_max=x_stop)
    if not bool(hit):
        return y, 0
    side = 1 if new[0] > 0 else -1
    events.append(StopEvent(t, "right" if side > 0 else "left", "hit", float(y[1])))
    return new, side if hyb.outward_acceleration(new, side) > 0.0 else 0


@dataclass(frozen=True)
class OpenLoopResult:
    """The open-loop tap experiment (thesis ch. 12): the run and what it shows."""

    run: RigRun
    params: RigParams = field(repr=False)
    impulse: float
    """Impulse at the cart's force input [N s]."""
    bridge: str
    label: str
    """Where the parameters come from, e.g. ``"preset thesis"``."""
    end_stops: bool = True
    """Whether the run had the end stops (``pendolo openloop --no-end-stops``: not)."""

    @property
    def duration(self) -> float:
        """Length of the run [s]."""
        return float(self.run.t[-1])

    @property
    def phi(self) -> Array:
        """Rod angle from upright, ``theta - pi`` [rad], not wrapped."""
        result: Array = self.run.states[:, 2] - np.pi
        return result

    @property
    def x(self) -> Array:
        """Cart position [m]."""
        result: Array = self.run.states[:, 0]
        return result

    @property
    def final_theta_rad(self) -> float:
        """Final rod angle from hanging, not wrapped [rad]."""
        return float(self.run.states[-1, 2])

    @property
    def final_phi_deg(self) -> float:
        """Final rod angle from upright, wrapped to (-180, 180] [deg]: +-180 is hanging."""
        return float(np.degrees(wrap_angle(self.phi[-1])))

    @property
    def cart_displacement_m(self) -> float:
        """Final minus initial cart position [m]."""
        return float(self.x[-1] - self.x[0])

    @property
    def max_abs_x_m(self) -> float:
        """Largest distance of the cart from the rail centre over the whole run [m]: the
        stop contacts and the turning points between the samples included
        (:attr:`RigRun.max_abs_x`)."""
        return float(max(self.run.max_abs_x, np.max(np.abs(self.x))))

    @property
    def end_stop_hit(self) -> bool:
        """Whether the cart reached an end stop."""
        return any(ev.kind == "hit" for ev in self.run.stop_events)

    @property
    def residual_swing_deg(self) -> float:
        """Half the peak-to-peak swing of phi over the last 10 % of the run [deg]."""
        tail = self.run.t >= 0.9 * self.duration
        return float(np.degrees(np.ptp(self.phi[tail])) / 2)

    def summary(self) -> dict[str, Any]:
        """The result as plain JSON types."""
        return {
            "final_phi_deg": self.final_phi_deg,
            "final_theta_rad": self.final_theta_rad,
            "cart_displacement_m": self.cart_displacement_m,
            "max_abs_x_m": self.max_abs_x_m,
            "residual_swing_deg": self.residual_swing_deg,
            "end_stops": self.end_stops,
            "end_stop_hit": self.end_stop_hit,
            "stop_events": [{**vars(ev), "t": round(ev.t, 9)} for ev in self.run.stop_events],
            "x_dot_after_tap_m_s": float(self.run.states[0, 1]),
            "duration_s": self.duration,
            "impulse_Ns": self.impulse,
            "bridge": self.bridge,
            "params": self.label,
        }

    def plot(self, fig: Figure | None = None) -> tuple[Figure, tuple[Axes, Axes]]:
        """Draw phi [deg] and x [cm] against time [s] on two stacked axes.

        Parameters
        ----------
        fig : matplotlib.figure.Figure, optional
            Figure to draw into; default a new one (not registered with pyplot).

        Returns
        -------
        fig, (ax_phi, ax_x)
        """
        from matplotlib.figure import Figure

        if fig is None:
            fig = Figure(figsize=(8, 6), layout="constrained")
        ax_phi, ax_x = fig.subplots(2, 1, sharex=True)
        t = self.run.t
        ax_phi.plot(t, np.degrees(self.phi), color="C0", label="rod angle phi")
        ax_phi.set_ylabel("rod angle phi from upright [deg]")
        ax_phi.axhline(180.0 * np.sign(self.phi[-1] or 1.0), color="0.5", ls=":",
                       label="hanging")
        ax_phi.legend(loc="best")
        ax_x.plot(t, 100.0 * self.x, color="C1", label="cart position x")
        ax_x.set_ylabel("cart position x [cm]")
        ax_x.set_xlabel("time t [s]")
        if self.end_stop_hit:
            for s in (-1, 1):
                ax_x.axhline(100.0 * s * self.params.sensors.x_stop, color="k", ls="--",
                             label="end stop" if s > 0 else None)
        ax_x.legend(loc="best")
        for ax in (ax_phi, ax_x):
            ax.grid(True, alpha=0.3)
        fig.suptitle(f"Open-loop response to a {self.impulse:g} N s tap at the cart, duty 0 "
                     f"({self.bridge} bridge; {self.label})")
        return fig, (ax_phi, ax_x)


def open_loop_tap(params: RigParams, *, duration: float = 60.0, impulse: float = 1.0,
                  bridge: str = "brake", end_stops: bool = True, sample: float = 0.01,
                  label: str = "preset thesis") -> OpenLoopResult:
    """The thesis' open-loop response: the upright rig at duty 0, tapped at t = 0.

    Parameters
    ----------
    params : RigParams
    duration : float
        Length of the run [s], > 0 (thesis plot: 60 s).
    impulse : float
        Impulse at the cart's force input [N s], applied with
        :func:`pendolo.physics.rig.rig_tap` (thesis ch. 12: "un impulso").
    bridge : {"brake", "coast"}
        Duty 0 on a driving bridge (armature shorted, the thesis' model) or a disabled one.
    end_stops : bool
        Stop the cart at the rail ends.
    sample : float
        Output sample period [s].
    label : str
        Where the parameters come from, for the plot's title.

    Returns
    -------
    OpenLoopResult

    Examples
    --------
    >>> from pendolo.params import preset
    >>> r = open_loop_tap(preset(), duration=60.0)
    >>> round(abs(r.final_phi_deg)), round(100 * r.cart_displacement_m, 1), r.end_stop_hit
    (180, 7.5, False)
    """
    if not math.isfinite(impulse):
        raise InputError(f"impulse must be a finite number of N s, got {impulse!r}")
    state0 = rig_tap(rest_state(params), impulse, params)
    run = integrate_rig(params, state0, duration, bridge=bridge, end_stops=end_stops,
                        sample=sample)
    return OpenLoopResult(run, params, float(impulse), bridge, label, end_stops)
