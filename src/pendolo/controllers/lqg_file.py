"""The LQG law's numbers: the built-in design for a rig, design files, the ``lqg`` spec.

CPython only (numpy, python-control, TOML); the board gets the plain numbers and runs
:class:`~pendolo.controllers.lqg.LQGLaw`. The spec forms (``pendolo.controllers.build``)::

    lqg          the built-in design, computed for the rig at build time (below)
    lqg:FILE     a design file written by ``pendolo lqr -o FILE`` (the matrices pinned)

The built-in design
-------------------
A discrete LQR at the rig's ``T_s`` on the ZOH model with the duty as input, weighted by
Bryson's rule with the largest acceptable (:data:`BUILTIN_BRYSON`)::

    x 0.02 m,  x_dot 1 m/s,  phi 0.1 rad,  phi_dot 5 rad/s,  duty 1

and the steady-state Kalman filter for the quantised encoders (measurement noise
``Delta^2 / 12`` per channel) with process noise on the duty of standard deviation
:data:`BUILTIN_SIGMA_U` = 0.01 and, as a fifth state, the error of the rod's calibration
zero, a random walk of :data:`BUILTIN_SIGMA_ZERO` = 5e-6 rad per sample (learnt in about
3 s). docs/control.md says why these numbers.

Design files
------------
TOML; the law reads the top-level keys, ``[design]`` records how the numbers were made::

    format = "pendolo-lqg-1"
    T_s = 0.005                      # [s], must equal the rig's
    m_per_tick = 9.86e-06            # one cart count [m], must equal the rig's
    rad_per_tick = 0.00314           # one rod count [rad], must equal the rig's
    duty_limit = 1.0                 # optional, default 1
    K_i = 0.0                        # optional, default 0 (no integral action)
    K = [k_x, k_xdot, k_phi, k_phidot, 0.0]     # duty per SI state (n >= 4 states)
    A = [[...], ...]                             # the filter's model, ZOH at T_s (n x n)
    B = [...]                                    # (n)
    C = [[1, 0, 0, 0, 0], [0, 0, 1, 0, 1]]       # optional: what the encoders read (2 x n);
                                                 #   default x and phi
    M = [[m_x, m_phi], ...]                      # current-estimate Kalman gain (n x 2)
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from pendolo.analysis.lq import (
    bryson,
    estimator_model,
    input_model,
    kalman_gain,
    lqr_gain,
    measurement,
    with_integrator,
    zoh,
)
from pendolo.controllers.lqg import LQGLaw
from pendolo.controllers.supervisor import Supervisor
from pendolo.errors import InputError
from pendolo.params import load_toml

if TYPE_CHECKING:
    from pendolo.params import RigParams

__all__ = ["BUILTIN_BRYSON", "BUILTIN_SIGMA_U", "BUILTIN_SIGMA_ZERO", "FORMAT", "LQGMatrices",
           "build_lqg", "builtin_matrices", "check_rig", "load_design", "lqg_matrices",
           "matrices_from_mapping"]

FORMAT = "pendolo-lqg-1"
"""The ``format`` key of a design file."""
BUILTIN_BRYSON = (0.02, 1.0, 0.1, 5.0, 1.0)
"""Largest acceptable x [m], x_dot [m/s], phi [rad], phi_dot [rad/s], duty of ``lqg``."""
BUILTIN_SIGMA_U = 0.01
"""Standard deviation of the process noise on the duty in ``lqg``'s Kalman filter."""
BUILTIN_SIGMA_ZERO = 5e-6
"""Standard deviation per sample [rad] of the random walk of the rod's zero error in
``lqg``'s Kalman filter."""

_REQUIRED = ("T_s", "m_per_tick", "rad_per_tick", "K", "A", "B", "M")
_OPTIONAL = ("format", "C", "duty_limit", "K_i", "design")


