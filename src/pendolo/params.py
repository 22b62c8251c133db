"""Parameter sets of the rig: frozen dataclasses, presets, TOML in and out, validation.

Every field carries its SI unit, a one-line meaning and the rule it must obey in its
dataclass metadata; :func:`fields_of` exposes them for the CLI and the docs. The
default of every field is the thesis' value (SPEC §2, thesis ch. 11), completed by the
values SPEC §6 infers from the thesis' transfer functions (``R_a``, ``V_max``) or that
the thesis neglects (``L_a``, ``J_m``, ``beta``, ``eta``).

Presets
-------
``thesis``
    The default: exactly the numbers the thesis computes with (I = 2.3e-3 kg m^2, rounded).
``consistent-rod``
    The thesis' rod read as a uniform rod of length 2L = 0.5 m hinged at one end, its
    centre of mass at L = 0.25 m: ``I = m (2L)^2 / 12`` (SPEC §7), unrounded.

A TOML file holds any subset of the sections ``[cartpole]``, ``[motor]``, ``[sensors]``,
``[timing]`` and an optional top-level ``preset = "NAME"``; what it leaves out comes from
that preset (``thesis`` by default).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from pendolo.errors import InputError, ParameterError

__all__ = [
    "PRESETS",
    "CartPoleParams",
    "FieldInfo",
    "MotorParams",
    "ParameterError",
    "RigParams",
    "SensorParams",
    "TimingParams",
    "fields_of",
    "load_params",
    "load_toml",
    "params_from_mapping",
    "preset",
    "to_toml",
]


def _q(default: float, unit: str, doc: str, *, lo: float, hi: float, lo_open: bool = True,
       kind: type = float) -> Any:
    """A dataclass field with unit, meaning and the allowed interval (lo, hi] or [lo, hi]."""
    return field(default=default,
                 metadata={"unit": unit, "doc": doc, "lo": lo, "hi": hi, "lo_open": lo_open,
                           "kind": kind})


@dataclass(frozen=True)
class FieldInfo:
    """What the metadata says of one parameter: for help texts, tables and docs."""

    section: str
    name: str
    value: float
    unit: str
    doc: str
    rule: str


def _rule(meta: Mapping[str, Any]) -> str:
    """The allowed interval of a field, as written in error messages."""
    lo, hi = meta["lo"], meta["hi"]
    unit = f" {meta['unit']}" if meta["unit"] and meta["unit"] != "1" else ""
    left = f"> {lo:g}" if meta["lo_open"] else f">= {lo:g}"
    return f"{left}{unit} and <= {hi:g}{unit}"


def _validate(section: str, obj: object) -> None:
    """Check every field of a parameter dataclass against its metadata."""
    for f in fields(obj):  # type: ignore[arg-type]
        meta = f.metadata
        value = getattr(obj, f.name)
        key = f"{section}.{f.name}"
        kind = meta["kind"]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(f"{key} must be a number, got {value!r}")
        if kind is int and not isinstance(value, int):
            raise ParameterError(f"{key} must be an integer, got {value!r}")
        if not math.isfinite(value):
            raise ParameterError(f"{key} must be a finite number, got {value!r}")
        lo, hi = meta["lo"], meta["hi"]
        below = value <= lo if meta["lo_open"] else value < lo
        if below or value > hi:
            raise ParameterError(f"{key} must be {_rule(meta)}, got {value!r}")


@dataclass(frozen=True)
class CartPoleParams:
    """The cart and the rod (SPEC §2-3, thesis ch. 6 and 11).

    ``L`` is the distance from the pivot to the rod's centre of mass and ``I`` the rod's
    inertia about its centre of mass, so the inertia about the pivot is ``J = I + m L^2``.
    """

    M: float = _q(0.564, "kg", "cart + encoder block + pivot (0.212 + 0.277 + 0.075)",
                  lo=0.0, hi=1000.0)
    m: float = _q(0.110, "kg", "rod", lo=0.0, hi=1000.0)
    L: float = _q(0.25, "m", "pivot to the rod's centre of mass", lo=0.0, hi=100.0)
    I: float = _q(2.3e-3, "kg m^2", "rod inertia about its centre of mass (thesis m l^2/3)",
                  lo=0.0, hi=1e4, lo_open=False)
    g: float = _q(9.81, "m/s^2", "gravity", lo=0.0, hi=100.0)
    b: float = _q(0.1, "N s/m", "cart viscous friction", lo=0.0, hi=1e4, lo_open=False)
    eta: float = _q(0.0, "N m s/rad", "pivot viscous friction (not in the thesis)",
                    lo=0.0, hi=1e3, lo_open=False)

    def __post_init__(self) -> None:
        _validate("cartpole", self)

    @property
    def J(self) -> float:
        """Rod inertia about the pivot, ``I + m L^2`` [kg m^2]."""
        return self.I + self.m * self.L**2

    @property
    def q(self) -> float:
        """``q = (M + m) J - m^2 L^2``, ``q(theta)`` upright or hanging [kg^2 m^2]."""
        return self.q_at(0.0)

    def q_at(self, theta: Any) -> Any:
        """``q(theta) = (M + m) J - m^2 L^2 cos^2(theta)`` (SPEC §3), broadcast over ``theta``."""
        import numpy as np

        return (self.M + self.m) * self.J - (self.m * self.L * np.cos(theta)) ** 2

    @property
    def natural_frequency(self) -> float:
        """``sqrt(m g L / J)`` [rad/s]: the reduced model's eigenvalue magnitude (ch. 6)."""
        return math.sqrt(self.m * self.g * self.L / self.J)


