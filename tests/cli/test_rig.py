"""``pendolo rig`` end to end: the virtual rig on a pseudo-terminal and the host's commands.

Every test starts ``pendolo rig virtual --link L`` as a process of its own and talks to
it through ``L`` with the real command line, as a user would with a board. No assertion
is on time: the counts (frames, lost frames, CRC errors) and the rig's state are.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from pendolo.hardware.image import build as build_image
from pendolo.identify.logs import read_rig_log

ENV = {**os.environ, "MPLBACKEND": "Agg", "PYTHONIOENCODING": "utf-8"}
START_TIMEOUT_S = 60.0


def pendolo(*argv: str, cwd: Path, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pendolo", *argv], cwd=cwd, env=ENV,
                          capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)


class Virtual:
    """A running ``pendolo rig virtual`` and its link."""

    def __init__(self, proc: subprocess.Popen[str], link: Path) -> None:
        self.proc, self.link = proc, link
        self.stderr = ""
        self.announcement = ""

    def stop(self, sig: int = signal.SIGTERM) -> int:
        self.proc.send_signal(sig)
        _, self.stderr = self.proc.communicate(timeout=30)
        return self.proc.returncode


@contextlib.contextmanager
def virtual_rig(tmp_path: Path, *extra: str) -> Iterator[Virtual]:
    link = tmp_path / "L"
    proc = subprocess.Popen([sys.executable, "-m", "pendolo", "rig", "virtual", "--link",
                             str(link), *extra], cwd=tmp_path, env=ENV, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL)
    rig = Virtual(proc, link)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()             # the announcement, once the link is there
        assert line.startswith(f"pendolo rig virtual: {link} -> /dev/"), (
            line + (proc.stderr.read() if proc.poll() is not None and proc.stderr else ""))
        assert link.is_symlink()
        rig.announcement = line
        yield rig
    finally:
        if proc.poll() is None:
            rig.stop()


def ok(result: subprocess.CompletedProcess[str]) -> str:
    assert result.returncode == 0, result.stderr
    return result.stdout


def refused(result: subprocess.CompletedProcess[str], words: str) -> None:
    assert result.returncode == 2 and result.stdout == "", result
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and words in lines[0], result.stderr


@pytest.mark.slow
def test_gains_start_and_a_5_s_log_lose_nothing_and_balance(tmp_path: Path) -> None:
    with virtual_rig(tmp_path) as rig:
        link = str(rig.link)
        ok(pendolo("rig", "set", "--port", link, "--gains", "tuned", cwd=tmp_path))
        assert ok(pendolo("rig", "send", "--port", link, "start", cwd=tmp_path)) == (
            "start: START pressed\n")
        doc = json.loads(ok(pendolo("rig", "log", "--port", link, "--duration", "5", "-o",
                                    "run.csv", "--json", cwd=tmp_path)))
        assert rig.stop() == 0
    assert not rig.link.exists() and not rig.link.is_symlink()      # the link cleaned up
    assert "lateness mean" in rig.stderr
    assert (doc["lost_frames"], doc["crc_errors"], doc["framing_errors"]) == (0, 0, 0)
    assert abs(doc["rate_hz"] - 200.0) < 0.01 and doc["T_s"] == 0.005   # of the board's clock
    assert doc["telemetry_frames"] >= 500 and doc["law"] == "cascade"     # 1000 when idle
    final = doc["final"]
    assert final["mode"] == "RUN" and final["fault"] is None
    log = read_rig_log(tmp_path / "run.csv")                     # what pendolo identify reads
    assert len(log) == doc["telemetry_frames"]
    t = log.t
    assert (np.diff(t) > 0).all()
    last_second = log.phi_ticks[t >= t[-1] - 1.0]
    assert abs(last_second).max() <= 3                           # the rod up, in RUN
    rows = (tmp_path / "run.csv").read_text().splitlines()
    assert rows[2].startswith("t,k,duty,bridge,x_ticks,phi_ticks,mode,fault")
    assert rows[-1].split(",")[6] == "RUN"


@pytest.mark.slow
def test_refusals_busy_ports_stop_and_the_dump(tmp_path: Path) -> None:
    with virtual_rig(tmp_path, "--controller", "lqg") as rig:
        booted = time.monotonic()
        link = str(rig.link)
        ok(pendolo("rig", "send", "--port", link, "start", cwd=tmp_path))
        time.sleep(0.5)
        refused(pendolo("rig", "set", "--port", link, "--gains", "practical", cwd=tmp_path),
                "the board refused LAW: the law cannot change in RUN: RESET first")
        refused(pendolo("rig", "set", "--port", link, "--ts", "0.01", cwd=tmp_path),
                "the board refused PERIOD: T_s cannot change in RUN: RESET first")
        monitor = subprocess.Popen([sys.executable, "-m", "pendolo", "rig", "monitor",
                                    "--port", link, "--duration", "3"], cwd=tmp_path,
                                   env=ENV, text=True, stdout=subprocess.PIPE,
                                   stderr=subprocess.PIPE)
        assert monitor.stdout is not None
        first = monitor.stdout.readline()          # the monitor has the port now
        refused(pendolo("rig", "send", "--port", link, "stop", cwd=tmp_path),
                f"--port {link!r}: the port is busy (another program has it open)")
        rest, err = monitor.communicate(timeout=60)
        assert monitor.returncode == 0, err
        lines = [first, *rest.splitlines()]
        assert all(" RUN " in line for line in lines[:-1]) and len(lines) >= 5
        assert "x_hat_m" in lines[0] and lines[-1].endswith(", 0 lost, 0 CRC errors")
        ok(pendolo("rig", "send", "--port", link, "stop", cwd=tmp_path))
        refused(pendolo("rig", "send", "--port", link, "start", cwd=tmp_path),
                "the board refused START: STOP is latched: RESET first")
        ok(pendolo("rig", "send", "--port", link, "reset", cwd=tmp_path))
        (tmp_path / "g.toml").write_text('preset = "tuned"\nkp_x = -0.0008\n')
        assert ok(pendolo("rig", "set", "--port", link, "--gains", "g.toml", cwd=tmp_path)) == (
            "law: cascade loaded from 11 floats\n")
        # the log holds the board's last 1024 samples (5.12 s at 5 ms) since it booted: a
        # quick machine gets here sooner, so wait for a full log
        time.sleep(max(0.0, 1024 * 0.005 + 0.5 - (time.monotonic() - booted)))
        doc = json.loads(ok(pendolo("rig", "log", "--port", link, "--dump", "-o", "dump.csv",
                                    "--json", cwd=tmp_path)))
        assert doc["records"] == 1024 and doc["law"] == "cascade"
        dump = read_rig_log(tmp_path / "dump.csv")
        assert len(dump) == 1024 and (dump.duty == 0.0).sum() >= 1
        build_image(tmp_path / "fw")
        refused(pendolo("rig", "flash", link, "--image", "fw", cwd=tmp_path),
                "the board refused to leave for the REPL: this board has no REPL to leave for")
        assert rig.stop(signal.SIGINT) == 0
    assert not rig.link.is_symlink()


@pytest.mark.slow
def test_a_minute_at_the_full_telemetry_rate_loses_no_frame(tmp_path: Path) -> None:
    # the soak: 12000 frames through the pseudo-terminal, the machine as loaded as it is
    with virtual_rig(tmp_path, "--noise", "0.3") as rig:
        link = str(rig.link)
        ok(pendolo("rig", "send", "--port", link, "start", cwd=tmp_path))
        doc = json.loads(ok(pendolo("rig", "log", "--port", link, "--duration", "60",
                                    "--json", cwd=tmp_path, timeout=180)))
        assert rig.stop() == 0
    assert (doc["lost_frames"], doc["crc_errors"], doc["framing_errors"],
            doc["malformed"]) == (0, 0, 0, 0)
    assert doc["telemetry_frames"] >= 6000 and abs(doc["rate_hz"] - 200.0) < 0.01
    assert doc["final"]["mode"] == "RUN"
    summary = rig.stderr.strip().splitlines()[-1]
    assert "0 frames dropped for a slow client" in summary
    print(f"soak: {doc['telemetry_frames']} frames in {doc['wall_s']:.1f} s, "
          f"{doc['lost_frames']} lost, {doc['crc_errors']} CRC errors; {summary}")


def rows(path: Path) -> list[dict[str, str]]:
    """A rig log's rows, by column (its comment lines skipped)."""
    lines = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    header = lines[0].split(",")
    return [dict(zip(header, line.split(","), strict=True)) for line in lines[1:]]


