"""Animation and filmstrip: geometry to scale, frame counts, writers, atomic files."""

import json
import math
import os
import stat
import sys

import numpy as np
import pytest
from PIL import Image

from pendolo.errors import InputError
from pendolo.params import params_from_mapping, preset
from pendolo.sim import simulate
from pendolo.viz import animation
from pendolo.viz.animation import (
    check_animation_path,
    filmstrip,
    frame_indices,
    rod_tip,
    save_animation,
)


@pytest.fixture(scope="module")
def run():
    return simulate(gains="theory", scenario="tilt:3", duration=0.6)


def test_rod_tip_follows_the_sign_convention():
    # phi = 0 upright; phi > 0 puts the top to the left (docs/model.md, scenarios: tilt)
    assert rod_tip(0.1, 0.0, 0.5) == pytest.approx((0.1, 0.5))
    x_tip, y_tip = rod_tip(0.0, math.radians(10), 0.5)
    assert x_tip < 0 < y_tip
    assert rod_tip(0.0, math.pi, 0.5) == pytest.approx((0.0, -0.5))   # hanging
    xs, ys = rod_tip(np.zeros(50), np.linspace(-3, 3, 50), 0.5)
    assert np.hypot(xs, ys) == pytest.approx(np.full(50, 0.5))


def test_frame_indices_subsample_to_the_frame_rate():
    t = np.arange(2001) * 0.005                       # a 10 s record at T_s = 5 ms
    idx = frame_indices(t, 25)
    assert idx.size == 251                            # ~250 frames for 10 s
    assert np.diff(t[idx]) == pytest.approx(np.full(250, 0.04))
    assert frame_indices(t, 10, t_range=(1.0, 2.0)).size == 11
    assert frame_indices(t, 1000).size == 10001       # faster than the data: repeats
    with pytest.raises(InputError, match="fps"):
        frame_indices(t, 0)
    with pytest.raises(InputError, match="t_range"):
        frame_indices(t, 25, t_range=(2.0, 1.0))


@pytest.mark.parametrize("n", [1, 4, 6])
def test_filmstrip_has_n_axes_with_the_rod_to_scale(run, n):
    params = preset()
    fig, axes = filmstrip(run, n, params=params)
    assert len(axes) == n
    times = []
    for ax in axes:
        rods = [line for line in ax.get_lines() if line.get_gid() == "rod"]
        assert len(rods) == 1
        (x0, x1), (y0, y1) = rods[0].get_xdata(), rods[0].get_ydata()
        assert math.hypot(x1 - x0, y1 - y0) == pytest.approx(2 * params.cartpole.L)
        assert y0 == 0.0 and abs(x0) <= params.sensors.x_stop
        labels = [line.get_label() for line in ax.get_lines()]
        assert "setpoint" in labels and "rail" in labels and "end stop" in labels
        assert ax.get_xlabel() in ("x [m]", "") and ax.get_aspect() == 1.0
        times.append(float(ax.get_title().split()[2]))
    assert times == sorted(times) and times[0] == pytest.approx(run.t[0])
    assert axes[0].get_ylabel() == "height [m]"
    assert fig.get_suptitle().startswith("Scenario tilt:3")


def test_filmstrip_draws_the_tilt_and_the_rigs_geometry(run):
    # a user's rig: a longer rod and rail are drawn at their own size
    params = params_from_mapping({"cartpole": {"L": 0.4}, "sensors": {"rail_length": 0.8}})
    traj = simulate(params, gains="theory", scenario="tilt:3", duration=0.05)
    _, (ax,) = filmstrip(traj, 1, params=params)
    rod = next(line for line in ax.get_lines() if line.get_gid() == "rod")
    (x0, x1), (y0, y1) = rod.get_xdata(), rod.get_ydata()
    assert math.hypot(x1 - x0, y1 - y0) == pytest.approx(0.8)
    assert math.degrees(math.atan2(x0 - x1, y1 - y0)) == pytest.approx(0.0, abs=1e-9)
    lo, hi = ax.get_xlim()
    assert lo < -0.4 - 0.8 and hi > 0.4 + 0.8                # rail half + rod length
    fig2, axes2 = filmstrip(traj, 5, params=params, ncols=3)
    assert len(axes2) == 5 and len(fig2.axes) == 6 and not fig2.axes[5].get_visible()


def test_filmstrip_rejects_bad_counts(run):
    with pytest.raises(InputError, match="n must be"):
        filmstrip(run, 0)
    with pytest.raises(InputError, match="ncols"):
        filmstrip(run, 3, ncols=4)


def test_gif_has_the_requested_frames(run, tmp_path):
    out = tmp_path / "run.gif"
    result = save_animation(run, out, fps=10)
    expected = frame_indices(run.t, 10).size
    assert result.frames == expected and result.format == "gif"
    with Image.open(out) as im:
        assert im.n_frames == expected
        assert im.size == (640, 320)
        assert im.info["duration"] == 100                 # ms per frame at 10 fps
    assert result.size_bytes == out.stat().st_size
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.gif"]   # no temporary left


