"""``pendolo lab`` as a user starts it: the address it prints, the page it serves, the
browser it opens, the signal that stops it. (Its mistakes are in ``cases_lab.py``.)"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

ENV = {**os.environ, "MPLBACKEND": "Agg", "PYTHONUNBUFFERED": "1", "PYTHONIOENCODING": "utf-8"}
READY_S = 120.0
URL = re.compile(r"^pendolo lab: the rig at (http://127\.0\.0\.1:(\d+)/) \(controller (\S+);")


def start(tmp_path: Path, *args: str, env: dict[str, str] | None = None
          ) -> tuple[subprocess.Popen[bytes], str, str]:
    """Start ``pendolo lab ARGS``; wait for its first line; the process, URL, controller."""
    with (tmp_path / "out.txt").open("wb") as out:
        proc = subprocess.Popen([sys.executable, "-m", "pendolo", "lab", *args], cwd=tmp_path,
                                stdout=out, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
                                env=env or ENV)
    text = ""
    deadline = time.monotonic() + READY_S
    while time.monotonic() < deadline:
        text = (tmp_path / "out.txt").read_text()
        match = URL.match(text)
        if match:
            return proc, match.group(1), match.group(3)
        if proc.poll() is not None:
            break
        time.sleep(0.1)
    proc.kill()
    _, err = proc.communicate()
    pytest.fail(f"pendolo lab gave no address: {text!r} {err.decode()!r}")


def stop(proc: subprocess.Popen[bytes], sig: int = signal.SIGTERM) -> tuple[int, str]:
    proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        pytest.fail("pendolo lab did not stop on a signal")
    return proc.returncode, err.decode()


def test_it_serves_the_page_on_a_free_port_and_stops_on_sigterm(tmp_path: Path) -> None:
    proc, url, controller = start(tmp_path, "--no-browser", "--port", "0")
    try:
        assert controller == "lqg"                                  # the default
        with urllib.request.urlopen(url, timeout=10) as reply:
            html = reply.read().decode()
        assert 'data-testid="start"' in html and "<canvas" in html
    finally:
        status, err = stop(proc)
    assert status == 0 and err == ""
    assert list(tmp_path.iterdir()) == [tmp_path / "out.txt"]       # it wrote nothing


def test_it_opens_the_browser_unless_told_not_to(tmp_path: Path) -> None:
    opened = tmp_path / "opened.txt"
    fake = tmp_path / "fake-browser"
    fake.write_text(f"#!/bin/sh\necho \"$1\" > {opened}\n")
    fake.chmod(0o755)
    proc, url, controller = start(tmp_path, "--port", "0", "--controller", "cascade:tuned",
                                  env={**ENV, "BROWSER": f"{fake} %s"})
    try:
        assert controller == "cascade:tuned"
        deadline = time.monotonic() + 30
        while not opened.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert opened.read_text().strip() == url
        with urllib.request.urlopen(url + "api/state", timeout=10) as reply:
            assert b'"controller": "cascade:tuned"' in reply.read()
    finally:
        status, err = stop(proc, signal.SIGINT)                      # Ctrl-C: a normal stop
    assert status == 0 and err == ""


def test_listening_beyond_the_loopback_warns(tmp_path: Path) -> None:
    proc, url, _ = start(tmp_path, "--no-browser", "--port", "0", "--host", "0.0.0.0")
    try:
        with urllib.request.urlopen(url + "api/state", timeout=10) as reply:
            assert reply.status == 200
    finally:
        status, err = stop(proc)
    assert status == 0
    assert err.splitlines() == ["pendolo lab: warning: listening on 0.0.0.0, beyond this "
                                "machine: anyone who reaches it can drive the lab"]