@dataclass(frozen=True)
class MotorParams:
    """The DC motor, the gearbox and pulley, and the H-bridge (SPEC §4, thesis ch. 7-9).

    ``R_a`` and ``V_max`` are inferred from the thesis' L_Phi (SPEC §6); ``L_a``, ``J_m``
    and ``beta`` are neglected by the thesis and default to 0.
    """

    K: float = _q(0.091, "V s/rad", "motor constant K = Ke = Km (measured, ch. 9)",
                  lo=0.0, hi=100.0)
    R_a: float = _q(24.9, "Ohm", "armature resistance (inferred, SPEC §6)", lo=0.0, hi=1e5)
    L_a: float = _q(0.0, "H", "armature inductance (neglected)", lo=0.0, hi=10.0, lo_open=False)
    J_m: float = _q(0.0, "kg m^2", "rotor inertia (neglected)", lo=0.0, hi=10.0, lo_open=False)
    beta: float = _q(0.0, "N m s/rad", "rotor viscous friction (neglected)",
                     lo=0.0, hi=100.0, lo_open=False)
    tau_m: float = _q(3.0, "1", "gear reduction", lo=0.0, hi=1e4)
    r: float = _q(0.015, "m", "pulley radius", lo=0.0, hi=10.0)
    V_max: float = _q(24.0, "V", "H-bridge full-scale voltage at duty 1", lo=0.0, hi=1e4)
    dead_band: float = _q(0.0, "1", "H-bridge dead band: |duty| up to it gives 0 V",
                          lo=0.0, hi=0.5, lo_open=False)

    def __post_init__(self) -> None:
        _validate("motor", self)


@dataclass(frozen=True)
class SensorParams:
    """Encoders, rail, end stops and limit switches (SPEC §1-2, thesis ch. 9, 11, 16).

    The rail's 0.39 m = 39540 ticks is the travel of the cart's centre between the two
    end stops, at ``x = +-rail_length / 2``; the limit switches trip ``switch_inset``
    before them (default 0: at the stops).
    """

    ticks_per_rev: int = _q(2000, "ticks", "pendulum encoder, 500 lines x4 quadrature",
                            lo=0, hi=10**9, kind=int)
    rail_length: float = _q(0.39, "m", "usable rail length", lo=0.0, hi=100.0)
    rail_ticks: int = _q(39540, "ticks", "cart encoder ticks over the rail length",
                         lo=0, hi=10**12, kind=int)
    switch_inset: float = _q(0.0, "m", "limit switches trip this far inside the end stops",
                             lo=0.0, hi=100.0, lo_open=False)
    switch_debounce: float = _q(0.005, "s", "limit-switch debounce time (thesis: RC, 10 uF)",
                                lo=0.0, hi=1.0, lo_open=False)

    def __post_init__(self) -> None:
        _validate("sensors", self)
        if self.switch_inset >= self.rail_length / 2:
            raise ParameterError(
                f"sensors.switch_inset must be < rail_length/2 = {self.rail_length / 2:g} m, "
                f"got {self.switch_inset!r}")

    @property
    def x_stop(self) -> float:
        """Cart travel limit: the end stops are at ``+-rail_length / 2`` [m]."""
        return self.rail_length / 2

    @property
    def switch_x(self) -> float:
        """Where the limit switches trip: ``+-(x_stop - switch_inset)`` [m]."""
        return self.x_stop - self.switch_inset

    @property
    def ticks_per_m(self) -> float:
        """Cart encoder scale [ticks/m]."""
        return self.rail_ticks / self.rail_length

    @property
    def ticks_per_rad(self) -> float:
        """Pendulum encoder scale [ticks/rad]."""
        return self.ticks_per_rev / (2.0 * math.pi)


@dataclass(frozen=True)
class TimingParams:
    """The controller's sample period (not given by the thesis: "a few ms", ch. 17)."""

    T_s: float = _q(0.005, "s", "controller sample period", lo=0.0, hi=1.0)

    def __post_init__(self) -> None:
        _validate("timing", self)


