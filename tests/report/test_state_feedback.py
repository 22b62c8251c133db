"""The report's state-feedback section: the LQG beside the cascades (thesis ch. 19, 21)."""

from __future__ import annotations

import pytest

from pendolo.params import preset
from pendolo.report.context import Context, ReportOptions
from pendolo.report.sections.state_feedback import CONTROLLERS, state_feedback_section


@pytest.fixture(scope="module")
def section():
    return state_feedback_section(Context(preset(), ReportOptions(closedloop_s=10.0)))


def test_every_controller_is_a_row_and_a_command(section):
    table = next(p for p in section.parts if getattr(p, "key", None) == "state-feedback")
    assert [row[0] for row in table.rows] == list(CONTROLLERS)
    assert len(section.commands) == len(CONTROLLERS) + 1
    assert all("--controller" in c for c in section.commands[:-1])


def test_the_lqg_row_is_what_the_motor_can_live_with(section):
    docs = section.data["state_feedback"]
    lqg, tuned = docs["lqg"]["metrics"], docs["cascade:tuned"]["metrics"]
    # docs/control.md: the LQG settles the rod within 0.5 s and the cart within 1 s of
    # the tap, and its duty at rest is far quieter than the best cascade's
    assert lqg["phi_settle_s"] <= 0.5 and lqg["x_settle_s"] <= 1.0
    assert lqg["duty_rms_steady"] <= 0.02
    assert lqg["duty_rms_steady"] < tuned["duty_rms_steady"]
    assert docs["lqg"]["final_mode"] == "RUN"
    assert docs["cascade:theory"]["final_mode"] == "FAULT"      # the printed gains
