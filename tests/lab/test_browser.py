"""The page in a real browser: headless Chromium (Debian's), driven by Playwright.

One server for the module (``pendolo lab --no-browser --port P``), a fresh page per test. The
rig runs in real time, which a loaded machine may not keep: every "after 2 s" is the
server's simulated time as the page shows it (``data-testid="sim-t"``), waited for with
generous timeouts, never a fixed sleep.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Browser, Page, sync_playwright

from pendolo.controllers.build import LAWS

from .conftest import chromium_path
from .labproc import LabProcess

WAIT_MS = 60_000          # wall time allowed for any one condition
SHOTS = Path("/tmp/pendolo-lab-screenshots")


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=chromium_path(), headless=True)
        yield chromium
        chromium.close()


class Tab:
    """One tab on the lab: its page, and what it logged as errors."""

    def __init__(self, browser: Browser, lab: LabProcess) -> None:
        self.context = browser.new_context(viewport={"width": 1400, "height": 1000})
        self.page: Page = self.context.new_page()
        self.page.set_default_timeout(WAIT_MS)
        self.problems: list[str] = []
        self.page.on("console", lambda m: self.problems.append(f"console {m.type}: {m.text}")
                     if m.type in ("error", "warning") else None)
        self.page.on("pageerror", lambda e: self.problems.append(f"page error: {e}"))
        self.lab = lab
        self.page.goto(lab.url)

    def testid(self, name: str) -> Any:
        return self.page.get_by_test_id(name)

    def text(self, name: str) -> str:
        return str(self.testid(name).text_content())

    def number(self, name: str) -> float:
        return float(self.text(name))

    def wait(self, js: str, arg: Any = None) -> None:
        """Wait until the JavaScript expression ``js`` (of ``arg``) is true on the page."""
        self.page.wait_for_function(js, arg=arg, timeout=WAIT_MS)

    def wait_text(self, name: str, text: str) -> None:
        self.wait("([id, text]) => document.querySelector(`[data-testid='${id}']`)"
                  "?.textContent.startsWith(text)", [name, text])

    def wait_sim(self, t: float) -> float:
        """Wait for the simulated time ``t`` [s]; the time shown then."""
        self.wait("t => Number(document.querySelector(\"[data-testid='sim-t']\")"
                  ".textContent) >= t", t)
        return self.number("sim-t")

    def drive(self) -> Tab:
        """Wait until this tab drives the lab (an earlier tab may still be closing)."""
        self.wait_text("role", "driving")
        return self

    def choose(self, spec: str) -> None:
        """Load ``spec`` from the selector; wait for the server to run it, rig reset."""
        self.testid("controller").select_option(spec)
        self.lab.wait_state(lambda s: s["controller"] == spec and s["mode"] == "IDLE")
        self.wait("spec => document.querySelector(\"[data-testid='controller']\").value"
                  " === spec && !document.querySelector(\"[data-testid='controller']\")"
                  ".disabled", spec)
        self.wait_text("mode", "IDLE")

    def event_t(self, kind: str, starts: str = "") -> float:
        """The simulated time of the last event ``kind`` whose detail starts with
        ``starts``, as the server told it; waits for one."""
        js = ("([kind, starts]) => window.lab.events.filter(e => e.kind === kind &&"
              " e.detail.startsWith(starts)).map(e => e.t).pop()")
        self.wait(f"args => ({js})(args) !== undefined", [kind, starts])
        value: float = self.page.evaluate(js, [kind, starts])
        return value

    def start(self, mode: str = "RUN") -> float:
        """Press START; the simulated time at which the controller entered ``mode``."""
        self.page.evaluate("() => { window.lab.events = []; }")
        self.testid("start").click()
        self.wait_text("mode", mode)
        return self.event_t("mode", mode)

    def tap(self) -> float:
        """Press TAP; the simulated time at which the server tapped the cart."""
        self.page.evaluate("() => { window.lab.events = []; }")
        self.testid("tap").click()
        return self.event_t("tap")

    def peak_phi_deg(self, since: float) -> float:
        """The largest |phi| [deg] in the page's own series from ``since`` on."""
        value: float = self.page.evaluate(
            "since => Math.max(0, ...window.lab.t.map((t, i) => t >= since ? "
            "Math.abs(window.lab.phi[i]) : 0)) * 180 / Math.PI", since)
        return value

    def shot(self, name: str) -> None:
        SHOTS.mkdir(parents=True, exist_ok=True)
        self.page.screenshot(path=str(SHOTS / f"{name}.png"), full_page=True)

    def close(self) -> None:
        self.context.close()


