"""Parameter sets of the rig: frozen dataclasses, presets, TOML in and out, validation.

Every field carries its SI unit, a one-line meaning and the rule it must obey in its
dataclass metadata; :func:`fields_of` exposes them for the CLI and the docs. The
default of every field is the thesis' value (thesis ch. 11), completed by the values
inferred from the thesis' transfer functions (``R_a``, ``V_max``; docs/thesis.md) or that
the thesis neglects (``L_a``, ``J_m``, ``beta``, ``eta``, the dry friction ``F_c``).

Presets
-------
``thesis``
    The default: exactly the numbers the thesis computes with (I = 2.3e-3 kg m^2, rounded).
``consistent-rod``
    The thesis' rod read as a uniform rod of length 2L = 0.5 m hinged at one end, its
    centre of mass at L = 0.25 m: ``I = m (2L)^2 / 12`` (docs/thesis.md), unrounded.

A TOML file holds any subset of the sections ``[cartpole]``, ``[motor]``, ``[sensors]``,
``[timing]`` and an optional top-level ``preset = "NAME"``; what it leaves out comes from
that preset (``thesis`` by default).
"""

from __future__ import annotations

import functools
import math
import tomllib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from pendolo.errors import InputError, ParameterError, shown
from pendolo.io import read_text

__all__ = [
    "MIN_ELECTRICAL_TIME_CONSTANT",
    "PRESETS",
    "T_S_MAX",
    "T_S_MIN",
    "CartPoleParams",
    "FieldInfo",
    "MotorParams",
    "ParameterError",
    "RigParams",
    "SensorParams",
    "TimingParams",
    "at_cart_of",
    "check_spread",
    "field_meta",
    "fields_of",
    "load_params",
    "load_params_file",
    "load_toml",
    "params_from_mapping",
    "preset",
    "q_of",
    "scaled_rig",
    "to_toml",
]

T_S_MIN = 1e-4
"""Shortest controller sample period [s]: 0.1 ms, ten thousand samples per simulated
second; the firmware's PIDs on a microcontroller do not run faster."""

T_S_MAX = 0.1
"""Longest controller sample period [s]: 100 ms, about two samples within the upright
rod's time constant (1 / 5.4 rad/s = 0.19 s with the thesis' rod), and at most 100 RK4
sub-steps of 1 ms per sample."""

MIN_ELECTRICAL_TIME_CONSTANT = 1e-5
"""Smallest ``L_a / R_a`` [s] other than 0: the RK4 sub-step stays below it, so a shorter
one would need more than 10^4 sub-steps per 0.1 s sample (0 neglects the inductance)."""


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
    whole = "an integer " if meta["kind"] is int else ""
    return f"{whole}{left}{unit} and <= {hi:g}{unit}"


@functools.cache
def _metadata(cls: type) -> dict[str, Mapping[str, Any]]:
    """Every field's metadata of a parameter dataclass, by name, in order (read once: a
    sweep builds thousands of rigs, each checked field by field)."""
    return {f.name: f.metadata for f in fields(cls)}


def field_meta(cls: type, name: str) -> Mapping[str, Any]:
    """A parameter's metadata (unit, meaning, allowed interval) by its dataclass and name."""
    return _metadata(cls)[name]


def at_cart_of(rotor: Any, tau_m: Any, r: Any) -> Any:
    """A rotor's inertia or friction seen at the cart through the gearing, ``rotor (tau_m /
    r)^2`` [kg or N s/m]: the one copy of the law (thesis ch. 9), which the range check of
    :class:`RigParams` and :func:`pendolo.physics.motor.reflected_mass` both use."""
    return rotor * (tau_m / r) ** 2


def _validate(section: str, obj: object) -> None:
    """Check every field of a parameter dataclass against its metadata."""
    cls: type = type(obj)
    for name, meta in _metadata(cls).items():
        value = getattr(obj, name)
        kind = meta["kind"]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(f"{section}.{name} must be a number, got {shown(value)}")
        if kind is int and not isinstance(value, int):
            raise ParameterError(f"{section}.{name} must be an integer, got {shown(value)}")
        if isinstance(value, float) and not math.isfinite(value):
            raise ParameterError(f"{section}.{name} must be a finite number, got {value!r}")
        lo, hi = meta["lo"], meta["hi"]
        below = value <= lo if meta["lo_open"] else value < lo
        if below or value > hi:     # ints of any size compare exactly with the float bounds
            raise ParameterError(f"{section}.{name} must be {_rule(meta)}, got {shown(value)}")


