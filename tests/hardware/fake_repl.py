"""A MicroPython board's raw REPL, faked on a pseudo-terminal, for ``pendolo rig flash``.

:class:`FakeBoard` answers what mpremote says on a serial port (Ctrl-A raw REPL, Ctrl-D
soft reset, the raw-paste request, code ended by Ctrl-D) and runs the code it is sent under
CPython with ``os``, ``open``, ``time`` and ``machine`` of its own: the files land under
``root`` (the board's ``/flash``), ``machine.reset()`` is counted. Enough of a board to
check that the flash copies the image where ``main.py`` finds it; not a MicroPython.
"""

from __future__ import annotations

import builtins
import contextlib
import errno
import io
import os
import threading
import traceback
import tty
import types
from pathlib import Path
from typing import Any

RAW_BANNER = b"raw REPL; CTRL-B to exit\r\n>"


class FakeBoard(threading.Thread):
    """The raw REPL of a board whose filesystem is ``root``, on a new pseudo-terminal."""

    def __init__(self, root: Path) -> None:
        super().__init__(daemon=True)
        self.root = root
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.device = os.ttyname(self.slave)
        self.resets = 0
        self.executed: list[str] = []
        self.raw = False
        self.code = bytearray()
        self.stopping = False
        self.namespace: dict[str, Any] = {"__builtins__": self._builtins()}

    # ---------------------------------------------------------------- the board's modules

    def _path(self, path: str) -> Path:
        return self.root / path.lstrip("/").removeprefix("flash/").lstrip("/")

    def _builtins(self) -> dict[str, Any]:
        board = self
        fake_os = types.SimpleNamespace(
            stat=lambda p: _stat(board._path(p)),
            mkdir=lambda p: board._path(p).mkdir(),
            remove=lambda p: board._path(p).unlink(),
            ilistdir=lambda p="": [(e.name, 0x4000 if e.is_dir() else 0x8000, 0, 0)
                                   for e in sorted(board._path(p).iterdir())])
        fake_time = types.SimpleNamespace(sleep_ms=lambda ms: None)

        def reset() -> None:
            board.resets += 1

        modules = {"os": fake_os, "time": fake_time,
                   "machine": types.SimpleNamespace(reset=reset)}

        def fake_import(name: str, *args: Any, **kwargs: Any) -> Any:
            if name not in modules:
                raise ImportError(f"no module named {name!r}")
            return modules[name]

        def fake_open(path: str, mode: str = "r") -> Any:
            return open(board._path(path), mode)         # the code sent closes it

        return {**vars(builtins), "__import__": fake_import, "open": fake_open}

    # ---------------------------------------------------------------- the REPL

    def run(self) -> None:
        while not self.stopping:
            try:
                data = os.read(self.master, 4096)
            except OSError:
                return
            for byte in data:
                self._byte(byte)

    def _write(self, data: bytes) -> None:
        os.write(self.master, data)

    def _byte(self, byte: int) -> None:
        if not self.raw:
            if byte == 0x01:                          # Ctrl-A: the raw REPL
                self.raw = True
                self.code.clear()
                self._write(b"\r\n" + RAW_BANNER)
            return                                    # the friendly REPL ignores the rest
        if byte == 0x02:                              # Ctrl-B: back to friendly
            self.raw = False
            self._write(b"\r\nMicroPython (fake)\r\n>>> ")
        elif byte == 0x03:
            self.code.clear()
        elif byte == 0x01:
            self.code.clear()
            self._write(b"\r\n" + RAW_BANNER)
        elif byte == 0x04:
            self._run_code()
        else:
            self.code.append(byte)
            if self.code == b"\x05A\x01":             # raw paste: not offered
                self.code.clear()
                self._write(b"R\x00")

    def _run_code(self) -> None:
        code = bytes(self.code).decode()
        self.code.clear()
        if not code:                                  # Ctrl-D alone: soft reset
            self.namespace = {"__builtins__": self._builtins()}
            self._write(b"OK\r\nsoft reboot\r\n" + RAW_BANNER[:-1])
            self._write(b">")
            return
        self.executed.append(code)
        out, err = io.StringIO(), ""
        try:
            with contextlib.redirect_stdout(out):
                exec(code, self.namespace)
        except OSError as exc:                        # as MicroPython prints it
            name = errno.errorcode.get(exc.errno or 0, str(exc.errno))
            err = f"Traceback (most recent call last):\nOSError: [Errno {exc.errno}] {name}\n"
        except Exception:
            err = traceback.format_exc()
        self._write(b"OK" + out.getvalue().encode() + b"\x04" + err.encode() + b"\x04>")

    def close(self) -> None:
        self.stopping = True
        for fd in (self.slave, self.master):
            with contextlib.suppress(OSError):
                os.close(fd)


def _stat(path: Path) -> tuple[int, ...]:
    st = path.stat()                                  # FileNotFoundError -> OSError: ENOENT
    mode = 0x4000 if path.is_dir() else 0x8000
    return (mode, 0, 0, 0, 0, 0, st.st_size, 0, 0, 0)
