"""The protocol's pieces against independent implementations, and every message both ways."""

from __future__ import annotations

import binascii
import math
import struct
from collections.abc import Callable

import pytest

from pendolo.hardware import protocol as proto

# ---------------------------------------------------------------- references


def bitwise_crc(data: bytes) -> int:
    """CRC-16/CCITT-FALSE bit by bit, from its definition (poly 0x1021, init 0xFFFF)."""
    crc = 0xFFFF
    for byte in data:
        for bit in range(7, -1, -1):
            top = (crc >> 15) ^ ((byte >> bit) & 1)
            crc = ((crc << 1) & 0xFFFF) ^ (0x1021 if top else 0)
    return crc


def reference_cobs_encode(data: bytes) -> bytes:
    """COBS from the zero-separated parts (Cheshire and Baker's construction)."""
    out = bytearray()
    parts = data.split(b"\x00")
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        while len(part) >= 254:
            out += b"\xff" + part[:254]
            part = part[254:]
            if last and not part:
                return bytes(out)             # ended on a full block: no empty block
        out += bytes([len(part) + 1]) + part
    return bytes(out)


CRCS: dict[str, Callable[[bytes], int]] = {
    "bitwise": bitwise_crc,
    "binascii.crc_hqx": lambda data: binascii.crc_hqx(data, 0xFFFF),
}
ENCODERS: dict[str, Callable[[bytes], bytes]] = {"parts": reference_cobs_encode}
DECODERS: dict[str, Callable[[bytes], bytes]] = {}
try:                                          # the well-kept packages, where installed
    from crc import Calculator, Crc16

    CRCS["crc package, CRC-16/IBM-3740"] = Calculator(Crc16.IBM_3740).checksum
except ImportError:
    pass
try:
    from cobs import cobs

    ENCODERS["cobs package"] = cobs.encode
    DECODERS["cobs package"] = cobs.decode
except ImportError:
    pass


def samples() -> list[bytes]:
    """Edge cases of COBS (empty, zeros, 253/254/255-byte runs) and some mixtures."""
    out = [b"", b"\x00", b"\x00\x00", b"\x11", b"\x11\x00", b"\x00\x11",
           bytes(range(1, 254)), bytes(range(1, 255)), bytes(range(1, 256)),
           bytes(range(1, 255)) + b"\x00", b"\x00" + bytes(range(1, 255)),
           bytes(range(256)) * 3, b"123456789"]
    out += [bytes((7 * i + j) % 256 for i in range(n)) for j in range(5) for n in (1, 30, 300)]
    return out


# ---------------------------------------------------------------- CRC and COBS


def test_crc_check_value() -> None:
    # the catalogue's check value of CRC-16/CCITT-FALSE (alias IBM-3740) for "123456789"
    assert proto.crc16(b"123456789") == 0x29B1
    assert proto.crc16(b"") == 0xFFFF


@pytest.mark.parametrize("name", sorted(CRCS))
def test_crc_agrees_with(name: str) -> None:
    reference = CRCS[name]
    for data in samples():
        assert proto.crc16(data) == reference(data), data[:20]


@pytest.mark.parametrize("name", sorted(ENCODERS))
def test_cobs_encoding_agrees_with(name: str) -> None:
    reference = ENCODERS[name]
    for data in samples():
        encoded = proto.cobs_encode(data)
        assert encoded == reference(data), data[:20]
        assert 0 not in encoded
        assert len(encoded) <= len(data) + 1 + len(data) // 254
        assert proto.cobs_decode(encoded) == data


@pytest.mark.parametrize("name", sorted(DECODERS) or ["none installed"])
def test_cobs_decoding_agrees_with(name: str) -> None:
    if name == "none installed":               # then the round trip above is the check
        assert proto.cobs_decode(reference_cobs_encode(b"a\x00b")) == b"a\x00b"
        return
    for data in samples():
        encoded = reference_cobs_encode(data)
        assert proto.cobs_decode(encoded) == DECODERS[name](encoded) == data


@pytest.mark.parametrize("bad", [b"\x05ab", b"\x02a\x00", b"\x00", b"\x03a"])
def test_cobs_decode_refuses_what_no_encoder_makes(bad: bytes) -> None:
    with pytest.raises(ValueError, match="COBS"):
        proto.cobs_decode(bad)


# ---------------------------------------------------------------- frames


def test_a_frame_is_cobs_of_header_body_and_crc() -> None:
    wire = proto.encode_frame(proto.TELEMETRY, 0x1234, b"\x00\x01")
    assert wire.endswith(b"\x00") and 0 not in wire[:-1]
    frame = proto.cobs_decode(wire[:-1])
    assert frame[:5] == bytes([proto.VERSION, proto.TELEMETRY, 0x34, 0x12, 2])
    assert frame[5:-2] == b"\x00\x01"
    assert int.from_bytes(frame[-2:], "big") == proto.crc16(frame[:-2])
    assert proto.crc16(frame) == 0           # the CRC over a whole frame is 0


def test_the_decoder_takes_frames_split_anywhere_and_resyncs() -> None:
    frames = [(proto.ACK, i, bytes(range(i))) for i in range(20)]
    wire = b"".join(proto.encode_frame(*f) for f in frames)
    for cut in range(1, 40):
        dec = proto.Decoder()
        got = []
        for i in range(0, len(wire), cut):
            got += dec.feed(wire[i:i + cut])
        assert got == frames
    dec = proto.Decoder()                     # joining mid-frame: the first is lost only
    assert dec.feed(wire[5:]) == frames[1:] and dec.framing_errors + dec.crc_errors == 1