def q_of(cos_theta: Any, M: Any, m: Any, L: Any, J: Any) -> Any:
    """``q(theta) = (M + m) J - (m L cos(theta))^2``: the determinant of the mass matrix (ch. 6).

    The one copy of ``q``: :meth:`CartPoleParams.q_at`, the equations of motion
    (:func:`pendolo.physics.cartpole.accelerations_of`), their Jacobians and the symbolic
    model all call it. Arithmetic only, so floats, numpy arrays, sympy expressions and
    numba's compiled code take it alike; ``J = I + m L^2`` is the inertia about the pivot.
    """
    return (M + m) * J - (m * L * cos_theta) ** 2


@dataclass(frozen=True)
class CartPoleParams:
    """The cart and the rod (thesis ch. 6 and 11).

    ``L`` is the distance from the pivot to the rod's centre of mass and ``I`` the rod's
    inertia about its centre of mass, so the inertia about the pivot is ``J = I + m L^2``.
    """

    M: float = _q(0.564, "kg", "cart + encoder block + pivot (0.212 + 0.277 + 0.075)",
                  lo=0.01, hi=50.0, lo_open=False)
    m: float = _q(0.110, "kg", "rod", lo=0.001, hi=10.0, lo_open=False)
    L: float = _q(0.25, "m", "pivot to the rod's centre of mass", lo=0.01, hi=5.0,
                  lo_open=False)
    I: float = _q(2.3e-3, "kg m^2", "rod inertia about its centre of mass (thesis m l^2/3)",
                  lo=0.0, hi=100.0, lo_open=False)
    g: float = _q(9.81, "m/s^2", "gravity", lo=0.0, hi=30.0)
    b: float = _q(0.1, "N s/m", "cart viscous friction", lo=0.0, hi=100.0, lo_open=False)
    eta: float = _q(0.0, "N m s/rad", "pivot viscous friction (not in the thesis)",
                    lo=0.0, hi=10.0, lo_open=False)
    F_c: float = _q(0.0, "N", "cart Coulomb (dry) friction, F_c tanh(x_dot/v_c) (not in "
                    "the thesis)", lo=0.0, hi=100.0, lo_open=False)
    v_c: float = _q(0.01, "m/s", "smoothing speed of the Coulomb friction's tanh",
                    lo=1e-4, hi=1.0, lo_open=False)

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
        """``q(theta) = (M + m) J - m^2 L^2 cos^2(theta)`` (ch. 6), broadcast over ``theta``."""
        import numpy as np

        return q_of(np.cos(theta), self.M, self.m, self.L, self.J)

    @property
    def natural_frequency(self) -> float:
        """``sqrt(m g L / J)`` [rad/s]: the reduced model's eigenvalue magnitude (ch. 6)."""
        return math.sqrt(self.m * self.g * self.L / self.J)