@dataclass(frozen=True)
class LQGMatrices:
    """What :class:`~pendolo.controllers.lqg.LQGLaw` runs, in plain numbers.

    Attributes
    ----------
    T_s : float
        Sample period [s].
    A : list of list of float
        ZOH model at ``T_s``, duty in, states ``x, x_dot, phi, phi_dot`` [SI].
    B : list of float
        Its input column [per unit duty].
    C : list of list of float
        What the encoders read of the model's states (2 x n) [m, rad].
    M : list of list of float
        Current-estimate Kalman gain (n x 2) [per m, per rad of innovation].
    K : list of float
        Duty per SI state, ``u = -K x_hat - K_i z`` (0 for a state beyond the rig's four,
        such as the rod's zero error).
    K_i : float
        Duty per m s of integrated cart position.
    m_per_tick, rad_per_tick : float
        One count of each encoder [m, rad].
    duty_limit : float
    design : dict
        How the numbers were made (weights, input, poles...); not read by the law.
    """

    T_s: float
    A: list[list[float]]
    B: list[float]
    C: list[list[float]]
    M: list[list[float]]
    K: list[float]
    K_i: float
    m_per_tick: float
    rad_per_tick: float
    duty_limit: float = 1.0
    design: dict[str, Any] = field(default_factory=dict, compare=False)

    def law(self) -> LQGLaw:
        """A fresh law with these numbers."""
        return LQGLaw(self.A, self.B, self.M, self.K, self.T_s, m_per_tick=self.m_per_tick,
                      rad_per_tick=self.rad_per_tick, C=self.C, K_i=self.K_i,
                      duty_limit=self.duty_limit)

    def closed_loop_poles(self) -> np.ndarray:
        """Poles of the sampled loop if the rig is the model: by the separation principle,
        those of the state feedback on the rig's four states and of the estimator (in
        ``z``; a rod zero error state adds one estimator pole)."""
        A, B = np.array(self.A), np.array(self.B).reshape(-1, 1)
        n = A.shape[0]
        K = np.array(self.K[:4]).reshape(1, -1)
        A_fb, B_fb = A[:4, :4], B[:4]
        if self.K_i:
            A_fb, B_fb = with_integrator(A_fb, B_fb, self.T_s)
            K = np.hstack([K, [[self.K_i]]])
        feedback = np.linalg.eigvals(A_fb - B_fb @ K)
        estimator = np.linalg.eigvals(A @ (np.eye(n) - np.array(self.M) @ np.array(self.C)))
        return np.concatenate([feedback, estimator])

    def to_dict(self) -> dict[str, Any]:
        """The design file's content as a mapping (:func:`matrices_from_mapping` inverts)."""
        out: dict[str, Any] = {"format": FORMAT, "T_s": self.T_s,
                               "m_per_tick": self.m_per_tick,
                               "rad_per_tick": self.rad_per_tick,
                               "duty_limit": self.duty_limit, "K_i": self.K_i, "K": self.K,
                               "A": self.A, "B": self.B, "C": self.C, "M": self.M}
        if self.design:
            out["design"] = self.design
        return out

    def to_toml(self, *, title: str = "pendolo LQG design") -> str:
        """A complete design file, loadable by :func:`load_design` (floats as ``repr``)."""
        lines = [f"# {title}",
                 "# u = -K x_hat - K_i z; x_hat from the Kalman filter x_pred = A x_hat + B u,",
                 "# x_hat = x_pred + M ([x, phi] - [x_pred[0], x_pred[2]]) (docs/control.md)"]
        data = self.to_dict()
        design = data.pop("design", None)
        for key, value in data.items():
            if isinstance(value, list) and value and isinstance(value[0], list):
                rows = [f"    {_toml_value(row)}," for row in value]   # a matrix: row by row
                lines += [f"{key} = [", *rows, "]"]
            else:
                lines.append(f"{key} = {_toml_value(value)}")
        if design:
            lines += ["", "[design]"]
            lines += [f"{k} = {_toml_value(v)}" for k, v in design.items() if v is not None]
        return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    """One TOML value: strings, booleans, finite numbers and (nested) lists of them."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)               # a JSON string is a TOML basic string
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if not math.isfinite(value):
            raise ValueError(f"cannot write the non-finite number {value!r} to a design file")
        return repr(float(value))
    if isinstance(value, (list, tuple, np.ndarray)):
        inner = ", ".join(_toml_value(v) for v in value)
        return f"[{inner}]"
    raise TypeError(f"cannot write {type(value).__name__} to a design file")


def _floats(key: str, value: Any, shape: tuple[int, ...]) -> Any:
    """``value`` as nested lists of finite floats of ``shape``; InputError naming ``key``."""
    if not shape:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{key} must be a number, got {value!r}")
        if not math.isfinite(value):
            raise InputError(f"{key} must be finite, got {value!r}")
        return float(value)
    if not isinstance(value, list) or len(value) != shape[0]:
        what = (f"a list of {shape[0]} numbers" if len(shape) == 1
                else f"a {'x'.join(str(s) for s in shape)} array of numbers")
        raise InputError(f"{key} must be {what}, got {value!r}")
    return [_floats(f"{key}[{i}]", v, shape[1:]) for i, v in enumerate(value)]


def matrices_from_mapping(data: Mapping[str, Any]) -> LQGMatrices:
    """Validate a design file's mapping (module docstring); InputError naming the key."""
    unknown = sorted(set(data) - set(_REQUIRED) - set(_OPTIONAL))
    if unknown:
        raise InputError(f"unknown key {unknown[0]!r} in an LQG design; expected "
                         f"{', '.join(_REQUIRED + _OPTIONAL)}")
    missing = [k for k in _REQUIRED if k not in data]
    if missing:
        raise InputError(f"missing key {missing[0]!r}: an LQG design needs "
                         f"{', '.join(_REQUIRED)}")
    if data.get("format", FORMAT) != FORMAT:
        raise InputError(f"format must be {FORMAT!r}, got {data['format']!r}")
    K = data["K"]
    n = len(K) if isinstance(K, list) else 0
    if n < 4:
        raise InputError(f"K must be a list of >= 4 gains (x, x_dot, phi, phi_dot, ...), "
                         f"got {K!r}")
    positive = {}
    for key in ("T_s", "m_per_tick", "rad_per_tick"):
        positive[key] = _floats(key, data[key], ())
        if not positive[key] > 0:
            raise InputError(f"{key} must be > 0, got {data[key]!r}")
    limit = _floats("duty_limit", data.get("duty_limit", 1.0), ())
    if not 0.0 < limit <= 1.0:
        raise InputError(f"duty_limit must be in (0, 1], got {limit!r}")
    design = data.get("design", {})
    if not isinstance(design, Mapping):
        raise InputError(f"design must be a table, got {design!r}")
    C = data.get("C", [[1.0 if j == 0 else 0.0 for j in range(n)],
                       [1.0 if j == 2 else 0.0 for j in range(n)]])
    return LQGMatrices(T_s=positive["T_s"], A=_floats("A", data["A"], (n, n)),
                       B=_floats("B", data["B"], (n,)), C=_floats("C", C, (2, n)),
                       M=_floats("M", data["M"], (n, 2)),
                       K=_floats("K", K, (n,)), K_i=_floats("K_i", data.get("K_i", 0.0), ()),
                       m_per_tick=positive["m_per_tick"],
                       rad_per_tick=positive["rad_per_tick"], duty_limit=limit,
                       design=dict(design))


