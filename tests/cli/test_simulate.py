"""``pendolo simulate``: JSON metrics and events, CSV and plot files, bad input."""

import json

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import pytest

from pendolo.cli import main
from pendolo.sim import simulate
from pendolo.viz.plots import plot_trajectory

KEYS = {"phi_settle_s", "x_settle_s", "peak_phi_deg", "peak_x_m", "peak_duty", "rms_duty"}


@pytest.mark.parametrize("gains", ["theory", "practical"])
def test_tap_json(gains, capsys):
    assert main(["simulate", "--gains", gains, "--scenario", "tap", "--duration", "10",
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert KEYS <= set(doc["metrics"])
    assert all(set(e) >= {"kind", "t"} for e in doc["events"])
    # a run that never settles reports null, not a number
    assert doc["metrics"]["phi_settle_s"] is None
    assert any(e["kind"] in ("fall", "limit_switch", "end_stop") for e in doc["events"])


def test_files_and_text(tmp_path, capsys):
    csv_path, png = tmp_path / "run.csv", tmp_path / "run.png"
    assert main(["simulate", "--scenario", "tilt:1", "--scaling", "per-sample", "--duration",
                 "1", "--ts", "0.002", "--csv", str(csv_path), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "scaling per-sample" in out and "T_s = 2 ms" in out and f"wrote {png}" in out
    assert csv_path.read_text().startswith("t,x,x_dot,theta")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("argv", "key"),
    [(["--duration", "-2"], "duration"),
     (["--scenario", "spin"], "scenario"),
     (["--gains", "nope"], "nope"),
     (["--noise", "-1"], "--noise"),
     (["--ts", "5"], "--ts")],
)
def test_bad_input_is_one_line_exit_2(argv, key, capsys, tmp_path):
    png = tmp_path / "never.png"
    assert main(["simulate", *argv, "--plot", str(png)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1 and key in err
    assert not png.exists()


def test_plot_shows_what_it_says():
    run = simulate(scenario="tap", duration=1.0)
    fig, axes = plot_trajectory(run)
    try:
        assert [ax.get_ylabel() for ax in axes] == ["phi [deg]", "x [cm]", "duty [-]"]
        assert axes[-1].get_xlabel() == "time t [s]"
        labels = [line.get_label() for line in axes[0].get_lines()]
        assert "rod angle phi" in labels and "rod setpoint (from PID_X)" in labels
        assert "release" in labels   # events are marked
        assert "scenario tap" in fig._suptitle.get_text()
        assert len(axes[2].get_lines()[0].get_xdata()) == run.t.size
    finally:
        plt.close(fig)


def test_tuned_gains_keep_the_promise(capsys):
    # the thesis' promise (ch. 15): phi_settle_s <= 1.0, x_settle_s <= 10, no limit switch or fall
    assert main(["simulate", "--gains", "tuned", "--scenario", "tap", "--duration", "11",
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    m = doc["metrics"]
    assert m["phi_settle_s"] is not None and m["phi_settle_s"] <= 1.0
    assert m["x_settle_s"] is not None and m["x_settle_s"] <= 10.0
    assert not [e for e in doc["events"] if e["kind"] in ("limit_switch", "fall", "end_stop")]
    assert doc["final_mode"] == "RUN"


def test_event_times_are_rounded_to_the_nanosecond(capsys):
    from pendolo.sim.trajectory import Event

    # k T_s in floats: 1229 * 0.005 is 6.1450000000000005, 7 * 0.1 is 0.7000000000000001
    d = Event("end_stop", 1229 * 0.005, "right", t_end=7 * 0.1).as_dict()
    assert (d["t"], d["t_end"]) == (6.145, 0.7)
    assert Event("release", 1.0).as_dict()["t_end"] is None
    assert main(["simulate", "--duration", "10", "--json"]) == 0
    text = capsys.readouterr().out
    events = json.loads(text)["events"]
    times = [e[k] for e in events for k in ("t", "t_end") if e[k] is not None]
    assert len(times) >= 3
    for t in times:
        assert t == round(t, 9) and abs(t / 0.005 - round(t / 0.005)) < 1e-6   # on the grid


def test_a_controller_spec_is_the_same_run_as_its_gains(capsys):
    # --gains NAME is the short form of --controller cascade:NAME: the same document
    assert main(["simulate", "--controller", "cascade:tuned", "--json"]) == 0
    spec = capsys.readouterr().out
    assert main(["simulate", "--gains", "tuned", "--json"]) == 0
    assert capsys.readouterr().out == spec
    assert json.loads(spec)["controller"] == "cascade:tuned"


def test_the_lqg_runs_from_the_command_line(capsys):
    # docs/control.md: the built-in LQG after the tap on the thesis rig
    assert main(["simulate", "--controller", "lqg", "--scenario", "tap", "--duration", "10",
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    m = doc["metrics"]
    assert m["phi_settle_s"] <= 0.5 and m["x_settle_s"] <= 1.0
    assert m["duty_rms_steady"] <= 0.02
    assert not [e for e in doc["events"] if e["kind"] in ("limit_switch", "fall", "end_stop")]
    assert doc["gains"] is None and doc["final_mode"] == "RUN"