def test_a_failed_write_leaves_nothing_behind(run, tmp_path, monkeypatch):
    out = tmp_path / "run.gif"
    out.write_bytes(b"old")

    def broken(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(animation._Animator, "render", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        save_animation(run, out, fps=5)
    assert out.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.gif"]


def test_output_checks(run, tmp_path, monkeypatch):
    with pytest.raises(InputError, match=r"must end in \.gif or \.mp4"):
        check_animation_path(tmp_path / "run.avi")
    with pytest.raises(InputError, match="does not exist"):
        save_animation(run, tmp_path / "nowhere" / "run.gif")
    with pytest.raises(InputError, match="fps"):
        save_animation(run, tmp_path / "run.gif", fps=0)
    monkeypatch.setattr(animation.shutil, "which", lambda name: None)
    with pytest.raises(InputError, match="ffmpeg"):
        check_animation_path(tmp_path / "run.mp4")
    assert check_animation_path(tmp_path / "run.GIF") == ".gif"


FAKE_FFMPEG = """#!{python}
import sys
data = sys.stdin.buffer.read()
size = sys.argv[sys.argv.index("-s") + 1]
with open(sys.argv[-1], "w") as fh:
    fh.write(f"{{len(data)}} {{size}}")
"""


def test_mp4_pipes_every_frame_to_ffmpeg(run, tmp_path, monkeypatch):
    # a stand-in for ffmpeg on the PATH records what matplotlib's FFMpegWriter sends it
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "ffmpeg"
    fake.write_text(FAKE_FFMPEG.format(python=sys.executable))
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    out = tmp_path / "run.mp4"
    result = save_animation(run, out, fps=5)
    n_bytes, size = out.read_text().split()
    assert size == "640x320"
    assert int(n_bytes) == result.frames * 640 * 320 * 4     # RGBA frames, all of them
    assert result.format == "mp4" and result.frames == frame_indices(run.t, 5).size


# --- where the motion is ------------------------------------------------------------

def test_motion_span_ends_with_the_fall_or_the_settling():
    # theory gains after the tap: the cart hits the left stop at 0.37 s, the switch faults
    # the supervisor, the rod falls: the span ends when it first hangs
    fell = simulate(gains="theory", scenario="tap", duration=10.0)
    t0, t1 = fell.motion_span()
    assert t0 == fell.t[0] and t1 < 2.0
    k = int(np.searchsorted(fell.t, t1))
    assert abs(fell.phi_unwrapped[k]) >= math.pi > np.max(np.abs(fell.phi_unwrapped[:k]))
    # the tuned gains settle: the span ends when both phi and x have
    settled = simulate(gains="tuned", scenario="tilt:2", duration=10.0)
    m = settled.metrics()
    t0, t1 = settled.motion_span()
    assert t1 == pytest.approx(settled.disturbance_t + max(m.phi_settle_s, m.x_settle_s))
    span = t1 - t0
    assert settled.motion_span(max_s=span / 2) == pytest.approx((t0, t0 + span / 2))
    # no fault, not settled (0.6 s is too short to be seen settled): all of it
    short = simulate(gains="theory", scenario="tilt:3", duration=0.6)
    assert short.meta["final_mode"] == "RUN" and short.metrics().x_settle_s is None
    assert short.motion_span() == (0.0, pytest.approx(short.t[-1]))


@pytest.mark.parametrize("text", ["1", "1:2:3", "a:b", "2:1", "-1:2", "0:inf", "nan:1", ""])
def test_parse_span_rejects_bad_spans(text):
    with pytest.raises(InputError, match=r"^--filmstrip-span must be T0:T1, two times \[s\] "
                                         r"with 0 <= T0 < T1, got "):
        animation.parse_span(text)
    assert animation.parse_span("0:0.5") == (0.0, 0.5)


def test_animate_filmstrip_frames_where_the_motion_is_or_over_a_span(tmp_path, capsys):
    from pendolo.cli import main

    out, strip = tmp_path / "a.gif", tmp_path / "strip.png"
    argv = ["animate", "--gains", "theory", "--duration", "3", "--fps", "2", "-o", str(out),
            "--filmstrip", str(strip), "--frames", "3", "--json"]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    expected = simulate(gains="theory", scenario="tap", duration=3.0).motion_span()
    assert doc["filmstrip"]["span_s"] == pytest.approx(list(expected))
    assert doc["filmstrip"]["span_s"][1] < 2.0           # the fall, not the 3 s record
    assert main([*argv, "--filmstrip-span", "0.5:2.5"]) == 0
    assert json.loads(capsys.readouterr().out)["filmstrip"]["span_s"] == [0.5, 2.5]
    strip.unlink()
    for bad, rule in [("2.5:0.5", "0 <= T0 < T1"), ("0:4", "end by the end of the run")]:
        assert main([*argv, "--filmstrip-span", bad]) == 2
        captured = capsys.readouterr()
        lines = captured.err.strip().splitlines()
        assert captured.out == "" and len(lines) == 1
        assert "--filmstrip-span" in lines[0] and rule in lines[0] and bad in lines[0]
        assert not strip.exists()