def test_the_decoder_counts_what_it_drops() -> None:
    good = proto.encode_frame(proto.ACK, 1, b"x")
    flipped = bytearray(good)
    flipped[3] ^= 0x10
    other = bytearray(proto.cobs_decode(good[:-1]))
    other[0] = proto.VERSION + 1              # another version, CRC made valid
    crc = proto.crc16(bytes(other[:-2]))
    other[-2:] = bytes((crc >> 8, crc & 0xFF))
    dec = proto.Decoder()
    stream = (bytes(flipped) + b"\x00\x00" + proto.cobs_encode(bytes(other)) + b"\x00"
              + b"\x01" * 300 + b"\x00" + good)
    assert dec.feed(stream) == [(proto.ACK, 1, b"x")]
    assert (dec.crc_errors, dec.version_errors, dec.framing_errors) == (1, 1, 1)


def test_a_body_too_long_is_refused() -> None:
    with pytest.raises(ValueError, match="at most 245"):
        proto.encode_frame(proto.LOG, 0, bytes(246))
    assert len(proto.encode_frame(proto.LOG, 0, bytes(245))) <= 254


def test_a_frame_cut_by_its_last_byte_is_refused() -> None:
    # a CRC ending in 0x00 makes COBS end the frame with a block that only adds that zero:
    # without it the CRC still holds (the register is 0 before a 0 byte); the length not
    body = next(bytes([i]) for i in range(256)
                if proto.crc16(bytes([proto.VERSION, 1, 0, 0, 1, i])) & 0xFF == 0)
    wire = proto.encode_frame(1, 0, body)
    assert wire[-2:] == b"\x01\x00"
    cut = proto.cobs_decode(wire[:-2])
    assert proto.crc16(cut) == 0              # what a CRC-only check would accept
    dec = proto.Decoder()
    assert dec.feed(wire[:-2] + b"\x00") == [] and dec.framing_errors == 1
    assert dec.feed(wire) == [(1, 0, body)]


# ---------------------------------------------------------------- messages


def f32(x: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", x))[0])


def test_telemetry_round_trip_and_clamps() -> None:
    body = proto.pack_telemetry(2**32 + 5, 3_000_000_000, -7, -0.25, 2, 1,
                                proto.FLAG_LEFT | proto.FLAG_STOPPED, 70_000, [0.1, -1e39])
    k, x, phi, duty, mode, fault, flags, overruns, values = proto.unpack_telemetry(body)
    assert (k, x, phi, duty, mode, fault, flags) == (5, 2**31 - 1, -7, -0.25, 2, 1, 17)
    assert overruns == 0xFFFF                 # saturates
    assert values == [f32(0.1), -3.4028234663852886e38]
    assert math.isnan(proto.unpack_telemetry(proto.pack_telemetry(
        0, 0, 0, math.nan, 0, 0, 0, 0, []))[3])
    with pytest.raises(ValueError, match="TELEMETRY body must be 30 bytes, got 25"):
        proto.unpack_telemetry(body[:-5])
    with pytest.raises(ValueError, match="at most 55 telemetry values"):
        proto.pack_telemetry(0, 0, 0, 0.0, 0, 0, 0, 0, [0.0] * 56)


def test_command_and_reply_round_trips() -> None:
    assert proto.unpack_ack(proto.pack_ack(70_000, proto.LAW, proto.ACK_REFUSED, "in RUN")) == (
        70_000 & 0xFFFF, proto.LAW, proto.ACK_REFUSED, "in RUN")
    info = (f32(0.005), 1, 1024, "lqg", ["a", "bb"], ["IDLE", "RUN", "SWING"])
    assert proto.unpack_info(proto.pack_info(*info)) == info
    assert proto.unpack_params(proto.pack_params(3, [1.5, -2.0])) == (3, [1.5, -2.0])
    assert proto.unpack_law(proto.pack_law("cascade", 11)) == ("cascade", 11)
    assert proto.unpack_rate(proto.pack_rate(70_000)) == 0xFFFF
    assert proto.unpack_period(proto.pack_period(0.005)) == f32(0.005)
    buf = bytearray(32)
    proto.pack_record_into(buf, 16, 9, -3, 4, -1.5, 2, 8)
    first, records = proto.unpack_log(proto.pack_log(7, bytes(buf)))
    assert first == 7 and records[1] == (9, -3, 4, -1.0, 2, 8)
    assert proto.unpack_log_end(proto.pack_log_end(12)) == 12
    with pytest.raises(ValueError, match="at most 60 floats"):
        proto.pack_params(0, [0.0] * 61)


@pytest.mark.parametrize(("unpack", "body"), [
    (proto.unpack_ack, b"\x01\x00\x02\x00\x05ab"), (proto.unpack_info, b"\x00" * 7),
    (proto.unpack_info, b"\x00" * 8 + b"\x00\x02\x01a"), (proto.unpack_params, b"\x00" * 5),
    (proto.unpack_law, b"\x01\x00"), (proto.unpack_rate, b"\x01"),
    (proto.unpack_period, b"\x00" * 5), (proto.unpack_log, b"\x00" * 17),
    (proto.unpack_log_end, b""), (proto.unpack_ack, b"\x01\x00\x02\x00\x01\xff"),
])
def test_malformed_bodies_are_value_errors(unpack: Callable[[bytes], object],
                                           body: bytes) -> None:
    with pytest.raises(ValueError):
        unpack(body)
