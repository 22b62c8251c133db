"""Encoders, limit switches and end stops of the rail (thesis ch. 9, 16, 17).

Conventions, stated once for the sensor boundary:

- the encoders are relative (thesis ch. 17): counts are 0 at calibration, with the rod
  upright (``theta = pi``) and the cart at the rail centre; ``x_ticks`` counts
  ``x * rail_ticks / rail_length`` (39540 ticks per 0.39 m, about 101385 ticks/m) and
  ``phi_ticks`` counts ``(theta - pi) * ticks_per_rev / (2 pi)`` (2000 ticks/rev), both
  positive in the positive direction of ``x`` and ``phi`` (thesis ch. 9);
- a quadrature counter changes by one at each edge it crosses, so it reports the whole
  number of tick cells between the calibration position and now:
  ``count = floor(u + phase)``, ``u`` the displacement in ticks and ``phase`` where the
  calibration position sits inside its cell (0.5: the count is ``u`` rounded);
- the end stops are at ``x = +-rail_length / 2``; the limit switches close
  ``switch_inset`` before them. The board reads a switch through an RC low-pass (thesis
  ch. 16: 10 uF across R2 on the left one), a delay of ``switch_debounce``, and latches
  its closing edges, so every contact is seen, however brief, ``switch_debounce`` after
  it began (:class:`LimitSwitch`).
"""

from __future__ import annotations

from collections import deque
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pendolo.params import CartPoleParams, RigParams, SensorParams, q_of
from pendolo.physics.cartpole import cartpole_of
from pendolo.physics.motor import effective_cartpole

__all__ = [
    "LimitSwitch",
    "QuadratureEncoder",
    "RailSwitches",
    "RigEncoders",
    "RigSensors",
    "SensorReadings",
    "apply_end_stops",
    "end_stop",
    "end_stop_of",
    "ideal_ticks",
    "quantize",
]

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]

THETA_CALIBRATION = np.pi
"""The rod's angle at calibration: upright (thesis ch. 17)."""

TIME_TOL = 1e-9
"""Slack [s] in comparing times, so ``k T_s`` grids meet a debounce time exactly."""


def _check_phase(phase: float) -> float:
    phase = float(phase)
    if not 0.0 <= phase < 1.0:
        raise ValueError(f"phase must be >= 0 and < 1 tick, got {phase!r}")
    return phase


def quantize(position: ArrayLike, ticks_per_unit: float, *, zero: ArrayLike = 0.0,
             phase: float = 0.5) -> IntArray:
    """Whole ticks an ideal quadrature counter shows, relative to ``zero``.

    ``count = floor((position - zero) * ticks_per_unit + phase)``: the error
    ``count - (position - zero) * ticks_per_unit`` lies in ``(phase - 1, phase]``, so it
    is below one tick for any phase and at most half a tick for ``phase = 0.5``.

    Parameters
    ----------
    position : array_like
        True position [m or rad].
    ticks_per_unit : float
        Encoder scale [ticks/m or ticks/rad].
    zero : array_like
        Position at calibration, where the count is 0.
    phase : float
        Where the calibration position sits in its tick cell, in [0, 1).

    Examples
    --------
    >>> quantize([0.0, 0.004, -0.004], 1000.0 / np.pi).tolist()   # rod: 2000 ticks/rev
    [0, 1, -1]
    """
    phase = _check_phase(phase)
    u = (np.asarray(position, dtype=float) - np.asarray(zero, dtype=float)) * ticks_per_unit
    return np.floor(u + phase).astype(np.int64)


def ideal_ticks(state: ArrayLike, sensors: SensorParams | RigParams) -> tuple[Array, Array]:
    """Unquantised encoder readings ``(x_ticks, phi_ticks)`` of a state (ch. 9).

    ``x_ticks = x * rail_ticks / rail_length``, ``phi_ticks = (theta - pi) * ticks/rad``,
    as floats: the "ideal sensing" option of a simulation.
    """
    s = sensors.sensors if isinstance(sensors, RigParams) else sensors
    st = np.asarray(state, dtype=float)
    x_ticks: Array = st[..., 0] * s.ticks_per_m
    phi_ticks: Array = (st[..., 2] - THETA_CALIBRATION) * s.ticks_per_rad
    return x_ticks, phi_ticks


