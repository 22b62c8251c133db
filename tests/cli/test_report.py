"""``pendolo report``: the file, its sidecar against ``model --json`` and ``simulate --json``."""

import contextlib
import io
import json
import re
import shlex

import pytest

from pendolo.cli import main
from pendolo.report import registry
from pendolo.report.sections import commands_section, errata_section

MY_RIG = "[cartpole]\nM = 0.8\nL = 0.3\n"


def run_json(argv):
    """Run a command, return its JSON output (the command must succeed)."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(argv) == 0
    return json.loads(buf.getvalue())


def build(folder, *extra):
    html = folder / "report.html"
    doc = run_json(["report", "--quick", "-o", str(html), "--figures", str(folder / "fig"),
                    "--json", *extra])
    sidecar = json.loads((folder / "report.json").read_text())
    return doc, html.read_text(encoding="utf-8"), sidecar


@pytest.fixture(scope="module")
def thesis(tmp_path_factory):
    return build(tmp_path_factory.mktemp("thesis"))


@pytest.fixture(scope="module")
def my_rig(tmp_path_factory):
    folder = tmp_path_factory.mktemp("my_rig")
    path = folder / "my_rig.toml"
    path.write_text(MY_RIG)
    return (*build(folder, "--params", str(path)), path)


def section(sidecar, key):
    return next(s for s in sidecar["sections"] if s["key"] == key)


def column(table, name):
    i = table["columns"].index(name)
    return {row[0]: row[i] for row in table["rows"]}


def test_files_and_json(thesis, tmp_path):
    doc, html, sidecar = thesis
    assert doc["html"].endswith("report.html") and doc["json"].endswith("report.json")
    assert doc["sections"] == [s["title"] for s in sidecar["sections"]]
    assert doc["thesis_columns"] is True and sidecar["params_source"] == "preset thesis"
    assert len(doc["figures"]) == sum(len(s["figures"]) for s in sidecar["sections"])
    for title in doc["sections"]:
        assert title in html
    assert "http://" not in html and "https://" not in html


def test_model_numbers_are_those_of_pendolo_model(thesis):
    _, html, sidecar = thesis
    model = run_json(["model", "--rig", "--json"])
    assert section(sidecar, "linear")["data"]["model"] == model
    derived = column(section(sidecar, "rig")["tables"]["derived"], "value")
    assert derived["J = I + m L^2, rod inertia about the pivot"] == model["derived"]["J"]
    assert derived["q = (M + m) J - m^2 L^2"] == model["derived"]["q"]
    assert derived["sqrt(m g L / J)"] == model["derived"]["natural_frequency"]
    ours = column(section(sidecar, "linear")["tables"]["transfer"], "pendolo")
    phi = model["tf"]["phi_over_force"]
    assert ours["Phi/U monic numerator"] == phi["num"][0]
    assert ours["Phi/U monic denominator, s coefficient"] == phi["den"][2]
    assert ours["X/U numerator, s^0 coefficient"] == model["tf"]["x_over_force"]["num"][2]
    plant = column(section(sidecar, "plant")["tables"]["complete_plant"], "pendolo")
    L = model["rig_tf"]["phi_ticks_over_pwm"]
    assert plant["L_Phi gain [ticks per unit duty]"] == L["gain"]
    assert plant["L_Phi fast pole [1/s]"] == L["poles"][-1][0]
    # the eigenvalues of the equilibria without friction, as pendolo model prints them
    rows = section(sidecar, "equilibria")["tables"]["equilibria"]["rows"]
    for eq in model["equilibria"]:
        for which in ("reduced", "full"):
            row = next(r for r in rows if r[:3] == [eq["name"], which, 0.0])
            assert row[3] == eq[f"eigenvalues_{which}"]
            assert row[4] == eq[f"linear_verdict_{which}"]
    # and what the HTML shows is those numbers, formatted
    assert f"{L['gain']:.6g}" in html and "5.0666" in html


def _simulate_json(command):
    """Run a `pendolo simulate ... --plot F` line from the report, without its plot."""
    words = shlex.split(command)[1:]
    i = words.index("--plot")
    return run_json(words[:i] + words[i + 2:])


def test_closed_loop_numbers_are_those_of_pendolo_simulate(thesis):
    _, _, sidecar = thesis
    closed = section(sidecar, "closed-loop")
    table = closed["tables"]["metrics"]
    names = [row[0] for row in table["rows"]]
    assert names[:2] == ["theory", "practical"]
    assert len(closed["commands"]) == len(names)
    for name, command in zip(names, closed["commands"], strict=True):
        assert f"--gains {name}" in command
        doc = _simulate_json(command)
        assert closed["data"]["closed_loop"][name]["metrics"] == doc["metrics"]
        assert closed["data"]["closed_loop"][name]["events"] == doc["events"]
        row = dict(zip(table["columns"], table["rows"][names.index(name)], strict=True))
        assert row["phi settles [s]"] == doc["metrics"]["phi_settle_s"]
        assert row["peak |x| [m]"] == doc["metrics"]["peak_x_m"]
        assert row["final mode"] == doc["final_mode"]


def test_open_loop_numbers_are_those_of_pendolo_openloop(thesis):
    _, _, sidecar = thesis
    ol = section(sidecar, "open-loop")
    words = shlex.split(ol["commands"][0])[1:]
    i = words.index("--plot")
    doc = run_json(words[:i] + words[i + 2:])
    assert ol["data"]["open_loop"] == doc
    assert column(ol["tables"]["open_loop"], "pendolo")["cart displacement [m]"] \
        == doc["cart_displacement_m"]


def test_a_users_rig_has_no_thesis_columns(my_rig):
    doc, html, sidecar, path = my_rig
    assert doc["thesis_columns"] is False and sidecar["thesis_columns"] is False
    assert sidecar["params"]["cartpole"]["M"] == 0.8 and sidecar["params"]["cartpole"]["L"] == 0.3
    assert sidecar["params_source"] == f"parameter file {path}"
    for s in sidecar["sections"]:
        for table in s["tables"].values():
            for name in table["columns"]:
                assert "thesis" not in name and "rel. error" not in name and name != "status"
    assert 'class="num thesis"' not in html and "thesis (ch. 12)" not in html
    model = run_json(["model", "--params", str(path), "--rig", "--json"])
    assert section(sidecar, "linear")["data"]["model"] == model
    assert column(section(sidecar, "rig")["tables"]["derived"], "value")["rod length 2L"] == 0.6
    assert all(f"--params {path}" in c for c in sidecar["commands"])
    assert "http://" not in html and "https://" not in html
    assert len(re.findall(r'<img src="data:image/png;base64,', html)) == len(doc["figures"])


def test_progress_on_a_terminal_only(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(registry, "SECTIONS", [errata_section, commands_section])
    out = tmp_path / "r.html"
    assert main(["report", "-o", str(out)]) == 0
    assert capsys.readouterr().err == ""
    monkeypatch.setattr("sys.stderr.isatty", lambda: True)
    assert main(["report", "-o", str(out)]) == 0
    captured = capsys.readouterr()
    assert captured.err.splitlines()[0].startswith("[1/2] Errata (")
    assert len(captured.err.splitlines()) == 2
    assert f"wrote {out}" in captured.out


@pytest.mark.parametrize(
    ("argv", "key"),
    [(["-o", "report.txt"], "report.txt"),
     (["-o", "nowhere/r.html"], "nowhere"),
     (["--figures", "afile"], "afile")],
)
def test_bad_output_is_one_line_exit_2(argv, key, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("x")
    assert main(["report", *argv]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert captured.out == "" and len(lines) == 1 and key in lines[0]


@pytest.mark.parametrize("discrete", [False, True])
def test_nyquist_numbers_are_those_of_pendolo_loops(thesis, discrete):
    _, _, sidecar = thesis
    nyq = section(sidecar, "nyquist")
    extra = ["--discrete"] if discrete else []
    doc = run_json(["loops", "--gains", "theory", *extra, "--json"])
    assert nyq["data"]["loops"]["theory"]["discrete" if discrete else "continuous"] == doc
    table = nyq["tables"]["nyquist_theory"]
    z = "z: " if discrete else ""
    for row in table["rows"][:3]:
        cells = dict(zip(table["columns"], row, strict=True))
        key = {"P alone": "inner_p_only", "inner": "inner", "outer": "outer"}[
            row[0].split(":")[0]]
        rep = doc[key]
        assert cells[f"{z}N"] == rep["encirclements"]
        assert cells[f"{z}P"] == rep["open_loop_rhp_poles"]
        assert cells[f"{z}Z"] == rep["predicted_closed_loop_rhp_poles"]
        assert cells[f"{z}verdict"] == ("stable" if rep["stable"] else "unstable")
        assert cells[f"{z}GM [dB]"] == rep["gain_margin_db"]
        assert cells[f"{z}PM [deg]"] == rep["phase_margin_deg"]
    cascade = dict(zip(table["columns"], table["rows"][3], strict=True))
    assert cascade[f"{z}verdict"] == ("stable" if doc["cascade"]["stable"] else "unstable")
    assert section(sidecar, "plant")["data"]["L_X"] == run_json(
        ["loops", "--gains", "theory", "--json"])["L_X"]


def test_tuned_margins_are_those_of_tuning_margins(thesis):
    from pendolo.controllers.gains import gain_preset
    from pendolo.design.tuning import margins
    from pendolo.io import to_jsonable
    from pendolo.params import preset

    _, _, sidecar = thesis
    tuning = section(sidecar, "tuning")
    assert tuning["data"]["margins"] == to_jsonable(margins(preset(), gain_preset("tuned")))


def test_a_users_rig_gets_the_loops_without_thesis_columns(my_rig):
    _, html, sidecar, path = my_rig
    nyq = section(sidecar, "nyquist")
    assert set(nyq["tables"]) == {"nyquist_theory", "nyquist_practical", "nyquist_tuned"}
    assert nyq["data"]["loops"]["theory"]["discrete"] == run_json(
        ["loops", "--params", str(path), "--gains", "theory", "--discrete", "--json"])
    l_x = section(sidecar, "plant")["tables"]["l_x"]
    assert l_x["columns"] == ["quantity", "pendolo"]
    assert {f["name"] for f in nyq["figures"]} >= {"nyquist_theory_inner", "nyquist_theory_outer"}
    assert f"pendolo loops --params {path} --gains theory --json --plot nyquist_theory.png" \
        in sidecar["commands"]
    assert "No reading of the firmware" not in html       # the thesis' conclusion only
    assert section(sidecar, "investigation")["data"]["investigation"]["findings"]


def test_the_terminal_gets_a_summary(tmp_path, capsys, monkeypatch):
    from pendolo.report.sections import closed_loop_section, nyquist_section, rig_section

    monkeypatch.setattr(registry, "SECTIONS",
                        [rig_section, nyquist_section, closed_loop_section, commands_section])
    out = tmp_path / "r.html"
    assert main(["report", "--quick", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.rstrip().endswith(f"Report: {out}")
    for head in ("Transfer functions, pendolo against the thesis",
                 "Loop verdicts, Nyquist (continuous | z at T_s = 5 ms)",
                 "Closed loop after the 1 N s tap, 2 s"):
        assert head in text
    rows = {line.split()[0]: line.split() for line in text.splitlines()
            if line.startswith(("  theory", "  practical", "  tuned")) and "|" not in line}
    assert rows["tuned"][1] != "never" and rows["theory"][1:3] == ["never", "never"]


@pytest.mark.parametrize(("argv", "words"), [
    (["-o", "r.html", "--figures", "r.json"],
     "--figures: 'r.json' is the name of the report's JSON sidecar (beside the HTML 'r.html')"),
    (["-o", "r.html", "--figures", "./r.json/figs"], "would be inside 'r.json', the name of the "
                                                    "report's JSON sidecar"),
    (["--figures", "out/report.json"], "'out/report.json' is the name of the report's JSON"),
    (["-o", "r.html", "--figures", "r.html"], "'r.html' is the name of the report's HTML file"),
    (["-o", "r.html", "--figures", "nodir/sub/figs"],
     "--figures: output directory 'nodir/sub' does not exist"),
])
def test_figures_cannot_take_a_reports_name_or_a_missing_parent(argv, words, tmp_path, capsys,
                                                                monkeypatch):
    monkeypatch.chdir(tmp_path)
    built = []
    monkeypatch.setattr("pendolo.report.build_report", lambda *a, **k: built.append(1))
    assert main(["report", "--quick", *argv]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1 and words in captured.err
    assert built == [] and list(tmp_path.iterdir()) == []       # refused before the work


def test_figures_in_the_default_out_directory(tmp_path, capsys, monkeypatch):
    # out/ does not exist yet: the default -o makes it, and --figures out/figs goes in it
    monkeypatch.setattr(registry, "SECTIONS", [errata_section, commands_section])
    monkeypatch.chdir(tmp_path)
    assert main(["report", "--figures", "out/figs"]) == 0
    assert (tmp_path / "out" / "report.html").is_file() and (tmp_path / "out" / "figs").is_dir()
    assert "wrote out/report.html" in capsys.readouterr().out


def test_the_quick_help_says_what_quick_shortens():
    from pendolo.cli.report import QUICK_HELP
    from pendolo.report import ReportOptions

    full, quick = ReportOptions(), ReportOptions.quick()
    said = [f"open loop {quick.openloop_s:g} s instead of {full.openloop_s:g}",
            f"closed loop {quick.closedloop_s:g} s instead of {full.closedloop_s:g}",
            f"{quick.fall_lengths} rod lengths instead of {full.fall_lengths}",
            f"{quick.dpi} instead of {full.dpi} dpi",
            f"one sample period instead of {len(full.investigation_sample_times)}"]
    assert len(quick.investigation_sample_times) == 1
    for words in said:
        assert words in QUICK_HELP
    assert "seconds" not in QUICK_HELP                       # no promise of a time
