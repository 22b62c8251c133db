"""The model at a glance: one JSON-ready summary that ``pendolo model`` and the report print."""

from __future__ import annotations

from typing import Any

import numpy as np

from pendolo.analysis.equilibria import equilibria
from pendolo.analysis.linear import linearize, monic, open_loop_poles, transfer_functions
from pendolo.params import RigParams, fields_of

__all__ = ["model_summary"]


def _tf_dict(tf: Any) -> dict[str, Any]:
    num, den = monic(tf)
    return {"num": num, "den": den, "zeros": np.asarray(tf.zeros()),
            "poles": np.asarray(tf.poles())}


def model_summary(params: RigParams, *, rig: bool = False) -> dict[str, Any]:
    """Parameters, derived values, equilibria, linear model and transfer functions.

    Returns
    -------
    dict
        ``params`` (sections of values), ``units``, ``derived`` (``J``, ``q``,
        ``natural_frequency``, ``ticks_per_m``, ``ticks_per_rad``), ``equilibria`` (see
        :meth:`pendolo.analysis.Equilibrium.as_dict`), ``linear`` (``A, B, C, D`` about
        upright, ``states``, ``inputs``, ``outputs``), ``tf`` (``phi_over_force``,
        ``x_over_force``, ``x_over_phi``, each ``{num, den, zeros, poles}`` with ``den``
        monic, highest power first) and ``poles.open_loop`` (of Phi/U). Complex numbers stay
        complex; the CLI writes them as ``[re, im]``. With ``rig=True`` also ``rig_tf``:
        the complete plant from PWM duty to ticks (``phi_ticks_over_pwm`` = L_Phi,
        ``x_ticks_over_pwm``), see :func:`pendolo.analysis.rig_linear.rig_transfer_functions`.
    """
    cp, sn = params.cartpole, params.sensors
    sys = linearize(params, "up")
    out: dict[str, Any] = {
        "params": params.to_dict(),
        "units": {f"{f.section}.{f.name}": f.unit for f in fields_of(params)},
        "derived": {"J": cp.J, "q": cp.q, "natural_frequency": cp.natural_frequency,
                    "ticks_per_m": sn.ticks_per_m, "ticks_per_rad": sn.ticks_per_rad},
        "equilibria": [e.as_dict() for e in equilibria(params)],
        "linear": {"about": "up", "states": list(sys.state_labels),
                   "inputs": list(sys.input_labels), "outputs": list(sys.output_labels),
                   "A": sys.A, "B": sys.B, "C": sys.C, "D": sys.D},
        "tf": {k: _tf_dict(v) for k, v in transfer_functions(params, "up").items()},
        "poles": {"open_loop": open_loop_poles(params, "up")},
    }
    if rig:
        from pendolo.analysis.rig_linear import rig_transfer_functions

        out["rig_tf"] = {key: {k: v for k, v in entry.items() if k != "tf"}
                         for key, entry in rig_transfer_functions(params).items()}
    return out
