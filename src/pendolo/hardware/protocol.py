"""The serial protocol between the board and the host: COBS frames with a CRC-16.

Plain Python that MicroPython runs unchanged (the board imports this file, the host too):
no numpy, no dataclasses, no f-strings, and only the ``struct`` codes MicroPython has
(``B H I b h i f s``; no ``?``). MicroPython's ``struct`` does not check ranges, so every
integer is clamped or wrapped here before it is packed: both interpreters give the same
bytes (tests/hardware/test_micropython.py).

A frame on the wire (docs/hardware.md, "The protocol")::

    COBS( version | type | seq (u16) | length (u8) | body | CRC-16 (big-endian) )  0x00

- **COBS** (consistent overhead byte stuffing, Cheshire and Baker 1999) removes every zero
  byte from the frame, so ``0x00`` delimits frames: a reader that starts in the middle of a
  frame, or meets a corrupted one, resynchronises at the next zero.
- **CRC-16/CCITT-FALSE** (poly 0x1021, init 0xFFFF, not reflected, no final xor; check
  value 0x29B1 for ``b"123456789"``) over the version, type, sequence number and body,
  appended most significant byte first, so that the CRC of a whole valid frame is 0.
- **version** :data:`VERSION`; a frame of another version is counted and dropped.
- **seq**: each side numbers the frames it sends, modulo 2**16; the board's numbers let the
  host count lost frames, and an acknowledgement names the command's number.
- **length**: the body's bytes. The CRC alone misses a frame cut by its last byte when
  that byte is a zero and the CRC register before it is 0 (one frame in 256 whose CRC
  ends in 0x00: COBS then ends the frame with a block that only adds that zero), which the
  fuzz test found; the length catches every cut.

All multi-byte fields of the bodies are little-endian. :class:`Decoder` never raises on
any input: it counts what it drops (``crc_errors``, ``framing_errors``,
``version_errors``) and returns ``(type, seq, body)`` for the frames whose CRC holds.
"""

# ruff: noqa: UP031  (%-formatting: every MicroPython port has it; f-strings are a build option)

import struct

__all__ = [
    "ACK", "ACK_INVALID", "ACK_OK", "ACK_REFUSED", "ACK_UNKNOWN", "COMMANDS", "FAULT_CODES",
    "FLAG_LEFT", "FLAG_RESET", "FLAG_RIGHT", "FLAG_START", "FLAG_STOPPED", "INFO", "LAW",
    "LOG", "LOG_END", "LOG_RECORD", "LOG_RECORDS_PER_FRAME", "MAX_PAYLOAD", "PARAMS",
    "PARAMS_PER_FRAME", "PERIOD", "RATE", "REPL", "REQUEST_INFO", "REQUEST_LOG", "RESET",
    "START", "STOP", "TELEMETRY", "VERSION", "Decoder", "as_sent", "cobs_decode", "cobs_encode",
    "crc16", "encode_frame", "pack_ack", "pack_info", "pack_law", "pack_log",
    "pack_log_end", "pack_params", "pack_period", "pack_rate", "pack_record_into",
    "pack_telemetry", "unpack_ack", "unpack_info", "unpack_law", "unpack_log",
    "unpack_log_end", "unpack_params", "unpack_period", "unpack_rate", "unpack_telemetry",
]

VERSION = 1
"""The protocol's version, the first byte of every frame."""
MAX_PAYLOAD = 250
"""Most bytes of header and body in one frame (COBS then adds one byte, the CRC two)."""
_HEADER = "<BBHB"
_HEADER_SIZE = 5
_MAX_ENCODED = MAX_PAYLOAD + 2 + 2     # + CRC + COBS overhead; longer runs are dropped

# ---------------------------------------------------------------- message types
# board -> host
TELEMETRY = 0x01
ACK = 0x02
INFO = 0x03
LOG = 0x04
LOG_END = 0x05
# host -> board
REQUEST_INFO = 0x10
START = 0x11
RESET = 0x12
STOP = 0x13
PARAMS = 0x14
LAW = 0x15
RATE = 0x16
PERIOD = 0x17
REQUEST_LOG = 0x18
REPL = 0x19
COMMANDS = (REQUEST_INFO, START, RESET, STOP, PARAMS, LAW, RATE, PERIOD, REQUEST_LOG, REPL)
"""The command types the board accepts."""

