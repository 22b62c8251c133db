"""Policy files: what ``pendolo learn`` writes and ``policy:FILE`` runs (CPython only).

A policy file is a numpy ``.npz`` archive (read without pickles) of these arrays::

    format        "pendolo-policy-1"
    env           the environment it was learnt on, e.g. "pendolo/Balance-v0"
    T_s           sample period [s]; must equal the rig's
    m_per_tick    one cart count [m]; must equal the rig's
    rad_per_tick  one rod count [rad]; must equal the rig's
    scale         (6,) what each input is multiplied by (x, phi, x_dot, phi_dot, switches)
    tau_f         (3,) low-pass time constants [s]: cart and rod velocity, duty (0: none)
    duty_limit    the duty's clamp, in (0, 1]
    W0, b0, ...   the layers, in order: W_k (outputs x inputs), b_k (outputs); ReLU
                  between them, the last one has one output, the duty

and optionally ``learning`` (a JSON string: how it was learnt; not read by the law).
:func:`load_policy` turns it into plain lists and a
:class:`~pendolo.controllers.policy.PolicyLaw`; a bad file is an
:class:`~pendolo.errors.InputError` naming the file, the key, the rule and the value.
"""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from pendolo.controllers.lqg_file import check_rig
from pendolo.controllers.policy import N_INPUTS, PolicyLaw
from pendolo.controllers.supervisor import Supervisor
from pendolo.errors import InputError, first_non_finite

if TYPE_CHECKING:
    from pendolo.params import RigParams

__all__ = ["ENVS", "FORMAT", "LAYERS_MAX", "NUMBER_MAX", "TAU_MAX", "UNITS_MAX", "PolicyFile",
           "build_policy", "load_policy", "policy_bytes"]

FORMAT = "pendolo-policy-1"
"""The ``format`` entry of a policy file."""
SWING_UP_ENVS = ("pendolo/SwingUp-v0",)
"""Environments whose policies start with the rod hanging (never "fallen")."""
ENVS = ("pendolo/Balance-v0", *SWING_UP_ENVS)
"""The environments a policy can have been learnt on (its ``env``)."""
NUMBER_MAX = 1e6
"""The largest ``|value|`` of a weight, a bias or an input's scale. The inputs are a few
units once scaled (a learnt weight is of order 1 to 10), and with this bound no product
or sum the law forms can overflow, so its duty is always a number."""
UNITS_MAX = 64
"""The most units of a hidden layer (as ``pendolo learn --hidden`` allows)."""
LAYERS_MAX = 4
"""The most layers (``pendolo learn`` writes one or two): with :data:`NUMBER_MAX` and
:data:`UNITS_MAX` the duty before its clamp stays below about 1e40."""
TAU_MAX = 1.0
"""The slowest low-pass [s]: a duty filtered over more than a second holds no rod."""
_SCALARS = ("T_s", "m_per_tick", "rad_per_tick", "duty_limit")
_REQUIRED = ("format", "env", *_SCALARS, "scale", "tau_f", "W0", "b0")


@dataclass(frozen=True)
class PolicyFile:
    """A policy's numbers in plain Python (module docstring)."""

    env: str
    T_s: float
    m_per_tick: float
    rad_per_tick: float
    scale: list[float]
    tau_f: list[float]
    duty_limit: float
    layers: list[tuple[list[list[float]], list[float]]]
    learning: dict[str, Any] = field(default_factory=dict)

    def law(self) -> PolicyLaw:
        """The board's law with these numbers."""
        return PolicyLaw(self.layers, self.T_s, m_per_tick=self.m_per_tick,
                         rad_per_tick=self.rad_per_tick, scale=self.scale, tau_f=self.tau_f,
                         duty_limit=self.duty_limit, swing_up=self.env in SWING_UP_ENVS)


