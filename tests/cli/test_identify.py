"""``pendolo identify``: fits of logged runs, demo logs, one-line errors."""

import json
import re

import pytest

from pendolo.cli import main

TRUE_TOML = "[cartpole]\nb = 0.25\n[motor]\nR_a = 18.0\nV_max = 22.0\n"


def run_json(argv, capsys):
    status = main([*argv, "--json"])
    out, err = capsys.readouterr()
    assert status == 0, err
    return json.loads(out)


def error_line(argv, capsys):
    status = main(argv)
    out, err = capsys.readouterr()
    assert status == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    return lines[0]


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """Demo logs written by the command: thesis values, and rig values off the preset."""
    import contextlib
    import io

    d = tmp_path_factory.mktemp("logs")
    (d / "true.toml").write_text(TRUE_TOML)
    with contextlib.redirect_stdout(io.StringIO()):
        for kind in ("motor", "friction", "rig"):
            assert main(["identify", "demo-log", kind, "-o", str(d / f"{kind}.csv")]) == 0
        assert main(["identify", "--params", str(d / "true.toml"), "demo-log", "rig",
                     "--noise", "0.3", "--seed", "3", "-o", str(d / "rig_true.csv")]) == 0
    return d


def test_motor_json(logs, capsys):
    doc = run_json(["identify", "motor", "--csv", str(logs / "motor.csv")], capsys)
    K = doc["estimates"]["K"]
    assert K["value"] == pytest.approx(0.091, rel=2e-3) and K["unit"] == "V s/rad"
    assert K["ci95"][0] < K["value"] < K["ci95"][1] and K["se"] > 0
    assert doc["n_samples"] == 60 and doc["dof"] == 59
    assert doc["voltage_from"] == "column V_a" and doc["params"] == "preset thesis"
    assert doc["csv"] == str(logs / "motor.csv")


def test_motor_text_with_voltage_option(tmp_path, capsys):
    f = tmp_path / "m.csv"
    f.write_text("t,rev_per_s\n" + "".join(f"{k},41.253\n" for k in range(1, 61)))
    assert main(["identify", "motor", "--csv", str(f), "--voltage", "23.7"]) == 0
    out = capsys.readouterr().out
    assert "Motor constant from 60 steady-state speed samples (thesis ch. 9)" in out
    # thesis ch. 9: 41.253 rev/s, 259.201 rad/s (2 pi 41.253 = 259.2002), K_e = 0.091
    assert "259.2 rad/s (41.253 rev/s)" in out
    assert "K                      0.0914351 V s/rad" in out
    assert "mean voltage V_a       23.7 V (--voltage)" in out


def test_friction_json_and_text(logs, capsys):
    doc = run_json(["identify", "friction", "--csv", str(logs / "friction.csv")], capsys)
    assert doc["estimates"]["b"]["value"] == pytest.approx(0.1, rel=1e-2)
    assert doc["centre_of_mass"] is True and doc["warnings"] == []
    assert main(["identify", "friction", "--csv", str(logs / "friction.csv"),
                 "--start", "0.2"]) == 0
    out = capsys.readouterr().out
    assert "Cart friction from a 0.8 s coast-down, 161 samples" in out
    assert "centre of mass (rod angle logged)" in out


def test_rig_recovers_values_off_the_preset(logs, capsys, tmp_path):
    png = tmp_path / "fit.png"
    doc = run_json(["identify", "rig", "--csv", str(logs / "rig_true.csv"),
                    "--plot", str(png)], capsys)
    est = doc["estimates"]
    # tolerance 1 %: see tests/identify/test_rig.py
    assert est["R_a"]["value"] == pytest.approx(18.0, rel=1e-2)
    assert est["b"]["value"] == pytest.approx(0.25, rel=1e-2)
    assert est["V_max"]["value"] == pytest.approx(22.0, rel=1e-2)
    assert doc["start"] == {"R_a": 24.9, "b": 0.1, "V_max": 24.0}
    assert doc["converged"] is True and doc["n_coast"] == 80
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and doc["plot"] == str(png)


def test_rig_text_with_known_b_and_params_after_the_method(logs, capsys):
    assert main(["identify", "rig", "--csv", str(logs / "rig.csv"), "--known-b", "0.1",
                 "--params", str(logs / "true.toml")]) == 0
    out = capsys.readouterr().out
    assert f"parameters {logs / 'true.toml'}" in out                  # --params was used
    assert "R_a " in out and "V_max" in out and "(start 18)" in out
    assert not re.search(r"\n  b +\d", out) and "b = 0.1" in out     # b assumed known