def load_design(path: str | Path) -> LQGMatrices:
    """Read a design file; errors are one line starting with the path."""
    matrices: LQGMatrices = load_toml(path, matrices_from_mapping, what="LQG design file",
                                      error=InputError)
    return matrices


def lqg_matrices(params: RigParams, K: ArrayLike, *, K_i: float = 0.0,
                 T_s: float | None = None, sigma_u: float = BUILTIN_SIGMA_U,
                 sigma_zero: float = 0.0, measurement_std: ArrayLike | None = None,
                 duty_limit: float = 1.0, design: Mapping[str, Any] | None = None
                 ) -> LQGMatrices:
    """The board's numbers for a duty gain ``K``: the ZOH model and the Kalman gain.

    Parameters
    ----------
    params : RigParams
    K : array_like, shape (4,)
        State-feedback gain, duty per SI state (:func:`pendolo.analysis.lq.to_duty`
        converts a force or voltage design).
    K_i : float
        Gain on the integral of the cart's position [duty per m s].
    T_s : float, optional
        Sample period [s]; default ``params.timing.T_s``.
    sigma_u : float
        Standard deviation of the process noise on the duty (per sample), > 0.
    sigma_zero : float
        Standard deviation per sample of the random walk of the rod's zero error [rad]
        (:func:`pendolo.analysis.lq.with_rod_zero`); 0 (default): no such state.
    measurement_std : array_like of 2 floats, optional
        Of the cart and rod measurements [m, rad]; default one count over ``sqrt(12)``.
    duty_limit : float
    design : mapping, optional
        Provenance to record in the file's ``[design]`` table.
    """
    T = params.timing.T_s if T_s is None else float(T_s)
    A, B, C, G, QN, RN = estimator_model(params, T, sigma_u=sigma_u, sigma_zero=sigma_zero,
                                         measurement_std=measurement_std)
    M, _P, _poles = kalman_gain(A, G, C, QN, RN)
    K = [float(k) for k in np.asarray(K, dtype=float).ravel()]
    K += [0.0] * (A.shape[0] - len(K))                # no feedback from the extra states
    _, step = measurement(params)
    return LQGMatrices(T_s=T, A=A.tolist(), B=B.ravel().tolist(), C=C.tolist(), M=M.tolist(),
                       K=K, K_i=float(K_i), m_per_tick=float(step[0]),
                       rad_per_tick=float(step[1]), duty_limit=float(duty_limit),
                       design=dict(design or {}))


