"""plot_trajectory: phi unwrapped, end stops and switches shaded, one legend entry each."""

import numpy as np
import pytest
from matplotlib.patches import Rectangle

from pendolo.sim import simulate
from pendolo.viz.plots import plot_trajectory


@pytest.fixture(scope="module")
def fallen():
    # practical gains after a 2 degree tilt: 4.7 s of bang-bang, the left stop, the fall
    return simulate(gains="practical", scenario="tilt:2", duration=10.0)


def _spans(ax):
    return [p for p in ax.patches if isinstance(p, Rectangle) and p.get_gid() is None
            and p.get_width() > 0]


def test_phi_is_plotted_unwrapped_as_theta_minus_pi(fallen):
    _, axes = plot_trajectory(fallen)
    (phi,) = [ln for ln in axes[0].get_lines() if ln.get_label() == "rod angle phi"]
    # the integrator never wraps theta, so theta - pi is the continuous angle
    assert phi.get_ydata() == pytest.approx(np.degrees(fallen.theta - np.pi))
    assert np.max(np.abs(phi.get_ydata())) > 200.0      # swung past hanging
    labels = [ln.get_label() for ln in axes[0].get_lines()]
    assert labels.count("hanging") == 1
    assert axes[0].get_title() and axes[1].get_title() and axes[2].get_title()


def test_contacts_are_shaded_intervals_not_lines(fallen):
    intervals = [e for e in fallen.events if e.kind in ("end_stop", "limit_switch")
                 and e.t_end is not None]
    assert 2 <= len(intervals) <= 10
    fig, axes = plot_trajectory(fallen)
    for ax in axes:
        assert len(_spans(ax)) == len(intervals)
        # one line per instant that is drawn (release, the fault) and the curves
        assert len(ax.get_lines()) <= 8
    for patch, ev in zip(_spans(axes[0]), intervals, strict=True):
        x0 = patch.get_x()
        assert x0 == pytest.approx(ev.t)
        # at least a sample, and at least 0.4 % of the record so that it is seen
        shortest = max(0.005, 0.004 * float(fallen.t[-1] - fallen.t[0]))
        assert x0 + patch.get_width() == pytest.approx(max(ev.t_end, ev.t + shortest))
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert sorted(legend) == sorted(set(legend))
    assert {"cart at an end stop", "limit switch pressed", "release"} <= set(legend)