def policy_bytes(policy: PolicyFile) -> bytes:
    """The ``.npz`` archive of ``policy`` (what :func:`load_policy` reads back)."""
    arrays: dict[str, Any] = {"format": np.array(FORMAT), "env": np.array(policy.env),
                              "scale": np.array(policy.scale), "tau_f": np.array(policy.tau_f),
                              "learning": np.array(json.dumps(policy.learning))}
    for key in _SCALARS:
        arrays[key] = np.array(float(getattr(policy, key)))
    for k, (W, b) in enumerate(policy.layers):
        arrays[f"W{k}"], arrays[f"b{k}"] = np.array(W, dtype=float), np.array(b, dtype=float)
    out = io.BytesIO()
    np.savez(out, **arrays)
    return out.getvalue()


def _text(where: str, key: str, value: np.ndarray) -> str:
    if value.shape != () or value.dtype.kind != "U":
        raise InputError(f"{where}: key {key!r} must be a text, got {value!r}")
    return str(value)


def _floats(where: str, key: str, value: np.ndarray, shape: tuple[int | None, ...],
            limit: float | None = None) -> Any:
    """``value`` as nested lists of finite floats of ``shape`` (None: any length), each
    within ``+-limit`` when given."""
    ok = value.dtype.kind in "fiu" and value.ndim == len(shape) and all(
        want is None or got == want for got, want in zip(value.shape, shape, strict=True))
    if not ok:
        what = "a number" if not shape else f"an array of shape {shape}".replace("None", "n")
        raise InputError(f"{where}: key {key!r} must be {what} of finite numbers, got "
                         f"{value.dtype} of shape {value.shape}")
    data = value.astype(float)
    bad = first_non_finite(data)
    if bad is not None:
        raise InputError(f"{where}: key {key!r} must be finite, got {bad!r}")
    if limit is not None and data.size and np.max(np.abs(data)) > limit:
        worst = float(data.flat[int(np.argmax(np.abs(data)))])
        raise InputError(f"{where}: key {key!r} must be within +-{limit:g}, got {worst!r}")
    return data.tolist()


def _layer_index(key: str) -> int | None:
    """``k`` of a layer's key ``W<k>`` or ``b<k>`` (``k`` written plainly: ``W1``, not
    ``W01`` or ``W¹``), else None."""
    digits = key[1:]
    if key[:1] not in ("W", "b") or not digits.isdecimal() or not digits.isascii():
        return None
    return int(digits) if digits == str(int(digits)) else None


def _layers(where: str, arrays: dict[str, np.ndarray]) -> list[tuple[Any, Any]]:
    layers = []
    width = N_INPUTS
    k = 0
    while f"W{k}" in arrays or f"b{k}" in arrays:
        for key in (f"W{k}", f"b{k}"):
            if key not in arrays:
                raise InputError(f"{where}: missing key {key!r}: layer {k} needs W{k} and b{k}")
        W = _floats(where, f"W{k}", arrays[f"W{k}"], (None, width), NUMBER_MAX)
        b = _floats(where, f"b{k}", arrays[f"b{k}"], (len(W),), NUMBER_MAX)
        if not W:
            raise InputError(f"{where}: key 'W{k}' must have at least one row, got none")
        layers.append((W, b))
        width = len(b)
        k += 1
        if width > UNITS_MAX:
            raise InputError(f"{where}: key 'W{k - 1}' must have at most {UNITS_MAX} rows "
                             f"(units), got {width}")
    if width != 1:
        raise InputError(f"{where}: key 'W{k - 1}' must have 1 row (the duty) in the last "
                         f"layer, got {width}")
    indices = {key: _layer_index(key) for key in arrays}
    after = sorted(key for key, index in indices.items() if index is not None and index >= k)
    if after:
        raise InputError(f"{where}: key {after[0]!r} follows no layer {k} (W{k}, b{k}): the "
                         f"layers are W0, b0, W1, b1, ... without a gap")
    if k > LAYERS_MAX:
        raise InputError(f"{where}: a policy has at most {LAYERS_MAX} layers (W0 to "
                         f"W{LAYERS_MAX - 1}), got {k}")
    return layers


