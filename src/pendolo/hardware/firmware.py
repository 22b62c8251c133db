"""The firmware's main loop (thesis ch. 16-17): the same code on the board and in the rig.

Every sample period, in this order (:meth:`Firmware.step`)::

    counts, switches, buttons = hw.read()      # latched since the last sample
    duty = supervisor.step(measurement)        # modes, limit switches, fall, stall, the law
    hw.drive(duty)                             # at once: the rest can wait
    log record; telemetry frame every `divider`-th sample

then the host's commands are served (:meth:`Firmware.service`) until the next tick. The
safety checks are the supervisor's and run on every sample whatever the host does; no
command is needed to keep the rod safe, and a host that goes away changes nothing. The
commands that would change the loop while it runs (the law, ``T_s``, leaving for the
REPL) are refused in CALIBRATE and RUN with a reason.

The hardware layer ``hw`` is any object with these methods
(docs/hardware.md, "The hardware layer"): the board's (``firmware/board.py``), the simulated rig's
(:mod:`pendolo.hardware.simulated`) and a replay of recorded readings
(:mod:`pendolo.hardware.replay`)::

    wait() -> n            block until the next tick; n periods elapsed (1 on time, > 1 late,
                           0: stop the loop)
    read() -> (x_ticks, phi_ticks, left, right, start, reset)
    drive(duty)            the duty in [-1, 1] until the next sample
    press(start, reset)    a host's START or RESET, as if the button were pressed: the next
                           read() carries it
    receive() -> bytes     what the host sent since the last call (b"" for nothing)
    transmit(data)         bytes to the host, without holding the loop up
    set_period(T_s)        the loop's new sample period [s]
    repl                   True if the layer can hand the serial link back to a REPL ...
    leave()                ... which leave() does, after the loop has stopped
    pose(hanging)          optional: the law just loaded starts from the rod hanging (True)
                           or held upright (False); a simulated operator puts the rod there

Host START and RESET go through ``hw.press`` so that a simulated operator can act on them
(the virtual rig's hand lets go of the rod after START, puts it back at RESET). A START
sent while a RESET is still on its way is pressed on the sample after the reset.

This file must stay plain Python that MicroPython runs unchanged (see ``pid.py``).
"""

# ruff: noqa: UP031  (%-formatting: every MicroPython port has it; f-strings are a build option)

import math

from pendolo.controllers.base import Measurement
from pendolo.controllers.supervisor import CALIBRATE, IDLE, MODES, RUN, Supervisor

from . import protocol as proto
from .laws import LAWS

__all__ = ["FIRMWARE_VERSION", "MAX_STAGED", "SERVICE_BYTES", "T_S_RANGE", "Firmware",
           "RigConfig"]

FIRMWARE_VERSION = "pendolo-fw 1"
MAX_STAGED = 1024
"""Most floats the board stages for a law (an LQG with 20 states needs 546, the swing-up
89, a policy of 64 hidden units 530), 18 PARAMS frames."""
SERVICE_BYTES = 512
"""Most bytes from the host served between two samples (two full frames and more; the
UART brings about 460 in a 5 ms sample at 921 600 baud); the rest waits for the next."""
T_S_RANGE = (1e-4, 0.1)
"""The sample periods [s] the PERIOD command accepts (as ``timing.T_s``)."""
_RUNNING = (CALIBRATE, RUN)


class RigConfig:
    """What the board knows of its rig: the sample period and the encoders' scales.

    Parameters
    ----------
    T_s : float
        Sample period [s].
    ticks_per_rev : int
        Rod encoder ticks per turn (500 lines, x4: 2000; thesis ch. 9).
    rail_ticks : int
        Cart encoder ticks over the rail (39540, thesis ch. 9).
    rail_length : float
        The rail's usable length [m] (0.39).
    """

    def __init__(self, T_s=0.005, ticks_per_rev=2000, rail_ticks=39540, rail_length=0.39):
        if not T_S_RANGE[0] <= T_s <= T_S_RANGE[1]:
            raise ValueError("T_s must be >= %g s and <= %g s, got %r"
                             % (T_S_RANGE[0], T_S_RANGE[1], T_s))
        self.T_s = float(T_s)
        self.ticks_per_rev = ticks_per_rev
        self.rail_ticks = rail_ticks
        self.rail_length = rail_length
        self.m_per_tick = rail_length / rail_ticks
        self.rad_per_tick = 2.0 * math.pi / ticks_per_rev

    def with_period(self, T_s):
        """The same rig at another sample period."""
        return RigConfig(T_s, self.ticks_per_rev, self.rail_ticks, self.rail_length)


