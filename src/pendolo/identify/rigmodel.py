"""The model side of the rig fit: what can be fitted, the simulated log, the log's rest.

:func:`simulate_log` runs the simulator's RK4 on a log's duty and bridge from rest;
:data:`FITTABLE` lists the parameters :func:`pendolo.identify.rig.fit_rig` can fit and
how it searches them; :func:`initial_rest` and :func:`noise_floor` read, from the rows
logged before the first drive, the counts' offset and noise, the yardstick of the
fit's residual (docs/identification.md, "Is the model right?").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np
from numpy.typing import NDArray

from pendolo.identify.logs import RigLog
from pendolo.params import MIN_ELECTRICAL_TIME_CONSTANT, RigParams
from pendolo.physics.rig import check_simulable, rest_state, stable_step
from pendolo.physics.sensors import ideal_ticks

__all__ = ["FITTABLE", "QUANTISATION_RMS", "Fittable", "NoiseFloor", "initial_rest",
           "longest_interval", "noise_floor", "simulate_log", "step_for", "with_values"]

Array = NDArray[np.float64]

QUANTISATION_RMS = 1.0 / math.sqrt(12.0)
"""RMS error [ticks] of reading a moving position as whole ticks (uniform over a tick)."""


@dataclass(frozen=True)
class Fittable:
    """A parameter the rig fit can estimate, and how it is searched.

    The search stays inside the field's allowed range (:mod:`pendolo.params`), so every
    trial is a valid rig (:meth:`value_range`).
    """

    name: str
    """The field's name."""
    section: str
    """``"cartpole"`` or ``"motor"``: where it lives in :class:`~pendolo.params.RigParams`."""
    unit: str
    log: bool
    """Searched as ``log(value)`` (positive by construction), else as the value."""
    scale: float = 1.0
    """Typical change of the searched variable (``x_scale`` of the optimiser)."""
    floor: float = 0.0
    """Smallest starting value of a log-searched parameter (log 0 is no start)."""
    least: float = 0.0
    """Smallest value searched, where the field allows down to 0 (a log never gets there)."""

    def value_range(self, params: RigParams) -> tuple[float, float]:
        """The values searched: the field's allowed range, from :attr:`least` up.

        ``R_a`` also keeps ``L_a / R_a >= MIN_ELECTRICAL_TIME_CONSTANT`` when ``L_a > 0``.

        Examples
        --------
        >>> from pendolo.params import preset
        >>> FITTABLE["v_c"].value_range(preset()), FITTABLE["R_a"].value_range(preset())
        ((0.0001, 1.0), (0.001, 1000.0))
        """
        cls = type(getattr(params, self.section))
        meta = next(f.metadata for f in fields(cls) if f.name == self.name)
        lo, hi = max(float(meta["lo"]), self.least), float(meta["hi"])
        L_a = params.motor.L_a
        if self.name == "R_a" and L_a > 0.0:
            hi = min(hi, L_a / MIN_ELECTRICAL_TIME_CONSTANT)
        return lo, hi

    def bounds(self, params: RigParams) -> tuple[float, float]:
        """The bounds of the searched variable: :meth:`value_range` encoded."""
        lo, hi = self.value_range(params)
        return (math.log(lo), math.log(hi)) if self.log else (lo, hi)

    def encode(self, value: float) -> float:
        """The searched variable of ``value``."""
        return math.log(max(value, self.floor)) if self.log else value

    def decode(self, z: float, params: RigParams | None = None) -> float:
        """The value of a searched variable; with ``params``, kept in :meth:`value_range`.

        (``exp(log(hi))`` may round above ``hi``.)
        """
        value = math.exp(z) if self.log else z
        if params is None:
            return value
        lo, hi = self.value_range(params)
        return min(max(value, lo), hi)