@dataclass(frozen=True)
class MotorParams:
    """The DC motor, the gearbox and pulley, and the H-bridge (thesis ch. 7-9).

    ``R_a`` and ``V_max`` are inferred from the thesis' L_Phi (docs/thesis.md); ``L_a``, ``J_m``
    and ``beta`` are neglected by the thesis and default to 0.
    """

    K: float = _q(0.091, "V s/rad", "motor constant K = Ke = Km (measured, ch. 9)",
                  lo=0.0, hi=10.0)
    R_a: float = _q(24.9, "Ohm", "armature resistance (inferred, docs/thesis.md)", lo=0.0,
                    hi=1000.0)
    L_a: float = _q(0.0, "H", "armature inductance (neglected)", lo=0.0, hi=1.0, lo_open=False)
    J_m: float = _q(0.0, "kg m^2", "rotor inertia (neglected)", lo=0.0, hi=1.0, lo_open=False)
    beta: float = _q(0.0, "N m s/rad", "rotor viscous friction (neglected)",
                     lo=0.0, hi=10.0, lo_open=False)
    tau_m: float = _q(3.0, "1", "gear reduction", lo=0.0, hi=1000.0)
    r: float = _q(0.015, "m", "pulley radius", lo=0.001, hi=0.5, lo_open=False)
    V_max: float = _q(24.0, "V", "H-bridge full-scale voltage at duty 1", lo=0.0, hi=1000.0)
    dead_band: float = _q(0.0, "1", "H-bridge dead band: |duty| up to it gives 0 V",
                          lo=0.0, hi=0.5, lo_open=False)

    def __post_init__(self) -> None:
        _validate("motor", self)
        # L_a against the product, with a last-bit allowance: 0.0003 H over 30 Ohm is 1e-5 s
        # though the quotient rounds to 9.999999999999999e-06
        if 0.0 < self.L_a < MIN_ELECTRICAL_TIME_CONSTANT * self.R_a * (1.0 - 1e-12):
            raise ParameterError(
                f"motor.L_a must be 0 or give L_a/R_a >= {MIN_ELECTRICAL_TIME_CONSTANT:g} s "
                f"(L_a >= {MIN_ELECTRICAL_TIME_CONSTANT * self.R_a:g} H with R_a = "
                f"{self.R_a:g} Ohm), got {self.L_a!r}")


