"""The lab's web server: the page, its WebSocket and the clock that runs the rig (aiohttp).

One process, one rig (:class:`~pendolo.lab.session.LabSession`), one asyncio loop. Every
frame (:data:`FRAME_S`, 40 a second) the clock runs the samples due since the last one
(:class:`~pendolo.lab.clock.Pacer`: real time times a speed factor, late frames made up)
and sends them to every page in one ``state`` message. The pages send commands
(:mod:`pendolo.lab.protocol`); the server answers a mistake with an ``error`` message to
that page alone and goes on.

Several tabs: the first page that connects drives the lab, the others watch the same rig
(every message reaches them, their commands are refused with an ``error``); when the
driving page goes, the longest-connected watcher drives.

Safety: the server listens on the loopback unless told otherwise; it answers only requests
whose ``Host`` is an IP address or ``localhost`` (a page on another site reaching it under
a name of its own, DNS rebinding, is refused) and WebSocket handshakes from its own pages
(the ``Origin`` must be the server's). The page loads nothing from elsewhere (its Content
Security Policy says so). docs/lab.md describes all of it.
"""

from __future__ import annotations

import asyncio
import contextlib
import errno
import ipaddress
import json
import math
import signal
import socket
import sys
import threading
import traceback
import webbrowser
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

from aiohttp import WSCloseCode, WSMsgType, web

from pendolo import __version__
from pendolo.errors import InputError, SimulationError
from pendolo.lab.clock import SPEED_MAX, SPEED_MIN, Pacer
from pendolo.lab.protocol import MAX_MESSAGE_CHARS, Message, ProtocolError, parse_message
from pendolo.lab.session import GAIN_KEYS, GAIN_RANGES, IMPULSE_MAX, LabSession, Sample
from pendolo.viz.animation import CART_HEIGHT, CART_WIDTH

__all__ = ["FRAME_S", "STATIC", "LabServer", "check_host", "listen", "serve", "url_of"]

STATIC = Path(__file__).parent / "static"
"""The page: ``index.html``, ``lab.css``, ``lab.js``."""

FRAME_S = 0.025
"""Time between two state messages [s] (40 a second; 5 samples each at 5 ms)."""

QUEUE_LIMIT = 400
"""Messages waiting for one page (10 s of frames) before it counts as gone."""

HEADERS = {
    "Content-Security-Policy": "default-src 'self'; img-src 'self' data:; "
                               "connect-src 'self'; frame-ancestors 'none'; base-uri 'none'",
    "X-Content-Type-Options": "nosniff",
    "Cache-Control": "no-store",
    "Referrer-Policy": "no-referrer",
}
"""Sent with every answer: nothing from elsewhere, no framing, no caching."""

WATCHING = ("this tab is watching: the lab is driven from the tab opened first; close that "
            "tab to drive from this one")


def check_host(host: str) -> str:
    """The address to listen on for ``--host``: an IP address, or ``localhost``
    (127.0.0.1). Names are not looked up.

    Examples
    --------
    >>> check_host("localhost"), check_host("::1")
    ('127.0.0.1', '::1')
    """
    if host == "localhost":
        return "127.0.0.1"
    try:
        return str(ipaddress.ip_address(host))
    except ValueError:
        raise InputError(f"host must be an IP address of this machine (such as 127.0.0.1, "
                         f"::1 or 0.0.0.0) or localhost, got {host!r}") from None


def listen(host: str, port: int) -> socket.socket:
    """A socket listening on ``host``:``port`` (0: any free port); ``InputError`` in one
    line when the port is taken or the address is not this machine's."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)   # not a live listener's
        sock.bind((host, port))
        sock.listen(64)
    except OSError as exc:
        sock.close()
        reason = exc.strerror or str(exc)
        if exc.errno == errno.EADDRINUSE:
            raise InputError(f"port {port} is in use on {host} ({reason}): another program "
                             "listens there; choose another --port, or 0 for any free one"
                             ) from None
        if exc.errno == errno.EADDRNOTAVAIL:
            raise InputError(f"host {host} is not an address of this machine ({reason})"
                             ) from None
        if exc.errno == errno.EACCES:
            raise InputError(f"port {port} on {host}: not allowed to listen there ({reason}; "
                             "ports below 1024 need privileges)") from None
        raise InputError(f"host {host} port {port}: cannot listen there ({reason})") from None
    sock.setblocking(False)
    return sock


def url_of(sock: socket.socket) -> str:
    """The page's address for a listening socket (the loopback for a wildcard address)."""
    host, port = sock.getsockname()[:2]
    ip = ipaddress.ip_address(host)
    if ip.is_unspecified:
        ip = ipaddress.ip_address("::1" if ip.version == 6 else "127.0.0.1")
    shown = f"[{ip}]" if ip.version == 6 else str(ip)
    return f"http://{shown}:{port}/"


