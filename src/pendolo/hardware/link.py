"""The host's end of the serial link (pyserial): commands, acknowledgements, telemetry.

:class:`BoardLink` opens the port exclusively, numbers the commands it sends and waits
for each one's acknowledgement; :func:`collect` reads telemetry for a while and counts
what the link lost. Every failure to reach the board is an
:class:`~pendolo.errors.InputError` of one line naming the port: missing, busy (another
program holds it), or silent (no answer within the timeout), so ``pendolo rig`` exits 2.

Synchronisation. A port holds whatever the board sent while nobody read it; the host asks
for INFO first and takes the frames after its acknowledgement as the fresh ones: the
lost-frame count (gaps in the board's sequence numbers) and the error counts start there.
"""

from __future__ import annotations

import select
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from pendolo.errors import InputError
from pendolo.hardware import protocol as proto

__all__ = ["COLUMNS", "DEFAULT_BAUD", "DEFAULT_TIMEOUT", "Ack", "BoardLink", "Info",
           "LogStats", "Sample", "collect", "dump_log", "records_csv", "samples_csv"]

DEFAULT_BAUD = 921600
"""The board's UART speed (firmware/pins.py); a pseudo-terminal ignores it."""
DEFAULT_TIMEOUT = 2.0
"""Seconds without an answer after which the board counts as silent."""

COMMAND_NAMES = {proto.REQUEST_INFO: "INFO", proto.START: "START", proto.RESET: "RESET",
                 proto.STOP: "STOP", proto.PARAMS: "PARAMS", proto.LAW: "LAW",
                 proto.RATE: "RATE", proto.PERIOD: "PERIOD", proto.REQUEST_LOG: "LOG",
                 proto.REPL: "REPL"}


@dataclass(frozen=True)
class Ack:
    """The board's answer to one command."""

    seq: int
    command: int
    code: int
    reason: str

    @property
    def ok(self) -> bool:
        return self.code == proto.ACK_OK


@dataclass(frozen=True)
class Info:
    """What the board says of itself (the INFO message)."""

    T_s: float
    divider: int
    log_capacity: int
    law: str
    names: list[str]
    modes: list[str]

    def mode(self, code: int) -> str:
        """The mode's name for a telemetry code."""
        return self.modes[code] if 0 <= code < len(self.modes) else f"MODE{code}"


@dataclass(frozen=True)
class Sample:
    """One telemetry frame, decoded."""

    seq: int
    k: int
    t: float
    x_ticks: int
    phi_ticks: int
    duty: float
    mode: str
    fault: str | None
    flags: int
    overruns: int
    values: dict[str, float]


@dataclass
class LogStats:
    """What a collection saw of the link."""

    frames: int = 0
    telemetry: int = 0
    lost_frames: int = 0
    crc_errors: int = 0
    framing_errors: int = 0
    version_errors: int = 0
    malformed: int = 0
    wall_s: float = 0.0
    first_t: float | None = None
    last_t: float | None = None
    gone: str | None = None
    """Why the port stopped answering mid-collection (a cable pulled, the board reset):
    the samples are what arrived before; None when it did not."""

    @property
    def rate_hz(self) -> float:
        """Telemetry frames per second of the board's clock."""
        if self.telemetry < 2 or self.first_t is None or self.last_t is None \
                or self.last_t <= self.first_t:
            return 0.0
        return (self.telemetry - 1) / (self.last_t - self.first_t)

    def as_dict(self) -> dict[str, Any]:
        return {"frames": self.frames, "telemetry_frames": self.telemetry,
                "lost_frames": self.lost_frames, "crc_errors": self.crc_errors,
                "framing_errors": self.framing_errors, "version_errors": self.version_errors,
                "malformed": self.malformed, "rate_hz": self.rate_hz,
                "wall_rate_hz": self.telemetry / self.wall_s if self.wall_s else 0.0,
                "wall_s": self.wall_s, "gone": self.gone}