@dataclass(frozen=True)
class SensorParams:
    """Encoders, rail, end stops and limit switches (thesis ch. 9, 11, 16).

    The rail's 0.39 m = 39540 ticks is the travel of the cart's centre between the two
    end stops, at ``x = +-rail_length / 2``; the limit switches trip ``switch_inset``
    before them (default 0: at the stops).
    """

    ticks_per_rev: int = _q(2000, "ticks", "pendulum encoder ticks per turn (500 lines x4 "
                            "quadrature)", lo=0, hi=10**7, kind=int)
    rail_length: float = _q(0.39, "m", "usable rail length", lo=0.01, hi=10.0, lo_open=False)
    rail_ticks: int = _q(39540, "ticks", "cart encoder ticks over the rail length",
                         lo=0, hi=10**9, kind=int)
    switch_inset: float = _q(0.0, "m", "limit switches trip this far inside the end stops",
                             lo=0.0, hi=10.0, lo_open=False)
    switch_debounce: float = _q(0.005, "s", "limit-switch RC filter delay (thesis: 10 uF "
                                "across R2); contacts are latched, never missed",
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
    """The controller's sample period (not given by the thesis: "a few ms", ch. 16)."""

    T_s: float = _q(0.005, "s", "controller sample period", lo=T_S_MIN, hi=T_S_MAX,
                    lo_open=False)

    def __post_init__(self) -> None:
        _validate("timing", self)


@dataclass(frozen=True)
class RigParams:
    """The whole rig: cart-pendulum, motor and drive, sensors, controller timing."""

    cartpole: CartPoleParams = field(default_factory=CartPoleParams)
    motor: MotorParams = field(default_factory=MotorParams)
    sensors: SensorParams = field(default_factory=SensorParams)
    timing: TimingParams = field(default_factory=TimingParams)

    def __post_init__(self) -> None:
        # The rotor, seen at the cart through the gearing, adds J_m (tau_m/r)^2 to the
        # cart's mass and beta (tau_m/r)^2 to its damping (the effective cart-pendulum the
        # equations use): the sums must stay within M's and b's own ranges.
        mo, cp = self.motor, self.cartpole
        for rotor, cart in (("J_m", "M"), ("beta", "b")):
            meta = field_meta(CartPoleParams, cart)
            own, value = getattr(cp, cart), getattr(mo, rotor)
            if own + at_cart_of(value, mo.tau_m, mo.r) > meta["hi"]:
                per_unit = at_cart_of(1.0, mo.tau_m, mo.r)
                raise ParameterError(
                    f"motor.{rotor} must keep cartpole.{cart} + motor.{rotor} (tau_m / r)^2 "
                    f"<= {meta['hi']:g} {meta['unit']} (the rotor seen at the cart): "
                    f"motor.{rotor} <= {(meta['hi'] - own) / per_unit:.3g} "
                    f"{field_meta(MotorParams, rotor)['unit']} with cartpole.{cart} = "
                    f"{own:g} and tau_m / r = {math.sqrt(per_unit):g}, got {value!r}")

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


def scaled_rig(scale: Callable[[Sequence[float]], RigParams], factors: Sequence[float],
               what: str) -> RigParams:
    """``scale(factors)``: a rig with some parameters multiplied by ``factors`` (a random
    draw around a nominal rig); a rig that leaves the allowed values is a ParameterError
    naming ``what`` (the option that asked for the spread) and the value drawn."""
    try:
        return scale(factors)
    except ParameterError as exc:
        raise ParameterError(f"{what}: a rig drawn around the nominal one leaves the allowed "
                             f"values ({exc}); lower the spread or move the nominal rig away "
                             "from the limit") from None


def check_spread(scale: Callable[[Sequence[float]], RigParams], width: int, fraction: float,
                 what: str) -> None:
    """Refuse, before any draw, a spread of ``+-fraction`` whose outermost rigs (every one of
    the ``width`` factors at ``1 - fraction``, then every one at ``1 + fraction``) leave the
    allowed values: the ranges, and the rules across keys that grow with the parameters
    together (:func:`scaled_rig`'s error)."""
    for sign in (-1.0, 1.0):
        scaled_rig(scale, [1.0 + sign * fraction] * width, what)


def _consistent_rod() -> RigParams:
    base = CartPoleParams()
    rod = replace(base, I=base.m * (2.0 * base.L) ** 2 / 12.0)  # docs/thesis.md, the rod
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
    >>> round(preset().cartpole.J, 9)            # I + m L^2 [kg m^2]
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
        base = preset("thesis" if name is None else name)
    updates: dict[str, Any] = {}
    for section, values in data.items():
        if section not in _SECTIONS:
            if not isinstance(values, Mapping):      # a key above every section
                where = [name for name, kind in _SECTIONS.items()
                         if section in {f.name for f in fields(kind)}]
                hint = f" (it belongs in [{where[0]}])" if where else ""
                raise ParameterError(f"key {section!r} must be inside a section, [" +
                                     "], [".join(_SECTIONS) + f"]{hint}; only preset stands "
                                     "above them")
            raise ParameterError(
                f"unknown section [{section}]; expected one of {', '.join(_SECTIONS)} or preset")
        if not isinstance(values, Mapping):
            raise ParameterError(f"{section} must be a table of values, got {shown(values)}")
        current = getattr(base, section)
        known = {f.name for f in fields(current)}
        for key in values:
            if key not in known:
                raise ParameterError(
                    f"unknown key {section}.{key}; expected one of {', '.join(sorted(known))}")
        kinds = {f.name: f.metadata["kind"] for f in fields(current)}
        values = {k: _as_float(f"{section}.{k}", v) if kinds[k] is float else v
                  for k, v in values.items()}
        updates[section] = replace(current, **values)
    return replace(base, **updates)


def _as_float(key: str, value: Any) -> Any:
    """An int given for a float field, as a float; a too large one is out of range."""
    if type(value) is not int:
        return value
    try:
        return float(value)
    except OverflowError:
        raise ParameterError(f"{key} must be a number below 1e308, got {shown(value)}") from None


def load_toml(path: str | Path, build: Any, *, what: str,
              error: type[InputError] = ParameterError) -> Any:
    """Read a TOML file and ``build(data)``; every failure is ``error("PATH: ...")``.

    The one reader of the package's TOML files (parameters, gain sets): a missing file,
    bad TOML, and whatever ``build`` rejects all become one line that starts with the path.
    """
    path = Path(path)
    text = read_text(path, what=what, error=error)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML ({exc})") from None
    try:
        return build(data)
    except InputError as exc:
        raise error(f"{path}: {exc}") from None


def load_params_file(path: str | Path, *, preset_name: str | None = None,
                     asked_by: str = "the preset asked for") -> tuple[RigParams, str]:
    """Load a TOML parameter file over a preset; return the parameters and that preset.

    Parameters
    ----------
    path : str or Path
        The file; its keys override the preset.
    preset_name : str, optional
        The preset under the file (e.g. the command line's ``--preset``). A file with
        its own ``preset = "..."`` must name the same one; without either, ``thesis``.
    asked_by : str
        How the messages name ``preset_name``'s origin (``"--preset"``).

    Raises
    ------
    ParameterError
        Missing file, not UTF-8, TOML syntax, unknown key, bad value, or two different
        presets: one line that starts with the file name.
    """
    chosen: list[str] = []

    def build(data: Mapping[str, Any]) -> RigParams:
        own = data.get("preset")
        if preset_name is not None:
            preset(preset_name)                  # an unknown name is the caller's error
            if isinstance(own, str) and own != preset_name:
                raise ParameterError(f"the file's preset = {own!r} differs from {asked_by} "
                                     f"{preset_name!r}; keep one of them")
            data = {**data, "preset": preset_name}
        params = params_from_mapping(data)
        chosen.append(data.get("preset") or "thesis")
        return params

    params: RigParams = load_toml(path, build, what="parameter file")
    return params, chosen[0]


def load_params(path: str | Path, *, preset_name: str | None = None) -> RigParams:
    """Load a TOML parameter file; what it leaves out comes from its preset.

    Errors (missing file, not UTF-8, TOML syntax, unknown key, bad value) raise
    :class:`ParameterError` with a one-line message that starts with the file name; see
    :func:`load_params_file` for ``preset_name``.
    """
    return load_params_file(path, preset_name=preset_name)[0]


def _meaning(doc: str) -> str:
    """A field's meaning without the trailing ``(...)`` that says where its default is from."""
    if not doc.endswith(")"):
        return doc
    depth = 0
    for i in range(len(doc) - 1, -1, -1):
        depth += {")": 1, "(": -1}.get(doc[i], 0)
        if depth == 0:
            return doc[:i].rstrip()
    return doc


def fields_of(params: RigParams, *, base: str = "thesis",
              source: str | None = None) -> list[FieldInfo]:
    """Every parameter with its section, value, unit, meaning and rule.

    A field's meaning ends, in brackets, with where its default (the thesis' value) comes
    from; that only holds for the default. A value that is not the default is described
    by its meaning and, in brackets, ``preset BASE`` when it is the value of the preset
    ``base``, else ``from SOURCE`` when a ``source`` (e.g. the parameter file) is given.
    """
    under = preset(base)
    out = []
    for section, sec in params.sections():
        for f in fields(sec):
            value = getattr(sec, f.name)
            doc = f.metadata["doc"]
            if value != f.default:
                origin = (f"preset {base}" if value == getattr(getattr(under, section), f.name)
                          else f"from {source}" if source else "")
                doc = _meaning(doc) + (f" ({origin})" if origin else "")
            out.append(FieldInfo(section, f.name, value, f.metadata["unit"], doc,
                                 _rule(f.metadata)))
    return out


def to_toml(params: RigParams, *, title: str = "pendolo parameters", base: str = "thesis",
            source: str | None = None) -> str:
    """A complete TOML file for ``params``, with the unit and meaning of each value.

    ``base`` and ``source`` describe where values that are not the thesis' come from
    (:func:`fields_of`); a ``base`` other than ``thesis`` is written as the file's
    ``preset``, so that keys deleted from the file come from it when it is loaded. The
    comments start in one column, after the longest ``key = value``.
    """
    lines = [f"# {title}", "# Every key is optional when loaded with --params: "
             "missing ones come from the preset.", ""]
    if base != "thesis":                         # the default preset needs no line
        lines += [f'preset = "{base}"', ""]
    fields = fields_of(params, base=base, source=source)
    # Python's repr of an int or finite float is valid TOML
    assignments = [f"{info.name} = {info.value!r}" for info in fields]
    width = max(len(a) for a in assignments)
    current = None
    for info, assignment in zip(fields, assignments, strict=True):
        if info.section != current:
            if current is not None:
                lines.append("")
            lines.append(f"[{info.section}]")
            current = info.section
        lines.append(f"{assignment:<{width}} # [{info.unit}] {info.doc}")
    return "\n".join(lines) + "\n"
