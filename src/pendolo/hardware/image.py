"""The firmware image: the board's files compiled with mpy-cross, flashed with mpremote.

``make firmware`` runs ``python -m pendolo.hardware.image out/firmware``, which lays out
what the board's filesystem gets (docs/hardware.md, "Building and flashing")::

    main.py, pins.py                 from firmware/ (sources: main.py must be, and the pin
                                     map stays editable on the board)
    board.mpy                        firmware/board.py, the pyb hardware layer
    lib/pendolo/__init__.mpy         a stub: the board has the controllers and hardware only
    lib/pendolo/controllers/*.mpy    the supervisor and the laws (all but the CPython files)
    lib/pendolo/hardware/*.mpy       protocol, laws, firmware (the main loop), replay

:func:`flash` copies that tree with ``mpremote`` (``pendolo rig flash PORT``), after
asking a firmware already running there to hand the port back to the REPL.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from pendolo.errors import InputError

__all__ = ["BOARD_FILES", "CPYTHON_ONLY", "FIRMWARE_DIR", "FIRMWARE_SOURCES", "PACKAGE", "build",
           "compile_file", "flash", "flash_command", "image_files"]

PACKAGE = Path(__file__).resolve().parents[1]
"""The ``pendolo`` package's directory."""
FIRMWARE_DIR = PACKAGE.parents[1] / "firmware"
"""The board-only sources, ``firmware/`` at the checkout's root."""
FIRMWARE_SOURCES = ("main.py", "pins.py", "board.py")
"""What ``firmware/`` holds; ``main.py`` and ``pins.py`` are copied as sources."""
CPYTHON_ONLY = ("build.py", "gains.py")
"""The controllers' files the board does without (and every ``*_file.py``: design files)."""


def _controllers() -> tuple[str, ...]:
    names = sorted(p.name for p in (PACKAGE / "controllers").glob("*.py"))
    return tuple(n for n in names if n not in CPYTHON_ONLY and not n.endswith("_file.py"))


BOARD_FILES = {
    "controllers": _controllers(),
    "hardware": ("__init__.py", "protocol.py", "laws.py", "firmware.py", "replay.py"),
}
"""The package's files the board runs, by subpackage: the controllers' plain Python (every
law a board may run), the hardware layer's board files."""
_STUB = '"""pendolo on the board: the controllers and the hardware layer only."""\n'


def compile_file(source: Path, target: Path) -> None:
    """``mpy-cross source -o target``; an error names the file and mpy-cross's message."""
    try:
        import mpy_cross
    except ImportError:
        raise InputError("mpy-cross is needed to build the firmware: pip install mpy-cross "
                         "(in pendolo's test extra)") from None
    target.parent.mkdir(parents=True, exist_ok=True)
    proc = mpy_cross.run(str(source), "-o", str(target), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    _, err = proc.communicate(timeout=120)
    if proc.returncode != 0:
        raise InputError(f"mpy-cross failed on {source}: {' '.join(err.decode().split())}")


def image_files() -> list[tuple[Path, str]]:
    """``(source, path on the board)`` of every file of the image, ``.py`` paths for the
    ones compiled."""
    if not all((FIRMWARE_DIR / name).is_file() for name in FIRMWARE_SOURCES):
        raise InputError(f"the firmware sources are not in {FIRMWARE_DIR} (a checkout of "
                         "pendolo has them)")
    out = [(FIRMWARE_DIR / name, name) for name in FIRMWARE_SOURCES]
    for sub, names in BOARD_FILES.items():
        out += [(PACKAGE / sub / name, f"lib/pendolo/{sub}/{name}") for name in names]
    return out


def build(out: Path) -> list[Path]:
    """Lay out and compile the image in ``out`` (replaced whole); returns its files."""
    out = Path(out)
    with tempfile.TemporaryDirectory() as tmp:
        stub = Path(tmp) / "__init__.py"
        stub.write_text(_STUB, encoding="utf-8")
        files = [*image_files(), (stub, "lib/pendolo/__init__.py")]
        staging = Path(tmp) / "image"
        for source, path in files:
            if path in ("main.py", "pins.py"):
                compile_file(source, Path(tmp) / "check.mpy")     # a syntax check
                (staging / path).parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(source, staging / path)
            else:
                compile_file(source, staging / Path(path).with_suffix(".mpy"))
        if out.exists():
            shutil.rmtree(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.copytree(staging, out)
    return sorted(p for p in out.rglob("*") if p.is_file())


def flash_command(port: str, image: Path) -> list[str]:
    """The mpremote command that copies ``image`` to the board and resets it."""
    tops = sorted(p for p in image.iterdir())
    return [sys.executable, "-m", "mpremote", "connect", port, "fs", "cp", "-r",
            *[str(p) for p in tops], ":", "+", "reset"]


def flash(port: str, image: Path, *, baudrate: int) -> None:
    """Copy ``image`` to the board on ``port`` (module docstring)."""
    from pendolo.hardware import protocol as proto
    from pendolo.hardware.link import BoardLink

    if not (image / "main.py").is_file() or not (image / "board.mpy").is_file():
        raise InputError(f"no firmware image in {str(image)!r}: run make firmware first")
    with BoardLink(port, baudrate=baudrate, timeout=1.0) as link:
        try:
            ack = link.request(proto.REPL)     # a running firmware steps aside ...
        except InputError:
            ack = None                     # ... silence: none runs, the REPL has the port
        if ack is not None and not ack.ok:
            raise InputError(f"the board refused to leave for the REPL: {ack.reason}")
    done = subprocess.run(flash_command(port, image), capture_output=True, text=True,
                          check=False, timeout=300)
    if done.returncode != 0:
        text = " ".join((done.stderr or done.stdout).split())[-300:]
        raise InputError(f"mpremote could not flash {port!r} (status {done.returncode}): "
                         f"{text}")


def main(argv: list[str] | None = None) -> int:
    """``python -m pendolo.hardware.image OUT``: build the image (``make firmware``)."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m pendolo.hardware.image OUT_DIR", file=sys.stderr)
        return 2
    try:
        files = build(Path(args[0]))
    except InputError as exc:
        print(f"make firmware: error: {exc}", file=sys.stderr)
        return 2
    print(f"built {len(files)} files in {args[0]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
