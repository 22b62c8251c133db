"""The board and the bridge (thesis ch. 16-18): the firmware's main loop, the serial
protocol, the hardware layers it runs on and the host's tools.

Board files (plain Python that MicroPython runs unchanged, like the controllers'):
``protocol`` (COBS frames, CRC-16, the messages), ``laws`` (the board's law table: a law
from a flat list of floats), ``firmware`` (the main loop: supervisor, law, telemetry,
commands, safety) and ``replay`` (a hardware layer that replays recorded readings).
CPython only: ``simulated`` (the hardware layer on the simulated rig), ``virtual`` (the
virtual rig on a pseudo-terminal), ``link`` (the host's side over pyserial) and ``image``
(the board's files compiled with mpy-cross, flashed with mpremote).
This file imports nothing, so that the board can import the package. docs/hardware.md
describes the pins, the protocol and the tools.
"""
