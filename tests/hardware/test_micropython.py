"""The board's files under real MicroPython: they compile, and they give the same bytes.

- every file of ``firmware/`` and every board file of ``pendolo.hardware`` compiles with
  mpy-cross, and ``make firmware``'s image holds them all;
- the protocol prints the same bytes under CPython and MicroPython;
- the firmware's main loop, run closed-loop on the simulated rig under CPython and
  recorded (:class:`~pendolo.hardware.replay.Recorder`), is replayed under MicroPython
  (:class:`~pendolo.hardware.replay.ReplayHardware`): the same duties to the last bit and
  the same frames, byte for byte;
- ``firmware/main.py`` boots under MicroPython on a stand-in ``pyb`` (fake_pyb.py): the
  pins set up, START from the UART, telemetry out, the REPL handed back.
"""

from __future__ import annotations

import binascii
import struct
import subprocess
from pathlib import Path

import pytest

from pendolo.controllers import build
from pendolo.hardware import protocol as proto
from pendolo.hardware.image import (
    BOARD_FILES,
    FIRMWARE_DIR,
    FIRMWARE_SOURCES,
    PACKAGE,
    flash_command,
)
from pendolo.hardware.image import build as build_image
from pendolo.hardware.laws import describe
from pendolo.hardware.replay import Recorder
from pendolo.hardware.simulated import SimulatedHardware
from pendolo.params import preset

from .bench import Bench
from .mp_board import harness, run_board_micropython

HERE = Path(__file__).resolve().parent
HARDWARE_BOARD = [PACKAGE / "hardware" / name for name in BOARD_FILES["hardware"]]
FIRMWARE_FILES = [FIRMWARE_DIR / name for name in FIRMWARE_SOURCES]


def same_lines(node: str, script: Path, tmp_path: Path,
               extra: dict[str, Path] | None = None) -> list[str]:
    """Run ``script`` under CPython and MicroPython; the lines must be equal."""
    cpy = harness.run_cpython(script)
    assert cpy.returncode == 0, cpy.stderr
    mpy = run_board_micropython(node, script, tmp_path, extra)
    assert mpy.returncode == 0, f"MicroPython failed:\n{mpy.stderr}"
    a, b = cpy.stdout.splitlines(), mpy.stdout.splitlines()
    for k, (x, y) in enumerate(zip(a, b, strict=False)):
        assert x == y, f"line {k + 1}: CPython {x!r} != MicroPython {y!r}"
    assert len(a) == len(b)
    return a


# ---------------------------------------------------------------- compiling