def idle_pose(link: str, tmp_path: Path) -> tuple[str, int, int, float]:
    """A short log of a board left alone: its law, the raw counts, the last time."""
    doc = json.loads(ok(pendolo("rig", "log", "--port", link, "--duration", "0.3", "--json",
                                cwd=tmp_path)))
    final = doc["final"]
    assert final["mode"] == "IDLE" and final["duty"] == 0.0
    return doc["law"], final["x_ticks"], final["phi_ticks"], final["t"]


@pytest.mark.slow
def test_a_swingup_starts_hanging_and_balances_within_15_s(tmp_path: Path) -> None:
    # the raw rod count is 0 upright and -1000 hanging (half a turn of 2000 ticks)
    with virtual_rig(tmp_path, "--controller", "swingup") as rig:
        link = str(rig.link)
        assert "law swingup" in rig.announcement and "the rod hanging at rest" in rig.announcement
        law, x, phi, t_idle = idle_pose(link, tmp_path)
        assert (law, x, phi) == ("swingup", 0, -1000)
        ok(pendolo("rig", "send", "--port", link, "start", cwd=tmp_path))
        doc = json.loads(ok(pendolo("rig", "log", "--port", link, "--duration", "15", "-o",
                                    "swing.csv", "--json", cwd=tmp_path)))
        assert (doc["lost_frames"], doc["crc_errors"], doc["framing_errors"]) == (0, 0, 0)
        run = rows(tmp_path / "swing.csv")
        modes = [r["mode"] for r in run]
        assert {"SWING_UP", "CATCH", "BALANCE"} <= set(modes) and modes[-1] == "BALANCE"
        t_balance = float(run[modes.index("BALANCE")]["t"])
        assert t_balance - t_idle <= 15.0           # of the board's clock, START in between
        upright = [abs((int(r["phi_ticks"]) + 1000) % 2000 - 1000) for r in run[-200:]]
        assert max(upright) <= 3                    # the last second: up, half a turn round
        # RESET hangs it again; the law changed outside RUN puts the rod where it starts
        ok(pendolo("rig", "send", "--port", link, "reset", cwd=tmp_path))
        assert idle_pose(link, tmp_path)[:3] == ("swingup", 0, -1000)
        ok(pendolo("rig", "set", "--port", link, "--gains", "tuned", cwd=tmp_path))
        assert idle_pose(link, tmp_path)[:3] == ("cascade", 0, 0)
        assert ok(pendolo("rig", "set", "--port", link, "--controller", "swingup",
                          cwd=tmp_path)) == "law: swingup loaded from 89 floats\n"
        assert idle_pose(link, tmp_path)[:3] == ("swingup", 0, -1000)
        assert rig.stop() == 0
    print(f"swing-up: BALANCE {t_balance - t_idle:.2f} s of the board's clock after the "
          f"idle log (START between), {doc['telemetry_frames']} frames")


