"""The virtual rig: the firmware's loop on the simulated rig, in real time, on a serial port.

:func:`run_virtual` opens a pseudo-terminal (``os.openpty``), puts it in raw mode, links
``path`` to its device, and runs :class:`~pendolo.hardware.firmware.Firmware` on
:class:`~pendolo.hardware.simulated.SimulatedHardware` with :class:`RealTimeClock`, so
that any serial client (pyserial, ``pendolo rig ...``, a terminal) opens ``path`` as if
it were the board, until SIGINT or SIGTERM; then it removes the link.

Timing on a loaded computer. The ticks are on a fixed grid, ``t0 + k T_s``; a sample
that starts late runs at once, and so do the next ones until the loop is back on the
grid: no sample is skipped and every telemetry frame is sent, only later
(:class:`RealTimeClock` measures how late). Behind by more than ``max_behind_s`` (the
process was stopped, say) the grid is moved instead, and the slip counted. The frames go
into the pseudo-terminal as fast as the client reads them; what it cannot take yet waits
in a queue of at most ``QUEUE_BYTES`` (a client that is gone loses the oldest frames, and
the board does not notice).
"""

from __future__ import annotations

import collections
import contextlib
import errno
import os
import signal
import sys
import time
import tty
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any

from pendolo.errors import InputError

__all__ = ["QUEUE_BYTES", "Lateness", "PtyLink", "RealTimeClock", "run_virtual"]

QUEUE_BYTES = 1 << 20
"""Most bytes of frames kept for a client that reads slowly (about 3 minutes of
telemetry at 200 frames/s)."""


@dataclass
class Lateness:
    """How late the loop's samples started [s], against their grid times."""

    samples: int = 0
    late: int = 0
    """Samples that started more than one period late (run to catch up)."""
    max_s: float = 0.0
    total_s: float = 0.0
    slips: int = 0
    """Times the grid was moved because the loop was too far behind."""

    def summary(self, T_s: float) -> str:
        mean = self.total_s / self.samples if self.samples else 0.0
        return (f"{self.samples} samples at T_s = {1e3 * T_s:g} ms; lateness mean "
                f"{1e3 * mean:.3f} ms, max {1e3 * self.max_s:.2f} ms; {self.late} samples "
                f"more than a period late (caught up), {self.slips} slips")


@dataclass
class RealTimeClock:
    """Ticks on the grid ``t0 + k T_s`` of the monotonic clock (module docstring)."""

    T_s: float
    max_behind_s: float = 1.0
    lateness: Lateness = field(default_factory=Lateness)
    stopped: bool = False

    def __post_init__(self) -> None:
        self._t0: float | None = None
        self._k = 0

    def wait(self) -> int:
        if self.stopped:
            return 0
        now = time.monotonic()
        if self._t0 is None:
            self._t0, self._k = now, 0
            return 1
        self._k += 1
        due = self._t0 + self._k * self.T_s
        if now < due:
            time.sleep(due - now)
            now = time.monotonic()
        late = max(0.0, now - due)
        lat = self.lateness
        lat.samples += 1
        lat.total_s += late
        lat.max_s = max(lat.max_s, late)
        if late > self.T_s:
            lat.late += 1
        if late > self.max_behind_s:
            lat.slips += 1
            self._t0, self._k = now, 0
        return 0 if self.stopped else 1

    def set_period(self, T_s: float) -> None:
        self.T_s = T_s
        self._t0 = None

    def stop(self) -> None:
        self.stopped = True