def _local_name(host_header: str) -> bool:
    """Whether a ``Host`` header names the server by address or as ``localhost``."""
    name = host_header.strip()
    if name.startswith("["):
        name = name[1:].partition("]")[0]
    elif name.count(":") == 1:
        name = name.partition(":")[0]
    if name.lower() == "localhost":
        return True
    try:
        ipaddress.ip_address(name)
    except ValueError:
        return False
    return True


def _rounded(sample: Sample) -> list[float | None]:
    t, x, phi, duty, sp = sample
    return [round(t, 6), round(x, 7), round(phi, 6), round(duty, 5),
            None if sp is None else round(sp, 6)]


class _Client:
    """One page: its socket and the queue of messages for it."""

    def __init__(self, ws: web.WebSocketResponse) -> None:
        self.ws = ws
        self.queue: asyncio.Queue[str | None] = asyncio.Queue()

    def put(self, doc: dict[str, Any]) -> bool:
        """Queue ``doc``; False when the page has fallen too far behind."""
        if self.queue.qsize() >= QUEUE_LIMIT:
            return False
        self.queue.put_nowait(json.dumps(doc, allow_nan=False, separators=(",", ":")))
        return True

    async def write(self) -> None:
        """Send the queued messages in order until told to stop (``None``)."""
        while (text := await self.queue.get()) is not None:
            if self.ws.closed:
                return
            try:
                await self.ws.send_str(text)
            except (ConnectionError, RuntimeError):
                return


