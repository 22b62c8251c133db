"""``pendolo lab``'s mistakes: a port in use, a bad host or port, a bad controller.

Each is caught before the server serves (and before the slow start of the rig where it can
be), so the command exits at once with one line. The port in use is one this module holds
open for the whole run.
"""

from __future__ import annotations

import atexit
import socket

from .cases import Case, case

_BUSY = socket.socket()
_BUSY.bind(("127.0.0.1", 0))
_BUSY.listen(1)
atexit.register(_BUSY.close)
BUSY_PORT = int(_BUSY.getsockname()[1])

LAB = ("lab", "--no-browser")
ANY_PORT = ("--port", "0")       # the controller cases must not meet a port in use

CASES: list[Case] = [
    case(*LAB, "--port", str(BUSY_PORT),
         expect=(f"--port {BUSY_PORT} is in use on 127.0.0.1", "choose another --port")),
    case(*LAB, "--port", str(BUSY_PORT), "--host", "localhost",
         expect=f"--port {BUSY_PORT} is in use"),
    case(*LAB, "--port", "70000", expect="--port must be an integer from 0 to 65535 (0: any "
                                         "free port), got 70000"),
    case(*LAB, "--port", "-1", expect="--port must be an integer from 0 to 65535"),
    case(*LAB, "--port", "http", expect=("argument --port", "invalid int value: 'http'")),
    case(*LAB, "--host", "example.com", expect=("--host must be an IP address of this machine",
                                                "'example.com'")),
    case(*LAB, "--host", "300.1.2.3", expect="--host must be an IP address"),
    case(*LAB, "--host", "", expect="--host must be an IP address"),
    case(*LAB, "--host", "192.0.2.1", *ANY_PORT,
         expect="--host 192.0.2.1 is not an address of this machine"),
    case(*LAB, "--controller", "pid", *ANY_PORT, expect=("--controller", "unknown law 'pid'")),
    case(*LAB, "--controller", "cascade:fast", *ANY_PORT,
         expect=("--controller", "gains must be a preset", "'fast'")),
    case(*LAB, "--controller", "cascade:", *ANY_PORT, expect="nothing after ':'"),
    case(*LAB, "--controller", "lqg:absent.toml", *ANY_PORT,
         expect=("--controller", "absent.toml")),
    case(*LAB, "--controller", "cascade:g.toml", *ANY_PORT,
         files={"g.toml": 'preset = "tuned"\nkp_x = "big"\n'},
         expect=("g.toml", "kp_x must be a number", "'big'")),
    case(*LAB, "--params", "bad.toml", *ANY_PORT, files={"bad.toml": "[cartpole]\nM = -1\n"},
         expect=("bad.toml", "cartpole.M must be >= 0.01 kg")),
    case(*LAB, "--speed", "2", expect="unrecognized arguments: --speed 2"),
]
