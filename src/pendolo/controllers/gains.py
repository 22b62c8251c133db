"""Gain sets of the double loop: the thesis' presets and TOML files, validated.

A TOML gain file holds the keys of :class:`GainSet` at top level and an optional
``preset = "NAME"``; with a preset, the keys it leaves out come from that preset, without
one the six gains are required. Every gain is a finite number with ``|gain| <= 1e4``
(:data:`MAX_GAIN`), ``duty_limit`` is in (0, 1], ``phi_setpoint_limit_ticks`` in
(0, 1e7] and the derivative filters' time constants ``tau_f_phi``, ``tau_f_x`` in
[0, 10] s (:data:`MAX_TAU_F`; 0, the default, is the thesis' unfiltered derivative).
Example::

    preset = "practical"
    kp_x = -0.002            # override one gain
    scaling = "per-sample"
    tau_f_phi = 0.02         # filter PID_Phi's derivative, 20 ms

Presets
-------
``theory``
    The Simulink PID Tuner's gains (thesis ch. 15; ch. 18 table, "valore teorico"):
    PID_Phi Kp 0.167, Ki 1.73 (the tuner's Kd 0.003 set to 0 by the thesis); PID_X
    Kp -0.00014, Kd -0.00047 (the tuner's Ki -1.0771e-5 set to 0).
``practical``
    The gains the rig ran with after a month of tuning (thesis ch. 18 table, "valore
    pratico"): PID_Phi Kp 0.16, Ki 3; PID_X Kp -0.003, Kd -0.00004; the table has no Kd_Phi
    and Ki_X, which stay 0 as in theory.

``tuned``
    The gains of ``pendolo tune`` (:mod:`pendolo.design.tuning`) for the thesis preset: a
    PD-PD cascade with filtered derivatives (15 ms on the rod, 10 ms on the cart) that
    keeps the thesis' promise after the 1 N s tap (phi within +-0.5 deg in 1 s, the cart
    within +-5 mm in 10 s) on the nominal rig and with R_a, b or V_max off by +-20 %, also
    with the duty one sample late or 0.3 tick of encoder jitter, with a steady duty RMS
    of 0.065 at most (the unfiltered set it replaced: 0.42), in the thesis' units and
    signs.

All presets carry ``scaling = "continuous"``: the thesis never says how its integral and
derivative gains are scaled by the sample period (docs/thesis.md), and that reading is the one
its continuous-time design (Simulink, Nyquist) implies. Which reading makes each set behave
as the thesis claims is an open question for the analysis, not settled here.

This module runs on CPython only (``tomllib``, dataclasses); the board needs ``pid.py`` and
``cascade.py`` alone.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pendolo.controllers.cascade import CascadeController
from pendolo.controllers.pid import SCALINGS
from pendolo.errors import InputError, shown
from pendolo.params import load_toml

if TYPE_CHECKING:
    from pendolo.params import RigParams

__all__ = ["GAIN_PRESETS", "MAX_GAIN", "MAX_PHI_SETPOINT_LIMIT", "MAX_TAU_F", "GainSet",
           "build_cascade", "gain_preset", "gains_from_mapping", "load_gains", "to_toml"]

_GAINS = ("kp_phi", "ki_phi", "kd_phi", "kp_x", "ki_x", "kd_x")

MAX_GAIN = 1e4
"""Largest ``|gain|`` accepted, in the gain's own unit. The thesis' gains are below 3 and
the tuned ones below 0.04; ``kp_phi = 1`` already drives the duty to its limit at one tick
of the rod, so 1e4 is far beyond any working loop, and keeps every product finite."""

MAX_PHI_SETPOINT_LIMIT = 1e7
"""Largest clamp of PID_X's output [ticks]: the largest encoder (sensors.ticks_per_rev)."""

MAX_TAU_F = 10.0
"""Largest derivative filter time constant [s]: a filter slower than the whole 10 s the
thesis gives the cart to return has left no derivative to speak of."""