class PtyLink:
    """The master side of a pseudo-terminal as the board's serial link.

    The slave is kept open here (so that a client closing it does not end the link) and
    set to raw mode: no echo, no line editing, bytes as they are.
    """

    def __init__(self, queue_bytes: int = QUEUE_BYTES) -> None:
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        os.set_blocking(self.master, False)
        self.device = os.ttyname(self.slave)
        self.queue: collections.deque[bytes] = collections.deque()
        self.queued = 0
        self.queue_bytes = queue_bytes
        self.dropped = 0
        self._head = b""

    def receive(self) -> bytes:
        self.flush()
        chunks = []
        while True:
            try:
                chunk = os.read(self.master, 65536)
            except (BlockingIOError, InterruptedError):
                break
            except OSError as exc:         # EIO: no slave open (not while we hold it)
                if exc.errno == errno.EIO:
                    break
                raise
            if not chunk:
                break
            chunks.append(chunk)
        return b"".join(chunks)

    def transmit(self, data: bytes) -> None:
        self.queue.append(bytes(data))
        self.queued += len(data)
        while self.queued > self.queue_bytes:
            self.queued -= len(self.queue.popleft())
            self.dropped += 1
        self.flush()

    def flush(self) -> None:
        """Write what the pseudo-terminal takes now."""
        while self.queue:
            head = self.queue[0]
            try:
                n = os.write(self.master, head)
            except (BlockingIOError, InterruptedError):
                return
            self.queued -= n
            if n < len(head):
                self.queue[0] = head[n:]
                return
            self.queue.popleft()

    def close(self) -> None:
        for fd in (self.master, self.slave):
            with contextlib.suppress(OSError):
                os.close(fd)


PTY_PREFIXES = ("/dev/pts/", "/dev/ttys")
"""Where pseudo-terminals live (Linux, macOS): a link to one is a virtual rig's."""


def _check_link_path(path: Path) -> None:
    if path.is_dir():
        raise InputError(f"--link {str(path)!r} is a directory; name the link to create")
    if path.exists() and not path.is_symlink():
        raise InputError(f"--link {str(path)!r} exists and is not a symbolic link; name a "
                         "new path")
    if path.is_symlink() and not os.readlink(path).startswith(PTY_PREFIXES):
        raise InputError(f"--link {str(path)!r} is a symbolic link to {os.readlink(path)!r}, "
                         "not to the pseudo-terminal of an earlier run; name a new path")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"--link: directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise InputError(f"--link: cannot create files in directory {str(parent)!r}")


def _warm_up(params: Any) -> None:
    """Step a released rig once, so that its kernel is compiled before the clock runs."""
    from pendolo.hardware.simulated import SimulatedHardware

    hw = SimulatedHardware(params)
    hw.press(start=True)
    for _ in range(3):
        hw.wait()


def run_virtual(firmware_args: dict[str, Any], params: Any, path: str | Path | None, *,
                tilt_deg: float = 2.0, seed: int = 0, noise: float = 0.0,
                duration: float | None = None, announce: Any = None) -> Lateness:
    """Run the virtual rig until SIGINT or SIGTERM (or ``duration`` seconds).

    ``firmware_args`` are :class:`~pendolo.hardware.firmware.Firmware`'s keyword
    arguments (the law to boot with); ``path`` the symbolic link to make to the
    pseudo-terminal (``None``: none). ``announce(device)`` is called once it is ready.
    Returns the lateness of the loop's samples.
    """
    from pendolo.hardware.firmware import Firmware
    from pendolo.hardware.simulated import SimulatedHardware, rig_config

    link_path = None if path is None else Path(path)
    if link_path is not None:
        _check_link_path(link_path)
    T_s = params.timing.T_s
    _warm_up(params)
    clock = RealTimeClock(T_s)
    link = PtyLink()
    hw = SimulatedHardware(params, link=link, clock=clock, tilt_deg=tilt_deg, seed=seed,
                           noise=noise)
    firmware = Firmware(hw, rig_config(params), **firmware_args)
    made = False
    previous = {}

    def stop(signum: int, frame: FrameType | None) -> None:
        clock.stop()

    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, stop)
        if link_path is not None:
            try:
                if link_path.is_symlink():
                    link_path.unlink()          # a stale link of an earlier run
                link_path.symlink_to(link.device)
            except OSError as exc:
                raise InputError(f"--link: cannot make {str(link_path)!r} a link to "
                                 f"{link.device} ({exc.strerror})") from None
            made = True
        if announce is not None:
            announce(link.device)
        if duration is not None:
            signal.setitimer(signal.ITIMER_REAL, duration)
            previous[signal.SIGALRM] = signal.signal(signal.SIGALRM, stop)
        firmware.run()
    finally:
        if signal.SIGALRM in previous:
            signal.setitimer(signal.ITIMER_REAL, 0)
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if made and link_path is not None:
            with contextlib.suppress(OSError):
                link_path.unlink()
        link.close()
    print(f"pendolo rig virtual: {clock.lateness.summary(clock.T_s)}; "
          f"{link.dropped} frames dropped for a slow client", file=sys.stderr)
    return clock.lateness