class BoardLink:
    """The serial port to the board (or to ``pendolo rig virtual``'s pseudo-terminal).

    Parameters
    ----------
    port : str
        The device (``/dev/ttyACM0``, a virtual rig's link).
    baudrate : int
    timeout : float
        Seconds to wait for an answer before the board counts as silent.
    """

    def __init__(self, port: str, *, baudrate: int = DEFAULT_BAUD,
                 timeout: float = DEFAULT_TIMEOUT) -> None:
        import serial

        self.port, self.timeout = port, timeout
        try:
            self.serial = serial.Serial(port, baudrate, timeout=0, exclusive=True)
        except serial.SerialException as exc:
            text = str(exc)
            if "exclusively lock" in text:
                raise InputError(f"--port {port!r}: the port is busy (another program has it "
                                 "open)") from None
            if getattr(exc, "errno", None) == 2 or "No such file" in text:
                raise InputError(f"--port {port!r}: no such port") from None
            raise InputError(f"--port {port!r}: cannot open the port ({' '.join(text.split())})"
                             ) from None
        except (OSError, ValueError) as exc:
            raise InputError(f"--port {port!r}: cannot open the port ({exc})") from None
        self.serial.reset_input_buffer()
        self.decoder = proto.Decoder()
        self.seq = 0
        self.ready: list[tuple[int, int, bytes]] = []
        """Frames read and counted, not yet delivered by :meth:`frames`."""
        self.pending: list[tuple[int, int, bytes]] = []
        """Frames read, not yet counted nor delivered."""
        self.expected: int | None = None
        self.lost = 0
        self.malformed = 0
        self.info_: Info | None = None

    def close(self) -> None:
        self.serial.close()

    def __enter__(self) -> BoardLink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---------------------------------------------------------------- frames

    def send(self, msg_type: int, body: bytes = b"") -> int:
        """One command frame; returns its sequence number."""
        seq = self.seq
        self.serial.write(proto.encode_frame(msg_type, seq, body))
        self.serial.flush()
        self.seq = (seq + 1) & 0xFFFF
        return seq

    def frames(self, wait: float) -> list[tuple[int, int, bytes]]:
        """The frames that arrived (waiting up to ``wait`` s for the first byte)."""
        ready, self.ready = self.ready, []
        if self.pending:
            fresh, self.pending = self.pending, []
        else:
            fresh = [] if ready else self._read(wait)
        self._account(fresh)
        return ready + fresh

    def _read(self, wait: float) -> list[tuple[int, int, bytes]]:
        ser = self.serial
        if not ser.in_waiting and wait > 0:
            select.select([ser.fileno()], [], [], wait)
        data = ser.read(ser.in_waiting) if ser.in_waiting else b""
        return self.decoder.feed(data) if data else []

    def _account(self, frames: Sequence[tuple[int, int, bytes]]) -> None:
        """Count the gaps in the board's numbers of the frames delivered, in order."""
        for _, seq, _ in frames:
            if self.expected is not None:
                self.lost += (seq - self.expected) & 0xFFFF
            self.expected = (seq + 1) & 0xFFFF

    def silent(self, what: str) -> InputError:
        return InputError(f"--port {self.port!r}: no {what} from the board in "
                          f"{self.timeout:g} s (is the firmware running on this port?)")

    def request(self, msg_type: int, body: bytes = b"", *, stale: bool = False) -> Ack:
        """Send a command and wait for its acknowledgement. INFO frames on the way are
        taken; the others are kept for :meth:`frames`, those before the acknowledgement
        only if not ``stale`` (then they are what the port held from before)."""
        seq = self.send(msg_type, body)
        deadline = time.monotonic() + self.timeout
        before, self.ready = self.ready, []     # counted already, in the stream's order
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                self.ready = [] if stale else before
                raise self.silent(f"answer to {COMMAND_NAMES.get(msg_type, msg_type)}")
            if self.pending:
                frames, self.pending = self.pending, []
            else:
                frames = self._read(min(left, 0.05))
            for i, frame in enumerate(frames):
                kind, _, payload = frame
                self._account([frame])
                if kind == proto.INFO:
                    self._take_info(payload)
                elif kind == proto.ACK:
                    ack = self._ack(payload)
                    if ack is not None and ack.seq == seq:
                        self.ready = [] if stale else before      # counted already
                        self.pending = frames[i + 1:]             # not yet
                        return ack
                if kind != proto.INFO:
                    before.append(frame)

    def _ack(self, body: bytes) -> Ack | None:
        try:
            return Ack(*proto.unpack_ack(body))
        except ValueError:
            self.malformed += 1
            return None

    def _take_info(self, body: bytes) -> None:
        try:
            T_s, *rest = proto.unpack_info(body)
        except ValueError:
            self.malformed += 1
            return
        self.info_ = Info(float(f"{T_s:.7g}"), *rest)   # the f32 on the wire: 7 digits

    # ---------------------------------------------------------------- commands

    def command(self, msg_type: int, body: bytes = b"") -> Ack:
        """A command that must be carried out: a refusal is an InputError with its reason."""
        ack = self.request(msg_type, body)
        if not ack.ok:
            raise InputError(f"the board refused {COMMAND_NAMES.get(msg_type, msg_type)}: "
                             f"{ack.reason}")
        return ack

    def info(self) -> Info:
        """Ask for INFO; from its acknowledgement on, the frames are fresh (module docstring)."""
        self.info_ = None
        ack = self.request(proto.REQUEST_INFO, stale=True)
        if not ack.ok or self.info_ is None:
            raise InputError(f"--port {self.port!r}: the board sent no INFO ({ack.reason})")
        self.lost = 0
        return self.info_

    def load_law(self, name: str, values: Sequence[float]) -> Ack:
        """Stage ``values`` (PARAMS frames) and build the law ``name`` from them (LAW)."""
        step = proto.PARAMS_PER_FRAME
        for offset in range(0, max(len(values), 1), step):
            chunk = list(values[offset:offset + step])
            self.command(proto.PARAMS, proto.pack_params(offset, chunk))
        return self.command(proto.LAW, proto.pack_law(name, len(values)))


