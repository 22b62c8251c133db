"""Hardware layers that record and replay: the same loop, run again on recorded readings.

:class:`Recorder` wraps any hardware layer and keeps what the loop read of it, sample by
sample: the counts, switches and buttons (``readings``) and the bytes the host sent
(``inputs``). :class:`ReplayHardware` plays such a recording back: the firmware's loop on
it reads the same numbers and receives the same bytes, so it must drive the same duties
and send the same frames, in any interpreter. The tests record a closed-loop run on the
simulated rig under CPython and replay it under MicroPython (docs/hardware.md, "Tests").

This file must stay plain Python that MicroPython runs unchanged (see ``pid.py``).
"""

# ruff: noqa: UP031  (%-formatting: every MicroPython port has it; f-strings are a build option)

__all__ = ["Recorder", "ReplayHardware"]


class Recorder:
    """Any hardware layer, with what the loop read of it recorded.

    Attributes
    ----------
    readings : list of tuple
        What each ``read()`` returned: ``(x_ticks, phi_ticks, left, right, start, reset)``.
    inputs : list of bytes
        What each ``receive()`` returned (one per sample served).
    duties : list of float
        Every ``drive()`` argument, in order.
    sent : list of bytes
        Every ``transmit()`` argument, in order.
    """

    def __init__(self, hw):
        self.hw = hw
        self.repl = hw.repl
        self.readings = []
        self.inputs = []
        self.duties = []
        self.sent = []

    def wait(self):
        return self.hw.wait()

    def read(self):
        reading = tuple(self.hw.read())
        self.readings.append(reading)
        return reading

    def drive(self, duty):
        self.duties.append(duty)
        self.hw.drive(duty)

    def press(self, start=False, reset=False):
        self.hw.press(start, reset)

    def receive(self):
        data = bytes(self.hw.receive())
        self.inputs.append(data)
        return data

    def transmit(self, data):
        self.sent.append(bytes(data))
        self.hw.transmit(data)

    def set_period(self, T_s):
        self.hw.set_period(T_s)

    def pose(self, hanging):
        pose = getattr(self.hw, "pose", None)
        if pose is not None:
            pose(hanging)

    def leave(self):
        self.hw.leave()


class ReplayHardware:
    """Recorded ``readings`` and ``inputs`` played back, one sample per tick.

    ``wait()`` returns 0 (stop) after the last reading. ``duties`` and ``sent`` record
    what the loop does, as :class:`Recorder`'s do.
    """

    repl = False

    def __init__(self, readings, inputs):
        if len(inputs) != len(readings):
            raise ValueError("one input per reading: %d readings, %d inputs"
                             % (len(readings), len(inputs)))
        self.readings = readings
        self.inputs = inputs
        self.i = -1
        self.duties = []
        self.sent = []

    def wait(self):
        self.i += 1
        return 1 if self.i < len(self.readings) else 0

    def read(self):
        return tuple(self.readings[self.i])

    def drive(self, duty):
        self.duties.append(duty)

    def press(self, start=False, reset=False):
        pass

    def receive(self):
        return self.inputs[self.i]

    def transmit(self, data):
        self.sent.append(bytes(data))

    def set_period(self, T_s):
        pass

    def leave(self):
        pass