class QuadratureEncoder:
    """An incremental encoder read by a quadrature counter (thesis ch. 9).

    It counts the tick edges crossed since calibration, one by one, as the hardware
    does. Without noise and misses the count is :func:`quantize` of the position.

    Parameters
    ----------
    ticks_per_unit : float
        Scale [ticks/m or ticks/rad], > 0.
    zero : array_like
        Position where the count is 0 (calibration); its shape is the batch shape.
    phase : float
        Where ``zero`` sits inside its tick cell, in [0, 1); 0.5 rounds.
    noise : float
        Standard deviation of the edge jitter [ticks], >= 0: each reading quantises
        ``u + noise * N(0, 1)``, so a count flickers near an edge.
    miss_probability : float
        Probability in [0, 1) that the counter misses an edge it crosses; misses
        accumulate (a relative encoder never recovers them).
    rng : int or numpy.random.Generator, optional
        Seed or generator for the noise and the misses (deterministic when seeded).

    Examples
    --------
    >>> enc = QuadratureEncoder(1000.0 / np.pi)
    >>> int(enc.update(0.5))                 # 0.5 rad = 159.15 ticks
    159
    """

    def __init__(self, ticks_per_unit: float, *, zero: ArrayLike = 0.0, phase: float = 0.5,
                 noise: float = 0.0, miss_probability: float = 0.0,
                 rng: int | np.random.Generator | None = None) -> None:
        if not ticks_per_unit > 0.0:
            raise ValueError(f"ticks_per_unit must be > 0, got {ticks_per_unit!r}")
        if not noise >= 0.0:
            raise ValueError(f"noise must be >= 0 ticks, got {noise!r}")
        if not 0.0 <= miss_probability < 1.0:
            raise ValueError(f"miss_probability must be >= 0 and < 1, got {miss_probability!r}")
        self.ticks_per_unit = float(ticks_per_unit)
        self.phase = _check_phase(phase)
        self.noise = float(noise)
        self.miss_probability = float(miss_probability)
        self._rng = np.random.default_rng(rng)
        self.calibrate(zero)

    def __repr__(self) -> str:
        return (f"QuadratureEncoder(ticks_per_unit={self.ticks_per_unit:g}, "
                f"phase={self.phase:g}, noise={self.noise:g}, "
                f"miss_probability={self.miss_probability:g})")

    def calibrate(self, position: ArrayLike) -> None:
        """Set the count to 0 at ``position`` (the thesis' calibration, ch. 17)."""
        self._zero = np.array(position, dtype=float)
        self._cell = np.zeros(self._zero.shape, dtype=np.int64)   # cell of the last reading
        self._count = np.zeros(self._zero.shape, dtype=np.int64)

    @property
    def count(self) -> IntArray:
        """The counter's value [ticks] at the last :meth:`update`."""
        return self._count.copy()

    def update(self, position: ArrayLike) -> IntArray:
        """Feed the true position [m or rad]; return the count [ticks].

        Call it often enough for the quantity to move a few ticks at most between calls
        only if misses matter: without misses the count does not depend on the path.
        """
        u = (np.asarray(position, dtype=float) - self._zero) * self.ticks_per_unit
        if self.noise > 0.0:
            u = u + self.noise * self._rng.standard_normal(np.shape(u))
        cell = np.floor(u + self.phase).astype(np.int64)
        crossed = cell - self._cell                          # signed edges crossed
        if self.miss_probability > 0.0:
            missed = self._rng.binomial(np.abs(crossed), self.miss_probability)
            crossed = crossed - np.sign(crossed) * missed
        self._cell = cell
        self._count = self._count + crossed
        return self.count


class RigEncoders:
    """The cart's and the rod's encoders, calibrated together (thesis ch. 9, 17).

    Parameters
    ----------
    sensors : SensorParams or RigParams
    calibration : array_like, shape (..., 4)
        State at calibration; default the rod upright and the cart centred.
    phase, noise, miss_probability : float
        As in :class:`QuadratureEncoder`, the same for both encoders.
    rng : int or numpy.random.Generator, optional
        One generator shared by the two encoders.
    """

    def __init__(self, sensors: SensorParams | RigParams, *,
                 calibration: ArrayLike = (0.0, 0.0, np.pi, 0.0), phase: float = 0.5,
                 noise: float = 0.0, miss_probability: float = 0.0,
                 rng: int | np.random.Generator | None = None) -> None:
        s = sensors.sensors if isinstance(sensors, RigParams) else sensors
        gen = np.random.default_rng(rng)
        cal = np.asarray(calibration, dtype=float)
        self.cart = QuadratureEncoder(s.ticks_per_m, zero=cal[..., 0], phase=phase,
                                      noise=noise, miss_probability=miss_probability, rng=gen)
        self.rod = QuadratureEncoder(s.ticks_per_rad, zero=cal[..., 2], phase=phase,
                                     noise=noise, miss_probability=miss_probability, rng=gen)

    def calibrate(self, state: ArrayLike) -> None:
        """Zero both counts at ``state`` (shape (..., 4) or more)."""
        st = np.asarray(state, dtype=float)
        self.cart.calibrate(st[..., 0])
        self.rod.calibrate(st[..., 2])

    def update(self, state: ArrayLike) -> tuple[IntArray, IntArray]:
        """Counts ``(x_ticks, phi_ticks)`` at ``state`` (shape (..., 4) or more)."""
        st = np.asarray(state, dtype=float)
        return self.cart.update(st[..., 0]), self.rod.update(st[..., 2])


