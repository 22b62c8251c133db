"""Controllers from spec strings: ``cascade``, ``cascade:tuned``, ``cascade:gains.toml``.

A spec names a law and, after a colon, its argument::

    cascade               the thesis' double loop with its printed gains (``theory``)
    cascade:PRESET        a gain preset: theory, practical, tuned
    cascade:FILE.toml     a TOML gain file (see :mod:`pendolo.controllers.gains`)
    lqg, lqg:FILE.toml    the LQG law (see :mod:`pendolo.controllers.lqg_file`)
    swingup[:FILE.toml]   swing-up from hanging, then the LQG
                          (see :mod:`pendolo.controllers.swingup_file`)
    policy:FILE.npz       a learned policy (see :mod:`pendolo.controllers.policy_file`)

:func:`build` turns a spec into a ready :class:`~pendolo.controllers.supervisor.Supervisor`
for a rig; the command line's ``--controller`` options, the library and the tests all go
through it. A new law is one entry in :data:`LAWS`. CPython only (gain files are TOML).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pendolo.errors import InputError

if TYPE_CHECKING:
    from pendolo.controllers.gains import GainSet
    from pendolo.controllers.supervisor import Supervisor
    from pendolo.params import RigParams

__all__ = ["LAWS", "LawEntry", "build", "cascade_gains", "parse_spec", "same_controller"]


@dataclass(frozen=True)
class LawEntry:
    """How to build one law from the argument of its spec."""

    make: Callable[[str | None, RigParams, dict[str, Any]], Supervisor]
    """``make(argument or None, params, supervisor options) -> Supervisor``."""
    usage: str
    """The spec forms it takes, for help texts and error messages."""


def parse_spec(spec: str) -> tuple[str, str | None]:
    """``"name:arg"`` -> ``("name", "arg")``; ``"name"`` -> ``("name", None)``.

    Examples
    --------
    >>> parse_spec("cascade:tuned")
    ('cascade', 'tuned')
    >>> parse_spec("cascade")
    ('cascade', None)
    """
    if not isinstance(spec, str) or not spec.strip():
        raise InputError(f"controller spec must be a non-empty string such as "
                         f"'cascade:tuned', got {spec!r}")
    name, sep, arg = spec.strip().partition(":")
    if sep and not arg:
        raise InputError(f"controller spec {spec!r}: nothing after ':'; expected e.g. "
                         f"'{name}:NAME'")
    if name not in LAWS:
        raise InputError(f"controller spec {spec!r}: unknown law {name!r}; expected one of "
                         + ", ".join(e.usage for e in LAWS.values()))
    return name, (arg if sep else None)


def same_controller(spec: str) -> tuple[str, str]:
    """What ``spec`` names, the same for two spellings of one controller: the law, and its
    argument with the law's default filled in (``cascade`` is ``cascade:theory``) and a
    file by its resolved path (``lqg:a.toml`` is ``lqg:./a.toml``).

    >>> same_controller("cascade") == same_controller("cascade:theory")
    True
    """
    import os

    name, arg = parse_spec(spec)
    arg = (arg or "").strip() or ("theory" if name == "cascade" else "")
    return name, (os.path.realpath(arg) if arg and os.path.isfile(arg) else arg)


def cascade_gains(spec: str) -> GainSet:
    """The gain set a ``cascade[:PRESET|:FILE]`` spec names (``theory`` without one)."""
    from pendolo.controllers.gains import load_gains

    name, arg = parse_spec(spec)
    if name != "cascade":
        raise InputError(f"controller spec {spec!r}: this needs the cascade's gains, "
                         f"i.e. 'cascade', 'cascade:PRESET' or 'cascade:FILE.toml'")
    return load_gains(arg or "theory")


def _cascade(arg: str | None, params: RigParams, options: dict[str, Any]) -> Supervisor:
    from pendolo.controllers.gains import build_cascade, load_gains

    return build_cascade(load_gains(arg or "theory"), params, **options)


def _lqg(arg: str | None, params: RigParams, options: dict[str, Any]) -> Supervisor:
    from pendolo.controllers.lqg_file import build_lqg

    return build_lqg(arg, params, options)


def _swingup(arg: str | None, params: RigParams, options: dict[str, Any]) -> Supervisor:
    from pendolo.controllers.swingup_file import build_swingup

    return build_swingup(arg, params, options)


def _policy(arg: str | None, params: RigParams, options: dict[str, Any]) -> Supervisor:
    from pendolo.controllers.policy_file import build_policy

    return build_policy(arg, params, options)


LAWS: dict[str, LawEntry] = {
    "cascade": LawEntry(_cascade, "cascade[:theory|practical|tuned|FILE.toml]"),
    "lqg": LawEntry(_lqg, "lqg[:FILE.toml]"),
    "swingup": LawEntry(_swingup, "swingup[:FILE.toml]"),
    "policy": LawEntry(_policy, "policy:FILE.npz"),
}
"""The laws a spec can name."""


def build(spec: str, params: RigParams | None = None, **options: Any) -> Supervisor:
    """A ready controller, the supervisor around the law ``spec`` names.

    Parameters
    ----------
    spec : str
        ``cascade``, ``cascade:PRESET`` or ``cascade:FILE.toml`` (module docstring).
    params : RigParams, optional
        The rig it controls (sample period, encoder scales); default the thesis preset.
    **options
        Supervisor options (``fall_limit_deg``, ``stall_duty``, ``stall_samples``,
        ``calibration_samples``).

    Returns
    -------
    Supervisor

    Raises
    ------
    InputError
        For a spec that names no law, a preset that does not exist or a bad gain file.

    Examples
    --------
    >>> ctl = build("cascade:tuned")
    >>> ctl.status.mode, type(ctl.law).__name__
    ('IDLE', 'CascadeLaw')
    """
    if params is None:
        from pendolo.params import preset

        params = preset("thesis")
    name, arg = parse_spec(spec)
    return LAWS[name].make(arg, params, options)
