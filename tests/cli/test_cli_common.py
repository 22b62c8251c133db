"""What every command shares: --params, one-line errors with exit 2, a fast --help."""

import json
import math
import random
import subprocess
import sys

import pytest

from pendolo.cli import NEGATIVE_NUMBER, build_parser, main, parse
from pendolo.params import fields_of, preset

# Extra arguments a command needs besides --params to get as far as loading them.
EXTRA_ARGS: dict[str, list[str]] = {"identify": ["motor", "--csv", "x.csv"],
                                    "learn": ["-o", "policy.npz"],
                                    "rig": ["virtual", "--link", "rig.link"]}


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


# ---------------------------------------------------------------- the parser's own errors


@pytest.mark.parametrize(("argv", "prog", "unknown"), [
    (["simulate", "extra"], "pendolo simulate", "extra"),
    (["tune", "--gains", "x"], "pendolo tune", "--gains x"),
    (["identify", "motor", "--csv", "x.csv", "extra"], "pendolo identify motor", "extra"),
    (["identify", "--bogus", "motor", "--csv", "x.csv"], "pendolo identify", "--bogus"),
    (["--bogus", "model"], "pendolo", "--bogus"),
])
def test_unknown_arguments_name_the_command_they_were_given_to(argv, prog, unknown, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == (f"{prog}: error: unrecognized arguments: {unknown} "
                            f"(see {prog} --help)\n")


@pytest.mark.parametrize("value", ["-1", "-0.5", "-.5", "-3.", "-1e3", "-2E-3", "-1.5e+2",
                                   "-inf", "-INF", "-Infinity", "-nan"])
def test_a_negative_number_is_an_options_value(value):
    args = parse(build_parser(), ["openloop", "--impulse", value])
    expected = float(value)                     # the reference: Python's own reading
    assert math.isnan(args.impulse) if math.isnan(expected) else args.impulse == expected


def test_the_number_pattern_reads_what_float_reads():
    rng = random.Random(7)
    samples = [-rng.uniform(0, 10) * 10.0 ** rng.randint(-300, 300) for _ in range(200)]
    for x in [*samples, -0.0, -1e-320, -math.inf, -5e-324]:
        assert NEGATIVE_NUMBER.match(repr(x)), repr(x)
    for text in ["-x", "-o", "--json", "-1x", "-e3", "-1e", "-in", "-", "--1", "-1-2"]:
        assert not NEGATIVE_NUMBER.match(text), text
        with pytest.raises(ValueError):
            float(text)


def test_a_value_that_looks_like_an_option_says_how_to_give_it(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--csv", "-x.csv"])
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("pendolo simulate: error: argument --csv: expected one argument; "
                          "write --csv=VALUE for a value that starts with '-' (see pendolo "
                          "simulate --help)")
    assert parse(build_parser(), ["simulate", "--csv=-x.csv"]).csv == "-x.csv"


def test_no_help_shows_a_doubled_percent_sign():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert "%%" not in parser.format_help()
    for name, p in sub.choices.items():
        assert "%%" not in p.format_help(), name
    assert "+-20 % R_a" in sub.choices["tune"].format_help().replace("\n", " ")


# ---------------------------------------------------------------- tables that line up


@pytest.mark.parametrize("name", ["thesis", "consistent-rod"])
def test_params_text_columns_line_up(name, capsys):
    # consistent-rod's I = 0.11 * 0.25 / 12 has a 19-digit repr, wider than the column was
    assert main(["params", "--preset", name]) == 0
    lines = capsys.readouterr().out.splitlines()
    fields = fields_of(preset(name), base=name)
    rows = lines[1:1 + len(fields)]
    ends = {row.index(repr(f.value), len(f"  {f.section}.{f.name}")) + len(repr(f.value))
            for row, f in zip(rows, fields, strict=True)}
    docs = {row.rindex(f.doc) for row, f in zip(rows, fields, strict=True)}
    assert len(ends) == 1 and len(docs) == 1              # right-aligned values, one doc column