def _check_number(key: str, value: Any) -> float:
    """A finite real number (an int is accepted and made a float), else InputError."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{key} must be a number, got {shown(value)}")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise InputError(f"{key} must be a finite number, got {shown(value)}")
    return number


def _check_gain(key: str, value: Any) -> float:
    """A gain: finite and ``|value| <= MAX_GAIN``."""
    gain = _check_number(key, value)
    if abs(gain) > MAX_GAIN:
        raise InputError(f"{key} must be >= {-MAX_GAIN:g} and <= {MAX_GAIN:g}, "
                         f"got {shown(value)}")
    return gain


@dataclass(frozen=True)
class GainSet:
    """The gains of the double loop and how to read them.

    Attributes
    ----------
    kp_phi, ki_phi, kd_phi : float
        PID_Phi, rod ticks in, duty out: Kp [1/tick], Ki [1/(tick s)], Kd [s/tick] with
        ``scaling="continuous"``.
    kp_x, ki_x, kd_x : float
        PID_X, cart ticks in, rod setpoint ticks out: Kp [1], Ki [1/s], Kd [s] with
        ``scaling="continuous"``; negative (thesis ch. 15).
    scaling : str
        One of :data:`pendolo.controllers.pid.SCALINGS`.
    phi_setpoint_limit_ticks : float
        Clamp of PID_X's output [ticks], > 0; 100 in the thesis (ch. 15).
    duty_limit : float
        Clamp of PID_Phi's output, in (0, 1]; 1 in the thesis (ch. 15).
    tau_f_phi, tau_f_x : float
        Time constants [s] of the first-order filters on PID_Phi's and PID_X's derivative
        (:class:`~pendolo.controllers.pid.PID`'s ``tau_f``), in [0, 10]; 0 (default): none,
        as in the thesis.
    """

    kp_phi: float
    ki_phi: float
    kd_phi: float
    kp_x: float
    ki_x: float
    kd_x: float
    scaling: str = "continuous"
    phi_setpoint_limit_ticks: float = 100.0
    duty_limit: float = 1.0
    tau_f_phi: float = 0.0
    tau_f_x: float = 0.0

    def __post_init__(self) -> None:
        for key in _GAINS:
            object.__setattr__(self, key, _check_gain(key, getattr(self, key)))
        if not isinstance(self.scaling, str) or self.scaling not in SCALINGS:
            raise InputError(f"scaling must be one of {', '.join(SCALINGS)}, "
                             f"got {shown(self.scaling)}")
        limit = _check_number("phi_setpoint_limit_ticks", self.phi_setpoint_limit_ticks)
        if not 0.0 < limit <= MAX_PHI_SETPOINT_LIMIT:
            raise InputError(f"phi_setpoint_limit_ticks must be > 0 ticks and <= "
                             f"{MAX_PHI_SETPOINT_LIMIT:g} ticks, got {limit!r}")
        duty = _check_number("duty_limit", self.duty_limit)
        if not 0.0 < duty <= 1.0:
            raise InputError(f"duty_limit must be > 0 and <= 1, got {duty!r}")
        object.__setattr__(self, "phi_setpoint_limit_ticks", limit)
        object.__setattr__(self, "duty_limit", duty)
        for key in ("tau_f_phi", "tau_f_x"):
            tau = _check_number(key, getattr(self, key))
            if not 0.0 <= tau <= MAX_TAU_F:
                raise InputError(f"{key} must be >= 0 s and <= {MAX_TAU_F:g} s "
                                 f"(0: no filter), got {tau!r}")
            object.__setattr__(self, key, tau)
        if self.scaling == "berk":
            self._check_berk()

    def _check_berk(self) -> None:
        """Berk's ideal form ``Kc (e + ...)`` needs ``kp != 0`` and ki, kd of kp's sign."""
        for loop in ("phi", "x"):
            kp, ki, kd = (getattr(self, f"k{t}_{loop}") for t in "pid")
            if kp == 0.0:
                raise InputError(f"kp_{loop} must be != 0 with scaling 'berk', got 0.0")
            for name, value in ((f"ki_{loop}", ki), (f"kd_{loop}", kd)):
                if value / kp < 0.0:
                    raise InputError(f"{name} must have the sign of kp_{loop} with scaling"
                                     f" 'berk', got {name}={value!r}, kp_{loop}={kp!r}")

    def to_dict(self) -> dict[str, Any]:
        """The gain set as a plain dictionary, in file order."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


GAIN_PRESETS: dict[str, GainSet] = {
    # thesis ch. 15 (Simulink PID Tuner) and ch. 18 table "valore teorico"
    "theory": GainSet(kp_phi=0.167, ki_phi=1.73, kd_phi=0.0,
                      kp_x=-0.00014, ki_x=0.0, kd_x=-0.00047),
    # thesis ch. 18 table "valore pratico"
    "practical": GainSet(kp_phi=0.16, ki_phi=3.0, kd_phi=0.0,
                         kp_x=-0.003, ki_x=0.0, kd_x=-0.00004),
    # `pendolo tune` on the thesis preset (pendolo.design.tuning, docs/tuning.md), rounded
    # to 4 digits; tests/design/test_tuning.py re-verifies it on the nominal and +-20 % rigs,
    # late and jittered, and its steady duty RMS
    "tuned": GainSet(kp_phi=0.01414, ki_phi=0.0, kd_phi=0.002493,
                     kp_x=-0.0006743, ki_x=0.0, kd_x=-0.001416,
                     tau_f_phi=0.01508, tau_f_x=0.01021),
}
"""The thesis' gain sets by name (module docstring)."""


def gain_preset(name: str) -> GainSet:
    """Return the named gain set.

    Parameters
    ----------
    name : str
        One of :data:`GAIN_PRESETS` (``"theory"``, ``"practical"``, ``"tuned"``).

    Examples
    --------
    >>> gain_preset("practical").ki_phi
    3.0
    """
    try:
        return GAIN_PRESETS[name]
    except KeyError:
        raise InputError(f"gain preset must be one of {', '.join(GAIN_PRESETS)}, "
                         f"got {name!r}") from None


def gains_from_mapping(data: Mapping[str, Any]) -> GainSet:
    """Build a gain set from a TOML-like mapping; ``preset`` names the base, if any.

    Unknown keys, missing gains (without a preset), wrong types and out-of-range values
    raise :class:`~pendolo.errors.InputError` naming the key, the rule and the value.
    """
    data = dict(data)
    name = data.pop("preset", None)
    if name is not None and not isinstance(name, str):
        raise InputError(f"preset must be a string, got {shown(name)}")
    known = [f.name for f in fields(GainSet)]
    for key in data:
        if key not in known:
            raise InputError(f"unknown key {key!r}; expected one of {', '.join(known)}"
                             " or preset")
    if name is not None:
        return replace(gain_preset(name), **data)
    missing = [key for key in _GAINS if key not in data]
    if missing:
        raise InputError(f"missing key {missing[0]}: a gain file without a preset needs all of"
                         f" {', '.join(_GAINS)}")
    return GainSet(**data)


def load_gains(name_or_path: str | Path) -> GainSet:
    """A gain set by preset name, or from a TOML file.

    Parameters
    ----------
    name_or_path : str or path
        A name in :data:`GAIN_PRESETS`, or the path of a TOML gain file.

    Raises
    ------
    InputError
        Unknown name, unreadable file, bad TOML or a bad value; a file's errors start with
        its path.

    Examples
    --------
    >>> load_gains("theory").kd_x
    -0.00047
    """
    if isinstance(name_or_path, str) and name_or_path in GAIN_PRESETS:
        return GAIN_PRESETS[name_or_path]
    path = Path(name_or_path)
    if not str(name_or_path) or (not path.exists() and not path.suffix):
        raise InputError(f"gains must be a preset ({', '.join(GAIN_PRESETS)}) or a TOML file,"
                         f" got {str(name_or_path)!r}")
    gains: GainSet = load_toml(path, gains_from_mapping, what="gain file", error=InputError)
    return gains


def to_toml(gains: GainSet, *, title: str = "pendolo gain set") -> str:
    """A complete TOML gain file for ``gains``, loadable by :func:`load_gains`."""
    lines = [f"# {title}"]
    for key, value in gains.to_dict().items():
        lines.append(f"{key} = {value!r}")  # repr of a str, int or finite float is valid TOML
    return "\n".join(lines) + "\n"


def build_cascade(gains: GainSet | str, params: RigParams | None = None,
                  **options: Any) -> CascadeController:
    """The thesis' double loop with ``gains`` on the rig described by ``params``.

    Parameters
    ----------
    gains : GainSet or str
        A gain set, or a preset name / TOML path for :func:`load_gains`.
    params : RigParams, optional
        The rig; its ``timing.T_s``, ``sensors.ticks_per_rev`` and ``sensors.rail_ticks``
        are used. Default: the ``thesis`` parameter preset.
    **options
        Further keyword arguments of :class:`CascadeController` (``fall_limit_deg``,
        ``stall_duty``, ``stall_samples``, ``calibration_samples``).

    Examples
    --------
    >>> build_cascade("theory").pid_phi
    PID(kp=0.167, ki=1.73, kd=0.0, T_s=0.005, scaling='continuous', output_limits=(-1.0, 1.0))
    """
    if not isinstance(gains, GainSet):
        gains = load_gains(gains)
    if params is None:
        from pendolo.params import preset

        params = preset("thesis")
    g = gains
    return CascadeController(g.kp_phi, g.ki_phi, g.kd_phi, g.kp_x, g.ki_x, g.kd_x,
                             params.timing.T_s, scaling=g.scaling,
                             phi_setpoint_limit_ticks=g.phi_setpoint_limit_ticks,
                             duty_limit=g.duty_limit, tau_f_phi=g.tau_f_phi,
                             tau_f_x=g.tau_f_x, ticks_per_rev=params.sensors.ticks_per_rev,
                             rail_ticks=params.sensors.rail_ticks, **options)
