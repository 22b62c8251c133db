"""Rigs known to a tolerance, and what a run cost the supply.

A user who built the rig knows its masses, its motor's resistance and its friction to
perhaps +-20 % (the thesis' own R_a is inferred, docs/thesis.md). :func:`random_rigs`
draws such rigs around a nominal one, the same ones for the same seed on every machine;
:func:`supply_energy` is what a run drew from the supply through the H-bridge.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from pendolo.errors import InputError
from pendolo.params import MotorParams, RigParams, check_spread, scaled_rig
from pendolo.physics.motor import armature_of, armature_voltage_of, check_bridge, motor_speed_of

if TYPE_CHECKING:
    from pendolo.sim.trajectory import Trajectory

Array = NDArray[np.float64]

__all__ = ["MAX_SPREAD_PCT", "SPREAD_FIELDS", "random_rigs", "supply_energies",
           "supply_energy"]

SPREAD_FIELDS = (("motor", "R_a"), ("cartpole", "b"), ("motor", "V_max"), ("cartpole", "M"),
                 ("cartpole", "m"), ("cartpole", "L"), ("motor", "K"))
"""The parameters drawn, in the order of the draws: each uniform within +-spread."""

MAX_SPREAD_PCT = 50.0
"""Largest spread [%]: beyond it a rig is another rig, not the same one mismeasured."""


def random_rigs(params: RigParams, n: int, spread_pct: float, seed: int) -> list[RigParams]:
    """``n`` rigs around ``params``, each of :data:`SPREAD_FIELDS` within +-``spread_pct``.

    The rod's inertia about its centre of mass follows its mass and length (``I`` scales
    with ``m L^2``: the same rod shape). Draws are ``numpy.random.default_rng(seed)``'s
    uniform numbers, ``n`` rows of seven, so a seed names the same rigs everywhere.

    >>> from pendolo.params import preset
    >>> rigs = random_rigs(preset(), 3, 20.0, seed=1)
    >>> len(rigs), all(19.92 <= r.motor.R_a <= 29.88 for r in rigs)
    (3, True)
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InputError(f"the number of rigs must be an integer >= 1, got {n!r}")
    if not isinstance(spread_pct, int | float) or not math.isfinite(spread_pct) \
            or not 0.0 <= spread_pct <= MAX_SPREAD_PCT:
        raise InputError(f"the spread must be between 0 and {MAX_SPREAD_PCT:g} %, "
                         f"got {spread_pct!r}")
    what = f"--spread {spread_pct:g} %"

    def scale(row: Sequence[float]) -> RigParams:
        f = dict(zip(SPREAD_FIELDS, (float(v) for v in row), strict=True))
        cp, mo = params.cartpole, params.motor
        f_m, f_L = f["cartpole", "m"], f["cartpole", "L"]
        cartpole = replace(cp, M=cp.M * f["cartpole", "M"], m=cp.m * f_m, L=cp.L * f_L,
                           b=cp.b * f["cartpole", "b"], I=cp.I * (f_m * f_L * f_L))
        motor = replace(mo, R_a=mo.R_a * f["motor", "R_a"], V_max=mo.V_max * f["motor", "V_max"],
                        K=mo.K * f["motor", "K"])
        return replace(params, cartpole=cartpole, motor=motor)

    check_spread(scale, len(SPREAD_FIELDS), spread_pct / 100.0, what)
    factors = 1.0 + (spread_pct / 100.0) * np.random.default_rng(seed).uniform(
        -1.0, 1.0, size=(n, len(SPREAD_FIELDS)))
    return [scaled_rig(scale, row.tolist(), what) for row in factors]


def supply_energy(traj: Trajectory, params: RigParams, *, bridge: str = "brake") -> float:
    """Energy drawn from the supply over the run [J]: the bridge's power, where positive.

    Per sample, the bridge's output voltage at the commanded duty times the armature current
    (with ``L_a = 0`` the current follows the voltage and the back EMF at once; with
    ``L_a > 0`` it is the run's recorded current, ``traj.i_a``), held for ``T_s``; power
    the motor sends back while braking is not counted as returned (a bench supply does not
    take it). The motor's own laws on the run's arrays (:mod:`pendolo.physics.motor`); one
    run's row of :func:`supply_energies`.
    """
    if params.motor.L_a > 0.0 and traj.i_a is None:
        raise ValueError("supply_energy: the motor has an inductance (L_a > 0) but the run "
                         "recorded no current (traj.i_a)")
    i_a = None if traj.i_a is None else traj.i_a[None]
    return float(supply_energies(traj.t, traj.x_dot[None], traj.duty[None], i_a, [params],
                                 bridge=bridge)[0])


def supply_energies(t: Array, x_dot: Array, duty: Array, i_a: Array | None,
                    params: Sequence[RigParams], *, bridge: str = "brake") -> Array:
    """:func:`supply_energy` of runs sampled at the same ``t``, one row each [J].

    ``x_dot``, ``duty`` and ``i_a`` (the recorded current; None when no rig has an
    inductance) are ``(rows, samples)``; ``params`` one rig per row. The rows without an
    inductance are taken together, each rig's constants a column; one with an inductance
    alone, on its recorded current.
    """
    check_bridge(bridge)
    T = float(t[1] - t[0]) if np.size(t) > 1 else 0.0
    out = np.empty(len(params))
    inductive = np.array([p.motor.L_a > 0.0 for p in params], dtype=bool)
    plain = np.flatnonzero(~inductive)
    for group in ([plain] if plain.size else []) + [np.array([k]) for k in
                                                     np.flatnonzero(inductive)]:
        motors = [params[int(k)].motor for k in group]
        K, R_a = _column(motors, "K"), _column(motors, "R_a")
        omega = motor_speed_of(x_dot[group], _column(motors, "tau_m"), _column(motors, "r"))
        volts = armature_voltage_of(duty[group], omega, K, _column(motors, "V_max"),
                                    _column(motors, "dead_band"), bridge == "coast")
        # the armature's law takes one L_a: 0 for the plain group, the rig's own alone
        current, _ = armature_of(volts, omega, None if i_a is None else i_a[group], K, R_a,
                                 motors[0].L_a)
        power = np.ascontiguousarray(np.asarray(volts, dtype=float) *
                                     np.asarray(current, dtype=float))  # rows summed in order
        out[group] = np.sum(np.clip(power, 0.0, None), axis=1) * T
    return out


def _column(motors: Sequence[MotorParams], name: str) -> Array:
    """One constant of each motor, as a column to broadcast against their rows."""
    return np.array([getattr(mo, name) for mo in motors])[:, None]
