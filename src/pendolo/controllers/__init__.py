"""Controllers that mirror the firmware: a supervisor around control laws, the thesis' PID.

Every controller is a :class:`Supervisor` (modes, START/RESET, limit-switch, fall and
stall checks) around a :class:`Law` (the thesis' double loop :class:`CascadeLaw`, the
estimator and state feedback :class:`LQGLaw`, ...);
:func:`build` makes one from a spec string such as ``cascade:tuned``.

``base``, ``supervisor``, ``pid``, ``cascade`` and ``lqg`` are plain Python that MicroPython runs
unchanged (the board imports this package too); ``gains`` (TOML gain sets), ``lqg_file``
(LQG design files) and ``build`` (spec strings) need CPython and are left out under MicroPython.
"""

import sys

from .base import (
    FAULT_FALL,
    FAULT_KINDS,
    FAULT_LIMIT_SWITCH,
    FAULT_STALL,
    Controller,
    Law,
    Measurement,
    Status,
)
from .cascade import CascadeController, CascadeLaw
from .lqg import LQGLaw
from .pid import AUTO, MANUAL, PID, SCALINGS
from .supervisor import CALIBRATE, FAULT, IDLE, MODES, RUN, Supervisor

__all__ = [
    "AUTO",
    "CALIBRATE",
    "FAULT",
    "FAULT_FALL",
    "FAULT_KINDS",
    "FAULT_LIMIT_SWITCH",
    "FAULT_STALL",
    "GAIN_PRESETS",
    "IDLE",
    "LAWS",
    "MANUAL",
    "MODES",
    "PID",
    "RUN",
    "SCALINGS",
    "CascadeController",
    "CascadeLaw",
    "Controller",
    "GainSet",
    "LQGLaw",
    "Law",
    "Measurement",
    "Status",
    "Supervisor",
    "build",
    "build_cascade",
    "gain_preset",
    "load_gains",
]

if sys.implementation.name != "micropython":
    from .build import LAWS, build
    from .gains import GAIN_PRESETS, GainSet, build_cascade, gain_preset, load_gains
