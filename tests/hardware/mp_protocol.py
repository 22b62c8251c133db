"""The protocol's bytes, printed: run under CPython and MicroPython, the lines must match."""

# ruff: noqa: UP031  (%-formatting: MicroPython runs this file too)

import binascii

from pendolo.hardware import protocol as proto


def show(label, data):
    print(label + " " + binascii.hexlify(bytes(data)).decode())


for n in (0, 1, 9, 253, 254, 255, 300):
    data = bytes((7 * i + 3) % 256 for i in range(n))
    show("cobs %d" % n, proto.cobs_encode(data))
    print("crc %d %04x" % (n, proto.crc16(data)))
print("check %04x" % proto.crc16(b"123456789"))

frames = [
    (proto.TELEMETRY, 65535, proto.pack_telemetry(2 ** 32 + 17, -40000, 2 ** 40, -0.123456789,
                                                  2, 1, 31, 70000, [1e39, -2.5, 0.1])),
    (proto.ACK, 3, proto.pack_ack(70000, proto.LAW, proto.ACK_REFUSED, "in RUN: RESET first")),
    (proto.INFO, 4, proto.pack_info(0.005, 1, 1024, "cascade", ["phi_setpoint_ticks"],
                                    ["IDLE", "CALIBRATE", "RUN", "FAULT"])),
    (proto.PARAMS, 5, proto.pack_params(60, [0.01414, -0.0006743, 100.0, -1e-40])),
    (proto.LAW, 6, proto.pack_law("lqg", 61)),
    (proto.RATE, 7, proto.pack_rate(5)),
    (proto.PERIOD, 8, proto.pack_period(0.0001)),
    (proto.LOG_END, 9, proto.pack_log_end(1024)),
]
buf = bytearray(32)
proto.pack_record_into(buf, 0, 5, -1, 2, 0.5, 2, 4)
proto.pack_record_into(buf, 16, 6, 3, -4, -2.0, 3, 1)
frames.append((proto.LOG, 10, proto.pack_log(0, buf)))
stream = b""
for kind, seq, body in frames:
    wire = proto.encode_frame(kind, seq, body)
    show("frame %d" % kind, wire)
    stream += wire

decoder = proto.Decoder()
got = []
corrupt = bytearray(stream)
corrupt[5] ^= 0x40                                # the first frame's CRC fails
corrupt = bytes(corrupt[:60]) + b"\x00\x13\x37" + bytes(corrupt[60:])
for i in range(0, len(corrupt), 7):
    got += decoder.feed(corrupt[i:i + 7])
for kind, seq, body in got:
    show("got %d %d" % (kind, seq), body)
print("errors %d %d %d" % (decoder.crc_errors, decoder.framing_errors, decoder.version_errors))
k, x, phi, duty, mode, fault, flags, overruns, values = proto.unpack_telemetry(frames[0][2])
print("telemetry", k, x, phi, mode, fault, flags, overruns, len(values))
print("info", proto.unpack_info(frames[2][2])[1:])
print("log", proto.unpack_log(frames[-1][2])[1][1][:3])
print("done")