# ---------------------------------------------------------------- acknowledgement codes
ACK_OK = 0
"""Done."""
ACK_REFUSED = 1
"""Not now: unsafe in the current mode (e.g. the law or T_s in RUN), or STOP is latched."""
ACK_INVALID = 2
"""A malformed body or an argument out of range; the reason says which."""
ACK_UNKNOWN = 3
"""An unknown command type or law name."""

# ---------------------------------------------------------------- telemetry fields
FLAG_LEFT = 1
"""Telemetry flag: the left limit switch (latched since the last sample)."""
FLAG_RIGHT = 2
"""Telemetry flag: the right limit switch."""
FLAG_START = 4
"""Telemetry flag: START reached the supervisor in this sample (button or host)."""
FLAG_RESET = 8
"""Telemetry flag: RESET reached the supervisor in this sample."""
FLAG_STOPPED = 16
"""Telemetry flag: the host's STOP is latched (START ignored until RESET)."""
FAULT_CODES = (None, "limit_switch", "fall", "stall")
"""Telemetry fault code -> the supervisor's fault kind (pendolo.controllers.base)."""

_TELEMETRY = "<IiifBBBHB"
_TELEMETRY_SIZE = 22
_MAX_VALUES = (MAX_PAYLOAD - _HEADER_SIZE - _TELEMETRY_SIZE) // 4

LOG_RECORD = "<IiihBB"
"""One sample of the board's log: k, x_ticks, phi_ticks, duty * 32767, mode, flags."""
_RECORD_SIZE = 16
LOG_RECORDS_PER_FRAME = (MAX_PAYLOAD - _HEADER_SIZE - 2) // _RECORD_SIZE
"""Log records in one LOG frame (after its u16 index of the first record)."""
PARAMS_PER_FRAME = (MAX_PAYLOAD - _HEADER_SIZE - 2) // 4
"""Floats in one PARAMS frame (after its u16 offset)."""

_F32_MAX = 3.4028234663852886e38
_I32 = 2147483647


# ---------------------------------------------------------------- CRC-16/CCITT-FALSE

def _crc_table():
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
        table.append(crc)
    return tuple(table)


_CRC_TABLE = _crc_table()


def crc16(data, crc=0xFFFF):
    """CRC-16/CCITT-FALSE of ``data`` (continuing from ``crc``).

    >>> hex(crc16(b"123456789"))
    '0x29b1'
    """
    table = _CRC_TABLE
    for byte in data:
        crc = ((crc << 8) & 0xFFFF) ^ table[(crc >> 8) ^ byte]
    return crc


# ---------------------------------------------------------------- COBS

def cobs_encode(data):
    """``data`` with its zero bytes stuffed away: the result has no zero byte.

    Each block is a code byte ``n`` and ``n - 1`` data bytes, followed in the data by a
    zero unless ``n`` is 0xFF (254 bytes without a zero) or the block is the last.

    >>> cobs_encode(b"\\x11\\x00\\x22")
    b'\\x02\\x11\\x02"'
    """
    out = bytearray()
    block = bytearray()
    full = False                    # the data ended with a block of 254 non-zero bytes
    for byte in data:
        full = False
        if byte == 0:
            out.append(len(block) + 1)
            out.extend(block)
            block = bytearray()
            continue
        block.append(byte)
        if len(block) == 254:
            out.append(0xFF)
            out.extend(block)
            block = bytearray()
            full = True
    if not full:
        out.append(len(block) + 1)
        out.extend(block)
    return bytes(out)


def cobs_decode(data):
    """Invert :func:`cobs_encode`; ValueError for a sequence no encoder makes."""
    out = bytearray()
    i = 0
    n = len(data)
    while i < n:
        code = data[i]
        if code == 0:
            raise ValueError("COBS: zero byte inside a frame")
        end = i + code
        if end > n:
            raise ValueError("COBS: block of %d bytes runs past the frame's end" % code)
        block = data[i + 1:end]
        if block.find(b"\x00") >= 0:             # no `0 in block`: MicroPython lacks it
            raise ValueError("COBS: zero byte inside a frame")
        out.extend(block)
        i = end
        if code != 0xFF and i < n:
            out.append(0)
    return bytes(out)


