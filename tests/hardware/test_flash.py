"""``pendolo rig flash`` through mpremote, to a board whose raw REPL is faked (fake_repl.py)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from pendolo.hardware import protocol as proto
from pendolo.hardware.image import build

from .fake_repl import FakeBoard


def test_the_repl_request_is_harmless_to_a_repl() -> None:
    # pendolo rig flash first asks a running firmware to leave; a board already at its REPL
    # reads the frame as keys: Ctrl-A and Ctrl-C are harmless there, Ctrl-B (friendly REPL),
    # Ctrl-D (soft reset: main.py would take the port) and Ctrl-E (paste mode) are not
    frame = proto.encode_frame(proto.REPL, 0)
    assert not set(frame[:-1]) & {0x02, 0x04, 0x05}


@pytest.mark.slow
def test_flash_copies_the_image_where_main_finds_it_and_resets(tmp_path: Path) -> None:
    image = tmp_path / "fw"
    files = build(image)
    root = tmp_path / "flash"
    root.mkdir()
    board = FakeBoard(root)
    board.start()
    try:
        done = subprocess.run([sys.executable, "-m", "pendolo", "rig", "flash", board.device,
                               "--image", str(image)], capture_output=True, text=True,
                              timeout=180, env={**os.environ, "MPLBACKEND": "Agg"},
                              stdin=subprocess.DEVNULL)
    finally:
        board.close()
    assert done.returncode == 0, done.stderr
    assert done.stdout == f"flashed {image} to {board.device}; the board was reset\n"
    for path in files:
        copied = root / path.relative_to(image)
        assert copied.read_bytes() == path.read_bytes(), path
    assert {str(p.relative_to(root)) for p in root.rglob("*") if p.is_file()} == {
        str(p.relative_to(image)) for p in files}
    assert board.resets == 1
