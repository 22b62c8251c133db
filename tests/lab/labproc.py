"""A lab server as the user starts it: ``python -m pendolo lab --no-browser --port P``."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

READY_S = 120.0      # the first start imports and compiles; generous on a loaded machine
ENV = {**os.environ, "MPLBACKEND": "Agg", "PYTHONUNBUFFERED": "1", "PYTHONIOENCODING": "utf-8"}


def free_port() -> int:
    """A TCP port nobody listens on now (the OS's choice)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class LabProcess:
    """A running ``pendolo lab``: its address, its output files, its state over HTTP."""

    def __init__(self, workdir: Path, *args: str) -> None:
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}/"
        self.stdout_path, self.stderr_path = workdir / "lab.out", workdir / "lab.err"
        with self.stdout_path.open("wb") as out, self.stderr_path.open("wb") as err:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "pendolo", "lab", "--no-browser", "--port",
                 str(self.port), *args], cwd=workdir, stdout=out, stderr=err,
                stdin=subprocess.DEVNULL, env=ENV)
        self._wait_ready()

    def _wait_ready(self) -> None:
        deadline = time.monotonic() + READY_S
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"pendolo lab exited with {self.proc.returncode}: "
                                   f"{self.stderr()}")
            try:
                self.state()
                return
            except (OSError, urllib.error.URLError):
                time.sleep(0.2)
        self.stop()
        raise RuntimeError(f"pendolo lab did not answer within {READY_S:g} s: {self.stderr()}")

    def state(self) -> dict[str, Any]:
        """``GET /api/state``: what the server itself uses (controller, gains, mode, t)."""
        with urllib.request.urlopen(self.url + "api/state", timeout=10) as reply:
            doc: dict[str, Any] = json.load(reply)
        return doc

    def wait_state(self, predicate: Any, timeout: float = 60.0) -> dict[str, Any]:
        """Poll ``/api/state`` until ``predicate(state)`` holds; the last state."""
        deadline = time.monotonic() + timeout
        while True:
            doc = self.state()
            if predicate(doc):
                return doc
            if time.monotonic() > deadline:
                raise AssertionError(f"the server's state never got there: {doc}")
            time.sleep(0.05)

    def stdout(self) -> str:
        return self.stdout_path.read_text(encoding="utf-8", errors="replace")

    def stderr(self) -> str:
        return self.stderr_path.read_text(encoding="utf-8", errors="replace")

    def stop(self) -> int:
        """SIGTERM, as a service manager stops it; the exit status."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode
