"""The lab's server over HTTP and its WebSocket, as a page talks to it (aiohttp's client).

Every mistake gets an ``error`` message to the page that made it, and the server goes on:
each test ends by checking that it still answers. Times are the server's simulated time.
"""

from __future__ import annotations

import asyncio
import itertools
import json
import urllib.error
import urllib.request
from collections.abc import Awaitable, Callable
from typing import Any

import aiohttp
import pytest

from pendolo.params import preset

from .labproc import LabProcess

TIMEOUT_S = 60.0


class Page:
    """One WebSocket client: the messages it got, by type."""

    def __init__(self, ws: aiohttp.ClientWebSocketResponse) -> None:
        self.ws = ws
        self.hello: dict[str, Any] = {}

    async def send(self, doc: Any) -> None:
        await self.ws.send_str(doc if isinstance(doc, str) else json.dumps(doc))

    async def next(self, kind: str, predicate: Callable[[dict[str, Any]], bool] = lambda d: True
                   ) -> dict[str, Any]:
        """The next message of type ``kind`` for which ``predicate`` holds."""
        async def wait() -> dict[str, Any]:
            async for msg in self.ws:
                assert msg.type == aiohttp.WSMsgType.TEXT, msg
                doc: dict[str, Any] = json.loads(msg.data)
                if doc["type"] == kind and predicate(doc):
                    return doc
            raise AssertionError(f"the socket closed before a {kind!r} message")
        return await asyncio.wait_for(wait(), TIMEOUT_S)


def run(lab: LabProcess, script: Callable[..., Awaitable[None]], pages: int = 1) -> None:
    """Run ``script(*pages)`` with ``pages`` connected clients, then check the server."""
    async def main() -> None:
        async with aiohttp.ClientSession() as http:
            clients = []
            for _ in range(pages):
                ws = await http.ws_connect(lab.url + "ws")
                page = Page(ws)
                page.hello = await page.next("hello")
                clients.append(page)
            try:
                await script(*clients)
            finally:
                for page in clients:
                    await page.ws.close()
    asyncio.run(main())
    assert lab.proc.poll() is None and lab.state()["t"] >= 0.0        # still serving


def test_hello_tells_the_page_what_to_draw_and_offer(lab: LabProcess) -> None:
    async def script(page: Page) -> None:
        h = page.hello
        p = preset()
        assert h["role"] == "driver" and h["clients"] == 1
        assert h["geometry"]["rod_length"] == 2 * p.cartpole.L
        assert h["geometry"]["x_stop"] == p.sensors.x_stop
        assert h["T_s"] == p.timing.T_s
        specs = [c["spec"] for c in h["controllers"]]
        assert specs[:4] == ["cascade:theory", "cascade:practical", "cascade:tuned", "lqg"]
        assert h["controller"]["spec"] == "lqg" and h["controller"]["gains"] is None
        assert h["state"]["mode"] == "IDLE" and h["state"]["held"]
        state = await page.next("state", lambda d: bool(d["samples"]))
        t, x, phi, duty, sp = state["samples"][-1]
        assert (x, phi, duty, sp) == (0.0, 0.0, 0.0, None) and t == state["t"]
    run(lab, script)


def test_start_runs_the_rig_and_a_tap_before_it_is_refused(lab: LabProcess) -> None:
    async def script(page: Page) -> None:
        await page.send({"type": "reset"})
        await page.send({"type": "tap", "impulse": 1.0})
        error = await page.next("error")
        assert error == {"type": "error", "about": "tap",
                         "message": "tap: the rod is still held by hand; press START first"}
        await page.send({"type": "start"})
        run_state = await page.next("state", lambda d: d["mode"] == "RUN")
        assert not run_state["held"]
        t0 = run_state["t"]
        await page.send({"type": "tap", "impulse": 1.0})
        samples: list[list[float]] = []

        def gather(doc: dict[str, Any]) -> bool:
            samples.extend(doc["samples"])
            return bool(doc["t"] >= t0 + 1.0)
        later = await page.next("state", gather)
        assert later["mode"] == "RUN"
        assert samples[0][0] <= t0 + 0.1 and samples[-1][0] == later["t"]
        steps = [b[0] - a[0] for a, b in itertools.pairwise(samples)]
        assert max(steps) == pytest.approx(min(steps)) == pytest.approx(0.005)  # none lost
        assert max(abs(phi) for _, _, phi, _, _ in samples) > 0.01           # disturbed [rad]
    run(lab, script)


@pytest.mark.parametrize(("message", "about", "words"), [
    ("{bad json", None, "not valid JSON"),
    ('{"type": "tap", "impulse": NaN}', None, "NaN is not a JSON number"),
    ('["start"]', None, "a message must be a JSON object"),
    ({"type": "fly"}, None, "unknown message type 'fly'"),
    ({"type": "tap"}, "tap", "tap: missing field 'impulse'"),
    ({"type": "tap", "impulse": "hard"}, "tap", "impulse must be a number"),
    ({"type": "gains", "gains": {"kp_phi": "abc"}}, "gains",
     "gains: the controller lqg is not a cascade"),
    ({"type": "gains", "gains": [1, 2]}, "gains", "gains must be an object"),
    ({"type": "controller", "spec": "lqg:/etc/passwd"}, "controller",
     "controller: spec must be one of cascade:theory"),
    ({"type": "controller", "spec": 7}, "controller", "spec must be one of"),
    ({"type": "speed", "speed": 100}, "speed", "speed: speed must be a number >= 0.05 and <= 5"),
    ({"type": "pause", "paused": "yes"}, "pause", 'paused must be true or false, got "yes"'),
    ("x" * 5000, None, "message too long: 5000 characters, at most 4096"),
])
def test_a_bad_message_is_answered_and_the_lab_goes_on(lab: LabProcess, message: Any,
                                                       about: str | None, words: str) -> None:
    async def script(page: Page) -> None:
        await page.send(message)
        error = await page.next("error")
        assert error["about"] == about and words in error["message"], error
        await page.send({"type": "reset"})                   # the same socket still works
        await page.next("state", lambda d: d["mode"] == "IDLE")
    run(lab, script)


