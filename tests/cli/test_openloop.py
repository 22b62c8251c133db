"""``pendolo openloop``: the thesis' open-loop tap (ch. 12) on the nonlinear rig."""

import json
import subprocess
import sys

import numpy as np
import pytest

from pendolo.cli import main
from pendolo.experiments import open_loop_tap
from pendolo.params import preset


@pytest.fixture(scope="module")
def doc():
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["openloop", "--json"]) == 0
    return json.loads(buf.getvalue())


def test_rod_ends_hanging_and_cart_moves_7_5_cm(doc):
    # thesis ch. 12: "si sposta di circa 7,5 cm"; the rod ends pi from upright
    assert abs(abs(doc["final_phi_deg"]) - 180.0) < 1.0
    assert doc["cart_displacement_m"] == pytest.approx(0.075, abs=0.005)
    # exact limit: P / (b + K^2 tau_m^2 / (r^2 R_a)) = 7.461 cm; still swinging at 60 s
    assert doc["cart_displacement_m"] == pytest.approx(0.07461, abs=5e-4)
    assert doc["residual_swing_deg"] < 2.0
    assert doc["final_theta_rad"] == pytest.approx(2 * np.pi, abs=np.radians(2))


def test_run_facts(doc):
    assert doc["duration_s"] == 60.0 and doc["impulse_Ns"] == 1.0
    assert doc["x_dot_after_tap_m_s"] == pytest.approx(1.69040, rel=1e-5)   # J P / q
    assert doc["end_stop_hit"] is False and doc["stop_events"] == []
    assert doc["max_abs_x_m"] < 0.195                                      # rail +-0.195 m
    assert doc["bridge"] == "brake" and doc["params"] == "preset thesis"


def test_text_output(capsys):
    assert main(["openloop", "--duration", "2"]) == 0
    out = capsys.readouterr().out
    assert "Open-loop tap (thesis ch. 12), preset thesis: 1 N s at the cart" in out
    assert "final rod angle phi" in out and "cart displacement" in out
    assert "end stops at +-19.5 cm: not reached" in out


def test_coast_hits_the_end_stops(capsys):
    assert main(["openloop", "--duration", "6", "--bridge", "coast", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["end_stop_hit"] is True and d["max_abs_x_m"] <= 0.195 + 1e-9
    assert d["stop_events"][0]["side"] == "right"


def test_params_file(tmp_path, capsys):
    f = tmp_path / "rig.toml"
    f.write_text("[motor]\nV_max = 12.0\n")
    assert main(["openloop", "--params", str(f), "--duration", "1", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["params"] == f"parameters {f}"


def test_plot_file(tmp_path, capsys):
    png = tmp_path / "ol.png"
    assert main(["openloop", "--duration", "3", "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"plot written to {png}" in capsys.readouterr().out
    assert [p.name for p in tmp_path.iterdir()] == ["ol.png"]           # no temporary left


def test_plot_is_labelled():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = open_loop_tap(preset(), duration=3.0)
    fig = plt.figure()
    try:
        fig, (ax_phi, ax_x) = r.plot(fig)
        assert ax_phi.get_ylabel() == "rod angle phi from upright [deg]"
        assert ax_x.get_ylabel() == "cart position x [cm]"
        assert ax_x.get_xlabel() == "time t [s]"
        title = fig.get_suptitle()
        assert "1 N s tap" in title and "preset thesis" in title and "Open-loop" in title
        (t, phi_deg), = [line.get_xydata().T for line in ax_phi.get_lines()[:1]]
        assert t[0] == 0.0 and t[-1] == 3.0
        assert np.allclose(phi_deg, np.degrees(r.phi))
        x_cm = ax_x.get_lines()[0].get_ydata()
        assert np.allclose(x_cm, 100 * r.x)
    finally:
        plt.close(fig)


@pytest.mark.parametrize(("argv", "words"), [
    (["--duration", "-1"], ["--duration", "> 0 s and <= 3600 s", "got -1.0"]),
    (["--duration", "nan"], ["--duration", "> 0 s", "got nan"]),
    (["--duration", "4000"], ["--duration", "<= 3600 s", "got 4000.0"]),
    (["--impulse", "inf"], ["--impulse", ">= -100 N s and <= 100 N s", "got inf"]),
    (["--plot", "out.pdf"], ["--plot", ".png", "'out.pdf'"]),
    (["--plot", "no/such/dir/out.png"], ["--plot", "does not exist", "'no/such/dir'"]),
])
def test_bad_input_exits_2_with_one_line(argv, words, capsys):
    assert main(["openloop", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("pendolo openloop: error: ")
    for w in words:
        assert w in err


def test_heavy_imports_stay_lazy():
    code = ("import sys, pendolo.cli.openloop, pendolo.physics.rig, pendolo.experiments; "
            "heavy = [m for m in ('scipy', 'control', 'matplotlib') if m in sys.modules]; "
            "print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


def test_without_end_stops_the_text_says_they_are_off(capsys):
    assert main(["openloop", "--impulse", "3", "--duration", "5", "--no-end-stops"]) == 0
    line = capsys.readouterr().out.splitlines()[-1]
    assert line.startswith("  largest |x|")
    assert "end stops off: the cart ran past the rail's ends at +-19.5 cm" in line
    assert "not reached" not in line
    assert main(["openloop", "--impulse", "3", "--duration", "5", "--no-end-stops",
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["end_stops"] is False and d["end_stop_hit"] is False and d["stop_events"] == []
    assert d["max_abs_x_m"] > 0.195


def test_the_largest_x_includes_the_stop_contact(capsys):
    # a 100 N s tap hits the right stop within 2 ms, between two 10 ms samples
    assert main(["openloop", "--impulse", "100", "--duration", "5", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["end_stop_hit"] is True and d["end_stops"] is True
    assert d["max_abs_x_m"] == 0.195                     # the stop, exactly: rail 0.39 m / 2
    assert d["stop_events"][0]["t"] == round(d["stop_events"][0]["t"], 9)
    assert main(["openloop", "--impulse", "100", "--duration", "5"]) == 0
    assert "19.500 cm (end stops at +-19.5 cm: reached)" in capsys.readouterr().out


@pytest.mark.parametrize("impulse", [0.3, -0.7])
def test_the_largest_x_is_the_turning_point_between_samples(impulse):
    # the reference: the same run sampled 100 times finer (the dense output at 0.1 ms)
    coarse = open_loop_tap(preset(), duration=3.0, impulse=impulse, end_stops=False)
    fine = open_loop_tap(preset(), duration=3.0, impulse=impulse, end_stops=False,
                         sample=1e-4)
    reference = float(np.max(np.abs(fine.x)))
    assert coarse.max_abs_x_m >= float(np.max(np.abs(coarse.x)))
    # a peak is within (x'' dt^2 / 8 ~ 1e-8 m at dt = 0.1 ms) of the fine samples' largest
    assert coarse.max_abs_x_m == pytest.approx(reference, abs=1e-7)
    assert coarse.max_abs_x_m >= reference - 1e-12