@dataclass(frozen=True)
class RigParams:
    """The whole rig: cart-pendulum, motor and drive, sensors, controller timing."""

    cartpole: CartPoleParams = field(default_factory=CartPoleParams)
    motor: MotorParams = field(default_factory=MotorParams)
    sensors: SensorParams = field(default_factory=SensorParams)
    timing: TimingParams = field(default_factory=TimingParams)

    def to_dict(self) -> dict[str, dict[str, float]]:
        """The parameters as nested plain dictionaries, one per section."""
        return {name: {f.name: getattr(sec, f.name) for f in fields(sec)}
                for name, sec in self.sections()}

    def sections(self) -> Iterator[tuple[str, Any]]:
        """Yield ``(section name, dataclass)`` in file order."""
        for f in fields(self):
            yield f.name, getattr(self, f.name)


_SECTIONS: dict[str, type] = {"cartpole": CartPoleParams, "motor": MotorParams,
                              "sensors": SensorParams, "timing": TimingParams}


def _consistent_rod() -> RigParams:
    base = CartPoleParams()
    rod = replace(base, I=base.m * (2.0 * base.L) ** 2 / 12.0)  # SPEC §7
    return RigParams(cartpole=rod)


PRESETS: dict[str, Any] = {
    "thesis": RigParams,
    "consistent-rod": _consistent_rod,
}


def preset(name: str = "thesis") -> RigParams:
    """Return the named parameter preset.

    Parameters
    ----------
    name : str
        One of :data:`PRESETS` (``"thesis"``, ``"consistent-rod"``).

    Examples
    --------
    >>> preset().cartpole.J
    0.009175
    """
    try:
        factory = PRESETS[name]
    except KeyError:
        raise ParameterError(
            f"preset must be one of {', '.join(PRESETS)}, got {name!r}") from None
    params: RigParams = factory()
    return params


def params_from_mapping(data: Mapping[str, Any], *, base: RigParams | None = None) -> RigParams:
    """Build parameters from a TOML-like mapping that overrides ``base``.

    A top-level ``preset`` key picks the base preset when ``base`` is not given. Unknown
    sections or keys, wrong types and out-of-range values raise :class:`ParameterError`
    naming the key, the rule and the value.
    """
    data = dict(data)
    name = data.pop("preset", None)
    if name is not None and not isinstance(name, str):
        raise ParameterError(f"preset must be a string, got {name!r}")
    if base is None:
        base = preset(name or "thesis")
    updates: dict[str, Any] = {}
    for section, values in data.items():
        if section not in _SECTIONS:
            raise ParameterError(
                f"unknown section [{section}]; expected one of {', '.join(_SECTIONS)} or preset")
        if not isinstance(values, Mapping):
            raise ParameterError(f"{section} must be a table of values, got {values!r}")
        current = getattr(base, section)
        known = {f.name for f in fields(current)}
        for key in values:
            if key not in known:
                raise ParameterError(
                    f"unknown key {section}.{key}; expected one of {', '.join(sorted(known))}")
        kinds = {f.name: f.metadata["kind"] for f in fields(current)}
        values = {k: float(v) if kinds[k] is float and type(v) is int else v
                  for k, v in values.items()}
        updates[section] = replace(current, **values)
    return replace(base, **updates)


def load_toml(path: str | Path, build: Any, *, what: str,
              error: type[InputError] = ParameterError) -> Any:
    """Read a TOML file and ``build(data)``; every failure is ``error("PATH: ...")``.

    The one reader of the package's TOML files (parameters, gain sets): a missing file,
    bad TOML, and whatever ``build`` rejects all become one line that starts with the path.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise error(f"{path}: cannot read {what} ({exc.strerror})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML ({exc})") from None
    try:
        return build(data)
    except InputError as exc:
        raise error(f"{path}: {exc}") from None


def load_params(path: str | Path) -> RigParams:
    """Load a TOML parameter file; what it leaves out comes from its preset.

    Errors (missing file, TOML syntax, unknown key, bad value) raise :class:`ParameterError`
    with a one-line message that starts with the file name.
    """
    params: RigParams = load_toml(path, params_from_mapping, what="parameter file")
    return params


def fields_of(params: RigParams) -> list[FieldInfo]:
    """Every parameter with its section, value, unit, meaning and rule."""
    out = []
    for section, sec in params.sections():
        for f in fields(sec):
            out.append(FieldInfo(section, f.name, getattr(sec, f.name), f.metadata["unit"],
                                 f.metadata["doc"], _rule(f.metadata)))
    return out


def to_toml(params: RigParams, *, title: str = "pendolo parameters") -> str:
    """A complete TOML file for ``params``, with the unit and meaning of each value."""
    lines = [f"# {title}", "# Every key is optional when loaded with --params: "
             "missing ones come from the preset.", ""]
    current = None
    for info in fields_of(params):
        if info.section != current:
            if current is not None:
                lines.append("")
            lines.append(f"[{info.section}]")
            current = info.section
        value = repr(info.value)  # Python's repr of an int or finite float is valid TOML
        lines.append(f"{f'{info.name} = {value}':<22} # [{info.unit}] {info.doc}")
    return "\n".join(lines) + "\n"