def test_a_gain_that_is_not_a_number_is_refused_by_the_cascade(lab: LabProcess) -> None:
    async def script(page: Page) -> None:
        await page.send({"type": "controller", "spec": "cascade:tuned"})
        loaded = await page.next("controller")
        before = loaded["gains"]
        for bad, words in [("abc", "kp_phi must be a number, got 'abc'"),
                           (None, "kp_phi must be a number, got None"),
                           (1e300, "kp_phi must be a finite number >= -10000 and <= 10000")]:
            await page.send({"type": "gains", "gains": {"kp_phi": bad}})
            error = await page.next("error")
            assert error["about"] == "gains" and words in error["message"]
        assert lab.state()["gains"] == before
        await page.send({"type": "gains", "gains": {"kp_phi": 0.03}})
        changed = await page.next("gains")
        assert changed["gains"] == {**before, "kp_phi": 0.03} == lab.state()["gains"]
        await page.send({"type": "controller", "spec": "lqg"})
        await page.next("controller")
    run(lab, script)


def test_a_binary_frame_is_answered(lab: LabProcess) -> None:
    async def script(page: Page) -> None:
        await page.ws.send_bytes(b"\x00\x01")
        error = await page.next("error")
        assert "binary frames are not understood" in error["message"]
    run(lab, script)


def test_a_huge_frame_closes_that_connection_only(lab: LabProcess) -> None:
    async def script(page: Page) -> None:
        await page.send("x" * (2 << 20))
        async for msg in page.ws:
            assert msg.type in (aiohttp.WSMsgType.TEXT, aiohttp.WSMsgType.CLOSE), msg
        assert page.ws.close_code == aiohttp.WSCloseCode.MESSAGE_TOO_BIG
    run(lab, script)


def test_pause_stops_the_time_and_speed_changes_it(lab: LabProcess) -> None:
    async def script(page: Page) -> None:
        await page.send({"type": "pause", "paused": True})
        paused = await page.next("state", lambda d: d["paused"])
        await asyncio.sleep(0.5)
        assert lab.state()["t"] == paused["t"]
        await page.send({"type": "speed", "speed": 2})
        await page.send({"type": "pause", "paused": False})
        running = await page.next("state", lambda d: not d["paused"] and d["speed"] == 2.0)
        assert running["t"] >= paused["t"]
        await page.send({"type": "speed", "speed": 1})
        await page.next("state", lambda d: d["speed"] == 1.0)
    run(lab, script)


def test_a_second_tab_watches_the_same_rig(lab: LabProcess) -> None:
    async def script(first: Page, second: Page) -> None:
        assert first.hello["role"] == "driver" and second.hello["role"] == "watcher"
        told = await first.next("role")
        assert told == {"type": "role", "role": "driver", "clients": 2}
        await second.send({"type": "start"})
        refused = await second.next("error")
        assert refused["about"] == "start" and "this tab is watching" in refused["message"]
        await second.send("{oops")                  # a watcher's mistakes are named too
        assert "not valid JSON" in (await second.next("error"))["message"]
        await first.send({"type": "reset"})
        await first.send({"type": "start"})
        seen = await second.next("state", lambda d: d["mode"] == "RUN")   # the same rig
        assert not seen["held"]
        await first.ws.close()
        promoted = await second.next("role")
        assert promoted == {"type": "role", "role": "driver", "clients": 1}
        await second.send({"type": "reset"})
        await second.next("state", lambda d: d["mode"] == "IDLE")
    run(lab, script, pages=2)


def test_pages_of_other_sites_are_refused(lab: LabProcess) -> None:
    async def main() -> None:
        async with aiohttp.ClientSession() as http:
            with pytest.raises(aiohttp.WSServerHandshakeError) as info:
                await http.ws_connect(lab.url + "ws", origin="http://evil.example")
            assert info.value.status == 403
            # the page's own origin is welcome
            ws = await http.ws_connect(lab.url + "ws", origin=lab.url.rstrip("/"))
            await ws.close()
    asyncio.run(main())
    request = urllib.request.Request(lab.url + "api/state", headers={"Host": "evil.example"})
    with pytest.raises(urllib.error.HTTPError) as info:
        urllib.request.urlopen(request, timeout=10)
    info.value.close()
    assert info.value.code == 403
    assert lab.state()["clients"] == 0


def test_the_page_and_its_files_are_served_with_a_strict_policy(lab: LabProcess) -> None:
    with urllib.request.urlopen(lab.url, timeout=10) as reply:
        html = reply.read().decode()
        policy = reply.headers["Content-Security-Policy"]
    assert "default-src 'self'" in policy and "connect-src 'self'" in policy
    for testid in ("start", "reset", "tap", "mode", "phi-deg", "x-cm", "controller"):
        assert f'data-testid="{testid}"' in html
    assert "http" not in html.replace("http-equiv", "")      # nothing from elsewhere
    for name in ("lab.js", "lab.css"):
        with urllib.request.urlopen(lab.url + "static/" + name, timeout=10) as reply:
            text = reply.read().decode()
        assert "http://" not in text and "https://" not in text and "@import" not in text
    with pytest.raises(urllib.error.HTTPError) as info:
        urllib.request.urlopen(lab.url + "static/../session.py", timeout=10)
    info.value.close()
    assert info.value.code in (403, 404)
