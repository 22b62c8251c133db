"""The swing-up's numbers for a rig, its settings files, the ``swingup`` spec (CPython).

The board runs :class:`~pendolo.controllers.swingup.SwingUpLaw` with plain numbers; this
module computes them from the rig's parameters (docs/control.md, "Swing-up")::

    J     = I + m L^2                        the rod's inertia about the pivot
    mgL   = m g L
    F_max = V_max K tau_m / (r R_a)          the force at duty 1 and standstill
    c     = K^2 tau_m^2 / (r^2 R_a) + b + beta (tau_m / r)^2     back-EMF and friction
    M_eff = M + m + J_m (tau_m / r)^2        what that force accelerates

and the catch gain, a discrete LQR on the duty model at the rig's ``T_s`` weighted by
Bryson's rule with :data:`~pendolo.controllers.swingup.CATCH_BRYSON`, softer than the
balancing LQG's so that the hand-over from a swinging rod does not ask for more than the
drive has. The balancing law is the built-in LQG (``pendolo.controllers.lqg_file``) unless
a settings file names a design.

The spec forms (``pendolo.controllers.build``)::

    swingup          the built-in tuning and the built-in LQG
    swingup:FILE     a TOML settings file: any tuning key of ``SwingUpLaw`` (the rest keep
                     their built-in values), optionally ``catch_bryson = [x, x_dot, phi,
                     phi_dot, duty]`` and ``balance = "design.toml"`` (an LQG design file
                     of ``pendolo lqr -o``, relative to the settings file)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from pendolo.analysis.lq import bryson, input_model, lqr_gain, zoh
from pendolo.controllers.lqg_file import builtin_matrices, check_rig, load_design
from pendolo.controllers.supervisor import Supervisor
from pendolo.controllers.swingup import CATCH_BRYSON, DEFAULTS, SwingUpLaw
from pendolo.errors import InputError
from pendolo.params import load_toml
from pendolo.physics.motor import (
    back_emf_damping,
    force_per_volt,
    reflected_damping,
    reflected_mass,
)

if TYPE_CHECKING:
    from pendolo.controllers.lqg import LQGLaw
    from pendolo.params import RigParams

__all__ = ["SwingUpSettings", "build_swingup", "catch_gain", "load_settings", "rig_numbers",
           "swingup_law"]


def rig_numbers(params: RigParams) -> dict[str, Any]:
    """The rig's numbers :class:`SwingUpLaw` takes after ``balance`` (module docstring).

    >>> from pendolo.params import preset
    >>> n = rig_numbers(preset("thesis"))
    >>> round(n["F_max"], 2), round(n["c"], 2), n["half_rev_ticks"]
    (17.54, 13.4, 1000)
    """
    cp, mo, s = params.cartpole, params.motor, params.sensors
    if s.ticks_per_rev % 2:
        raise InputError(f"sensors.ticks_per_rev must be even for a swing-up (upright is "
                         f"half a turn from hanging), got {s.ticks_per_rev}")
    return {"T_s": params.timing.T_s, "m_per_tick": 1.0 / s.ticks_per_m,
            "rad_per_tick": 1.0 / s.ticks_per_rad, "half_rev_ticks": s.ticks_per_rev // 2,
            "J": cp.I + cp.m * cp.L**2, "mgL": cp.m * cp.g * cp.L,
            "F_max": mo.V_max * force_per_volt(mo),
            "c": back_emf_damping(mo) + cp.b + reflected_damping(mo),
            "M_eff": cp.M + cp.m + reflected_mass(mo)}


def catch_gain(params: RigParams, limits: Any = CATCH_BRYSON) -> list[float] | None:
    """The CATCH gain, duty per SI state: a discrete LQR with Bryson's ``limits``.

    ``None`` when ``limits`` is ``None`` (the balancing law's own gain catches).
    """
    if limits is None:
        return None
    A, B = zoh(*input_model(params, "duty"), params.timing.T_s)
    K, _ = lqr_gain(A, B, *bryson(tuple(limits)), discrete=True)
    return [float(k) for k in np.asarray(K, dtype=float).ravel()]


class SwingUpSettings:
    """What a settings file says: tuning keys, the catch's Bryson limits, the LQG file."""

    def __init__(self, tuning: Mapping[str, float] | None = None,
                 catch_bryson: Any = CATCH_BRYSON, balance: Path | None = None) -> None:
        self.tuning = dict(tuning or {})
        self.catch_bryson = catch_bryson
        self.balance = balance

    def __repr__(self) -> str:
        return (f"SwingUpSettings(tuning={self.tuning!r}, catch_bryson={self.catch_bryson!r}, "
                f"balance={self.balance!r})")


def _number(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{key} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise InputError(f"{key} must be a finite number, got {value!r}")
    return float(value)


def settings_from_mapping(data: Mapping[str, Any], base: Path) -> SwingUpSettings:
    """Validate a settings file's mapping; ``base`` is the directory of relative paths."""
    keys = sorted(DEFAULTS) + ["balance", "catch_bryson"]
    unknown = sorted(set(data) - set(keys))
    if unknown:
        raise InputError(f"unknown key {unknown[0]!r}; a swing-up settings file takes "
                         + ", ".join(keys))
    tuning = {k: _number(k, v) for k, v in data.items() if k in DEFAULTS}
    limits: Any = CATCH_BRYSON
    if "catch_bryson" in data:
        raw = data["catch_bryson"]
        if not isinstance(raw, list) or len(raw) != 5:
            raise InputError(f"catch_bryson must be a list of 5 numbers (x, x_dot, phi, "
                             f"phi_dot, duty), got {raw!r}")
        limits = [_number(f"catch_bryson[{i}]", v) for i, v in enumerate(raw)]
        if not all(v > 0 for v in limits):
            raise InputError(f"catch_bryson must be 5 numbers > 0, got {raw!r}")
    balance = None
    if "balance" in data:
        if not isinstance(data["balance"], str) or not data["balance"].strip():
            raise InputError(f"balance must be the path of an LQG design file, got "
                             f"{data['balance']!r}")
        balance = base / data["balance"]
    return SwingUpSettings(tuning, limits, balance)


def load_settings(path: str | Path) -> SwingUpSettings:
    """Read a settings file; errors are one line starting with the path."""
    path = Path(path)
    settings: SwingUpSettings = load_toml(
        path, lambda data: settings_from_mapping(data, path.parent),
        what="swing-up settings file", error=InputError)
    return settings


def swingup_law(params: RigParams, settings: SwingUpSettings | None = None) -> SwingUpLaw:
    """The swing-up law for ``params``: the built-in one, or as ``settings`` say."""
    settings = settings or SwingUpSettings()
    balance: LQGLaw
    if settings.balance is None:
        balance = builtin_matrices(params).law()
    else:
        matrices = load_design(settings.balance)
        check_rig(matrices, params, str(settings.balance))
        balance = matrices.law()
    numbers = rig_numbers(params)
    return SwingUpLaw(balance, numbers["T_s"], numbers["m_per_tick"], numbers["rad_per_tick"],
                      numbers["half_rev_ticks"], numbers["J"], numbers["mgL"],
                      numbers["F_max"], numbers["c"], numbers["M_eff"],
                      catch_K=catch_gain(params, settings.catch_bryson), **settings.tuning)


def build_swingup(arg: str | None, params: RigParams, options: dict[str, Any]) -> Supervisor:
    """``swingup`` or ``swingup:FILE`` as a ready :class:`Supervisor` (module docstring)."""
    settings = None if arg is None else load_settings(arg)
    where = "controller spec 'swingup'" if arg is None else arg
    try:
        return Supervisor(swingup_law(params, settings), params, **options)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{where}: {exc}") from None
