"""Identification from logs: the motor constant, the cart's friction, R_a, b and V_max.

Three methods, each a fit to a CSV log (docs/identification.md):

- :func:`~pendolo.identify.motor.motor_constant`: ``K`` from steady-state speeds at a
  known voltage, the thesis' 60-sample method (ch. 9);
- :func:`~pendolo.identify.friction.coast_down`: the cart's viscous friction ``b`` from
  a coast-down with the bridge disabled;
- :func:`~pendolo.identify.rig.fit_rig`: ``R_a``, ``b`` and ``V_max`` (and on request the
  cart's dry friction ``F_c``, its smoothing ``v_c``, the bridge's dead band) by least
  squares on the simulated nonlinear rig, from an open-loop run with duty steps and coast
  segments; the counts' offsets estimated, the residual checked against the noise.

:mod:`~pendolo.identify.logs` reads and validates the logs,
:mod:`~pendolo.identify.rigmodel` simulates a rig log and measures its noise,
:mod:`~pendolo.identify.rigcheck` refuses, before the fit, a rig log it cannot use,
:mod:`~pendolo.identify.demo` generates logs from the simulator.
"""

from __future__ import annotations

from pendolo.identify.demo import (
    KINDS,
    RIG_EXPERIMENT,
    DemoLog,
    Segment,
    demo_log,
    friction_demo_log,
    motor_demo_log,
    rig_demo_log,
)
from pendolo.identify.estimate import LEVEL, Estimate, covariance, t_quantile
from pendolo.identify.friction import FrictionFit, coast_down, coast_position
from pendolo.identify.logs import (
    CoastLog,
    RigLog,
    SpeedLog,
    Table,
    format_csv,
    parse_table,
    read_coast_log,
    read_rig_log,
    read_speed_log,
    read_table,
)
from pendolo.identify.motor import MotorFit, k_from_ratio, motor_constant
from pendolo.identify.rig import DEFAULT_FIT, FIT_CHOICES, RigFit, fit_rig, parse_fit
from pendolo.identify.rigmodel import (
    FITTABLE,
    NoiseFloor,
    noise_floor,
    simulate_log,
    with_values,
)

__all__ = [
    "DEFAULT_FIT",
    "FITTABLE",
    "FIT_CHOICES",
    "KINDS",
    "LEVEL",
    "RIG_EXPERIMENT",
    "CoastLog",
    "DemoLog",
    "Estimate",
    "FrictionFit",
    "MotorFit",
    "NoiseFloor",
    "RigFit",
    "RigLog",
    "Segment",
    "SpeedLog",
    "Table",
    "coast_down",
    "coast_position",
    "covariance",
    "demo_log",
    "fit_rig",
    "format_csv",
    "friction_demo_log",
    "k_from_ratio",
    "motor_constant",
    "motor_demo_log",
    "noise_floor",
    "parse_fit",
    "parse_table",
    "read_coast_log",
    "read_rig_log",
    "read_speed_log",
    "read_table",
    "rig_demo_log",
    "simulate_log",
    "t_quantile",
    "with_values",
]