FITTABLE: dict[str, Fittable] = {
    "R_a": Fittable("R_a", "motor", "Ohm", log=True, least=1e-3),
    "b": Fittable("b", "cartpole", "N s/m", log=True, floor=0.01, least=1e-6),
    "V_max": Fittable("V_max", "motor", "V", log=True, least=1e-3),
    # dry friction and dead band may be 0: searched linearly, bounded like their fields
    "F_c": Fittable("F_c", "cartpole", "N", log=False, scale=0.1),
    "v_c": Fittable("v_c", "cartpole", "m/s", log=True, floor=1e-4),
    "dead_band": Fittable("dead_band", "motor", "1", log=False, scale=0.05),
}
"""The fittable parameters, by field name."""


def with_values(params: RigParams, values: dict[str, float]) -> RigParams:
    """``params`` with some of the :data:`FITTABLE` fields replaced.

    Examples
    --------
    >>> from pendolo.params import preset
    >>> with_values(preset(), {"b": 0.25, "F_c": 0.1}).cartpole.F_c
    0.1
    """
    updates: dict[str, dict[str, float]] = {"cartpole": {}, "motor": {}}
    for name, value in values.items():
        updates[FITTABLE[name].section][name] = float(value)
    return replace(params, cartpole=replace(params.cartpole, **updates["cartpole"]),
                   motor=replace(params.motor, **updates["motor"]))


def longest_interval(log: RigLog) -> float:
    """The log's longest sample interval [s] (0 for one row)."""
    return float(np.max(np.diff(log.t))) if len(log) > 1 else 0.0


def step_for(params: RigParams, log: RigLog) -> float:
    """The RK4 step [s] for simulating ``log`` with ``params``.

    :func:`pendolo.physics.rig.stable_step`, the dry friction's limit taken at the log's
    largest ``|duty|``.
    """
    duty_max = float(np.max(np.abs(log.duty))) if len(log) else 0.0
    return stable_step(params, duty_max=min(duty_max, 1.0))


def initial_rest(log: RigLog) -> int:
    """Number of leading rows whose counts are read with the rig still at rest.

    Row ``k``'s counts are read at ``t_k``, before its duty acts; so the rows up to and
    including the first one that drives (duty != 0) or coasts are read at rest.
    """
    active = np.flatnonzero((log.duty != 0.0) | log.coast)
    return int(active[0]) + 1 if active.size else len(log)


@dataclass(frozen=True)
class NoiseFloor:
    """The counts at the initial rest, and the residual noise and quantisation explain.

    At rest the true count is constant, so the counts' spread there is their noise alone
    (and the quantisation, once noise dithers it); in motion whole-tick reading adds an
    error uniform over a tick, RMS ``1/sqrt(12)``.
    """

    rest_rows: int
    """Rows read at rest before the first drive (:func:`initial_rest`)."""
    mean: tuple[float, float]
    """Mean ``x_ticks``, ``phi_ticks`` over the rest rows."""
    sd: tuple[float, float]
    """Their standard deviations [ticks] (0 with fewer than 2 rest rows)."""

    @property
    def expected_rms(self) -> tuple[float, float]:
        """The residual RMS [ticks] noise and quantisation explain, ``sqrt(sd^2 + 1/12)``."""
        q2 = QUANTISATION_RMS**2
        return (math.sqrt(self.sd[0] ** 2 + q2), math.sqrt(self.sd[1] ** 2 + q2))

    def limit_rms(self, ratio: float = 2.0, false_alarm: float = 1e-3
                  ) -> tuple[float, float]:
        """The residual RMS [ticks] above which the model does not explain the log.

        ``sqrt(max(ratio^2, U) sd^2 + ratio^2 / 12)``: ``ratio`` times what noise and
        quantisation explain, where the noise part, measured on ``n`` rest rows, may
        also be up to ``U = (n - 1) / chi2_{false_alarm}(n - 1)`` times its estimate (the
        upper ``1 - false_alarm`` confidence bound of the noise variance). With 20 rest
        rows ``U = 3.4 < 4`` and the limit is ``ratio`` times the expected RMS; with 5,
        ``U = 44``: a short rest measures the noise too loosely to judge a residual.

        Examples
        --------
        >>> floor = NoiseFloor(21, (0.0, 0.0), (3.0, 0.0))
        >>> [round(v, 3) for v in floor.limit_rms()]        # 2 sqrt(9 + 1/12), 2/sqrt(12)
        [6.028, 0.577]
        """
        from scipy.special import chdtri

        n = self.rest_rows
        U = (n - 1) / float(chdtri(n - 1, 1.0 - false_alarm)) if n >= 2 else 1.0
        k2 = max(ratio**2, U)
        q2 = ratio**2 * QUANTISATION_RMS**2
        return (math.sqrt(k2 * self.sd[0] ** 2 + q2), math.sqrt(k2 * self.sd[1] ** 2 + q2))