def test_the_link_never_replaces_what_is_not_an_earlier_runs_link(tmp_path: Path) -> None:
    # a user's own symbolic link stays; a place no link can be made is one line, exit 2
    (tmp_path / "notes.txt").write_text("mine\n")
    (tmp_path / "mine").symlink_to(tmp_path / "notes.txt")
    refused(pendolo("rig", "virtual", "--duration", "0.5", "--link", "mine", cwd=tmp_path),
            "--link 'mine' is a symbolic link to")
    assert (tmp_path / "mine").read_text() == "mine\n"
    refused(pendolo("rig", "virtual", "--duration", "0.5", "--link", "/proc/pendolo-link",
                    cwd=tmp_path), "--link: cannot make '/proc/pendolo-link' a link")


def test_a_board_that_goes_away_mid_log_keeps_what_arrived(tmp_path: Path) -> None:
    # the virtual rig stops after 2 s (a cable pulled): the log says so in one line and
    # keeps the frames that came before, as a CSV of its own
    with virtual_rig(tmp_path, "--duration", "2") as rig:
        result = pendolo("rig", "log", "--port", str(rig.link), "--duration", "20", "-o",
                         "part.csv", "--timeout", "1", cwd=tmp_path)
    refused(result, "the board went away after")
    assert "wrote part.csv with what arrived" in result.stderr
    kept = rows(tmp_path / "part.csv")
    assert len(kept) > 50                     # 200 frames/s for the last second or more