def _sample(info: Info, seq: int, body: bytes, t: float) -> Sample:
    k, x, phi, duty, mode, fault, flags, overruns, values = proto.unpack_telemetry(body)
    kind = proto.FAULT_CODES[fault] if fault < len(proto.FAULT_CODES) else f"fault{fault}"
    names = info.names if len(info.names) == len(values) else [
        f"value{i}" for i in range(len(values))]
    return Sample(seq, k, t, x, phi, duty, info.mode(mode), kind, flags, overruns,
                  dict(zip(names, values, strict=True)))


def collect(link: BoardLink, duration: float | None, *,
            on_sample: Callable[[Sample], object] | None = None,
            keep: bool = True) -> tuple[Info, list[Sample], LogStats]:
    """Telemetry for ``duration`` seconds of wall time (``None``: until Ctrl-C).

    Returns the board's INFO, the samples (if ``keep``) and what the link lost. Silence for
    longer than the link's timeout is an InputError; a port that fails on the way ends
    the collection with what arrived, :attr:`LogStats.gone` saying why.
    """
    info = link.info()
    decoder = link.decoder
    base = (decoder.crc_errors, decoder.framing_errors, decoder.version_errors)
    malformed0 = link.malformed
    stats = LogStats()
    samples: list[Sample] = []
    start = time.monotonic()
    last_heard = start
    last_k: int | None = None
    t_base = 0.0
    try:
        while duration is None or time.monotonic() - start < duration:
            now = time.monotonic()
            wait = 0.05 if duration is None else min(0.05, max(0.0, start + duration - now))
            frames = link.frames(wait)
            if frames:
                last_heard = time.monotonic()
            elif time.monotonic() - last_heard > link.timeout:
                raise link.silent("telemetry")
            for kind, seq, body in frames:
                stats.frames += 1
                if kind == proto.INFO:
                    link._take_info(body)
                    info = link.info_ or info
                if kind != proto.TELEMETRY:
                    continue
                try:
                    k = proto.unpack_telemetry(body)[0]
                    if last_k is not None and k < last_k:          # a new time base (PERIOD)
                        t_base = (stats.last_t or 0.0) + info.T_s
                        link.send(proto.REQUEST_INFO)
                    last_k = k
                    sample = _sample(info, seq, body, t_base + k * info.T_s)
                except ValueError:
                    link.malformed += 1
                    continue
                stats.telemetry += 1
                if stats.first_t is None:
                    stats.first_t = sample.t
                stats.last_t = sample.t
                if keep:
                    samples.append(sample)
                if on_sample is not None:
                    on_sample(sample)
    except KeyboardInterrupt:
        if duration is not None:
            raise
    except OSError as exc:              # the port itself failed: keep what arrived
        stats.gone = f"{type(exc).__name__}: {exc}"
    stats.wall_s = time.monotonic() - start
    stats.lost_frames = link.lost
    stats.crc_errors = decoder.crc_errors - base[0]
    stats.framing_errors = decoder.framing_errors - base[1]
    stats.version_errors = decoder.version_errors - base[2]
    stats.malformed = link.malformed - malformed0
    return info, samples, stats