# ---------------------------------------------------------------- frames

def encode_frame(msg_type, seq, body=b""):
    """One frame, ready for the wire: COBS(header, body, CRC) and the 0x00 delimiter."""
    if len(body) + _HEADER_SIZE > MAX_PAYLOAD:
        raise ValueError("frame body of %d bytes: at most %d"
                         % (len(body), MAX_PAYLOAD - _HEADER_SIZE))
    payload = struct.pack(_HEADER, VERSION, msg_type & 0xFF, seq & 0xFFFF, len(body)) + body
    crc = crc16(payload)
    return cobs_encode(payload + bytes((crc >> 8, crc & 0xFF))) + b"\x00"


class Decoder:
    """Frames out of a byte stream, whatever it holds.

    :meth:`feed` takes any bytes and returns the frames completed in them, as
    ``(type, seq, body)`` with ``body`` bytes; it never raises. A run of bytes between two
    zeros that is not a valid frame (bad COBS, too short or too long, bad CRC, another
    version) is counted and dropped; decoding goes on at the next zero.

    Attributes
    ----------
    frames : int
        Frames accepted.
    crc_errors : int
        Frames dropped for a CRC mismatch.
    framing_errors : int
        Runs dropped for bad COBS, or being shorter than a header and a CRC, or longer
        than the longest frame, or of another length than their header says.
    version_errors : int
        Frames with a valid CRC but another protocol version.
    """

    def __init__(self):
        self.buf = bytearray()
        self.skipping = False
        self.frames = 0
        self.crc_errors = 0
        self.framing_errors = 0
        self.version_errors = 0

    def feed(self, data):
        """The frames completed by ``data`` (bytes, bytearray or memoryview)."""
        data = bytes(data)
        out = []
        start = 0
        n = len(data)
        while start < n:
            end = data.find(b"\x00", start)
            if end < 0:
                self._extend(data[start:])
                break
            self._extend(data[start:end])
            self._close(out)
            start = end + 1
        return out

    def _extend(self, chunk):
        if self.skipping or not chunk:
            return
        if len(self.buf) + len(chunk) > _MAX_ENCODED:
            self.framing_errors += 1           # no frame is this long: skip to the next zero
            self.skipping = True
            self.buf = bytearray()
            return
        self.buf.extend(chunk)

    def _close(self, out):
        if self.skipping:
            self.skipping = False
            return
        raw = self.buf
        if not raw:
            return                             # a lone delimiter
        self.buf = bytearray()
        try:
            frame = cobs_decode(raw)
        except ValueError:
            self.framing_errors += 1
            return
        if len(frame) < _HEADER_SIZE + 2:
            self.framing_errors += 1
            return
        if crc16(frame) != 0:                  # the CRC over the frame and its CRC
            self.crc_errors += 1
            return
        version, msg_type, seq, length = struct.unpack_from(_HEADER, frame, 0)
        if length != len(frame) - _HEADER_SIZE - 2:
            self.framing_errors += 1
            return
        if version != VERSION:
            self.version_errors += 1
            return
        self.frames += 1
        out.append((msg_type, seq, frame[_HEADER_SIZE:-2]))


# ---------------------------------------------------------------- helpers

def _f32(value):
    """``value`` as a float ``struct`` packs alike everywhere: finite beyond f32 clamped."""
    value = float(value)
    if value > _F32_MAX:
        return _F32_MAX if value - value == 0.0 else value
    if value < -_F32_MAX:
        return -_F32_MAX if value - value == 0.0 else value
    return value


def _i32(value):
    value = int(value)
    if value > _I32:
        return _I32
    if value < -_I32 - 1:
        return -_I32 - 1
    return value


def _byte(value):
    value = int(value)
    return 0 if value < 0 else (255 if value > 255 else value)


def _u16(value):
    value = int(value)
    return 0 if value < 0 else (0xFFFF if value > 0xFFFF else value)


def _text(value):
    raw = str(value).encode()
    return bytes((len(raw[:255]),)) + raw[:255]


def _read_text(body, at):
    if at >= len(body):
        raise ValueError("text field past the body's end")
    n = body[at]
    end = at + 1 + n
    if end > len(body):
        raise ValueError("text field of %d bytes past the body's end" % n)
    return bytes(body[at + 1:end]).decode(), end