def _read(where: str, data: bytes) -> dict[str, np.ndarray]:
    if not data.startswith(b"PK\x03\x04"):         # an .npz is a zip archive
        raise InputError(f"{where}: not a policy file: not a numpy .npz archive (a zip file "
                         f"starts with PK), got {len(data)} bytes starting {data[:8]!r}")
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as archive:
            return {key: archive[key] for key in archive.files}
    except (ValueError, OSError, zipfile.BadZipFile, EOFError) as exc:
        raise InputError(f"{where}: not a policy file (a numpy .npz archive without "
                         f"pickles): {str(exc).splitlines()[0] if str(exc) else exc!r}"
                         ) from None


def policy_from_arrays(where: str, arrays: dict[str, np.ndarray]) -> PolicyFile:
    """Validate the archive's arrays (module docstring); InputError naming the key."""
    known = set(_REQUIRED) | {"learning"}
    for key in sorted(arrays):
        if key not in known and _layer_index(key) is None:
            raise InputError(f"{where}: unknown key {key!r} in a policy file; expected "
                             f"{', '.join(_REQUIRED)}, W1, b1, ... and learning")
    for key in _REQUIRED:
        if key not in arrays:
            raise InputError(f"{where}: missing key {key!r}: a policy file needs "
                             f"{', '.join(_REQUIRED)}")
    if _text(where, "format", arrays["format"]) != FORMAT:
        raise InputError(f"{where}: key 'format' must be {FORMAT!r}, got "
                         f"{str(arrays['format'])!r}")
    env = _text(where, "env", arrays["env"])
    if env not in ENVS:
        raise InputError(f"{where}: key 'env' must be one of {', '.join(ENVS)}, got {env!r}")
    scalars = {key: _floats(where, key, arrays[key], ()) for key in _SCALARS}
    for key in ("T_s", "m_per_tick", "rad_per_tick"):
        if not scalars[key] > 0.0:
            raise InputError(f"{where}: key {key!r} must be > 0, got {scalars[key]!r}")
    if not 0.0 < scalars["duty_limit"] <= 1.0:
        raise InputError(f"{where}: key 'duty_limit' must be in (0, 1], got "
                         f"{scalars['duty_limit']!r}")
    tau_f = _floats(where, "tau_f", arrays["tau_f"], (3,))
    if not all(0.0 <= tau <= TAU_MAX for tau in tau_f):
        worst = min(tau_f) if min(tau_f) < 0.0 else max(tau_f)
        raise InputError(f"{where}: key 'tau_f' must be between 0 and {TAU_MAX:g} s, got "
                         f"{worst!r}")
    learning: dict[str, Any] = {}
    if "learning" in arrays:
        try:
            learning = json.loads(_text(where, "learning", arrays["learning"]))
        except json.JSONDecodeError as exc:
            raise InputError(f"{where}: key 'learning' must be JSON text: {exc}") from None
    return PolicyFile(env=env, T_s=scalars["T_s"], m_per_tick=scalars["m_per_tick"],
                      rad_per_tick=scalars["rad_per_tick"],
                      scale=_floats(where, "scale", arrays["scale"], (N_INPUTS,),
                                    NUMBER_MAX),
                      tau_f=tau_f, duty_limit=scalars["duty_limit"],
                      layers=_layers(where, arrays), learning=learning)


def load_policy(path: str | Path) -> PolicyFile:
    """Read a policy file; errors are one line starting with the path."""
    where = str(path)
    try:
        data = Path(path).read_bytes()
    except IsADirectoryError:
        raise InputError(f"{where}: is a directory, not a policy file") from None
    except FileNotFoundError:
        raise InputError(f"{where}: no such policy file") from None
    except OSError as exc:
        raise InputError(f"{where}: cannot read the policy file: {exc.strerror}") from None
    return policy_from_arrays(where, _read(where, data))




def build_policy(arg: str | None, params: RigParams, options: dict[str, Any]) -> Supervisor:
    """``policy:FILE`` as a ready :class:`Supervisor` around the policy's law."""
    if arg is None:
        raise InputError("controller spec 'policy' needs a file: policy:FILE.npz (written "
                         "by pendolo learn)")
    policy = load_policy(arg)
    check_rig(policy, params, arg, remedy="learn again for this rig")
    try:
        return Supervisor(policy.law(), params, **options)
    except (TypeError, ValueError) as exc:
        raise InputError(f"controller spec 'policy': {exc}") from None