class Firmware:
    """The board's program around a hardware layer (module docstring).

    Parameters
    ----------
    hw : hardware layer
    rig : RigConfig
    laws : dict, optional
        The law table (default :data:`pendolo.hardware.laws.LAWS`).
    law : str, optional
        The law to load at boot, built from ``values`` (else none: START is refused).
    values : list of float
    divider : int
        Telemetry every ``divider``-th sample (1: every sample; 0: none).
    log_capacity : int
        Samples the board's log keeps (16 bytes each).
    fall_limit_deg, stall_duty, stall_samples, calibration_samples
        The supervisor's options: the board's safety limits, never sent by the host.
    """

    def __init__(self, hw, rig, *, laws=None, law=None, values=None, divider=1,
                 log_capacity=1024, fall_limit_deg=30.0, stall_duty=0.6, stall_samples=40,
                 calibration_samples=1):
        self.hw = hw
        self.rig = rig
        self.laws = LAWS if laws is None else laws
        self.safety = (fall_limit_deg, stall_duty, stall_samples, calibration_samples)
        self.divider = divider
        self.k = 0
        self.seq = 0
        self.overruns = 0
        self.decoder = proto.Decoder()
        self.backlog = b""
        self.staged = []
        self.sup = None
        self.law_name = ""
        self.law_values = []
        self.names = []
        self.mode_names = list(MODES)
        self.stopped = False
        self.reset_pending = False
        self.start_pending = False
        self.leaving = False
        self.m = Measurement()
        self.log_capacity = log_capacity
        self.log = bytearray(16 * log_capacity)
        self.log_head = 0
        self.log_count = 0
        self.dump = None
        self.handlers = {
            proto.REQUEST_INFO: self._info, proto.START: self._start,
            proto.RESET: self._reset, proto.STOP: self._stop, proto.PARAMS: self._params,
            proto.LAW: self._law, proto.RATE: self._rate, proto.PERIOD: self._period,
            proto.REQUEST_LOG: self._request_log, proto.REPL: self._repl,
        }
        if law is not None:
            self.load(law, values)

    # ---------------------------------------------------------------- the loop

    def run(self):
        """Sample and serve until the hardware layer says stop (or the REPL is asked for)."""
        hw = self.hw
        while not self.leaving:
            elapsed = hw.wait()
            if elapsed <= 0:
                break
            self.step(elapsed)
            self.service()
        hw.drive(0.0)
        if self.leaving:
            hw.leave()

    def step(self, elapsed=1):
        """One sample: read, supervise and control, drive, log, telemetry."""
        hw = self.hw
        if elapsed > 1:
            self.overruns += elapsed - 1
        self.k += elapsed
        x, phi, left, right, start, reset = hw.read()
        if reset:
            self.stopped = False
            self.reset_pending = False
        if self.stopped:
            start = False
        m = self.m
        m.x_ticks = x
        m.phi_ticks = phi
        m.left_switch = left
        m.right_switch = right
        m.start = start
        m.reset = reset
        sup = self.sup
        duty = 0.0 if sup is None else sup.step(m)
        hw.drive(duty)
        if self.start_pending and not self.reset_pending:
            self.start_pending = False
            hw.press(True, False)
        flags = ((proto.FLAG_LEFT if left else 0) | (proto.FLAG_RIGHT if right else 0)
                 | (proto.FLAG_START if start else 0) | (proto.FLAG_RESET if reset else 0)
                 | (proto.FLAG_STOPPED if self.stopped else 0))
        mode = self._mode_code()
        proto.pack_record_into(self.log, 16 * self.log_head, self.k, x, phi, duty, mode, flags)
        self.log_head = (self.log_head + 1) % self.log_capacity
        if self.log_count < self.log_capacity:
            self.log_count += 1
        if self.divider and self.k % self.divider == 0:
            status = None if sup is None else sup.status
            fault = 0
            values = []
            if status is not None:
                if status.fault is not None:
                    fault = (proto.FAULT_CODES.index(status.fault)
                             if status.fault in proto.FAULT_CODES else 255)
                tel = status.telemetry
                values = [tel[name] for name in self.names]
            self.send(proto.TELEMETRY, proto.pack_telemetry(
                self.k, x, phi, duty, mode, fault, flags, self.overruns, values))
        return duty

    def _mode_code(self):
        if self.sup is None:
            return 0
        mode = self.sup.status.mode
        names = self.mode_names
        if mode in names:
            return names.index(mode)
        if len(names) < 250:
            names.append(mode)               # a law's own mode: INFO names it, sent now,
            self._send_info()                # ahead of the first telemetry that has it
            return len(names) - 1
        return 255

    def service(self):
        """Serve what the host sent since the last sample (at most :data:`SERVICE_BYTES`
        of it: a host that floods the link cannot hold the next sample up), and go on with
        a log dump."""
        backlog = self.backlog
        if len(backlog) < SERVICE_BYTES:
            backlog = backlog + self.hw.receive()
        data, self.backlog = backlog[:SERVICE_BYTES], backlog[SERVICE_BYTES:]
        if data:
            for msg_type, seq, body in self.decoder.feed(data):
                self.command(msg_type, seq, body)
        if self.dump is not None:
            self._dump_next()

    def send(self, msg_type, body):
        """One frame to the host, numbered."""
        self.hw.transmit(proto.encode_frame(msg_type, self.seq, body))
        self.seq = (self.seq + 1) & 0xFFFF

    # ---------------------------------------------------------------- commands

    def command(self, msg_type, seq, body):
        """Carry out one command and acknowledge it (with the reason of a refusal)."""
        handler = self.handlers.get(msg_type)
        if handler is None:
            code, reason = proto.ACK_UNKNOWN, "unknown command type 0x%02x" % msg_type
        else:
            try:
                code, reason = handler(body)
            except (ValueError, TypeError, OverflowError, ZeroDivisionError) as exc:
                code, reason = proto.ACK_INVALID, str(exc)
        self.send(proto.ACK, proto.pack_ack(seq, msg_type, code, reason[:200]))

    def running(self):
        """Whether the supervisor is in CALIBRATE or RUN (unsafe to change the loop)."""
        return self.sup is not None and self.sup.mode in _RUNNING

    def _empty(self, body):
        if body:
            raise ValueError("this command takes no body, got %d bytes" % len(body))

    def _info(self, body):
        self._empty(body)
        self._send_info()
        return proto.ACK_OK, FIRMWARE_VERSION

    def _send_info(self):
        self.send(proto.INFO, proto.pack_info(self.rig.T_s, self.divider, self.log_capacity,
                                              self.law_name, self.names, self.mode_names))

    def _start(self, body):
        self._empty(body)
        if self.sup is None:
            return proto.ACK_REFUSED, "no law loaded: send one (PARAMS, LAW) first"
        if self.stopped:
            return proto.ACK_REFUSED, "STOP is latched: RESET first"
        if not self.reset_pending and self.sup.mode != IDLE:
            return proto.ACK_REFUSED, "START works in IDLE; the mode is %s: RESET first" % (
                self.sup.mode,)
        self.start_pending = True
        return proto.ACK_OK, "START pressed"

    def _reset(self, body):
        self._empty(body)
        self.hw.press(False, True)
        self.stopped = False
        self.reset_pending = True
        self.start_pending = False
        return proto.ACK_OK, "RESET pressed"

    def _stop(self, body):
        self._empty(body)
        self.stopped = True
        self.start_pending = False
        if self.sup is not None:
            self.sup.reset()
        self.hw.drive(0.0)
        return proto.ACK_OK, "stopped: duty 0, IDLE; START ignored until RESET"

    def _params(self, body):
        offset, values = proto.unpack_params(body)
        staged = self.staged
        if offset > len(staged):
            raise ValueError("PARAMS offset %d leaves a gap after %d staged floats"
                             % (offset, len(staged)))
        if offset + len(values) > MAX_STAGED:
            raise ValueError("at most %d staged floats, got %d" % (MAX_STAGED,
                                                                  offset + len(values)))
        self.staged = staged[:offset] + values
        return proto.ACK_OK, "%d floats staged" % len(self.staged)

    def _law(self, body):
        name, count = proto.unpack_law(body)
        if self.running():
            return proto.ACK_REFUSED, "the law cannot change in %s: RESET first" % self.sup.mode
        if name not in self.laws:
            return proto.ACK_UNKNOWN, "unknown law %r; the board has %s" % (
                name, ", ".join(sorted(self.laws)))
        if count > len(self.staged):
            raise ValueError("LAW %s needs %d floats, %d are staged" % (name, count,
                                                                      len(self.staged)))
        self.load(name, self.staged[:count])
        return proto.ACK_OK, "%s loaded from %d floats" % (name, count)

    def load(self, name, values, rig=None):
        """Build the law ``name`` from ``values`` and put it under a new supervisor (IDLE).

        Raises ValueError or TypeError (and changes nothing) if the law refuses them. A
        hardware layer with a ``pose`` method is told where the law starts (hanging or
        upright).
        """
        rig = self.rig if rig is None else rig
        entry = self.laws[name]
        law = entry.make(list(values), rig)
        fall, stall_duty, stall_samples, calibration = self.safety
        sup = Supervisor(law, ticks_per_rev=rig.ticks_per_rev, fall_limit_deg=fall,
                         stall_duty=stall_duty, stall_samples=stall_samples,
                         calibration_samples=calibration)
        self.sup = sup
        self.law_name = name
        self.law_values = list(values)
        self.names = sorted(law.telemetry)
        self.start_pending = False
        pose = getattr(self.hw, "pose", None)
        if pose is not None:
            pose(entry.hanging(law))

    def _rate(self, body):
        self.divider = proto.unpack_rate(body)
        if not self.divider:
            return proto.ACK_OK, "telemetry off"
        return proto.ACK_OK, "telemetry every %d samples" % self.divider

    def _period(self, body):
        T_s = proto.unpack_period(body)
        if self.running():
            return proto.ACK_REFUSED, "T_s cannot change in %s: RESET first" % self.sup.mode
        lo, hi = T_S_RANGE
        if not lo * 0.999999 <= T_s <= hi * 1.000001:
            raise ValueError("T_s must be >= %g s and <= %g s, got %r" % (lo, hi, T_s))
        T_s = min(max(T_s, lo), hi)                           # the wire's f32 rounding
        rig = self.rig.with_period(T_s)
        if self.sup is not None:
            self.load(self.law_name, self.law_values, rig)   # the law made for the new T_s
        self.rig = rig
        self.hw.set_period(T_s)
        self.k = 0                                            # a new time base
        return proto.ACK_OK, "T_s = %g s; sample count restarted" % T_s

    def _request_log(self, body):
        self._empty(body)
        first = (self.log_head - self.log_count) % self.log_capacity
        self.dump = [first, self.log_count, 0]
        return proto.ACK_OK, "%d records follow" % self.log_count

    def _dump_next(self):
        first, count, sent = self.dump
        n = count - sent
        if n <= 0:
            self.dump = None
            self.send(proto.LOG_END, proto.pack_log_end(count))
            return
        n = min(n, proto.LOG_RECORDS_PER_FRAME)
        chunk = bytearray(16 * n)
        cap = self.log_capacity
        for i in range(n):
            at = 16 * ((first + sent + i) % cap)
            chunk[16 * i:16 * i + 16] = self.log[at:at + 16]
        self.send(proto.LOG, proto.pack_log(sent, chunk))
        self.dump[2] = sent + n

    def _repl(self, body):
        self._empty(body)
        if not self.hw.repl:
            return proto.ACK_REFUSED, "this board has no REPL to leave for"
        if self.running():
            return proto.ACK_REFUSED, "the REPL is not for %s: RESET first" % self.sup.mode
        self.leaving = True
        return proto.ACK_OK, "leaving for the REPL"