@pytest.fixture
def tabs(browser: Browser, lab: LabProcess) -> Iterator[list[Tab]]:
    """Open tabs with :func:`open_tab`; closed after the test, which must leave no errors."""
    opened: list[Tab] = []
    yield opened
    problems = [p for tab in opened for p in tab.problems]
    for tab in opened:
        tab.close()
    assert not problems, problems


def open_tab(tabs: list[Tab], browser: Browser, lab: LabProcess) -> Tab:
    tab = Tab(browser, lab)
    tabs.append(tab)
    return tab


def test_the_page_loads_and_shows_the_idle_rig(tabs: list[Tab], browser: Browser,
                                               lab: LabProcess) -> None:
    tab = open_tab(tabs, browser, lab).drive()
    tab.choose("lqg")
    assert tab.text("connection") == "connected"
    assert tab.text("held") == "held by hand"
    assert (tab.number("phi-deg"), tab.number("x-cm")) == (0.0, 0.0)
    options = tab.page.eval_on_selector_all("[data-testid='controller'] option",
                                            "os => os.map(o => o.value)")
    assert options[:4] == ["cascade:theory", "cascade:practical", "cascade:tuned", "lqg"]
    assert ("swingup" in options) == ("swingup" in LAWS)
    for name in ("rig-canvas", "chart-phi", "chart-x", "chart-duty"):
        box = tab.testid(name).bounding_box()
        assert box is not None and box["width"] > 300 and box["height"] > 100, name
    # the LQG has no PID gains: the sliders are there, disabled
    assert tab.testid("gain-kp_phi").is_disabled()
    assert "not the cascade" in tab.text("gains-note")
    tab.shot("idle")


def test_start_balances_and_the_rod_recovers_from_a_tap(tabs: list[Tab], browser: Browser,
                                                        lab: LabProcess) -> None:
    tab = open_tab(tabs, browser, lab).drive()
    tab.choose("lqg")
    t_run = tab.start()
    tab.wait_sim(t_run + 2.0)
    assert tab.text("mode") == "RUN" and abs(tab.number("phi-deg")) < 2.0
    assert tab.text("held") == "free"
    t_tap = tab.tap()
    tab.wait("() => [...document.querySelectorAll(\"[data-testid='log'] li\")]"
             ".some(li => li.textContent.includes('tap: +1 N s'))")   # told in the log
    tab.wait_sim(t_tap + 0.6)
    tab.shot("after-tap")
    tab.wait_sim(t_tap + 4.0)                         # 4 s after the tap
    assert tab.text("mode") == "RUN", tab.text("detail")
    assert abs(tab.number("phi-deg")) < 1.0
    assert tab.peak_phi_deg(t_tap) > 1.0              # the tap did disturb it


def test_the_thesis_gains_fault_after_a_tap(tabs: list[Tab], browser: Browser,
                                            lab: LabProcess) -> None:
    tab = open_tab(tabs, browser, lab).drive()
    tab.choose("cascade:theory")
    assert not tab.testid("gain-kp_phi").is_disabled()
    assert tab.testid("gain-kp_phi-value").input_value() == "0.167"    # thesis ch. 15
    tab.testid("reset").click()
    tab.wait_text("mode", "IDLE")
    t_run = tab.start()
    tab.wait_sim(t_run + 0.5)
    t_tap = tab.tap()
    tab.wait_text("mode", "FAULT")
    assert tab.event_t("mode", "FAULT") - t_tap < 4.0
    assert "limit switch" in tab.text("detail") or "fall" in tab.text("detail")
    tab.shot("theory-fault")