def _length(name, body, size):
    if len(body) != size:
        raise ValueError("%s body must be %d bytes, got %d" % (name, size, len(body)))


# ---------------------------------------------------------------- telemetry

def pack_telemetry(k, x_ticks, phi_ticks, duty, mode, fault, flags, overruns, values):
    """The TELEMETRY body of one sample.

    ``k``: the sample's index (u32, wraps); ``x_ticks``, ``phi_ticks``: the raw counts
    (i32, clamped); ``duty`` (f32); ``mode``: an index into INFO's mode names; ``fault``:
    an index into :data:`FAULT_CODES`; ``flags``: ``FLAG_*`` bits; ``overruns``: samples
    the board's loop missed so far (u16, saturating); ``values``: the law's telemetry in
    the order of INFO's names (f32 each).
    """
    n = len(values)
    if n > _MAX_VALUES:
        raise ValueError("at most %d telemetry values, got %d" % (_MAX_VALUES, n))
    body = bytearray(_TELEMETRY_SIZE + 4 * n)
    struct.pack_into(_TELEMETRY, body, 0, int(k) & 0xFFFFFFFF, _i32(x_ticks), _i32(phi_ticks),
                     _f32(duty), _byte(mode), _byte(fault), _byte(flags), _u16(overruns), n)
    at = _TELEMETRY_SIZE
    for value in values:
        struct.pack_into("<f", body, at, _f32(value))
        at += 4
    return bytes(body)


def unpack_telemetry(body):
    """``(k, x_ticks, phi_ticks, duty, mode, fault, flags, overruns, values)``."""
    if len(body) < _TELEMETRY_SIZE:
        raise ValueError("TELEMETRY body must be >= %d bytes, got %d"
                         % (_TELEMETRY_SIZE, len(body)))
    k, x, phi, duty, mode, fault, flags, overruns, n = struct.unpack_from(_TELEMETRY, body, 0)
    _length("TELEMETRY", body, _TELEMETRY_SIZE + 4 * n)
    values = [struct.unpack_from("<f", body, _TELEMETRY_SIZE + 4 * i)[0] for i in range(n)]
    return (k, x, phi, duty, mode, fault, flags, overruns, values)


# ---------------------------------------------------------------- acknowledgements

def pack_ack(seq, command, code, reason=""):
    """The ACK body: the command's ``seq`` and type, an ``ACK_*`` code, a reason."""
    return struct.pack("<HBB", seq & 0xFFFF, _byte(command), _byte(code)) + _text(reason)


def unpack_ack(body):
    """``(seq, command, code, reason)``."""
    if len(body) < 5:
        raise ValueError("ACK body must be >= 5 bytes, got %d" % len(body))
    seq, command, code = struct.unpack_from("<HBB", body, 0)
    reason, end = _read_text(body, 4)
    _length("ACK", body, end)
    return (seq, command, code, reason)


# ---------------------------------------------------------------- information

def pack_info(T_s, divider, log_capacity, law, names, modes):
    """The INFO body: ``T_s`` [s] (f32), the telemetry divider, the log's capacity
    [samples], the law's name, its telemetry names and the mode names (by code)."""
    body = struct.pack("<fHH", _f32(T_s), _u16(divider), _u16(log_capacity)) + _text(law)
    for items in (names, modes):
        body += bytes((_byte(len(items)),))
        for item in items:
            body += _text(item)
    return body


def unpack_info(body):
    """``(T_s, divider, log_capacity, law, names, modes)``."""
    if len(body) < 8:
        raise ValueError("INFO body must be >= 8 bytes, got %d" % len(body))
    T_s, divider, capacity = struct.unpack_from("<fHH", body, 0)
    law, at = _read_text(body, 8)
    lists = []
    for _ in range(2):
        if at >= len(body):
            raise ValueError("INFO body ends before its lists")
        count = body[at]
        at += 1
        items = []
        for _ in range(count):
            item, at = _read_text(body, at)
            items.append(item)
        lists.append(items)
    _length("INFO", body, at)
    return (T_s, divider, capacity, law, lists[0], lists[1])


# ---------------------------------------------------------------- commands with arguments

