"""The report builder: sections, embedded figures, no external URLs, thesis columns, helpers."""

import base64
import html
import io
import math
import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from pendolo.controllers import gains as gains_module
from pendolo.params import params_from_mapping, preset
from pendolo.report import (
    PENDING,
    SECTIONS,
    Column,
    Context,
    ReportOptions,
    Section,
    Table,
    build_report,
    write_report,
)
from pendolo.report import results as report_results
from pendolo.report.fall import MODELS, fall_time, fall_times, plot_fall_times
from pendolo.report.html import fmt, fmt_pct, fmt_poly, fmt_roots, render_table
from pendolo.report.sections import (
    closed_loop_section,
    commands_section,
    errata_section,
    nyquist_section,
)
from pendolo.report.summary import summary_text

IMG = re.compile(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"')


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The whole report for the thesis preset (quick runs), written with its figures."""
    folder = tmp_path_factory.mktemp("report")
    calls = []
    report = build_report(options=ReportOptions.quick(),
                          progress=lambda i, n, title, s: calls.append((i, n, title)))
    written = write_report(report, folder / "report.html", figures_dir=folder / "figures")
    return report, written, calls


def test_every_section_is_there_in_order(built):
    report, _, calls = built
    assert len(report.titles) == len(SECTIONS)
    positions = [report.html.index(f"{i}. {t}") for i, t in enumerate(report.titles, 1)]
    assert positions == sorted(positions)
    for title in ("The rig and its parameters", "Equilibria and their stability",
                  "Linearisation and transfer functions", "The motor and the complete rig",
                  "The open-loop response to a tap", "The closed loop after a tap",
                  "Loop functions and the Nyquist criterion",
                  "The closed loop, frame by frame", "The mass distribution and the fall",
                  "What the printed gains mean: the investigation", "The autotuned gains",
                  "Errata", "Reproducing this report"):
        assert title in report.titles
    assert [c[0] for c in calls] == list(range(1, len(SECTIONS) + 1))   # one per section


def test_figures_are_embedded_decodable_pngs(built):
    report, written, _ = built
    embedded = [base64.b64decode(m) for m in IMG.findall(report.html)]
    names = [f["name"] for s in report.data["sections"] for f in s["figures"]]
    assert len(embedded) == len(names) == len(report.figures) >= 6
    assert {"openloop", "filmstrip", "mass_distribution", "closed_loop_theory",
            "closed_loop_practical", "closed_loop_tuned", "nyquist_theory_inner_p_only",
            "nyquist_theory_inner", "nyquist_theory_outer", "nyquist_tuned_outer"} <= set(names)
    for png, name in zip(embedded, names, strict=True):
        assert png == report.figures[name]
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5_000
        with Image.open(io.BytesIO(png)) as im:
            assert im.width >= 300 and im.height >= 150
    files = sorted(p.rsplit("/", 1)[-1] for p in written["figures"])
    assert files == sorted(f"{n}.png" for n in names)


def test_self_contained_no_external_urls(built):
    report, written, _ = built
    text = Path(written["html"]).read_text(encoding="utf-8")
    assert text == report.html
    assert "http://" not in text and "https://" not in text
    assert "<script" not in text and "<link" not in text
    assert all(src.startswith("data:image/png;base64,")
               for src in re.findall(r'src="([^"]*)"', text))
    assert "<style>" in text and text.startswith("<!DOCTYPE html>")


def test_inferred_parameters_are_marked(built):
    report, _, _ = built
    rig = next(s for s in report.data["sections"] if s["key"] == "rig")
    table = rig["tables"]["parameters"]
    status = {row[0]: row[table["columns"].index("status")] for row in table["rows"]}
    for key in ("motor.R_a", "motor.V_max", "timing.T_s"):
        assert status[key] == "inferred"
    for key in ("motor.L_a", "motor.J_m", "motor.beta", "cartpole.eta"):
        assert status[key] == "neglected"
    assert status["cartpole.M"] == "thesis"
    assert re.search(r'<tr class="inferred"><td class="txt">motor\.R_a</td>', report.html)


def test_thesis_columns_with_relative_errors(built):
    report, _, _ = built
    linear = next(s for s in report.data["sections"] if s["key"] == "linear")
    table = linear["tables"]["transfer"]
    assert table["columns"] == ["quantity", "thesis (ch. 12)", "pendolo", "rel. error"]
    for _, printed, ours, err in table["rows"]:
        assert err == pytest.approx((ours - printed) / abs(printed))
        assert abs(err) < 0.01                 # the thesis' rounding, under 1 %
    plant = next(s for s in report.data["sections"] if s["key"] == "plant")
    gain = plant["tables"]["complete_plant"]["rows"][0]
    assert gain[1] == 27718 and gain[3] == pytest.approx(0.0207, abs=1e-3)   # docs/thesis.md


def test_adding_a_section_is_one_function():
    def hello(ctx):
        table = Table("numbers", ["what", Column("value"), Column("thesis", thesis=True)],
                      [["pi", math.pi, 3.14]], "A table")
        return Section("Hello", ["<p>hi</p>", table], commands=[ctx.command("model")],
                       data={"answer": 42})

    report = build_report(sections=[hello, commands_section])
    assert report.titles == ["Hello", "Reproducing this report"]
    hello_data = report.data["sections"][0]
    assert hello_data["tables"]["numbers"]["rows"] == [["pi", math.pi, 3.14]]
    assert hello_data["data"] == {"answer": 42} and "3.1416" in report.html
    assert report.data["commands"] == ["pendolo model"]
    custom = build_report(params_from_mapping({"cartpole": {"M": 0.8}}),
                          params_file="my rig.toml", sections=[hello, commands_section])
    assert custom.data["sections"][0]["tables"]["numbers"]["columns"] == ["what", "value"]
    assert custom.data["commands"] == ["pendolo model --params 'my rig.toml'"]
    assert "thesis" not in render_table(Table("t", ["a", Column("b", thesis=True)],
                                              [["x", 1.0]]), thesis=False)


def test_a_new_gain_preset_appears_in_the_closed_loop(monkeypatch):
    extra = dict(gains_module.GAIN_PRESETS)
    extra["mine"] = gains_module.GAIN_PRESETS["theory"]
    monkeypatch.setattr(gains_module, "GAIN_PRESETS", extra)
    assert report_results.gain_sets()[-1] == "mine"
    ctx = Context(preset(), ReportOptions(closedloop_s=0.2))
    section = closed_loop_section(ctx)
    rows = section.tables[1].rows
    assert [r[0] for r in rows] == list(extra)
    assert set(section.data["closed_loop"]) == set(extra)


def test_context_knows_the_thesis_preset():
    assert Context(preset()).thesis
    assert not Context(preset("consistent-rod")).thesis
    assert not Context(params_from_mapping({"cartpole": {"L": 0.3}})).thesis
    ctx = Context(preset())
    assert ctx.cached("k", lambda: [1]) is ctx.cached("k", lambda: [2])


def test_errata_cover_the_thesis_errata():
    section = errata_section(Context(preset()))
    chapters = [row[0] for row in section.tables[0].rows]
    for chapter in ("ch. 6", "ch. 8", "ch. 11", "ch. 12", "ch. 15"):
        assert chapter in chapters
    text = " ".join(row[1] for row in section.tables[0].rows)
    assert "0.075 kg" in text and "L_a / R_a" in text and "(3 g / (2 d))" in text


# ---- number formatting


def test_formatting():
    assert fmt(5.4277e-3) == "0.0054277" and fmt(28291.128) == "28291"
    assert fmt(101384.6) == "101385" and fmt(3.0064e6) == "3.0064e6"
    assert fmt(-2.5e-5) == "-2.5e-5" and fmt(0.0) == "0" and fmt(None) == "—"
    assert fmt(True) == "yes" and fmt("a<b") == "a&lt;b" and fmt(np.float64(1.5)) == "1.5"
    assert fmt(complex(-6.04, -67.3)) == "-6.04 - 67.3j"
    assert fmt_roots([5.4225j, -5.4225j]) == "±5.4225j"
    assert fmt_roots([complex(5.7779), 0j]) == "5.7779, 0"
    assert fmt_pct(0.0207) == "+2.07 %" and fmt_pct(-1e-17) == "0.00 %" and fmt_pct(None) == "—"
    assert fmt_poly([1.0, 0.16904, -33.5, 0.0]) == "s^3 + 0.16904 s^2 - 33.5 s"
    with pytest.raises(ValueError, match="2 cells for 3 columns"):
        Table("bad", ["a", "b", "c"], [[1, 2]])


# ---- the mass-distribution argument (thesis ch. 15)


def test_fall_time_matches_the_small_angle_closed_form():
    # small angles: alpha = alpha0 cosh(w t), so t = acosh(alpha_end / alpha0) / w, w2 = w^2
    for w2 in (5.0, 29.43, 196.2):
        t = fall_time(w2, 1e-5, 1e-3)
        assert t == pytest.approx(math.sqrt(1.0 / w2) * math.acosh(100.0), rel=1e-6)
    # 1 to 30 degrees: sin(alpha) < alpha, so the real fall is slower, by a little
    w2 = 1.5 * 9.81 / 0.5
    closed = math.sqrt(1 / w2) * math.acosh(30.0)
    t = fall_time(w2, math.radians(1), math.radians(30))
    assert closed < t < 1.01 * closed


def test_fall_times_scale_with_the_model_and_the_length():
    res = fall_times([0.1, 0.4, 1.6], g=9.81)
    tip, rod, thesis = res.times["tip"], res.times["uniform"], res.times["thesis"]
    assert tip / rod == pytest.approx(np.full(3, math.sqrt(1.5)), rel=1e-7)
    assert rod / thesis == pytest.approx(np.full(3, math.sqrt(2.0)), rel=1e-7)
    assert tip[1] / tip[0] == pytest.approx(2.0, rel=1e-7)        # t grows as sqrt(d)
    assert MODELS["uniform"][0] == 1.5 and MODELS["tip"][0] == 1.0


def test_fall_time_plot_shows_both_models():
    res = fall_times(np.linspace(0.1, 1.5, 5))
    _, ax = plot_fall_times(res, mark_length=0.5)
    lines = {line.get_label(): line for line in ax.get_lines()}
    rod = next(v for k, v in lines.items() if k.startswith("uniform rod"))
    tip = next(v for k, v in lines.items() if k.startswith("mass at the tip"))
    assert np.allclose(rod.get_ydata(), res.times["uniform"])
    assert np.allclose(tip.get_xdata(), res.lengths)
    assert "this rig's rod, 0.5 m" in lines
    assert ax.get_xlabel() == "rod length d [m]" and ax.get_ylabel() == "fall time [s]"
    assert ax.get_xlim()[1] >= 1.5 and ax.get_ylim()[0] == 0.0
    assert "1 to 30 degrees" in ax.get_title()


def _section(report, key):
    return next(s for s in report.data["sections"] if s["key"] == key)


def test_nothing_is_pending_and_every_new_command_is_listed(built):
    report, _, _ = built
    assert PENDING == () and "Not yet in this report" not in report.html
    commands = report.data["commands"]
    for cmd in ("pendolo loops --gains theory --json --plot nyquist_theory.png",
                "pendolo loops --gains theory --discrete --json",
                "pendolo gains --investigate --json", "pendolo tune --json"):
        assert cmd in commands
    assert _section(report, "reproduce")["data"]["commands"][:len(commands)] == commands


def test_l_x_printed_against_computed(built):
    # thesis ch. 15:
    # L_X = 4.9062e5 (s -+ 5.425)(s + 10.36) / (s^2 (s + 10.59)(s^2 + 12.08 s + 4460))
    report, _, _ = built
    table = _section(report, "plant")["tables"]["l_x"]
    assert table["columns"] == ["quantity", "thesis", "pendolo", "rel. error"]
    rows = {r[0]: r for r in table["rows"]}
    assert rows["L_X gain (zeros-poles-gain form)"][1] == 4.9062e5
    assert rows["L_X gain (zeros-poles-gain form)"][3] == pytest.approx(0.0233, abs=1e-3)
    assert rows["L_X poles at s = 0 (count)"][2] == 2
    assert [r[1] for r in table["rows"] if r[0].startswith("L_X zero")] == [5.425, -5.425, -10.36]
    for _, printed, ours, err in table["rows"]:
        if err is not None:
            assert err == pytest.approx((ours - printed) / abs(printed))
            assert abs(err) < 0.025                     # the thesis' V_max ~ 23.5 V: ~2 %


def test_nyquist_tables_state_n_p_z_for_every_gain_set(built):
    report, _, _ = built
    nyq = _section(report, "nyquist")
    assert set(nyq["tables"]) == {"nyquist_theory", "nyquist_practical", "nyquist_tuned"}
    theory = nyq["tables"]["nyquist_theory"]
    cols = theory["columns"]
    assert cols[:7] == ["loop", "N", "P", "Z", "verdict", "GM [dB]", "PM [deg]"]
    assert cols[7:] == ["z: " + c for c in cols[1:7]]
    by = {r[0].split(":")[0]: dict(zip(cols, r, strict=True)) for r in theory["rows"]}
    # docs/tuning.md, ch. 15 reproduced: P alone +0, 1, 1; PI +1, 1, 0; outer -2, 0, 2
    assert [by["P alone"][k] for k in ("N", "P", "Z", "verdict")] == [0, 1, 1, "unstable"]
    assert [by["inner"][k] for k in ("N", "P", "Z", "verdict")] == [1, 1, 0, "stable"]
    assert [by["outer"][k] for k in ("N", "P", "Z", "z: N")] == [-2, 0, 2, -2]
    assert by["whole cascade"]["verdict"] == "unstable"
    tuned = {r[0].split(":")[0]: r for r in nyq["tables"]["nyquist_tuned"]["rows"]}
    assert tuned["inner"][4] == "unstable" and tuned["outer"][4] == "stable"
    assert tuned["whole cascade"][4] == "stable" and tuned["whole cascade"][10] == "stable"
    assert "unstable by design" in report.html


def test_nyquist_figures_through_what_was_drawn():
    ctx = Context(preset(), ReportOptions.quick())
    section = nyquist_section(ctx)
    plots = {p.name: p for p in section.plots}
    assert list(plots) == ["nyquist_theory_inner_p_only", "nyquist_theory_inner",
                           "nyquist_theory_outer", "nyquist_tuned_outer"]
    expect = {"nyquist_theory_inner_p_only": "N = +0, P = 1, Z = P - N = 1: unstable",
              "nyquist_theory_inner": "N = +1, P = 1, Z = P - N = 0: stable",
              "nyquist_theory_outer": "N = -2, P = 0, Z = P - N = 2: unstable",
              "nyquist_tuned_outer": "N = +1, P = 1, Z = P - N = 0: stable"}
    for name, plot in plots.items():
        full, zoom = plot.fig.axes[:2]
        assert expect[name] in full.get_title() and expect[name] in plot.caption
        assert full.get_xlabel() == "Re L(jω)" and full.get_ylabel() == "Im L(jω)"
        assert sum(len(line.get_xdata()) for line in full.get_lines()) > 100
        half = 12.0 if name == "nyquist_theory_outer" else 2.0   # its loops ~10 wide
        assert zoom.get_xlim() == pytest.approx((-1.0 - half, -1.0 + half))
        assert zoom.get_ylim() == pytest.approx((-half, half))
        assert any(h.get_label() == "-1" for h in full.get_legend_handles_labels()[0])


def test_investigation_and_tuning_sections(built):
    report, _, _ = built
    inv = _section(report, "investigation")
    sims = inv["tables"]["simulations"]["rows"]
    assert len(sims) == 2 * 3                     # quick: theory, practical x 3 scalings, 5 ms
    assert {r[2] for r in sims} == {5.0}
    assert inv["data"]["investigation"]["findings"]
    for finding in inv["data"]["investigation"]["findings"]:
        assert html.escape(finding) in report.html
    assert "No reading of the firmware makes either printed gain set" in report.html
    tuning = _section(report, "tuning")
    rigs = tuning["tables"]["rigs"]["rows"]
    # the seven rigs (nominal, R_a, b, V_max +-20 %), each plain, delayed and with jitter
    assert rigs[0][0] == "nominal" and len(rigs) == 7 * 3
    assert all(r[-1] == "yes" for r in rigs)
    assert tuning["data"]["evaluation"]["meets"] is True
    assert set(tuning["data"]["margins"]) == {"inner", "outer"}
    assert "pendolo tune --json" in tuning["commands"]


def test_the_summary_says_what_matters(built):
    report, written, _ = built
    text = summary_text(report.data, written["html"])
    lines = text.splitlines()
    assert lines[-1] == f"Report: {written['html']}"
    assert any(line.split()[:3] == ["L_Phi", "gain", "27718"] and "+2.07 %" in line
               for line in lines)
    assert any(line.split()[:2] == ["L_X", "gain"] and "+2.33 %" in line for line in lines)
    verdicts = {line.split()[0]: line for line in lines
                if line.startswith(("  theory", "  practical", "  tuned")) and "|" in line}
    assert verdicts["tuned"].split()[1:4] == ["unstable", "|", "unstable"]
    assert verdicts["tuned"].split()[-3:] == ["stable", "|", "stable"]
    settle = [line.split() for line in lines if line.startswith("  theory") and "|" not in line]
    assert settle[0][1:3] == ["never", "never"] and "FAULT" in settle[0]
    only = summary_text({"sections": [], "thesis_columns": False}, "r.html")
    assert only == "Report: r.html"
