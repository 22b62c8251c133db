"""Controllers that mirror the firmware: the thesis' PID, its double loop and a supervisor.

``base``, ``pid`` and ``cascade`` are plain Python that MicroPython runs unchanged (the
board imports this package too); ``gains`` (TOML gain sets) needs CPython and is left out
under MicroPython.
"""

import sys

from .base import Controller, Measurement
from .cascade import CALIBRATE, FAULT, IDLE, MODES, RUN, CascadeController
from .pid import AUTO, MANUAL, PID, SCALINGS

__all__ = [
    "AUTO",
    "CALIBRATE",
    "FAULT",
    "GAIN_PRESETS",
    "IDLE",
    "MANUAL",
    "MODES",
    "PID",
    "RUN",
    "SCALINGS",
    "CascadeController",
    "Controller",
    "GainSet",
    "Measurement",
    "build_cascade",
    "gain_preset",
    "load_gains",
]

if sys.implementation.name != "micropython":
    from .gains import GAIN_PRESETS, GainSet, build_cascade, gain_preset, load_gains