class LimitSwitch:
    """A limit switch at one end of the rail, read through an RC filter and a latch (ch. 16).

    The contact is closed while the cart is at or beyond ``position`` (``x >= position``
    on the right, ``x <= position`` on the left). The board reads it through the thesis'
    RC low-pass (10 uF across R2), modelled as a pure delay of ``debounce`` seconds: a
    low-pass delays a contact, it does not hide one that closes the switch. Every closing
    edge of the filtered input is latched (an edge interrupt sets a flag, which the
    reading at the next sample clears), so a contact is never missed however brief it is.
    The reading at time ``t`` is pressed when the contact was closed at some instant of
    ``(t_prev - debounce, t - debounce]``, ``t_prev`` the time of the previous reading:

    - a press is reported ``debounce`` after it began, at the first :meth:`update` from
      then on, and held ``debounce`` after it ended (times compared to within 1 ns, so
      a sample grid ``k T_s`` meets it exactly);
    - a contact shorter than a sample is reported once, ``debounce`` late;
    - between the instants it is fed, the contact holds its last fed value.

    The contact is fed at the instants of :meth:`update`, with, for what happened in
    between, ``touched``: the cart reached the switch at some instant since the previous
    update (the simulator tells it from the path between two samples).

    Parameters
    ----------
    position : float
        Where the switch trips [m].
    side : {"left", "right"}
    debounce : float
        Delay of the RC filter [s], >= 0 (0: the raw contact, latched).
    pressed : array_like of bool
        Initial contact and reading; its shape is the batch shape.

    Examples
    --------
    >>> sw = LimitSwitch(0.195, "right", debounce=0.005)
    >>> [bool(sw.update(c, t)) for c, t in [(False, 0.0), (True, 0.005), (False, 0.01),
    ...                                       (False, 0.015)]]
    [False, False, True, False]
    """

    def __init__(self, position: float, side: str, *, debounce: float = 0.005,
                 pressed: ArrayLike = False) -> None:
        if side not in ("left", "right"):
            raise ValueError(f"unknown side {side!r}; expected one of 'left', 'right'")
        if not debounce >= 0.0:
            raise ValueError(f"debounce must be >= 0 s, got {debounce!r}")
        self.position = float(position)
        self.side = side
        self.debounce = float(debounce)
        self.reset(pressed)

    def __repr__(self) -> str:
        return (f"LimitSwitch(position={self.position:g}, side={self.side!r}, "
                f"debounce={self.debounce:g})")

    def reset(self, pressed: ArrayLike = False) -> None:
        """Forget the history; the contact and the reading are ``pressed``."""
        self._pressed = np.array(pressed, dtype=bool)
        self._level = self._pressed.copy()          # the filtered contact, last consumed
        self._pending: deque[tuple[float, NDArray[np.bool_], NDArray[np.bool_]]] = deque()
        self._t: float | None = None

    def contact(self, x: ArrayLike) -> NDArray[np.bool_]:
        """The raw contact at cart position ``x`` [m]."""
        xa = np.asarray(x, dtype=float)
        result: NDArray[np.bool_] = (xa >= self.position if self.side == "right"
                                     else xa <= self.position)
        return result

    @property
    def pressed(self) -> NDArray[np.bool_]:
        """The state read at the last :meth:`update`."""
        return self._pressed.copy()

    def update(self, raw: ArrayLike, t: float, touched: ArrayLike = False
               ) -> NDArray[np.bool_]:
        """Feed the contact (bool) at time ``t`` [s]; return the reading at ``t``.

        ``touched`` (bool) says the contact closed at some instant since the previous
        update, even if it is open at ``t``.
        """
        if self._t is not None and t < self._t:
            raise ValueError(f"time must not go backwards: got t = {t!r} s after {self._t!r} s")
        self._t = t
        closed = np.asarray(raw, dtype=bool)
        self._pending.append((t, closed, closed | np.asarray(touched, dtype=bool)))
        due = t - self.debounce + TIME_TOL
        seen = None
        while self._pending and self._pending[0][0] <= due:
            _, self._level, reached = self._pending.popleft()
            seen = reached if seen is None else seen | reached
        out = np.asarray(self._level if seen is None else seen)
        self._pressed = np.array(np.broadcast_to(out, np.broadcast_shapes(out.shape, closed.shape)),
                                 dtype=bool)
        return self.pressed

    def sense(self, x: ArrayLike, t: float, reach: ArrayLike | None = None
              ) -> NDArray[np.bool_]:
        """:meth:`update` with the contact at cart position ``x`` [m] at time ``t`` [s].

        ``reach`` [m], optional: the cart's farthest position towards the switch since
        the previous call (the largest ``x`` for the right switch, the smallest for the
        left one); the switch is touched if it lies at or beyond ``position``.
        """
        touched = False if reach is None else self.contact(reach)
        return self.update(self.contact(x), t, touched)


