"""What every command shares: --params, one-line errors with exit 2, a fast --help."""

import json
import subprocess
import sys

import pytest

from pendolo.cli import build_parser, main

# Extra arguments a command needs besides --params to get as far as loading them.
EXTRA_ARGS: dict[str, list[str]] = {"identify": ["motor", "--csv", "x.csv"]}


def command_names():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return sorted(sub.choices)


BAD_FILES = {
    "negative": ("[cartpole]\nM = -1\n", "cartpole.M"),
    "string": ('[cartpole]\nm = "heavy"\n', "cartpole.m"),
    "unknown": ("[cartpole]\nmass = 1\n", "cartpole.mass"),
}


@pytest.mark.parametrize("command", command_names())
@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_every_command_rejects_a_bad_parameter_file(command, case, tmp_path, capsys):
    text, key = BAD_FILES[case]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    status = main([command, "--params", str(path), *EXTRA_ARGS.get(command, [])])
    out, err = capsys.readouterr()
    assert status == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and "Traceback" not in err


def test_help_does_not_import_heavy_libraries():
    code = ("import sys; from pendolo.cli import build_parser; build_parser(); "
            "heavy = [m for m in ('control', 'scipy', 'matplotlib', 'sympy', 'numpy') "
            "if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


def test_help_exits_zero(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    assert "params" in capsys.readouterr().out


def test_params_toml_is_loadable(tmp_path, capsys):
    assert main(["params", "--preset", "consistent-rod", "--toml"]) == 0
    path = tmp_path / "p.toml"
    path.write_text(capsys.readouterr().out)
    assert main(["params", "--params", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["cartpole"]["I"] == pytest.approx(0.11 * 0.25 / 12)


def test_params_text(capsys):
    assert main(["params"]) == 0
    out = capsys.readouterr().out
    assert "cartpole.M" in out and "kg" in out and "0.009175 kg m^2" in out