@pytest.mark.parametrize("path", FIRMWARE_FILES + HARDWARE_BOARD, ids=lambda p: p.name)
def test_compiles_with_mpy_cross(path: Path, tmp_path: Path) -> None:
    import mpy_cross

    out = tmp_path / (path.stem + ".mpy")
    proc = mpy_cross.run(str(path), "-o", str(out), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err.decode()
    assert out.read_bytes()[:1] == b"M"          # an .mpy file's magic


def test_every_firmware_file_is_in_the_image(tmp_path: Path) -> None:
    assert sorted(p.name for p in FIRMWARE_DIR.glob("*.py")) == sorted(FIRMWARE_SOURCES)
    files = {str(p.relative_to(tmp_path / "fw")) for p in build_image(tmp_path / "fw")}
    assert {"main.py", "pins.py", "board.mpy", "lib/pendolo/__init__.mpy",
            "lib/pendolo/controllers/cascade.mpy", "lib/pendolo/controllers/lqg.mpy",
            "lib/pendolo/hardware/protocol.mpy", "lib/pendolo/hardware/firmware.mpy",
            "lib/pendolo/hardware/laws.mpy"} <= files
    assert len(files) == 3 + 1 + len(BOARD_FILES["controllers"]) + len(BOARD_FILES["hardware"])
    # every file the controllers' own MicroPython tests run is on the board too
    assert set(harness.BOARD_FILES) <= set(BOARD_FILES["controllers"])
    command = flash_command("/dev/ttyACM0", tmp_path / "fw")
    assert command[1:6] == ["-m", "mpremote", "connect", "/dev/ttyACM0", "fs"]
    tops = [str(tmp_path / "fw" / name) for name in ("board.mpy", "lib", "main.py", "pins.py")]
    assert command[6:] == ["cp", "-r", *tops, ":", "+", "reset"]


# ---------------------------------------------------------------- the protocol


def test_the_protocol_gives_the_same_bytes(node: str, tmp_path: Path) -> None:
    lines = same_lines(node, HERE / "mp_protocol.py", tmp_path)
    assert lines[-1] == "done" and "check 29b1" in lines
    assert lines[lines.index("check 29b1") - 1].startswith("crc 300 ")


# ---------------------------------------------------------------- the main loop, replayed


def record_run() -> tuple[Recorder, list[float]]:
    """A closed-loop run of the firmware on the simulated rig, with a host's commands."""
    params = preset()
    recorder = Recorder(SimulatedHardware(params))
    bench = Bench(params, hw=recorder)
    cascade = describe(build("cascade:tuned", params).law)
    lqg = describe(build("lqg", params).law)
    script = {0: [("law", cascade)], 5: [(proto.START, b"")], 300: [(proto.RATE, b"\x02\x00")],
              350: [(proto.REQUEST_LOG, b"")], 420: [(proto.REQUEST_INFO, b"")],
              450: [(proto.STOP, b"")], 455: [(proto.START, b"")],
              460: [(proto.RESET, b""), ("law", lqg), (proto.RATE, b"\x01\x00"),
                    (proto.START, b"")],
              700: [(0x42, b""), (proto.LAW, proto.pack_law("cascade", 3))]}
    for k in range(900):
        for kind, arg in script.get(k, []):
            if kind == "law":
                bench.load_values(*arg)          # sends and serves one sample
            else:
                bench.send(kind, arg)
        bench.run(1)
        if k == 600:
            bench.link.inbox += (b"\x00\x05noise\x00" + proto.encode_frame(proto.ACK, 1)[:-3]
                                 + b"\x00")   # noise and a cut frame, then a delimiter
    return recorder, recorder.duties


def replay_script(recorder: Recorder, tmp_path: Path) -> Path:
    readings = [tuple(int(v) for v in r) for r in recorder.readings]
    inputs = [binascii.hexlify(b).decode() for b in recorder.inputs]
    script = tmp_path / "replay.py"
    script.write_text(
        "import binascii, struct\n"
        "from pendolo.hardware.firmware import Firmware, RigConfig\n"
        "from pendolo.hardware.replay import ReplayHardware\n"
        f"READINGS = {readings!r}\n"
        f"INPUTS = {inputs!r}\n"
        "readings = [(r[0], r[1], bool(r[2]), bool(r[3]), bool(r[4]), bool(r[5]))"
        " for r in READINGS]\n"
        "hw = ReplayHardware(readings, [binascii.unhexlify(i) for i in INPUTS])\n"
        "fw = Firmware(hw, RigConfig())\n"
        "while hw.wait():\n"
        "    fw.step(1)\n"
        "    fw.service()\n"
        "for d in hw.duties:\n"
        "    print('duty', binascii.hexlify(struct.pack('<d', d)).decode())\n"
        "for f in hw.sent:\n"
        "    print('frame', binascii.hexlify(f).decode())\n"
        "print('done', len(hw.duties), len(hw.sent))\n", encoding="utf-8")
    return script


@pytest.mark.slow
def test_the_main_loop_replayed_under_micropython_gives_the_same_bytes(
        node: str, tmp_path: Path) -> None:
    recorder, duties = record_run()
    lines = same_lines(node, replay_script(recorder, tmp_path), tmp_path)
    assert lines[-1] == f"done {len(duties)} {len(recorder.sent)}"
    got_duties = [line.split()[1] for line in lines if line.startswith("duty ")]
    assert got_duties == [binascii.hexlify(struct.pack("<d", d)).decode() for d in duties]
    got_frames = [line.split()[1] for line in lines if line.startswith("frame ")]
    assert got_frames == [binascii.hexlify(f).decode() for f in recorder.sent]
    # the run did what the host asked: the cascade, STOP, the LQG, a refusal, all in RUN
    frames = proto.Decoder().feed(b"".join(recorder.sent))
    acks = [proto.unpack_ack(b) for t, _, b in frames if t == proto.ACK]
    tel = [proto.unpack_telemetry(b) for t, _, b in frames if t == proto.TELEMETRY]
    assert [a[2] for a in acks].count(proto.ACK_REFUSED) >= 2       # START after STOP, LAW
    assert any(a[1] == 0x42 and a[2] == proto.ACK_UNKNOWN for a in acks)
    assert any(t == proto.LOG_END for t, _, _ in frames)
    assert tel[-1][4] == 2 and len(tel[-1][8]) == 5 and abs(tel[-1][2]) <= 3  # LQG in RUN
    assert sum(1 for t in tel if t[6] & proto.FLAG_STOPPED) > 0


# ---------------------------------------------------------------- the law table


def laws_script(tmp_path: Path) -> tuple[Path, list[tuple[str, list[float]]], int]:
    """A script that builds the swing-up and a policy from their floats (as the wire
    carries them, f32 bytes) and steps them on recorded counts, printing every duty."""
    from .bench import record_counts
    from .test_laws import policy_file

    counts = record_counts(build("swingup").law, samples=1200)   # swing, catch, balance
    laws = [describe(build("swingup").law), describe(policy_file((16,), seed=4).law())]
    wire = [(name, binascii.hexlify(struct.pack(f"<{len(v)}f", *v)).decode())
            for name, v in laws]
    script = tmp_path / "laws.py"
    script.write_text(
        "import binascii, struct\n"
        "from pendolo.hardware.firmware import RigConfig\n"
        "from pendolo.hardware.laws import LAWS\n"
        f"COUNTS = {counts!r}\n"
        f"WIRE = {wire!r}\n"
        "for name, data in WIRE:\n"
        "    raw = binascii.unhexlify(data)\n"
        "    law = LAWS[name].make(list(struct.unpack('<%df' % (len(raw) // 4), raw)),"
        " RigConfig())\n"
        "    modes = {}\n"
        "    for x, phi in COUNTS:\n"
        "        d = law.step(x, phi)\n"
        "        modes[getattr(law, 'mode', None)] = 1\n"
        "        print(name, binascii.hexlify(struct.pack('<d', d)).decode())\n"
        "    print(name, 'modes', ' '.join(sorted(str(m) for m in modes)))\n"
        "print('done')\n", encoding="utf-8")
    return script, laws, len(counts)


def test_the_swingup_and_a_policy_from_the_table_run_alike(node: str, tmp_path: Path) -> None:
    script, laws, samples = laws_script(tmp_path)
    lines = same_lines(node, script, tmp_path)
    assert lines[-1] == "done" and len(lines) == 2 * (samples + 1) + 1
    assert "swingup modes BALANCE CATCH SWING_UP" in lines
    for name, _ in laws:
        assert len({line for line in lines if line.startswith(name + " ")}) > 100


# ---------------------------------------------------------------- the board's program


def test_main_boots_on_a_stand_in_pyb(node: str, tmp_path: Path) -> None:
    start = proto.encode_frame(proto.START, 0)
    host = [(20, start[:2]), (21, start[2:]), (50, proto.encode_frame(proto.RESET, 1)),
            (60, proto.encode_frame(proto.REPL, 2))]
    script = tmp_path / "boot.py"
    script.write_text(
        "import binascii\n"
        "import pyb\n"
        f"pyb.HOST = {host!r}\n"
        "pyb.SCRIPT = {30: ('switch', 'PA10'), 40: ('encoder', 2, 65530),"
        " 41: ('encoder', 2, 5)}\n"
        "import main\n"
        "print('out', binascii.hexlify(pyb.UART_OUT).decode())\n"
        "print('log', ' '.join(pyb.LOG))\n", encoding="utf-8")
    extra = {"/lib/pyb.py": HERE / "fake_pyb.py"}
    extra.update({f"/lib/{p.name}": p for p in FIRMWARE_FILES})
    done = run_board_micropython(node, script, tmp_path, extra)
    assert done.returncode == 0, done.stderr
    lines = dict(line.split(" ", 1) for line in done.stdout.splitlines())
    log = lines["log"].split()
    # the pins of pins.py, set up as docs/hardware.md says
    for event in ("encoder:2:PA0:PA1", "encoder:3:PB4:PB5", "pwm:1:1:PA8:20000",
                  "extint:PA10", "extint:PB3", "extint:PC8", "extint:PC9", "uart:2:921600",
                  "repl_uart:None", "timer:6:200"):
        assert event in log, event
    assert log[-2:] == ["uart:2:115200", "repl_uart:UART"]          # the REPL back at the end
    frames = proto.Decoder().feed(binascii.unhexlify(lines["out"]))
    acks = [proto.unpack_ack(b) for t, _, b in frames if t == proto.ACK]
    assert [(a[1], a[2]) for a in acks] == [(proto.START, proto.ACK_OK),
                                             (proto.RESET, proto.ACK_OK),
                                             (proto.REPL, proto.ACK_OK)]
    tel = [proto.unpack_telemetry(b) for t, _, b in frames if t == proto.TELEMETRY]
    modes = [t[4] for t in tel]
    assert 2 in modes                                  # RUN, after START
    hit = next(t for t in tel if t[6] & proto.FLAG_LEFT)
    assert hit[4] == 3 and hit[5] == 1 and hit[3] == 0.0  # the switch: FAULT, duty 0
    cart = [t[1] for t in tel]
    assert -6 in cart and 5 in cart                    # the 16-bit counter unwrapped
    assert "halt" in log[log.index("switch:PA10") + 1]  # the interrupt stopped the motor
