"""The lab's rig without the network: the operator's START, RESET and TAP, live gains."""

from __future__ import annotations

import math

import pytest

from pendolo.controllers.build import LAWS
from pendolo.controllers.gains import gain_preset
from pendolo.errors import InputError
from pendolo.lab.session import GAIN_KEYS, GAIN_RANGES, LabSession, offered_controllers


@pytest.fixture(scope="module")
def tuned() -> LabSession:
    return LabSession(controller="cascade:tuned")


def run_s(session: LabSession, seconds: float) -> list[tuple]:
    return session.advance(round(seconds / session.T_s))


def test_the_rig_waits_as_the_operator_leaves_it(tuned: LabSession) -> None:
    tuned.reset()
    samples = run_s(tuned, 1.0)
    # thesis ch. 17: rod held upright, cart centred, nothing happens before START
    assert tuned.mode == "IDLE" and tuned.held
    assert all(x == 0.0 and phi == 0.0 and duty == 0.0 for _, x, phi, duty, _ in samples)
    assert samples[-1][0] == pytest.approx(1.0)


def test_start_calibrates_then_lets_go_and_reset_puts_it_back(tuned: LabSession) -> None:
    tuned.reset()
    tuned.take_events()
    tuned.start()
    run_s(tuned, 0.5)
    kinds = [e["kind"] for e in tuned.take_events()]
    assert kinds[:3] == ["mode", "release", "mode"]          # CALIBRATE, release, RUN
    assert tuned.mode == "RUN" and not tuned.held
    tuned.tap(1.0)                                            # the thesis' 1 N s (ch. 12)
    samples = run_s(tuned, 0.3)
    assert max(abs(phi) for _, _, phi, _, _ in samples) > math.radians(1.0)
    tuned.reset()
    assert (tuned.mode, tuned.held, tuned.x, tuned.phi, tuned.t) == ("IDLE", True, 0.0, 0.0,
                                                                       0.0)
    assert not tuned.history


def test_a_tap_needs_the_rod_let_go_and_a_sane_impulse(tuned: LabSession) -> None:
    tuned.reset()
    with pytest.raises(InputError, match="still held by hand; press START first"):
        tuned.tap(1.0)
    tuned.start()
    run_s(tuned, 0.1)
    for bad in (0.0, 6.0, -1e9, math.nan, math.inf, "1", True, None):
        with pytest.raises(InputError, match=r"tap: impulse must be a number with 0 < "
                                             r"\|impulse\| <= 5 N s"):
            tuned.tap(bad)  # type: ignore[arg-type]


def test_gains_change_the_pids_at_once_and_are_checked_first(tuned: LabSession) -> None:
    tuned.install("cascade:tuned", tuned.make("cascade:tuned"))
    preset = gain_preset("tuned")
    assert tuned.gains == {k: getattr(preset, k) for k in GAIN_KEYS}
    new = tuned.set_gains({"kp_phi": 0.02, "kd_x": -0.002})
    law = tuned.controller.law
    assert law.pid_phi.gains == (0.02, preset.ki_phi, preset.kd_phi)
    assert law.pid_x.gains == (preset.kp_x, preset.ki_x, -0.002)
    assert new == tuned.gains
    for changes, words in [({"kp_phi": "abc"}, "kp_phi must be a number, got 'abc'"),
                           ({"kd_phi": math.nan}, "kd_phi must be a finite number"),
                           ({"ki_x": 1e5}, "ki_x must be a finite number >= -10000"),
                           ({"kp": 1.0}, "unknown gain 'kp'"),
                           ({}, "name at least one of kp_phi"),
                           ({"kp_x": -0.001, "ki_phi": None}, "ki_phi must be a number")]:
        with pytest.raises(InputError, match=words):
            tuned.set_gains(changes)
        assert tuned.gains == new                 # all or nothing
    tuned.reset()
    assert tuned.gains == new                     # RESET keeps them; a new controller does not
    tuned.install("cascade:tuned", tuned.make("cascade:tuned"))
    assert tuned.gains == {k: getattr(preset, k) for k in GAIN_KEYS}


def test_the_slider_spans_cover_every_preset_with_room() -> None:
    for name in ("theory", "practical", "tuned"):
        preset = gain_preset(name)
        for key, (span, unit) in GAIN_RANGES.items():
            assert abs(getattr(preset, key)) * 2 <= span, (name, key)
            assert unit


def test_other_laws_have_no_gains_and_bad_specs_are_refused() -> None:
    session = LabSession(controller="lqg")
    assert session.gains is None and not session.is_cascade
    with pytest.raises(InputError, match="controller lqg is not a cascade"):
        session.set_gains({"kp_phi": 0.1})
    with pytest.raises(InputError, match="unknown law 'pid'"):
        session.make("pid")
    with pytest.raises(InputError, match="gains must be a preset"):
        LabSession(controller="cascade:fast")


def test_the_offered_controllers_follow_the_laws() -> None:
    specs = [s for s, _ in offered_controllers("cascade:mine.toml")]
    assert specs[:4] == ["cascade:theory", "cascade:practical", "cascade:tuned", "lqg"]
    assert ("swingup" in specs) == ("swingup" in LAWS)
    assert specs[-1] == "cascade:mine.toml"
    assert offered_controllers("lqg") == offered_controllers()