def dump_log(link: BoardLink) -> tuple[Info, list[tuple[int, int, int, float, int, int]]]:
    """The board's log of its last samples (REQUEST_LOG): ``(k, x, phi, duty, mode,
    flags)`` records, oldest first."""
    info = link.info()
    ack = link.command(proto.REQUEST_LOG)
    records: list[tuple[int, int, int, float, int, int]] = []
    deadline = time.monotonic() + link.timeout
    while True:
        frames = link.frames(0.05)
        if frames:
            deadline = time.monotonic() + link.timeout
        elif time.monotonic() > deadline:
            raise link.silent(f"log (after {len(records)} records; {ack.reason})")
        for kind, _, body in frames:
            if kind == proto.LOG:
                first, chunk = proto.unpack_log(body)
                if first != len(records):
                    raise InputError(f"--port {link.port!r}: the log dump lost records "
                                     f"{len(records)} to {first - 1}")
                records.extend(chunk)
            elif kind == proto.LOG_END:
                if proto.unpack_log_end(body) != len(records):
                    raise InputError(f"--port {link.port!r}: the log dump ended after "
                                     f"{len(records)} of {proto.unpack_log_end(body)} records")
                return info, records


COLUMNS = ("t", "k", "duty", "bridge", "x_ticks", "phi_ticks", "mode", "fault", "left",
           "right", "start", "reset", "stopped", "overruns")
"""The CSV's fixed columns, then the law's telemetry. ``t``, ``duty``, ``bridge``,
``x_ticks``, ``phi_ticks`` are a rig log's (``pendolo identify rig``)."""


def samples_csv(samples: Sequence[Sample], info: Info, *, port: str) -> str:
    """The samples as CSV: :data:`COLUMNS`, then the law's telemetry names."""
    from pendolo.identify.logs import format_csv

    names = list(samples[0].values) if samples else list(info.names)
    columns: dict[str, list[object]] = {c: [] for c in COLUMNS}
    columns.update({name: [] for name in names})
    for s in samples:
        row = {"t": s.t, "k": s.k, "duty": s.duty, "bridge": "brake", "x_ticks": s.x_ticks,
               "phi_ticks": s.phi_ticks, "mode": s.mode, "fault": s.fault or "",
               "left": int(bool(s.flags & proto.FLAG_LEFT)),
               "right": int(bool(s.flags & proto.FLAG_RIGHT)),
               "start": int(bool(s.flags & proto.FLAG_START)),
               "reset": int(bool(s.flags & proto.FLAG_RESET)),
               "stopped": int(bool(s.flags & proto.FLAG_STOPPED)), "overruns": s.overruns}
        for c in COLUMNS:
            columns[c].append(row[c])
        for name in names:
            columns[name].append(s.values.get(name, float("nan")))
    comments = [f"pendolo rig log of {port}: law {info.law or 'none'}, T_s = {info.T_s!r} s",
                "row k: the counts read at t and the duty applied from t to the next row"]
    return format_csv(columns, comments=comments)


def records_csv(records: Sequence[tuple[int, int, int, float, int, int]], info: Info, *,
                port: str) -> str:
    """The board's log dump as CSV (the fixed columns a dump has)."""
    from pendolo.identify.logs import format_csv

    def flag(bit: int) -> list[object]:
        return [int(bool(r[5] & bit)) for r in records]

    columns: dict[str, list[object]] = {
        "t": [r[0] * info.T_s for r in records], "k": [r[0] for r in records],
        "duty": [r[3] for r in records], "bridge": ["brake"] * len(records),
        "x_ticks": [r[1] for r in records], "phi_ticks": [r[2] for r in records],
        "mode": [info.mode(r[4]) for r in records], "left": flag(proto.FLAG_LEFT),
        "right": flag(proto.FLAG_RIGHT), "start": flag(proto.FLAG_START),
        "reset": flag(proto.FLAG_RESET), "stopped": flag(proto.FLAG_STOPPED)}
    comments = [f"pendolo rig log --dump of {port}: the board's last {len(records)} samples, "
                f"law {info.law or 'none'}, T_s = {info.T_s!r} s (duty to 1/32767)"]
    return format_csv(columns, comments=comments)