def test_a_slider_changes_the_gain_the_server_uses(tabs: list[Tab], browser: Browser,
                                                   lab: LabProcess) -> None:
    tab = open_tab(tabs, browser, lab).drive()
    tab.choose("cascade:tuned")
    before = lab.state()["gains"]
    tab.testid("gain-kp_x").fill("-0.002")            # a drag to -0.002
    after = lab.wait_state(lambda s: s["gains"]["kp_x"] == -0.002)["gains"]
    assert after == {**before, "kp_x": -0.002}
    assert tab.testid("gain-kp_x-value").input_value() == "-2.000e-3"
    slider = tab.testid("gain-kd_phi")
    slider.focus()
    slider.press("End")                               # the keyboard: to the slider's end
    lab.wait_state(lambda s: s["gains"]["kd_phi"] == 0.01)
    # a typed value acts too; one that is not a number is refused, and said so on the page
    box = tab.testid("gain-ki_phi-value")
    box.fill("0.5")
    box.press("Enter")
    lab.wait_state(lambda s: s["gains"]["ki_phi"] == 0.5)
    box.fill("fast")
    box.press("Enter")
    tab.wait_text("error", "ki_phi must be a number, got 'fast'")
    assert lab.state()["gains"]["ki_phi"] == 0.5
    tab.wait("() => document.querySelector(\"[data-testid='gain-ki_phi-value']\").value"
             " === '0.5'")                             # the box shows the gain in use again
    tab.shot("gains")


def test_bad_input_from_the_page_is_shown_and_the_lab_goes_on(tabs: list[Tab],
                                                              browser: Browser,
                                                              lab: LabProcess) -> None:
    tab = open_tab(tabs, browser, lab).drive()
    tab.choose("lqg")
    tab.testid("tap").click()                              # before START: the rod is held
    tab.wait_text("error", "tap: the rod is still held by hand; press START first")
    for raw, words in [("{oops", "not valid JSON"),
                       ('{"type": "fly"}', "unknown message type 'fly'"),
                       ('{"type": "gains", "gains": {"kp_x": "x"}}',
                        "gains: the controller lqg is not a cascade")]:
        tab.page.evaluate("raw => window.lab.ws.send(raw)", raw)
        tab.wait_text("error", words)
    tab.start()                                            # and the lab goes on
    assert tab.text("connection") == "connected"


def test_a_second_tab_watches_and_takes_over(tabs: list[Tab], browser: Browser,
                                             lab: LabProcess) -> None:
    first = open_tab(tabs, browser, lab).drive()
    first.choose("lqg")
    second = open_tab(tabs, browser, lab)
    second.wait_text("role", "watching")
    assert "2 tabs" in second.text("role")
    for name in ("start", "reset", "tap", "controller", "pause"):
        assert second.testid(name).is_disabled(), name
    first.start()
    second.wait_text("mode", "RUN")                   # the same rig
    second.shot("watcher")
    first.close()
    tabs.remove(first)
    second.wait_text("role", "driving")
    assert not second.testid("start").is_disabled()
    second.testid("reset").click()
    second.wait_text("mode", "IDLE")


def test_pause_and_speed(tabs: list[Tab], browser: Browser, lab: LabProcess) -> None:
    tab = open_tab(tabs, browser, lab).drive()
    tab.testid("pause").click()
    tab.wait_text("rate", "paused")
    t = tab.number("sim-t")
    assert lab.state()["t"] == pytest.approx(t, abs=0.05) and lab.state()["paused"]
    tab.testid("pause").click()
    tab.wait_text("pause", "Pause")
    tab.testid("speed").select_option("2")
    lab.wait_state(lambda s: s["speed"] == 2.0 and not s["paused"])
    tab.testid("speed").select_option("1")
    lab.wait_state(lambda s: s["speed"] == 1.0)


def test_the_swing_up_brings_the_hanging_rod_upright(tabs: list[Tab], browser: Browser,
                                                    lab: LabProcess) -> None:
    from pendolo.controllers.swingup import BALANCE, SWING_UP

    tab = open_tab(tabs, browser, lab).drive()
    tab.choose("swingup")
    tab.wait_text("held", "hanging at rest")        # the held line may follow mode by a frame
    assert tab.text("held") == "hanging at rest"
    assert abs(abs(tab.number("phi-deg")) - 180.0) < 1.0        # RESET: the rod hangs
    assert "hanging" in tab.text("controller-note")
    assert tab.testid("gain-kp_phi").is_disabled()
    tab.start(SWING_UP)
    tab.wait_text("mode", BALANCE)
    t_up = tab.event_t("mode", BALANCE)
    tab.wait_sim(t_up + 2.0)
    assert tab.text("mode") == BALANCE and abs(tab.number("phi-deg")) < 2.0   # upright
    tab.shot("swingup")
    tab.choose("lqg")