class LabServer:
    """The lab's web application around one session.

    Parameters
    ----------
    session : LabSession
        The rig and its controller.
    """

    def __init__(self, session: LabSession) -> None:
        self.session = session
        self.clients: list[_Client] = []
        self.pacer: Pacer | None = None
        self._run = 0                            # counts the resets: the page's charts restart
        self._changed = True
        self._tasks: set[asyncio.Task[Any]] = set()

    # ---------------------------------------------------------------- the application

    def app(self) -> web.Application:
        """The aiohttp application: ``/`` the page, ``/static/``, ``/ws``, ``/api/state``."""
        app = web.Application(middlewares=[self._guard], client_max_size=64 * 1024)
        app.router.add_get("/", self._index)
        app.router.add_static("/static/", STATIC, show_index=False, follow_symlinks=False)
        app.router.add_get("/ws", self._websocket)
        app.router.add_get("/api/state", self._state)
        app.on_response_prepare.append(self._headers)
        app.on_shutdown.append(self._shutdown)
        return app

    @web.middleware
    async def _guard(self, request: web.Request,
                     handler: Callable[[web.Request], Awaitable[web.StreamResponse]]
                     ) -> web.StreamResponse:
        if not _local_name(request.host):
            return web.Response(status=403, text="pendolo lab: this server answers only to "
                                "its IP address or localhost, not to the name in Host\n")
        return await handler(request)

    async def _headers(self, request: web.Request, response: web.StreamResponse) -> None:
        for name, value in HEADERS.items():
            response.headers.setdefault(name, value)

    async def _index(self, request: web.Request) -> web.StreamResponse:
        return web.FileResponse(STATIC / "index.html")

    async def _state(self, request: web.Request) -> web.Response:
        doc = self.session.snapshot()
        pacer = self._pacer()
        doc.update(paused=pacer.paused, speed=pacer.speed, rate=pacer.rate,
                   behind_s=pacer.behind_s, clients=len(self.clients),
                   controllers=[s for s, _ in self.session.offered])
        return web.json_response(doc)

    async def _shutdown(self, app: web.Application) -> None:
        for client in list(self.clients):
            await client.ws.close(code=WSCloseCode.GOING_AWAY, message=b"server stopping")

    # ---------------------------------------------------------------- the clock

    @staticmethod
    def _time() -> float:
        """The wall clock [s]: the event loop's (monotonic)."""
        return asyncio.get_running_loop().time()

    def _pacer(self) -> Pacer:
        if self.pacer is None:
            self.pacer = Pacer(self.session.T_s, self._time())
        return self.pacer

    async def run_clock(self) -> None:
        """Run the rig in real time and send each frame's samples, until cancelled."""
        pacer = self._pacer()
        pacer.pause(False, self._time())
        last_sent = -math.inf
        while True:
            begun = self._time()
            try:
                samples = self._advance(pacer.due(begun))
                if samples or self._changed or begun - last_sent >= 1.0:
                    self._broadcast(self.state_message(samples))
                    self._changed = False
                    last_sent = begun
            except Exception:                     # a bug: tell, and keep the server up
                traceback.print_exc(file=sys.stderr)
            await asyncio.sleep(max(0.0, FRAME_S - (self._time() - begun)))

    def _advance(self, n: int) -> list[Sample]:
        try:
            return self.session.advance(n)
        except SimulationError as exc:
            self._run += 1
            self._broadcast({"type": "error", "about": None,
                             "message": f"the simulation failed ({exc}); the rig was put "
                                        "back as after RESET"})
            return []

    # ---------------------------------------------------------------- messages out

    def state_message(self, samples: list[Sample],
                      events: list[dict[str, Any]] | None = None) -> dict[str, Any]:
        """What every page gets each frame; ``events`` default: the session's new ones."""
        s, pacer = self.session, self._pacer()
        status = s.controller.status
        return {"type": "state", "run": self._run, "t": round(s.t, 6), "mode": status.mode,
                "fault": status.fault, "detail": status.detail, "held": s.held,
                "x": round(s.x, 7), "phi": round(s.phi, 6), "duty": round(s.duty, 5),
                "paused": pacer.paused, "speed": pacer.speed,
                "rate": None if pacer.rate is None else round(pacer.rate, 3),
                "behind_s": round(pacer.behind_s, 3),
                "samples": [_rounded(x) for x in samples],
                "events": s.take_events() if events is None else events}

    def controller_message(self) -> dict[str, Any]:
        """The controller in use, its gains (a cascade's) and the rig's start."""
        s = self.session
        return {"type": "controller", "spec": s.spec, "cascade": s.is_cascade,
                "gains": s.gains, "hanging": s.hanging}

    def hello(self, client: _Client) -> dict[str, Any]:
        """The first message to a page: all it needs to draw and to offer."""
        s = self.session
        p = s.params
        return {
            "type": "hello", "version": __version__, "role": self._role(client),
            "clients": len(self.clients),
            "controllers": [{"spec": spec, "label": label} for spec, label in s.offered],
            "controller": self.controller_message(),
            "gain_keys": list(GAIN_KEYS),
            "gain_ranges": {k: {"span": r, "unit": u} for k, (r, u) in GAIN_RANGES.items()},
            "geometry": {"rail_length": p.sensors.rail_length, "x_stop": p.sensors.x_stop,
                         "switch_x": p.sensors.switch_x, "rod_length": 2.0 * p.cartpole.L,
                         "cart_width": CART_WIDTH, "cart_height": CART_HEIGHT},
            "T_s": s.T_s, "impulse_max": IMPULSE_MAX, "speed_min": SPEED_MIN,
            "speed_max": SPEED_MAX, "max_message_chars": MAX_MESSAGE_CHARS,
            "history": [_rounded(x) for x in s.history],
            "state": self.state_message([], []),
        }

    def _role(self, client: _Client) -> str:
        return "driver" if self.clients and self.clients[0] is client else "watcher"

    def _broadcast(self, doc: dict[str, Any]) -> None:
        for client in list(self.clients):
            self._send(client, doc)

    def _send(self, client: _Client, doc: dict[str, Any]) -> None:
        if not client.put(doc):                       # stalled: let it go, keep the rest
            self._drop(client)
            task = asyncio.ensure_future(client.ws.close(
                code=WSCloseCode.POLICY_VIOLATION, message=b"too slow to follow the rig"))
            self._tasks.add(task)
            task.add_done_callback(self._tasks.discard)

    def _error(self, client: _Client, message: str, about: str | None) -> None:
        self._send(client, {"type": "error", "about": about, "message": message})

    def _drop(self, client: _Client) -> None:
        if client not in self.clients:
            return
        was_driver = self.clients[0] is client
        self.clients.remove(client)
        client.queue.put_nowait(None)
        if was_driver or self.clients:
            self._roles()

    def _roles(self) -> None:
        for client in self.clients:
            self._send(client, {"type": "role", "role": self._role(client),
                                "clients": len(self.clients)})

    # ---------------------------------------------------------------- messages in

    async def _websocket(self, request: web.Request) -> web.StreamResponse:
        origin = request.headers.get("Origin")
        if origin is not None and origin != f"{request.scheme}://{request.host}":
            return web.Response(status=403, text="pendolo lab: WebSocket from another "
                                "site's page refused\n")
        ws = web.WebSocketResponse(heartbeat=15.0, compress=False, max_msg_size=1 << 20)
        await ws.prepare(request)
        client = _Client(ws)
        self.clients.append(client)
        writer = asyncio.ensure_future(client.write())
        client.put(self.hello(client))
        if len(self.clients) > 1:
            self._roles()
        try:
            async for msg in ws:
                if msg.type == WSMsgType.TEXT:
                    await self._receive(client, msg.data)
                elif msg.type == WSMsgType.BINARY:
                    self._error(client, "binary frames are not understood: send JSON text",
                                None)
        finally:
            self._drop(client)
            with contextlib.suppress(asyncio.CancelledError):
                await writer
        return ws

    async def _receive(self, client: _Client, text: str) -> None:
        """Act on one message; any mistake is answered, nothing stops the server."""
        about = None
        try:
            message = parse_message(text)
            about = message.type
            if not self.clients or self.clients[0] is not client:
                raise ProtocolError(WATCHING, about)
            await self._act(message)
        except InputError as exc:
            about = exc.about if isinstance(exc, ProtocolError) else about
            self._error(client, " ".join(str(exc).split()), about)
        except Exception as exc:                      # a bug: tell the page and the log
            traceback.print_exc(file=sys.stderr)
            self._error(client, f"internal error ({type(exc).__name__}: {exc}); the lab "
                        "goes on", about)

    async def _act(self, message: Message) -> None:
        s, f, kind = self.session, message.fields, message.type
        now = self._time()
        if kind == "start":
            s.start()
        elif kind == "reset":
            s.reset()
            self._run += 1
        elif kind == "tap":
            s.tap(f["impulse"])
        elif kind == "pause":
            if not isinstance(f["paused"], bool):
                raise ProtocolError(f"pause: paused must be true or false, got "
                                    f"{json.dumps(f['paused'])}", kind)
            self._pacer().pause(f["paused"], now)
        elif kind == "speed":
            try:
                self._pacer().set_speed(f["speed"], now)
            except InputError as exc:
                raise ProtocolError(f"speed: {exc}", kind) from None
        elif kind == "gains":
            if not isinstance(f["gains"], dict):
                raise ProtocolError("gains: gains must be an object such as "
                                    '{"kp_x": -0.001}', kind)
            s.set_gains(f["gains"])
            self._broadcast({"type": "gains", "gains": s.gains})
        elif kind == "controller":
            await self._load(f["spec"])
        self._changed = True

    async def _load(self, spec: Any) -> None:
        offered = [s for s, _ in self.session.offered]
        if not isinstance(spec, str) or spec not in offered:
            raise ProtocolError(f"controller: spec must be one of {', '.join(offered)}, got "
                                f"{json.dumps(spec)[:60]}", "controller")
        loop = asyncio.get_running_loop()
        controller = await loop.run_in_executor(None, self.session.make, spec)
        self.session.install(spec, controller)
        self._run += 1
        self._broadcast(self.controller_message())


def _open_page(url: str) -> None:
    """Open the page in the user's browser (off the loop: some browsers take a while)."""
    if not webbrowser.open(url):
        print(f"pendolo lab: no web browser found; open {url} in one", flush=True)


async def _serve(server: LabServer, sock: socket.socket, url: str, open_browser: bool
                 ) -> None:
    runner = web.AppRunner(server.app(), handle_signals=False, access_log=None)
    await runner.setup()
    await web.SockSite(runner, sock, shutdown_timeout=2.0).start()
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    clock = asyncio.ensure_future(server.run_clock())
    print(f"pendolo lab: the rig at {url} (controller {server.session.spec}; Ctrl-C stops)",
          flush=True)
    if open_browser:
        threading.Thread(target=_open_page, args=(url,), daemon=True).start()
    try:
        await stop.wait()
    finally:
        clock.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await clock
        await runner.cleanup()


def serve(session: LabSession, sock: socket.socket, *, open_browser: bool = True) -> None:
    """Serve the lab on the listening ``sock`` until SIGINT or SIGTERM; open the page in
    the browser (:mod:`webbrowser`) if asked."""
    asyncio.run(_serve(LabServer(session), sock, url_of(sock), open_browser))