class RailSwitches:
    """The two limit switches, at ``+-(rail_length/2 - switch_inset)`` (thesis ch. 16)."""

    def __init__(self, sensors: SensorParams | RigParams, *, pressed: ArrayLike = False
                 ) -> None:
        s = sensors.sensors if isinstance(sensors, RigParams) else sensors
        self.left = LimitSwitch(-s.switch_x, "left", debounce=s.switch_debounce,
                                pressed=pressed)
        self.right = LimitSwitch(s.switch_x, "right", debounce=s.switch_debounce,
                                 pressed=pressed)

    def sense(self, x: ArrayLike, t: float,
              swept: tuple[ArrayLike, ArrayLike] | None = None
              ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """Readings ``(left, right)`` at cart position ``x`` [m] and time ``t`` [s].

        ``swept = (x_lo, x_hi)`` [m], optional: the lowest and highest cart positions
        since the previous reading, which latch a switch the cart touched in between.
        """
        lo, hi = (None, None) if swept is None else swept
        return self.left.sense(x, t, lo), self.right.sense(x, t, hi)


class SensorReadings(NamedTuple):
    """What the board reads at one sample: ticks and switch states."""

    x_ticks: IntArray
    """Cart encoder count [ticks], 0 at calibration."""
    phi_ticks: IntArray
    """Rod encoder count [ticks], 0 at calibration (upright)."""
    left: NDArray[np.bool_]
    """Left limit switch, as the board reads it (delayed and latched)."""
    right: NDArray[np.bool_]
    """Right limit switch, as the board reads it (delayed and latched)."""


class RigSensors:
    """Everything the board reads: the two encoders and the two limit switches.

    Parameters
    ----------
    sensors : SensorParams or RigParams
    calibration : array_like, shape (..., 4)
        State at calibration (default upright, centred); its batch shape is the
        sensors' batch shape.
    phase, noise, miss_probability, rng
        Encoder options, see :class:`QuadratureEncoder`.

    Examples
    --------
    >>> from pendolo.params import SensorParams
    >>> board = RigSensors(SensorParams())
    >>> r = board.read([0.1, 0.0, np.pi + 0.1, 0.0], t=0.0)
    >>> int(r.x_ticks), int(r.phi_ticks), bool(r.left), bool(r.right)
    (10138, 32, False, False)
    """

    def __init__(self, sensors: SensorParams | RigParams, *,
                 calibration: ArrayLike = (0.0, 0.0, np.pi, 0.0), phase: float = 0.5,
                 noise: float = 0.0, miss_probability: float = 0.0,
                 rng: int | np.random.Generator | None = None) -> None:
        self.encoders = RigEncoders(sensors, calibration=calibration, phase=phase,
                                    noise=noise, miss_probability=miss_probability, rng=rng)
        batch = np.shape(np.asarray(calibration, dtype=float)[..., 0])
        self.switches = RailSwitches(sensors, pressed=np.zeros(batch, dtype=bool))

    def read(self, state: ArrayLike, t: float,
             swept: tuple[ArrayLike, ArrayLike] | None = None) -> SensorReadings:
        """Counts and switch readings at ``state`` and time ``t`` [s].

        ``swept = (x_lo, x_hi)`` [m], optional: the cart's lowest and highest positions
        since the previous reading (see :meth:`RailSwitches.sense`).
        """
        st = np.asarray(state, dtype=float)
        x_ticks, phi_ticks = self.encoders.update(st)
        left, right = self.switches.sense(st[..., 0], t, swept)
        return SensorReadings(x_ticks, phi_ticks, left, right)


def end_stop(state: ArrayLike, params: CartPoleParams | RigParams, *, x_min: float,
             x_max: float) -> tuple[Array, NDArray[np.bool_]]:
    """Halt the cart at a hard stop: an inelastic, impulsive constraint.

    Where the cart is at or beyond a stop and moving outwards, its position is clamped
    to the stop and an impulse ``P`` on the cart brings ``x_dot`` to 0; the rod gets the
    velocity change the same impulse causes through the mass matrix
    (:func:`~pendolo.physics.cartpole.tap`)::

        x_dot + J P / q(theta) = 0   =>   P = -x_dot q(theta) / J
        theta_dot' = theta_dot - m L cos(theta) P / q = theta_dot + m L cos(theta) x_dot / J

    so the rod's angular momentum about the pivot, ``m L cos(theta) x_dot + J theta_dot``,
    is conserved. A cart beyond a stop but moving inwards is only clamped.

    Parameters
    ----------
    state : array_like, shape (..., 5), or the cart-pendulum's (..., 4)
        Rig state (:data:`pendolo.physics.layout.RIG_STATE`); the fifth entry, the
        armature current, passes through.
    params : CartPoleParams or RigParams
        For RigParams the rotor, which stops with the cart, is included
        (:func:`~pendolo.physics.motor.effective_cartpole`).
    x_min, x_max : float
        The stops [m], ``x_min < x_max``.

    Returns
    -------
    state : ndarray, same shape
    hit : ndarray of bool
        Where a stop acted.
    """
    if not x_min < x_max:
        raise ValueError(f"x_min must be < x_max, got {x_min!r} and {x_max!r}")
    cp = effective_cartpole(params) if isinstance(params, RigParams) else cartpole_of(params)
    st = np.array(state, dtype=float)
    st[..., 0], st[..., 1], st[..., 3], hit = end_stop_of(
        st[..., 0], st[..., 1], st[..., 2], st[..., 3], x_min, x_max, cp.M, cp.m, cp.L, cp.J)
    return st, np.asarray(hit)


def end_stop_of(x: Any, x_d: Any, th: Any, th_d: Any, x_min: float, x_max: float, M: float,
                m: float, L: float, J: float) -> tuple[Any, Any, Any, Any]:
    """:func:`end_stop` on plain numbers or arrays: ``(x, x_dot, theta_dot, hit)``.

    The one copy of the stop's law: the numpy simulator (:func:`end_stop`) and the batch's
    compiled kernel (:mod:`pendolo.sim.batch`) both call it. ``M`` and ``J`` are the
    cart's and the rod's as the stop sees them (the rotor reflected onto the cart). The
    impulse is :func:`~pendolo.physics.cartpole.tap`'s, ``P = -x_dot q(theta) / J``, and the
    cart's speed is set to exactly 0 (not ``x_dot + J P / q``, which leaves round-off).
    Arithmetic and ufuncs only, so numba compiles it unchanged for one rig: the choices are
    products with ``outward`` (1 or 0), which leave a velocity where no stop acts exactly
    as it was (less a zero) and make ``v - v`` an exact 0 where one does.
    """
    outward = ((x >= x_max) & (x_d > 0.0)) | ((x <= x_min) & (x_d < 0.0))
    hit = outward | (x > x_max) | (x < x_min)
    cos = np.cos(th)
    q = q_of(cos, M, m, L, J)
    P = (-x_d * q / J) * outward
    jumped = x_d + J * P / q
    return (np.minimum(np.maximum(x, x_min), x_max), jumped - jumped * outward,
            th_d - m * L * cos * P / q, hit)


def apply_end_stops(state: ArrayLike, params: RigParams) -> tuple[Array, NDArray[np.bool_]]:
    """:func:`end_stop` with the rig's stops at ``+-rail_length / 2``.

    Meant to run between the integration steps of a simulator.
    """
    x_stop = params.sensors.x_stop
    return end_stop(state, params, x_min=-x_stop, x_max=x_stop)