def builtin_matrices(params: RigParams) -> LQGMatrices:
    """The built-in ``lqg`` design for ``params`` (module docstring)."""
    T = params.timing.T_s
    A, B = zoh(*input_model(params, "duty"), T)
    Q, R = bryson(BUILTIN_BRYSON)
    K, poles = lqr_gain(A, B, Q, R, discrete=True)
    design = {"input": "duty", "discrete": True, "bryson": list(BUILTIN_BRYSON),
              "sigma_u": BUILTIN_SIGMA_U, "sigma_zero": BUILTIN_SIGMA_ZERO,
              "lqr_poles": [[float(p.real), float(p.imag)] for p in poles]}
    return lqg_matrices(params, K, T_s=T, sigma_u=BUILTIN_SIGMA_U,
                        sigma_zero=BUILTIN_SIGMA_ZERO, design=design)


def check_rig(made: Any, params: RigParams, source: str, *,
              remedy: str = "redesign with pendolo lqr for this rig") -> None:
    """Numbers made for a rig (a design, a learnt policy) run only at the sample period and
    on the encoders they were made for: ``made.T_s``, ``m_per_tick``, ``rad_per_tick``."""
    s = params.sensors
    for key, mine, rigs, unit in (("T_s", made.T_s, params.timing.T_s, "s"),
                                  ("m_per_tick", made.m_per_tick, 1.0 / s.ticks_per_m, "m"),
                                  ("rad_per_tick", made.rad_per_tick, 1.0 / s.ticks_per_rad,
                                   "rad")):
        if abs(mine - rigs) > 1e-9 * abs(rigs):
            raise InputError(f"{source}: {key} = {mine!r} {unit} but the rig has {rigs!r} "
                             f"{unit}; {remedy}")


def build_lqg(arg: str | None, params: RigParams, options: dict[str, Any]) -> Supervisor:
    """``lqg`` or ``lqg:FILE`` as a ready :class:`Supervisor` (module docstring)."""
    if arg is None:
        matrices = builtin_matrices(params)
    else:
        matrices = load_design(arg)
        check_rig(matrices, params, arg)
    try:
        return Supervisor(matrices.law(), params, **options)
    except (TypeError, ValueError) as exc:
        raise InputError(f"controller spec 'lqg': {exc}") from None
