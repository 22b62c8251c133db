"""``pendolo lab``: the simulated rig live in the browser, with its buttons and controllers."""

from __future__ import annotations

import argparse
import ipaddress
import sys

from pendolo.cli._common import load
from pendolo.errors import InputError

NAME = "lab"
HELP = "the rig live in the browser: START, RESET, a tap, controllers and gains (docs/lab.md)"
ORDER = 47

DEFAULT_PORT = 8642


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", type=int, default=DEFAULT_PORT, metavar="P",
                        help=f"TCP port to listen on, 0 to 65535; 0 picks a free one "
                             f"(default {DEFAULT_PORT})")
    parser.add_argument("--host", default="127.0.0.1", metavar="ADDRESS",
                        help="IP address to listen on, or localhost (default 127.0.0.1, "
                             "this machine only; 0.0.0.0 lets anyone who reaches the machine "
                             "drive the lab)")
    parser.add_argument("--no-browser", action="store_true",
                        help="do not open the page in the web browser")
    parser.add_argument("--controller", default="lqg", metavar="CTRL",
                        help="the controller the rig starts with, as a spec: cascade[:PRESET|"
                             ":FILE], lqg[:FILE], ... (docs/controllers.md); the page offers "
                             "the others (default lqg)")


def run(args: argparse.Namespace) -> int:
    try:
        import aiohttp  # noqa: F401
    except ImportError:
        raise InputError("the lab needs aiohttp: pip install 'pendolo[lab]'") from None
    from pendolo.lab.server import check_host, listen, serve
    from pendolo.lab.session import LabSession

    if not 0 <= args.port <= 65535:
        raise InputError(f"--port must be an integer from 0 to 65535 (0: any free port), "
                         f"got {args.port}")
    try:
        host = check_host(args.host)
    except InputError as exc:
        raise InputError(f"--{exc}") from None
    params = load(args)
    try:
        sock = listen(host, args.port)
    except InputError as exc:
        raise InputError(f"--{exc}") from None
    try:
        session = LabSession(params, args.controller)
    except InputError as exc:
        sock.close()
        raise InputError(f"--controller: {exc}") from None
    if not ipaddress.ip_address(host).is_loopback:
        print(f"pendolo lab: warning: listening on {host}, beyond this machine: anyone who "
              "reaches it can drive the lab", file=sys.stderr)
    serve(session, sock, open_browser=not args.no_browser)
    return 0
