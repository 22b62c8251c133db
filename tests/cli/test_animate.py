"""``pendolo animate``: GIF frames and size, the filmstrip, MP4 without ffmpeg, bad input."""

import json

import pytest
from PIL import Image

from pendolo.cli import main
from pendolo.viz import animation


def test_five_second_gif_frames_and_size(tmp_path, capsys):
    out = tmp_path / "tap.gif"
    assert main(["animate", "--duration", "5", "-o", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    # the record runs 5 s from the release plus the calibration sample: 126 frames at 25 fps
    assert doc["animation"]["frames"] == 126 and doc["animation"]["fps"] == 25
    with Image.open(out) as im:
        assert im.n_frames == 126 and im.size == (640, 320)
        assert im.info["duration"] == 40
    assert out.stat().st_size < 3_000_000                   # a 5 s GIF stays small
    assert doc["animation"]["size_bytes"] == out.stat().st_size
    assert doc["scenario"] == "tap" and doc["controller"] == "cascade:theory"


def test_text_output_and_filmstrip(tmp_path, capsys):
    out, strip = tmp_path / "a.gif", tmp_path / "strip.png"
    assert main(["animate", "--gains", "practical", "--scenario", "tilt:2", "--duration",
                 "0.4", "--fps", "5", "-o", str(out), "--filmstrip", str(strip),
                 "--frames", "4"]) == 0
    text = capsys.readouterr().out
    assert f"wrote {out}: 3 frames at 5 fps" in text and f"wrote {strip}: 4 instants" in text
    with Image.open(out) as im:
        assert im.n_frames == 3
    assert strip.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_mp4_without_ffmpeg_is_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(animation.shutil, "which", lambda name: None)
    out = tmp_path / "run.mp4"
    assert main(["animate", "-o", str(out)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert captured.out == "" and len(lines) == 1 and "ffmpeg" in lines[0]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("argv", "key"),
    [(["-o", "x.avi"], "x.avi"),
     (["-o", "nowhere/x.gif"], "nowhere"),
     (["--fps", "0"], "--fps"),
     (["--fps", "500"], "--fps"),
     (["--frames", "0"], "--frames"),
     (["--frames", "3"], "--frames needs --filmstrip F.png, got only --frames 3"),
     (["--filmstrip-span", "0:1"], "--filmstrip-span needs --filmstrip F.png"),
     (["--filmstrip", "s.png", "--frames", "25"], "--frames must be >= 1 and <= 24, got 25"),
     (["--filmstrip", "strip.jpg"], "--filmstrip"),
     (["--scenario", "spin"], "scenario"),
     (["--duration", "-1"], "duration"),
     (["--gains", "nope"], "nope")],
)
def test_bad_input_is_one_line_exit_2(argv, key, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["animate", *argv]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert captured.out == "" and len(lines) == 1 and key in lines[0]
    assert not (tmp_path / "out" / "animation.gif").exists()


def test_the_output_help_says_which_directories_are_made(tmp_path, capsys, monkeypatch):
    from pendolo.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    text = " ".join(sub.choices["animate"].format_help().split())
    assert "out/ is made if missing; a file you name must be in an existing directory" in text
    monkeypatch.chdir(tmp_path)
    assert main(["animate", "-o", "nodir/x.gif"]) == 2
    assert "-o: output directory 'nodir' does not exist" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