def pack_params(offset, values):
    """The PARAMS body: floats for the board's staging list from index ``offset``."""
    if len(values) > PARAMS_PER_FRAME:
        raise ValueError("at most %d floats per PARAMS frame, got %d"
                         % (PARAMS_PER_FRAME, len(values)))
    body = bytearray(2 + 4 * len(values))
    struct.pack_into("<H", body, 0, _u16(offset))
    for i, value in enumerate(values):
        struct.pack_into("<f", body, 2 + 4 * i, _f32(value))
    return bytes(body)


def as_sent(values):
    """``values`` as the board receives them in PARAMS frames: each rounded to f32.

    >>> as_sent([0.1, 2.0])
    [0.10000000149011612, 2.0]
    """
    out = []
    for value in values:
        out.append(struct.unpack("<f", struct.pack("<f", _f32(value)))[0])
    return out


def unpack_params(body):
    """``(offset, values)``."""
    if len(body) < 2 or (len(body) - 2) % 4:
        raise ValueError("PARAMS body must be 2 + 4 n bytes, got %d" % len(body))
    offset = struct.unpack_from("<H", body, 0)[0]
    values = [struct.unpack_from("<f", body, 2 + 4 * i)[0] for i in range((len(body) - 2) // 4)]
    return (offset, values)


def pack_law(name, count):
    """The LAW body: build the law ``name`` from the first ``count`` staged floats."""
    return struct.pack("<H", _u16(count)) + _text(name)


def unpack_law(body):
    """``(name, count)``."""
    if len(body) < 3:
        raise ValueError("LAW body must be >= 3 bytes, got %d" % len(body))
    count = struct.unpack_from("<H", body, 0)[0]
    name, end = _read_text(body, 2)
    _length("LAW", body, end)
    return (name, count)


def pack_rate(divider):
    """The RATE body: telemetry every ``divider``-th sample (0: none)."""
    return struct.pack("<H", _u16(divider))


def unpack_rate(body):
    _length("RATE", body, 2)
    return struct.unpack_from("<H", body, 0)[0]


def pack_period(T_s):
    """The PERIOD body: the new sample period [s] (f32)."""
    return struct.pack("<f", _f32(T_s))


def unpack_period(body):
    _length("PERIOD", body, 4)
    return struct.unpack_from("<f", body, 0)[0]


# ---------------------------------------------------------------- the board's log

def pack_record_into(buf, at, k, x_ticks, phi_ticks, duty, mode, flags):
    """Write one log record (:data:`LOG_RECORD`) into ``buf`` at byte ``at``."""
    d = int(_f32(duty) * 32767.0)
    d = 32767 if d > 32767 else (-32767 if d < -32767 else d)
    struct.pack_into(LOG_RECORD, buf, at, int(k) & 0xFFFFFFFF, _i32(x_ticks),
                     _i32(phi_ticks), d, _byte(mode), _byte(flags))


def pack_log(first, records):
    """The LOG body: the index of its first record in the dump and the records' bytes."""
    if len(records) % _RECORD_SIZE or len(records) > LOG_RECORDS_PER_FRAME * _RECORD_SIZE:
        raise ValueError("LOG records must be whole and at most %d, got %d bytes"
                         % (LOG_RECORDS_PER_FRAME, len(records)))
    return struct.pack("<H", _u16(first)) + bytes(records)


def unpack_log(body):
    """``(first, records)``, each record ``(k, x_ticks, phi_ticks, duty, mode, flags)``."""
    if len(body) < 2 or (len(body) - 2) % _RECORD_SIZE:
        raise ValueError("LOG body must be 2 + %d n bytes, got %d" % (_RECORD_SIZE, len(body)))
    first = struct.unpack_from("<H", body, 0)[0]
    records = []
    for i in range((len(body) - 2) // _RECORD_SIZE):
        k, x, phi, d, mode, flags = struct.unpack_from(LOG_RECORD, body, 2 + _RECORD_SIZE * i)
        records.append((k, x, phi, d / 32767.0, mode, flags))
    return (first, records)


def pack_log_end(count):
    """The LOG_END body: how many records the dump held."""
    return struct.pack("<H", _u16(count))


def unpack_log_end(body):
    _length("LOG_END", body, 2)
    return struct.unpack_from("<H", body, 0)[0]
