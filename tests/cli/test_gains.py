"""``pendolo gains``: the presets, and the investigation whose table docs/tuning.md holds."""

import contextlib
import io
import json
from pathlib import Path

import pytest

import pendolo.design.investigate as inv_module
from pendolo.cli import main
from pendolo.design.investigate import Investigation, docs_block

DOCS = Path(__file__).resolve().parents[2] / "docs" / "tuning.md"


@pytest.fixture(scope="module")
def investigation():
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        assert main(["gains", "--investigate", "--json"]) == 0
    return json.loads(out.getvalue()), err.getvalue()


def test_investigation_rows(investigation):
    doc, err = investigation
    assert err == ""                                   # no progress with --json
    rows = doc["simulations"]
    assert len(rows) == 24
    assert {(r["gains"], r["scaling"]) for r in rows} == {
        (g, s) for g in ("theory", "practical") for s in ("continuous", "per-sample", "berk")}
    assert sorted({r["T_s"] for r in rows}) == [0.001, 0.002, 0.005, 0.01]
    assert doc["claim"]["phi_settle_s"] == 1.0 and doc["claim"]["x_settle_s"] == 10.0
    assert doc["findings"] and all(isinstance(f, str) for f in doc["findings"])


def test_docs_table_is_the_command_s(investigation):
    # docs/tuning.md's block between the markers is regenerated from the command's rows
    doc, _ = investigation
    expected = Investigation.from_dict(doc).markdown()
    assert docs_block(DOCS.read_text(encoding="utf-8")) == expected, (
        "docs/tuning.md is out of date: paste `Investigation.from_dict(json).markdown()` "
        "from `pendolo gains --investigate --json` between the markers")


def test_text_output_of_the_investigation(monkeypatch, capsys):
    small = inv_module.investigate(gain_sets=["practical"], scalings=["per-sample"],
                                   sample_times=[0.002], filters=[], progress=False)
    monkeypatch.setattr(inv_module, "investigate", lambda *a, **k: small)
    assert main(["gains", "--investigate"]) == 0
    out = capsys.readouterr().out
    assert "| practical | per-sample | 2 |" in out and "Findings:" in out
    assert "<!--" not in out


def test_presets(capsys):
    assert main(["gains"]) == 0
    out = capsys.readouterr().out
    assert "theory" in out and "practical" in out and "-0.00047" in out and "1.73" in out
    assert main(["gains", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["presets"]["practical"]["ki_phi"] == 3.0
    assert doc["presets"]["theory"]["kd_x"] == -0.00047
