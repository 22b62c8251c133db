"""``pendolo loops``: the ch. 15 verdicts in JSON and text, the plot, bad input."""

import contextlib
import io
import json

import pytest

from pendolo.cli import main


def run_json(*argv):
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["loops", *argv, "--json"]) == 0
    return json.loads(buf.getvalue())


@pytest.fixture(scope="module")
def theory():
    return run_json("--gains", "theory")


def close(poles, expected, rel):
    got = sorted((complex(*p) for p in poles), key=lambda z: (z.real, z.imag))
    want = sorted(expected, key=lambda z: (z.real, z.imag))
    return len(got) == len(want) and all(abs(g - w) <= rel * abs(w)
                                         for g, w in zip(got, want, strict=True))


def test_inner_loop_with_the_thesis_PI(theory):
    # ch. 15: stable, one ccw encirclement, one open-loop RHP pole, poles
    # within 3 % of -10.58, -6.04 +- 67.3j (docs/thesis.md)
    inner = theory["inner"]
    assert inner["stable"] is True and inner["encirclements"] == 1
    assert inner["open_loop_rhp_poles"] == 1 and inner["closed_loop_rhp_poles"] == 0
    assert close(inner["closed_loop_poles"], [-10.58, -6.04 + 67.3j, -6.04 - 67.3j], 0.03)
    assert inner["python_control_count"] == -1


def test_p_alone_is_unstable(theory):
    p_only = theory["inner_p_only"]
    assert p_only["stable"] is False and p_only["encirclements"] == 0
    assert p_only["open_loop_rhp_poles"] == 1 and p_only["closed_loop_rhp_poles"] == 1


def test_outer_and_cascade(theory):
    keys = {"open_loop_rhp_poles", "encirclements", "closed_loop_rhp_poles", "stable",
            "gain_margin_db", "phase_margin_deg", "closed_loop_poles"}
    for entry in ("inner", "outer", "inner_p_only"):
        assert keys <= set(theory[entry])
    assert theory["outer"]["stable"] is False and theory["outer"]["encirclements"] == -2
    cascade = [complex(*p) for p in theory["cascade"]["closed_loop_poles"]]
    assert len(cascade) == 5 and theory["cascade"]["stable"] is False
    assert max(p.real for p in cascade) == pytest.approx(201.1, abs=0.5)
    # L_X as the thesis writes it: zeros +-5.42 and -Ki/Kp, a double pole at 0
    zeros = sorted(complex(*z).real for z in theory["L_X"]["zeros"])
    assert zeros == pytest.approx([-10.36, -5.42, 5.42], abs=0.01)
    assert sum(complex(*p) == 0 for p in theory["L_X"]["poles"]) == 2


def test_discrete_practical():
    doc = run_json("--gains", "practical", "--discrete", "--ts", "0.001")
    assert doc["discrete"] is True and doc["T_s"] == 0.001
    assert doc["inner"]["stable"] is True and doc["cascade"]["stable"] is False
    assert all(abs(complex(*p)) < 1 for p in doc["inner"]["closed_loop_poles"])


def test_scaling_override():
    doc = run_json("--scaling", "per-sample")
    assert doc["scaling"] == "per-sample" and doc["inner"]["stable"] is False
    assert doc["inner_law"]["ki"] == pytest.approx(1.73 / 0.005)


def test_the_json_is_the_librarys_document_and_the_reports():
    # one document, built by pendolo.design: the command and the report print the same
    from pendolo.controllers.gains import load_gains
    from pendolo.design.loops import cascade_loops
    from pendolo.design.nyquist import loop_reports, loops_document
    from pendolo.io import to_jsonable
    from pendolo.params import preset
    from pendolo.report import Context
    from pendolo.report import results as report_results

    loops = cascade_loops(preset(), load_gains("practical"), discrete=True)
    doc = json.loads(json.dumps(to_jsonable(loops_document(loops, loop_reports(loops)))))
    assert run_json("--gains", "practical", "--discrete") == doc
    assert report_results.loops_doc(Context(preset()), "practical", discrete=True) == doc


def test_text_and_plot(tmp_path, capsys):
    png = tmp_path / "nyquist.png"
    assert main(["loops", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "N = +1, P = 1, Z = P - N = 0: stable" in out
    assert "inner loop, P alone" in out and "Whole cascade (unstable)" in out
    assert "L_X   = 5.0207e+05 (s - 5.422)(s + 5.422)(s + 10.36) / [s^2" in out
    assert f"wrote {png}" in out and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("argv", "key"),
    [(["--ts", "0"], "--ts"),
     (["--gains", "nope"], "nope"),
     (["--plot", "out.txt"], "--plot"),
     (["--plot", "/no/such/dir/x.png"], "directory")],
)
def test_bad_input_is_one_line_exit_2(argv, key, capsys):
    assert main(["loops", *argv]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1 and key in err


def test_bad_gain_file(tmp_path, capsys):
    path = tmp_path / "g.toml"
    path.write_text('preset = "theory"\nscaling = "berk"\nkd_x = 0.001\n')
    assert main(["loops", "--gains", str(path)]) == 2
    err = capsys.readouterr().err
    assert "kd_x" in err and len(err.strip().splitlines()) == 1