def test_demo_log_to_stdout(capsys):
    assert main(["identify", "demo-log", "motor"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("# pendolo demo log (motor)")
    assert "\nt,rev_per_s,V_a\n1,41." in out


def test_demo_log_json(tmp_path, capsys):
    doc = run_json(["identify", "demo-log", "friction", "-o", str(tmp_path / "f.csv")],
                   capsys)
    assert doc["rows"] == 201 and doc["columns"] == ["t", "x_ticks", "phi_ticks"]
    assert doc["true"] == {"b": 0.1}


BAD_CSV = {
    "missing column": ("t,V_a\n1,23.7\n2,23.7\n3,23.7\n",
                       ["missing column 'omega' or 'rev_per_s'", "t, V_a"]),
    "non-numeric": ("t,omega,V_a\n1,259.2,23.7\n2,fast,23.7\n3,259.2,23.7\n",
                    ["line 3, column 'omega'", "must be a number", "'fast'"]),
    "too few rows": ("t,omega,V_a\n1,259.2,23.7\n",
                     ["too few data rows", "need >= 3", "got 1"]),
    "time backwards": ("t,omega,V_a\n1,259.2,23.7\n3,259.2,23.7\n2,259.2,23.7\n",
                       ["line 4, column 't'", "must increase strictly", "got 2 s after 3 s"]),
    "empty file": ("", ["no header row"]),
}


@pytest.mark.parametrize("case", sorted(BAD_CSV))
def test_bad_csv_is_one_line_exit_2(case, tmp_path, capsys):
    text, parts = BAD_CSV[case]
    f = tmp_path / "bad.csv"
    f.write_text(text)
    line = error_line(["identify", "motor", "--csv", str(f)], capsys)
    assert line.startswith(f"pendolo identify: error: {f}: ")
    for part in parts:
        assert part in line


@pytest.mark.parametrize(("argv", "parts"), [
    (["rig", "--csv", "{logs}/friction.csv"], ["missing column 'duty'"]),
    (["friction", "--csv", "{logs}/missing.csv"], ["missing.csv: cannot read CSV file"]),
    (["motor", "--csv", "{logs}/motor.csv", "--voltage", "24"],
     ["either as the column 'V_a' or as the voltage option (--voltage 24)"]),
    (["motor", "--csv", "{logs}/motor.csv", "--voltage", "0"],
     ["--voltage must be nonzero with |V| <= 10000 V", "got 0.0"]),
    (["motor", "--csv", "{logs}/motor.csv", "--voltage=-1e6"],
     ["--voltage must be nonzero with |V| <= 10000 V (of the sign of the speeds), got "
      "-1000000.0"]),
    (["rig", "--csv", "{logs}/rig.csv", "--known-b", "1e3"],
     ["--known-b must be >= 0 N s/m and <= 100 N s/m, got 1000.0"]),
    (["motor", "--csv", "{logs}/motor.csv", "--start", "5", "--stop", "2"],
     ["--start must be < --stop, got 5.0 and 2.0"]),
    (["friction", "--csv", "{logs}/friction.csv", "--stop", "nan"],
     ["--stop must be a finite time in s, got nan"]),
    (["rig", "--csv", "{logs}/rig.csv", "--known-b", "-1"], ["--known-b must be >= 0"]),
    (["rig", "--csv", "{logs}/rig.csv", "--plot", "fit.svg"], ["--plot must name a .png"]),
    (["demo-log", "rig", "--json"], ["--json needs --output FILE"]),
    (["demo-log", "rig", "--noise", "-1"], ["--noise must be >= 0 ticks"]),
    (["demo-log", "rig", "-o", "{logs}/no/such/dir/r.csv"], ["output directory"]),
])
def test_bad_options_are_one_line_exit_2(argv, parts, logs, capsys):
    line = error_line(["identify", *[a.format(logs=logs) for a in argv]], capsys)
    for part in parts:
        assert part in line


def test_rig_log_without_coast_says_what_to_do(tmp_path, capsys):
    rows = "".join(f"{0.01 * k},{0.1 if k > 5 else 0},{k * k},-1000,brake\n"
                   for k in range(40))
    f = tmp_path / "brake.csv"
    f.write_text("t,duty,x_ticks,phi_ticks,bridge\n" + rows)
    line = error_line(["identify", "rig", "--csv", str(f)], capsys)
    assert "'coast' rows to fit b, got 0" in line and "--known-b" in line


def test_params_are_rejected_before_the_csv_is_read(tmp_path, capsys):
    # what tests/cli/test_cli_common.py needs: a bad --params wins over a missing CSV
    bad = tmp_path / "bad.toml"
    bad.write_text("[cartpole]\nM = -1\n")
    for tail in (["motor", "--csv", "x.csv"], ["rig", "--csv", "x.csv"],
                 ["demo-log", "rig"]):
        line = error_line(["identify", "--params", str(bad), *tail], capsys)
        assert "cartpole.M" in line
    line = error_line(["identify", "friction", "--csv", "x.csv", "--params", str(bad)],
                      capsys)
    assert "cartpole.M" in line


def test_demo_log_with_unsimulable_params(tmp_path, capsys):
    p = tmp_path / "strong.toml"
    p.write_text("[motor]\nV_max = 200.0\n")                # the steps hit the end stops
    line = error_line(["identify", "--params", str(p), "demo-log", "rig"], capsys)
    assert "cannot simulate a rig log" in line and "end stop" in line


def test_help_lists_the_methods(capsys):
    with pytest.raises(SystemExit) as info:
        main(["identify", "--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for method in ("motor", "friction", "rig", "demo-log"):
        assert method in out


@pytest.fixture(scope="module")
def dry_log(tmp_path_factory):
    """A demo rig log with 0.1 N of the cart's dry friction, 1 tick of jitter."""
    import contextlib
    import io

    d = tmp_path_factory.mktemp("dry")
    (d / "dry.toml").write_text(TRUE_TOML.replace("b = 0.25\n", "b = 0.25\nF_c = 0.1\n"))
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["identify", "--params", str(d / "dry.toml"), "demo-log", "rig",
                     "--noise", "1", "-o", str(d / "dry.csv")]) == 0
    return d / "dry.csv"


def test_rig_warns_in_text_and_json_when_the_model_misses_dry_friction(dry_log, capsys):
    assert main(["identify", "rig", "--csv", str(dry_log)]) == 0      # a warning, not an error
    out = capsys.readouterr().out
    assert "\n  warning: the model does not explain the log: x_ticks residual RMS" in out
    assert "--fit ...,F_c" in out
    assert "noise + quantisation explain: x " in out and "count offsets: x " in out
    doc = run_json(["identify", "rig", "--csv", str(dry_log)], capsys)
    assert any("does not explain the log" in w for w in doc["warnings"])
    assert doc["fitted"] == ["R_a", "b", "V_max", "offset"]


def test_rig_fit_option_adds_dry_friction(dry_log, capsys):
    doc = run_json(["identify", "rig", "--csv", str(dry_log), "--fit",
                    "R_a,b,V_max,F_c,offset"], capsys)
    est = doc["estimates"]
    # pendolo's own model made this log, 1 tick of jitter: b and F_c within 1 %
    assert est["F_c"]["value"] == pytest.approx(0.1, rel=1e-2) and est["F_c"]["unit"] == "N"
    assert est["b"]["value"] == pytest.approx(0.25, rel=1e-2)
    assert doc["warnings"] == [] and "F_c" not in doc["assumed"]
    assert main(["identify", "rig", "--csv", str(dry_log), "--fit", "R_a,b,V_max,F_c"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"\n  F_c +0\.\d+ +N +\+- ", out)              # the fitted row
    assert "(initial rest)" in out and "warning" not in out


@pytest.mark.parametrize(("options", "parts"), [
    (["--fit", "R_a,friction"], ["--fit must list names from R_a, b, V_max, F_c, v_c, "
                                 "dead_band, offset, got 'friction' in 'R_a,friction'"]),
    (["--fit", "offset"], ["--fit must name at least one of"]),
    (["--fit", "R_a,b,V_max", "--known-b", "0.1"], ["--fit must not list b when b is given"]),
])
def test_bad_fit_option_is_one_line_exit_2(options, parts, logs, capsys):
    line = error_line(["identify", "rig", "--csv", str(logs / "rig.csv"), *options], capsys)
    for part in parts:
        assert part in line


def test_rig_table_columns_line_up(dry_log, capsys):
    # the review's table: a 7-digit F_c (1.70122e-10) pushed its unit and error right
    assert main(["identify", "rig", "--csv", str(dry_log), "--fit",
                 "R_a,b,V_max,F_c,dead_band,offset"]) == 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines()
            if re.match(r"  (R_a|b|V_max|F_c|dead_band|b \+ D_emf|G) ", line)]
    assert len(rows) == 7
    for mark in ("+- ", "95 % ["):
        assert len({row.index(mark) for row in rows}) == 1, (mark, rows)
    units = {row.index(" " + unit + " ", 12) for row, unit in
             zip(rows, ("Ohm", "N s/m", "V", "N", "1", "N s/m", "N"), strict=True)}
    assert len(units) == 1, rows


def test_an_undetermined_estimate_is_said_so_in_text(logs, capsys):
    # no dry friction in the log: the width v_c of its tanh is not determined by it
    assert main(["identify", "rig", "--csv", str(logs / "rig.csv"), "--fit",
                 "R_a,b,V_max,F_c,v_c,offset"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and "nan" not in out
    v_c = next(line for line in out.splitlines() if line.startswith("  v_c "))
    assert "+- ?" in v_c and "not determined by the log" in v_c and "inf" not in v_c
    assert "warning: the log does not determine v_c" in out


def test_help_states_the_ranges(capsys):
    for argv, parts in ((["motor"], ["nonzero, |V| <= 10000", "sign of the speeds"]),
                        (["rig"], ["[N s/m], 0 to 100"]),
                        (["demo-log"], ["with -o: print one JSON document",
                                        "without -o the CSV itself goes to standard"])):
        with pytest.raises(SystemExit):
            main(["identify", *argv, "--help"])
        out = " ".join(capsys.readouterr().out.split())       # argparse wraps the lines
        for part in parts:
            assert part in out, (argv, part)