def noise_floor(log: RigLog) -> NoiseFloor:
    """The :class:`NoiseFloor` of a log, from its :func:`initial_rest` rows."""
    n = initial_rest(log)
    means, sds = [], []
    for counts in (log.x_ticks[:n], log.phi_ticks[:n]):
        means.append(float(np.mean(counts)))
        sds.append(float(np.std(counts, ddof=1)) if n >= 2 else 0.0)
    return NoiseFloor(n, (means[0], means[1]), (sds[0], sds[1]))


def simulate_log(log: RigLog, params: RigParams, *, h: float | None = None,
                 offsets: tuple[float, float] | None = None) -> tuple[Array, Array]:
    """Simulate the ticks of a log's duty and bridge, from rest with the rod hanging.

    Parameters
    ----------
    log : RigLog
        Starts with the rig at rest, the rod hanging.
    params : RigParams
    h : float, optional
        Largest RK4 step [s]; default :func:`step_for`. Each sample interval is cut into
        equal steps no longer than ``h``.
    offsets : (float, float), optional
        The counts ``x_ticks``, ``phi_ticks`` at the initial rest; default their mean
        over the log's :func:`initial_rest` rows (``(0, 0)`` gives displacements).

    Returns
    -------
    x_ticks, phi_ticks : ndarray, shape (n,)
        Unquantised counts (:func:`pendolo.physics.sensors.ideal_ticks` from the rest).

    Raises
    ------
    InputError
        Without ``h``: for a rig too stiff to simulate over the log's sample intervals
        (:func:`pendolo.physics.rig.check_simulable`).
    FloatingPointError
        When the simulated state stops being finite.

    Notes
    -----
    The RK4 is the simulator's (:func:`pendolo.sim.kernel.advance`, compiled on the
    physics' own cores, :func:`pendolo.physics.rig.rig_derivative_of`, with the rig's
    packed constants of each bridge mode), the duty of row ``k`` held from ``t_k`` to
    ``t_k+1``.
    """
    from pendolo.sim.kernel import advance, constants

    if h is None:
        check_simulable(params, T_s=longest_interval(log))
        h = step_for(params, log)
    if offsets is None:
        offsets = noise_floor(log).mean
    c = {False: constants(params, bridge="brake"), True: constants(params, bridge="coast")}
    n = len(log)
    y = rest_state(params, theta=0.0)                 # rest, rod hanging, centred
    states = np.empty((n, y.size))
    states[0] = y
    dts = np.diff(log.t)
    steps = np.maximum(1, np.ceil(dts / h - 1e-9)).astype(int)
    for k in range(n - 1):
        y = advance(y, float(log.duty[k]), 0.0, float(dts[k] / steps[k]), int(steps[k]),
                    c[bool(log.coast[k])])
        states[k + 1] = y
    x_t, phi_t = ideal_ticks(states, params)
    x0, phi0 = ideal_ticks(states[0], params)
    return offsets[0] + (x_t - x0), offsets[1] + (phi_t - phi0)
