"""Bad input the way a user meets it: some 200 mistakes through the real command line.

Each case runs ``python -m pendolo ARGV`` as a subprocess in a directory of its own that
holds a few ordinary files (a regular ``file.txt``, an empty ``adir/``, a valid parameter
file, gain file and logs) and the case's own files. Every case must end with exit status 2,
exactly one line on standard error naming the option or file (the case's expected
substrings), nothing on standard output, no traceback, nothing created, changed or removed
in its directory, and within a few seconds: a mistake is caught before the long work.

The cases run in a pool of three threads (the machine has two cores); the corpus files
that are awkward to write inline (binary, Latin-1, UTF-16) are in ``bad_inputs/``.
"""

from __future__ import annotations

import importlib
import os
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

from .cases import Case, case, corpus

FAST_S = 15.0        # a mistake must be caught long before any real work (tune: minutes)
TIMEOUT_S = 90.0
WORKERS = 3


def _log(header: str, rows: list[str]) -> str:
    return "# a log with one flaw\n" + header + "\n" + "\n".join(rows) + "\n"


MOTOR_ROWS = [f"{i},{4.12 + 0.001 * (i % 3):.4f},23.7" for i in range(60)]
FRICTION_ROWS = [f"{0.01 * i:.2f},{int(3000 * (1 - 0.97 ** i))},{(i % 3) - 1}"
                 for i in range(100)]
RIG_ROWS = [f"{0.01 * i:.2f},{0.1 if i < 20 else 0.0},{'brake' if i < 20 else 'coast'},"
            f"{i * i},{-(i % 5)}" for i in range(40)]

COMMON_FILES: dict[str, bytes | str] = {
    "file.txt": "a regular file, so that file.txt/... is under a file\n",
    "good.toml": "[cartpole]\nb = 0.2\n",
    "gains.toml": 'preset = "tuned"\nkp_x = -0.0008\n',
    "motor.csv": _log("t,rev_per_s,V_a", MOTOR_ROWS),
    "friction.csv": _log("t,x_ticks,phi_ticks", FRICTION_ROWS),
    "rig.csv": _log("t,duty,bridge,x_ticks,phi_ticks", RIG_ROWS),
}
COMMON_DIRS = ("adir",)


# ---------------------------------------------------------------- the cases

# how each command gets as far as loading its parameters
COMMANDS: dict[str, tuple[str, ...]] = {
    "params": ("params",),
    "model": ("model",),
    "openloop": ("openloop", "--duration", "1"),
    "simulate": ("simulate", "--duration", "1"),
    "loops": ("loops",),
    "gains": ("gains",),
    "tune": ("tune", "--max-evals", "0"),
    "animate": ("animate", "--duration", "1"),
    "report": ("report", "--quick"),
    "identify": ("identify", "motor", "--csv", "motor.csv"),
}

BAD_PARAMS: list[tuple[bytes | str, tuple[str, ...]]] = [
    ("[cartpole\nM = 1\n", ("not valid TOML",)),
    ("[cartpole]\nM = 1\nM = 2\n", ("not valid TOML",)),
    ("[cartpole]\nM = \n", ("not valid TOML",)),
    ("[cartpole]\nmass = 1\n", ("unknown key cartpole.mass",)),
    ("[wheels]\nn = 4\n", ("unknown section [wheels]",)),
    ('[cartpole]\nm = "heavy"\n', ("cartpole.m must be a number", "'heavy'")),
    ("[cartpole]\nM = true\n", ("cartpole.M must be a number, got True",)),
    ("[cartpole]\nM = [1, 2]\n", ("cartpole.M must be a number",)),
    ("[cartpole]\nM = -1\n", ("cartpole.M must be >= 0.01 kg and <= 50 kg", "-1")),
    ("[cartpole]\nM = 1000\n", ("cartpole.M must be >= 0.01 kg and <= 50 kg", "1000")),
    ("[cartpole]\nL = 20\n", ("cartpole.L must be >= 0.01 m and <= 5 m",)),
    ("[cartpole]\nm = 0\n", ("cartpole.m must be >= 0.001 kg",)),
    ("[cartpole]\nL = inf\n", ("cartpole.L must be a finite number, got inf",)),
    ("[cartpole]\ng = nan\n", ("cartpole.g must be a finite number, got nan",)),
    ("[motor]\nR_a = 1e308\n", ("motor.R_a must be > 0 Ohm and <= 1000 Ohm",)),
    ("[motor]\nV_max = -inf\n", ("motor.V_max must be a finite number",)),
    ("[cartpole]\nM = 1" + "0" * 400 + "\n", ("cartpole.M must be a number below 1e308",)),
    ("[sensors]\nrail_ticks = 1" + "0" * 40 + "\n", ("sensors.rail_ticks must be",)),
    ("[sensors]\nticks_per_rev = 2000.5\n", ("sensors.ticks_per_rev must be an integer",)),
    ("[sensors]\nrail_length = 0.4\nswitch_inset = 0.3\n", ("sensors.switch_inset must be <",)),
    ("[timing]\nT_s = 1e-7\n", ("timing.T_s must be >= 0.0001 s and <= 0.1 s",)),
    ("[timing]\nT_s = 0.5\n", ("timing.T_s must be >= 0.0001 s and <= 0.1 s",)),
    ("[motor]\nL_a = 1e-9\n", ("motor.L_a must be 0 or give L_a/R_a >= 1e-05 s",)),
    ("[motor]\ndead_band = 0.9\n", ("motor.dead_band must be >= 0 and <= 0.5",)),
    ("preset = 4\n", ("preset must be a string, got 4",)),
    ('preset = "nope"\n', ("preset must be one of thesis, consistent-rod",)),
    ("cartpole = 3\n", ("cartpole must be a table of values, got 3",)),
    (b"[cartpole]\x00\nM = 1\n", ("not valid TOML",)),
]

BAD_GAINS: list[tuple[bytes | str, tuple[str, ...]]] = [
    ("kp_phi = [\n", ("not valid TOML",)),
    ('preset = "theory"\nkp = 1.0\n', ("unknown key 'kp'",)),
    ('preset = "theory"\nkp_x = "fast"\n', ("kp_x must be a number", "'fast'")),
    ('preset = "theory"\nkd_phi = true\n', ("kd_phi must be a number, got True",)),
    ('preset = "theory"\nki_x = nan\n', ("ki_x must be a finite number, got nan",)),
    ('preset = "theory"\nkp_phi = inf\n', ("kp_phi must be a finite number, got inf",)),
    ('preset = "theory"\nkp_phi = 1e308\n', ("kp_phi must be >= -10000 and <= 10000",)),
    ('preset = "theory"\nkd_x = -1e5\n', ("kd_x must be >= -10000 and <= 10000",)),
    ('preset = "theory"\nki_phi = 1' + "0" * 400 + "\n", ("ki_phi must be a finite number",)),
    ('preset = "theory"\nscaling = "tustin"\n', ("scaling must be one of",)),
    ('preset = "theory"\nduty_limit = 1.5\n', ("duty_limit must be > 0 and <= 1",)),
    ('preset = "theory"\nphi_setpoint_limit_ticks = 0\n', ("phi_setpoint_limit_ticks must be",)),
    ('preset = "theory"\nphi_setpoint_limit_ticks = 1e12\n', ("phi_setpoint_limit_ticks",)),
    ('preset = 3\n', ("preset must be a string, got 3",)),
    ('preset = "best"\n', ("gain preset must be one of theory, practical, tuned",)),
    ("kp_phi = 0.1\n", ("missing key ki_phi",)),
    ('preset = "theory"\nscaling = "berk"\nki_phi = -1.0\n', ("ki_phi must have the sign",)),
    ('preset = "theory"\nscaling = "berk"\nkp_x = 0.0\n', ("kp_x must be != 0",)),
]

GAIN_COMMANDS = {"simulate": COMMANDS["simulate"], "animate": COMMANDS["animate"],
                 "loops": COMMANDS["loops"]}


def _param_cases() -> list[Case]:
    cmds = list(COMMANDS)
    out = []
    for i, (text, words) in enumerate(BAD_PARAMS):
        argv = COMMANDS[cmds[i % len(cmds)]]
        out.append(case(*argv, "--params", "bad.toml", files={"bad.toml": text},
                        expect=("bad.toml", *words)))
    for name in cmds:        # the undecodable files, through every command
        argv = COMMANDS[name]
        out.append(case(*argv, "--params", "bin.toml", files={"bin.toml": corpus("binary.toml")},
                        expect="bin.toml: not UTF-8 text (byte 0x89 at offset 0)"))
        out.append(case(*argv, "--params", "l1.toml",
                        files={"l1.toml": corpus("latin1_comment.toml")},
                        expect=("l1.toml: not UTF-8 text (byte 0xf9 at offset ",)))
        out.append(case(*argv, "--params", "absent.toml",
                        expect="absent.toml: cannot read parameter file (No such file"))
    out += [
        case("params", "--params", "u16.toml", files={"u16.toml": corpus("utf16.toml")},
             expect="u16.toml: not UTF-8 text (byte 0xff at offset 0)"),
        case("model", "--params", "adir", expect="adir: cannot read parameter file (Is a dir"),
        case("simulate", "--params", "/dev/zero", expect="/dev/zero: cannot read parameter file"
                                                         " (not a regular file)"),
        case("params", "--params", "", expect="--params must name a TOML file, got ''"),
        case("params", "--params", "own.toml", "--preset", "consistent-rod",
             files={"own.toml": 'preset = "thesis"\n[cartpole]\nb = 0.2\n'},
             expect=("own.toml", "preset = 'thesis' differs from --preset 'consistent-rod'")),
        case("params", "--preset", "nope", expect=("--preset", "invalid choice: 'nope'")),
        case("identify", "--params", "bad.toml", "rig", "--csv", "rig.csv",
             files={"bad.toml": "[motor]\nR_a = 0\n"}, expect="motor.R_a must be > 0 Ohm"),
        case("identify", "demo-log", "rig", "--params", "bad.toml",
             files={"bad.toml": "[motor]\nK = 50\n"}, expect="motor.K must be > 0 V s/rad"),
    ]
    return out


def _gain_cases() -> list[Case]:
    cmds = list(GAIN_COMMANDS)
    out = []
    for i, (text, words) in enumerate(BAD_GAINS):
        argv = GAIN_COMMANDS[cmds[i % len(cmds)]]
        out.append(case(*argv, "--gains", "g.toml", files={"g.toml": text},
                        expect=("g.toml", *words)))
    for argv in GAIN_COMMANDS.values():
        out.append(case(*argv, "--gains", "gbin.toml",
                        files={"gbin.toml": corpus("binary.toml")},
                        expect="gbin.toml: not UTF-8 text (byte 0x89 at offset 0)"))
        out.append(case(*argv, "--gains", "gl1.toml",
                        files={"gl1.toml": corpus("latin1_gains.toml")},
                        expect="gl1.toml: not UTF-8 text (byte 0xe0 at offset 32)"))
        out.append(case(*argv, "--gains", "nope",
                        expect="--gains must be a preset (theory, practical, tuned) or a TOML"))
    out += [
        case("simulate", "--gains", "absent.toml", expect="absent.toml: cannot read gain file"),
        case("loops", "--gains", "adir", expect="adir: cannot read gain file (Is a directory)"),
        case("animate", "--gains", "", expect="--gains must be a preset"),
        case("simulate", "--gains", "Theory", expect="got 'Theory'"),
        case("simulate", "--scaling", "tustin", expect=("--scaling", "invalid choice")),
        case("loops", "--scaling", "berk", "--gains", "g.toml",
             files={"g.toml": 'preset = "tuned"\nkd_x = 0.001\n'},
             expect="kd_x must have the sign of kp_x with scaling 'berk'"),
    ]
    return out


SCENARIOS = [
    ("tilt:abc", "the tilt [deg] must be a number, got 'abc'"),
    ("tilt:1e308", "the tilt [deg] must be between -180 and 180"),
    ("tilt:nan", "the tilt [deg] must be between -180 and 180"),
    ("tilt:-inf", "the tilt [deg] must be between -180 and 180"),
    ("tilt:", "the tilt [deg] must be a number, got ''"),
    ("tap:1e308", "the impulse [N s] must be between -100 and 100"),
    ("tap:x", "the impulse [N s] must be a number"),
    ("tap:1:2", "--scenario must be one of"),
    ("pulse:1", "--scenario must be one of"),
    ("pulse:x:1", "the force [N] must be a number"),
    ("pulse:1:-1", "the duration [s] must be between 0 and 1000"),
    ("pulse:1e9:1", "the force [N] must be between -1000 and 1000"),
    ("start:2", "--scenario must be one of"),
    ("spin", "--scenario must be one of"),
    ("TAP", "--scenario must be one of"),
    ("", "--scenario must be one of"),
]


def _option_cases() -> list[Case]:
    out = []
    for i, (spec, words) in enumerate(SCENARIOS):
        argv = ("simulate", "--duration", "1") if i % 2 == 0 else ("animate", "--duration", "1")
        out.append(case(*argv, "--scenario", spec, expect=words))
    sim = ("simulate",)
    out += [
        case(*sim, "--ts", "0", expect="--ts must be >= 0.0001 s and <= 0.1 s, got 0.0"),
        case(*sim, "--ts", "-1", expect="--ts must be >= 0.0001 s"),
        case(*sim, "--ts", "1e-7", expect="--ts must be >= 0.0001 s and <= 0.1 s, got 1e-07"),
        case(*sim, "--ts", "0.5", expect="--ts must be >= 0.0001 s and <= 0.1 s, got 0.5"),
        case(*sim, "--ts", "nan", expect="--ts must be a finite number, got nan"),
        case(*sim, "--ts", "inf", expect="--ts must be a finite number, got inf"),
        case(*sim, "--ts", "abc", expect=("argument --ts", "invalid float value: 'abc'")),
        case(*sim, "--ts", "0.05", "--duration", "0.01",
             expect="--duration must be >= the sample period T_s = 0.05 s, got 0.01"),
        case(*sim, "--duration", "0", expect="--duration must be >= the sample period"),
        case(*sim, "--duration", "-2", expect="--duration must be >= the sample period"),
        case(*sim, "--duration", "nan", expect="--duration must be a finite number, got nan"),
        case(*sim, "--duration", "inf", expect="--duration must be a finite number, got inf"),
        case(*sim, "--duration", "100000", expect=("--duration 100000 s", "20000000 samples",
                                                   "9 GB", "at most 2000000 samples")),
        case(*sim, "--ts", "0.0001", "--duration", "300", expect="3000000 samples"),
        case(*sim, "--duration", "1e308", expect="--duration must be <= 200000 s"),
        case(*sim, "--duration", "ten", expect=("argument --duration", "invalid float")),
        case(*sim, "--noise", "-1", expect="--noise must be >= 0 ticks and <= 100 ticks"),
        case(*sim, "--noise", "nan", expect="--noise must be a finite number, got nan"),
        case(*sim, "--noise", "inf", expect="--noise must be a finite number"),
        case(*sim, "--noise", "1e3", expect="--noise must be >= 0 ticks and <= 100 ticks"),
        case(*sim, "--seed", "-1", expect="--seed must be an integer >= 0 and < 2**32, got -1"),
        case(*sim, "--seed", str(2**32), expect="--seed must be an integer >= 0 and < 2**32"),
        case(*sim, "--seed", "1.5", expect=("argument --seed", "invalid int value: '1.5'")),
        case(*sim, "--seed", "abc", expect=("argument --seed", "invalid int value")),
        case(*sim, "--controller", "lqr", expect=("--controller", "unknown law 'lqr'")),
        case(*sim, "--controller", "lqg", "--gains", "tuned",
             expect="--gains and --controller: give one"),
        case(*sim, "--controller", "cascade:", expect="nothing after ':'"),
        case(*sim, "--controller", "lqg", "--scaling", "berk",
             expect="--scaling reads the cascade's gains"),
        case(*sim, "--controller", "lqg:nofile.toml", expect="nofile.toml"),
        case("loops", "--controller", "lqg", expect="this needs the cascade's gains"),
        case(*sim, "--bogus", expect="unrecognized arguments: --bogus"),
        case(*sim, "--duration", expect="argument --duration: expected one argument"),
        case("animate", "--fps", "0", expect="--fps must be >= 1 and <= 100, got 0"),
        case("animate", "--fps", "101", expect="--fps must be >= 1 and <= 100"),
        case("animate", "--fps", "2.5", expect=("argument --fps", "invalid int value")),
        case("animate", "--dpi", "5", expect="--dpi must be >= 10 and <= 600"),
        case("animate", "--dpi", "600", expect=("8.7 GB", "at most 1 GB", "--dpi")),
        case("animate", "--duration", "200", expect=("5001 frames", "at most 1 GB")),
        case("animate", "--filmstrip", "s.png", "--frames", "0",
             expect="--frames must be >= 1 and <= 24"),
        case("animate", "--filmstrip", "s.png", "--frames", "25",
             expect="--frames must be >= 1 and <= 24"),
        case("animate", "--duration", "0.001", expect="--duration must be >= the sample period"),
        case("animate", "--duration", "nan", expect="--duration must be a finite number"),
        case("openloop", "--duration", "-1", expect="--duration must be > 0 s and <= 3600 s"),
        case("openloop", "--duration", "4000", expect="--duration must be > 0 s and <= 3600 s"),
        case("openloop", "--duration", "nan", expect="--duration must be > 0 s"),
        case("openloop", "--impulse", "inf", expect="--impulse must be >= -100 N s"),
        case("openloop", "--impulse", "1e3", expect="--impulse must be >= -100 N s"),
        case("openloop", "--bridge", "open", expect=("--bridge", "invalid choice")),
        case("loops", "--ts", "0", expect="--ts must be >= 0.0001 s and <= 0.1 s"),
        case("loops", "--ts", "nan", expect="--ts must be >= 0.0001 s"),
        case("loops", "--ts", "2", expect="--ts must be >= 0.0001 s and <= 0.1 s, got 2.0"),
        case("tune", "--max-evals", "-1", expect="--max-evals must be between 0 and 10000"),
        case("tune", "--params", "la.toml", files={"la.toml": "[motor]\nL_a = 0.01\n"},
             expect="--params: the tuner needs motor.L_a = 0"),
        case("tune", "--max-evals", "100000", expect="--max-evals must be between 0 and 10000"),
        # a drive so stiff that the fixed-step RK4 would need 1e8 sub-steps per sample
        case("simulate", "--params", "stiff.toml",
             files={"stiff.toml": "[motor]\nR_a = 0.001\nK = 10\n"},
             expect=("the rig is too stiff", "at most 1000")),
        case("tune", "--max-evals", "many", expect=("argument --max-evals", "invalid int")),
        case("gains", "--investigate", "now", expect="unrecognized arguments: now"),
        case("report", "--quick", "--fast", expect="unrecognized arguments: --fast"),
        case("model", "--rig", "yes", expect="unrecognized arguments: yes"),
        case("params", "--toml", "--json", expect="not allowed with argument"),
        case("nosuchcommand", expect=("invalid choice: 'nosuchcommand'",)),
        case("identify", expect="the following arguments are required: METHOD"),
        case("identify", "motor", expect="the following arguments are required: --csv"),
        case("identify", "fit", "--csv", "motor.csv", expect="invalid choice: 'fit'"),
        case("identify", "motor", "--csv", "motor.csv", "--voltage", "0",
             expect="--voltage must be nonzero with |V| <= 10000 V"),
        case("identify", "motor", "--csv", "motor.csv", "--voltage", "nan",
             expect="--voltage must be nonzero with |V| <= 10000 V"),
        case("identify", "motor", "--csv", "motor.csv", "--voltage", "1e5",
             expect="--voltage must be nonzero with |V| <= 10000 V"),
        case("identify", "motor", "--csv", "motor.csv", "--start", "nan",
             expect="--start must be a finite time"),
        case("identify", "motor", "--csv", "motor.csv", "--start", "500",
             expect="no sample has start <= t <= stop (start = 500.0 s; the log's t runs"),
        case("identify", "motor", "--csv", "bin.csv", files={"bin.csv": b"\x00\x01binary"},
             expect=("bin.csv: holds NUL characters (at character 0): a binary file",)),
        case("identify", "friction", "--csv", "friction.csv", "--start", "2", "--stop", "1",
             expect="--start must be < --stop"),
        case("identify", "rig", "--csv", "rig.csv", "--known-b", "-1",
             expect="--known-b must be >= 0 N s/m"),
        case("identify", "rig", "--csv", "rig.csv", "--known-b", "inf",
             expect="--known-b must be >= 0 N s/m"),
        case("identify", "demo-log", "pendulum", expect="invalid choice: 'pendulum'"),
        case("identify", "demo-log", "rig", "--params", "db.toml",
             files={"db.toml": "[motor]\ndead_band = 0.5\n"},
             expect="the experiment's largest duty, 0.2, is inside the motor's dead band"),
        case("identify", "demo-log", "rig", "--seed", "-1",
             expect="--seed must be an integer >= 0 and < 2**32"),
        case("identify", "demo-log", "rig", "--noise", "nan", expect="--noise must be >= 0"),
        case("identify", "demo-log", "rig", "--noise", "500", expect="--noise must be >= 0"),
        case("identify", "demo-log", "rig", "--json",
             expect="--json needs --output FILE"),
    ]
    return out


# output options: (argv before the option, the option)
OUTPUTS: list[tuple[tuple[str, ...], str, str]] = [
    (("simulate", "--duration", "1"), "--csv", ".csv"),
    (("simulate", "--duration", "1"), "--plot", ".png"),
    (("openloop", "--duration", "1"), "--plot", ".png"),
    (("loops",), "--plot", ".png"),
    (("identify", "rig", "--csv", "rig.csv"), "--plot", ".png"),
    (("identify", "demo-log", "motor"), "-o", ".csv"),
    (("tune", "--max-evals", "0"), "-o", ".toml"),
    (("animate", "--duration", "1"), "-o", ".gif"),
    (("animate", "--duration", "1"), "--filmstrip", ".png"),
    (("report", "--quick"), "-o", ".html"),
]


def _output_cases() -> list[Case]:
    out = []
    for argv, option, suffix in OUTPUTS:
        out += [
            case(*argv, option, "adir", expect=(option, "'adir'")),
            case(*argv, option, f"dir{suffix}", dirs=(f"dir{suffix}",),
                 expect=(option, f"'dir{suffix}' is a directory")),
            case(*argv, option, f"nowhere/x{suffix}",
                 expect=(option, "output directory 'nowhere' does not exist")),
            case(*argv, option, f"file.txt/x{suffix}", expect=(option, "'file.txt' is not a dir")),
            case(*argv, option, f"file.txt/sub/x{suffix}",
                 expect=(option, "'file.txt' is not a directory")),
            case(*argv, option, "x.wrong", expect=(option, f"must name a {suffix}", "'x.wrong'")),
            case(*argv, option, f"/proc/x{suffix}",
                 expect=(option, "cannot create files in directory '/proc'")),
            case(*argv, option, f"/sys/x{suffix}",
                 expect=(option, "cannot create files in directory '/sys'")),
        ]
    out += [
        case("simulate", "--csv", "", expect="--csv must name a file, got ''"),
        case("simulate", "--csv", "sub/", expect="--csv must name a file, got 'sub/'"),
        case("simulate", "--csv", "fifo.csv", fifos=("fifo.csv",),
             expect="--csv: 'fifo.csv' exists and is not a regular file"),
        case("loops", "--plot", "/dev/null", expect="--plot must name a .png file"),
        case("report", "--figures", "file.txt", expect="--figures must be a directory"),
        case("report", "--figures", "file.txt/figs", expect="--figures: 'file.txt' is not a"),
        case("report", "--figures", "/proc/figs",
             expect="--figures: cannot create files in directory '/proc'"),
        case("report", "--figures", "", expect="--figures must name a directory, got ''"),
        case("report", "-o", "r.html", dirs=("r.json",), expect="-o: 'r.json' is a directory"),
        case("report", "-o", "report.txt", expect="-o must name a .html or .htm file"),
        case("animate", "-o", "x.avi", expect="-o must name a .gif or .mp4 file, got 'x.avi'"),
        case("tune", "-o", "g.txt", expect="-o must name a .toml file, got 'g.txt'"),
        case("tune", "--params", "good.toml", "-o", "good.toml",
             expect="-o: 'good.toml' is also the input of --params"),
        case("tune", "--params", "good.toml", "-o", "adir/../good.toml",
             expect="-o: 'adir/../good.toml' is also the input of --params"),
        # several outputs, one of them bad: nothing at all is written
        case("simulate", "--duration", "1", "--csv", "ok.csv", "--plot", "file.txt/x.png",
             expect="--plot: 'file.txt' is not a directory"),
        case("simulate", "--duration", "1", "--csv", "/sys/x.csv", "--plot", "ok.png",
             expect="--csv: cannot create files in directory '/sys'"),
        case("animate", "--duration", "1", "-o", "a.gif", "--filmstrip", "/proc/s.png",
             expect="--filmstrip: cannot create files in directory '/proc'"),
        case("animate", "--duration", "1", "--filmstrip", "s.png", "-o", "nowhere/a.gif",
             expect="-o: output directory 'nowhere' does not exist"),
        case("animate", "--duration", "1", "--filmstrip", "file.txt/s.png",
             expect="--filmstrip: 'file.txt' is not a directory"),      # no out/ made either
        case("report", "--quick", "--figures", "file.txt",
             expect="--figures must be a directory"),                   # no out/ made either
        case("report", "--quick", "-o", "ok.html", "--figures", "/sys/figs",
             expect="--figures: cannot create files in directory '/sys'"),
    ]
    return out


def _csv_cases() -> list[Case]:
    motor = ("identify", "motor", "--csv", "log.csv")
    friction = ("identify", "friction", "--csv", "log.csv")
    rig = ("identify", "rig", "--csv", "log.csv")
    flawed = [
        (motor, _log("t,rev_per_s,V_a", [*MOTOR_ROWS[:5], "5,abc,23.7", *MOTOR_ROWS[6:]]),
         "line 8, column 'rev_per_s': must be a number, got 'abc'"),
        (motor, _log("t,rev_per_s,V_a", [*MOTOR_ROWS[:5], "5,nan,23.7", *MOTOR_ROWS[6:]]),
         "column 'rev_per_s': must be a finite number, got 'nan'"),
        (motor, _log("t,V_a", [r.rsplit(",", 2)[0] + ",23.7" for r in MOTOR_ROWS]),
         "missing column 'omega' or 'rev_per_s'"),
        (motor, _log("t,omega,rev_per_s,V_a", [r + ",1" for r in MOTOR_ROWS]),
         "give one of the columns 'omega' or 'rev_per_s', not both"),
        (motor, _log("t,rev_per_s,V_a", [*MOTOR_ROWS[:3], "3,4.12", *MOTOR_ROWS[4:]]),
         "line 6: expected 3 fields (t, rev_per_s, V_a), got 2"),
        (motor, _log("t,rev_per_s,V_a", ["0,4.1,23.7", "0,4.1,23.7", *MOTOR_ROWS[2:]]),
         "time must increase strictly"),
        (motor, _log("t,rev_per_s,rev_per_s", MOTOR_ROWS), "appears more than once"),
        (motor, _log("t,,V_a", MOTOR_ROWS), "empty column name"),
        (motor, "", "no header row (the file has no data)"),
        (motor, "# only a comment\n", "no header row"),
        (motor, "t,rev_per_s,V_a\n", "too few data rows"),
        (motor, corpus("latin1_log.csv"), "log.csv: not UTF-8 text (byte 0x"),
        (motor, corpus("binary.toml"), "log.csv: not UTF-8 text (byte 0x"),
        (motor, _log("t,rev_per_s,V_a", [r.replace(",23.7", ",1e999") for r in MOTOR_ROWS]),
         "column 'V_a': must be a finite number"),
        (friction, _log("t,x_ticks,phi_ticks", [*FRICTION_ROWS[:9], "0.09,x,0",
                                                *FRICTION_ROWS[10:]]),
         "column 'x_ticks': must be a number, got 'x'"),
        (friction, _log("t,phi_ticks", [r.split(",", 1)[0] + ",0" for r in FRICTION_ROWS]),
         "missing column"),
        (friction, "t,x_ticks\n0,1\n", "too few"),
        (friction, '"t,x_ticks\n0,1\n', "fields must not span lines"),
        (rig, _log("t,duty,bridge,x_ticks,phi_ticks",
                   [*RIG_ROWS[:10], "0.10,0.1,fly,100,0", *RIG_ROWS[11:]]),
         "column 'bridge': must be one of brake, coast, got 'fly'"),
        (rig, _log("t,duty,bridge,x_ticks,phi_ticks",
                   [*RIG_ROWS[:10], "0.10,2.5,brake,100,0", *RIG_ROWS[11:]]),
         "column 'duty': must be >= -1 and <= 1, got '2.5'"),
        (rig, _log("t,duty,x_ticks", [",".join(r.split(",")[:2] + [r.split(",")[3]])
                                      for r in RIG_ROWS]), "missing column 'phi_ticks'"),
    ]
    out = [case(*argv, files={"log.csv": text}, expect=("log.csv", words))
           for argv, text, words in flawed]
    out += [
        case("identify", "motor", "--csv", "absent.csv",
             expect="absent.csv: cannot read CSV file (No such file or directory)"),
        case("identify", "rig", "--csv", "adir", expect="adir: cannot read CSV file (Is a dir"),
        case("identify", "friction", "--csv", "/dev/zero",
             expect="/dev/zero: cannot read CSV file (not a regular file)"),
        case("identify", "motor", "--csv", "", expect="--csv must name a file, got ''"),
        case("identify", "motor", "--csv", "pipe.csv", fifos=("pipe.csv",),
             expect="pipe.csv: cannot read CSV file (not a regular file)"),
        case("model", "--params", "pipe.toml", fifos=("pipe.toml",),
             expect="pipe.toml: cannot read parameter file (not a regular file)"),
        case("loops", "--gains", "pipe.toml", fifos=("pipe.toml",),
             expect="pipe.toml: cannot read gain file (not a regular file)"),
    ]
    return out


def _review_cases() -> list[Case]:
    """A fresh user's mistakes: the command that met them, values that start with '-',
    the report's files against --figures, options that need another."""
    motor = ("identify", "motor", "--csv", "motor.csv")
    return [
        # unknown arguments are reported by the command they were given to
        case("simulate", "extra",
             expect="pendolo simulate: error: unrecognized arguments: extra (see pendolo "
                    "simulate --help)"),
        case("tune", "--gains", "x",
             expect="pendolo tune: error: unrecognized arguments: --gains x (see pendolo tune"),
        case(*motor, "--bogus",
             expect="pendolo identify motor: error: unrecognized arguments: --bogus (see "
                    "pendolo identify motor --help)"),
        case("identify", "--bogus", "motor", "--csv", "motor.csv",
             expect="pendolo identify: error: unrecognized arguments: --bogus"),
        case("--bogus", "model",
             expect="pendolo: error: unrecognized arguments: --bogus (see pendolo --help)"),
        # a negative number, -inf or -nan is a value and meets the option's own rule
        case(*motor, "--stop", "-inf", expect="--stop must be a finite time in s, got -inf"),
        case("identify", "friction", "--csv", "friction.csv", "--stop=-inf",
             expect="--stop must be a finite time in s, got -inf"),
        case("openloop", "--impulse", "-1e3",
             expect="--impulse must be >= -100 N s and <= 100 N s, got -1000.0"),
        case("openloop", "--impulse", "-INF", expect="--impulse must be >= -100 N s"),
        case("simulate", "--duration", "-nan", expect="--duration must be a finite number"),
        case("simulate", "--noise", "-2.5e-1", expect="--noise must be >= 0 ticks"),
        case("simulate", "--csv", "-x.csv",
             expect=("argument --csv: expected one argument",
                     "write --csv=VALUE for a value that starts with '-'")),
        case("animate", "-o", expect="write --output=VALUE"),
        # --figures and the report's own files
        case("report", "--quick", "-o", "r.html", "--figures", "r.json",
             expect=("--figures: 'r.json' is the name of the report's JSON sidecar",
                     "beside the HTML 'r.html'")),
        case("report", "--quick", "-o", "r.html", "--figures", "r.json/figs",
             expect="--figures: 'r.json/figs' would be inside 'r.json', the name of the "
                    "report's JSON sidecar"),
        case("report", "--quick", "--figures", "out/report.json",
             expect="'out/report.json' is the name of the report's JSON sidecar"),
        case("report", "--quick", "-o", "r.html", "--figures", "r.html",
             expect="'r.html' is the name of the report's HTML file"),
        # DIR is made, the directory it is in must exist: the rule of -o
        case("report", "--quick", "-o", "r.html", "--figures", "nodir/sub/figs",
             expect="--figures: output directory 'nodir/sub' does not exist"),
        case("report", "--quick", "--figures", "nodir/figs",
             expect="--figures: output directory 'nodir' does not exist"),
        # an option of the filmstrip needs --filmstrip
        case("animate", "--frames", "3",
             expect="--frames needs --filmstrip F.png, got only --frames 3"),
        case("animate", "--duration", "1", "--frames", "0", expect="--frames needs --filmstrip"),
    ]


def _fields(rows: list[str], j: int, value: str) -> list[str]:
    """``rows`` with field ``j`` of each written by ``value`` ({} is the old field)."""
    out = []
    for row in rows:
        cells = row.split(",")
        cells[j] = value.format(cells[j])
        out.append(",".join(cells))
    return out


def _identify_limit_cases() -> list[Case]:
    """Logs no fit can use: numbers out of any sensible range (the first data row of
    _log is line 3), a cart that never moved, a log too long or a rig too stiff to
    simulate; and the ranges of --voltage and --known-b."""
    motor = ("identify", "motor", "--csv", "log.csv")
    friction = ("identify", "friction", "--csv", "log.csv")
    rig = ("identify", "rig", "--csv", "log.csv")
    rig_head = "t,duty,bridge,x_ticks,phi_ticks"
    long_rows = [f"{0.1 * i:.1f},0.1,{'brake' if i < 3000 else 'coast'},{i},0"
                 for i in range(6000)]                  # 600 s: 6e5 RK4 steps of 1 ms
    stiff = "[cartpole]\nM = 0.01\n[motor]\nK = 1\ntau_m = 30\nr = 0.005\nR_a=1\n"
    flawed = [
        (motor, _log("t,omega,V_a", [f"{i},1e-300,23" for i in range(1, 4)]),
         ("line 3, column 'omega': the speed must be >= |V_a| / (20 V s/rad) = 1.15 rad/s",
          "got '1e-300'")),
        (motor, _log("t,omega,V_a", [f"{i},100,1e308" for i in range(1, 4)]),
         ("line 3, column 'V_a': must be within +-10000 V, got '1e308'",)),
        (motor, _log("t,rev_per_s,V_a", [*MOTOR_ROWS[:7], "7,1e308,23.7", *MOTOR_ROWS[8:]]),
         ("line 10, column 'rev_per_s': must be within +-1e+06 rev/s, got '1e308'",)),
        (friction, _log("t,x_ticks,phi_ticks", _fields(FRICTION_ROWS, 1, "{}e300")),
         ("line 4, column 'x_ticks': must be within +-1e+12 ticks, got '90e300'",)),
        (friction, _log("t,x_ticks,phi_ticks", [*FRICTION_ROWS[:5], "1e300,0,0",
                                                *FRICTION_ROWS[6:]]),
         ("line 8, column 't': must be within +-1e+06 s, got '1e300'",)),
        (friction, _log("t,x_ticks,phi_ticks", _fields(FRICTION_ROWS, 1, "5")),
         ("the cart must move in a coast-down", "in all 100 samples")),
        (rig, _log(rig_head, _fields(RIG_ROWS, 3, "0")),
         ("column 'x_ticks' must change", "got 0 in all 40 rows: the cart never moved")),
        (rig, _log(rig_head, _fields(RIG_ROWS, 0, "{}e3")),
         ("line 4, column 't': the sample interval must be >= 1e-05 s and <= 0.1 s",
          "got 10 s")),
        (rig, _log(rig_head, _fields(RIG_ROWS, 3, "{}e300")),
         ("line 4, column 'x_ticks': must be within +-1e+12 ticks, got '1e300'",)),
        (rig, _log(rig_head, long_rows),
         ("the log is too long to fit: it lasts 599.9 s", "599900 for one simulation")),
    ]
    out = [case(*argv, files={"log.csv": text}, expect=("log.csv", *words))
           for argv, text, words in flawed]
    out += [
        case("identify", "motor", "--csv", "motor.csv", "--voltage=-1e6",
             expect="--voltage must be nonzero with |V| <= 10000 V (of the sign of the "
                    "speeds), got -1000000.0"),
        case("identify", "rig", "--csv", "rig.csv", "--known-b", "1000",
             expect="--known-b must be >= 0 N s/m and <= 100 N s/m, got 1000.0"),
        case("identify", "--params", "stiff2.toml", "demo-log", "rig", "-o", "sr.csv",
             files={"stiff2.toml": stiff}, expect=("the rig is too stiff", "motor.K")),
        case("identify", "--params", "stiff2.toml", "rig", "--csv", "rig.csv",
             files={"stiff2.toml": stiff}, expect=("the rig is too stiff", "at most 1000")),
    ]
    return out


def _module_cases() -> list[Case]:
    """The ``CASES`` of every ``cases_*.py`` beside this file (one per later command)."""
    out: list[Case] = []
    for path in sorted(Path(__file__).parent.glob("cases_*.py")):
        out.extend(importlib.import_module(f"{__package__}.{path.stem}").CASES)
    return out


CASES: list[Case] = [*_param_cases(), *_gain_cases(), *_option_cases(), *_output_cases(),
                     *_csv_cases(), *_review_cases(), *_identify_limit_cases(),
                     *_module_cases()]


# ---------------------------------------------------------------- running them


@dataclass(frozen=True)
class Result:
    status: int
    stdout: str
    stderr: str
    seconds: float
    before: dict[str, tuple[object, ...]]
    after: dict[str, tuple[object, ...]]


def _snapshot(root: Path) -> dict[str, tuple[object, ...]]:
    """Every entry under ``root``: kind, and for files size and modification time."""
    out: dict[str, tuple[object, ...]] = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames:
            out[os.path.relpath(os.path.join(dirpath, name), root)] = ("dir",)
        for name in filenames:
            st = os.lstat(os.path.join(dirpath, name))
            out[os.path.relpath(os.path.join(dirpath, name), root)] = (
                "file", st.st_mode, st.st_size, st.st_mtime_ns)
    return out


def _populate(work: Path, c: Case) -> None:
    for name in COMMON_DIRS + c.dirs:
        (work / name).mkdir(parents=True, exist_ok=True)
    for name, data in {**COMMON_FILES, **c.files}.items():
        raw = data.encode("utf-8") if isinstance(data, str) else data
        (work / name).write_bytes(raw)
    for name in c.fifos:        # a named pipe: reading or replacing it would be wrong
        os.mkfifo(work / name)


ENV = {**os.environ, "MPLBACKEND": "Agg", "PYTHONIOENCODING": "utf-8"}


def _run(c: Case, work: Path) -> Result:
    work.mkdir()
    _populate(work, c)
    before = _snapshot(work)
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "pendolo", *c.argv], cwd=work,
                          capture_output=True, timeout=TIMEOUT_S, stdin=subprocess.DEVNULL,
                          env=ENV)
    seconds = time.perf_counter() - start
    return Result(proc.returncode, proc.stdout.decode("utf-8", "replace"),
                  proc.stderr.decode("utf-8", "replace"), seconds, before, _snapshot(work))


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> list[Result]:
    root = tmp_path_factory.mktemp("bad_inputs")
    with ThreadPoolExecutor(max_workers=WORKERS) as pool:
        done = list(pool.map(lambda ic: _run(ic[1], root / f"case{ic[0]:03d}"),
                             enumerate(CASES)))
    shutil.rmtree(root, ignore_errors=True)
    return done


def test_the_corpus_covers_every_command_and_is_large() -> None:
    assert len(CASES) >= 150
    used = {c.argv[0] for c in CASES}
    assert set(COMMANDS) <= used
    keys = {(c.argv, tuple(sorted(c.files.items())), c.dirs, c.fifos) for c in CASES}
    assert len(keys) == len(CASES), "a case is listed twice"


@pytest.mark.parametrize("index", range(len(CASES)), ids=[c.id for c in CASES])
def test_a_mistake_is_one_line_and_exit_2(results: list[Result], index: int) -> None:
    c, r = CASES[index], results[index]
    lines = r.stderr.splitlines()
    assert r.status == 2, f"exit {r.status}; stderr: {r.stderr[-2000:]}"
    assert "Traceback" not in r.stderr
    assert len(lines) == 1 and r.stderr.endswith("\n"), r.stderr
    assert lines[0].startswith("pendolo") and "error:" in lines[0], lines[0]
    assert r.stdout == ""
    for words in c.expect:
        assert words in lines[0], f"{words!r} not in {lines[0]!r}"
    assert r.after == r.before, "the command left files behind or changed them"
    assert r.seconds < FAST_S, f"took {r.seconds:.1f} s: not caught before the work"


# ---------------------------------------------------------------- the output plan itself


def _files(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def test_a_plan_writes_everything_with_an_ordinary_mode(tmp_path: Path) -> None:
    from pendolo.io import OutputPlan

    plan = OutputPlan()
    csv = plan.file("--csv", tmp_path / "a.csv", suffixes=(".csv",))
    png = plan.file("--plot", tmp_path / "b.PNG", suffixes=(".png",))      # any case
    figs = plan.directory("--figures", tmp_path / "figs" / "deep")
    assert csv is not None and png is not None and figs is not None
    assert _files(tmp_path) == []                  # declaring creates nothing
    plan.add(csv, "t\n0\n")
    plan.add(png, b"\x89PNG")
    plan.add(figs / "one.png", lambda p: p.write_bytes(b"1"))
    assert plan.commit() == [csv, png, figs / "one.png"]
    assert csv.read_text() == "t\n0\n" and (figs / "one.png").read_bytes() == b"1"
    mask = os.umask(0)
    os.umask(mask)
    assert csv.stat().st_mode & 0o777 == 0o666 & ~mask
    assert _files(tmp_path) == ["a.csv", "b.PNG", "figs", "figs/deep", "figs/deep/one.png"]


def test_a_failing_write_leaves_nothing_and_keeps_old_files(tmp_path: Path) -> None:
    from pendolo.errors import InputError
    from pendolo.io import OutputPlan

    (tmp_path / "old.csv").write_text("old\n")
    plan = OutputPlan()
    old = plan.file("--csv", tmp_path / "old.csv", suffixes=(".csv",))
    new = plan.file("-o", None, default=tmp_path / "out" / "a.gif")   # out/ made at commit
    strip = plan.file("--filmstrip", tmp_path / "s.png")
    assert old is not None and new is not None and strip is not None

    def encoder(path: Path) -> None:
        path.write_bytes(b"half a GIF")
        raise OSError(28, "No space left on device")

    plan.add(old, "new\n")
    plan.add(strip, b"png")
    plan.add(new, encoder)
    with pytest.raises(InputError, match=r"^-o: cannot write '.*a\.gif' \(No space left"):
        plan.commit()
    assert _files(tmp_path) == ["old.csv"] and (tmp_path / "old.csv").read_text() == "old\n"


def test_a_bug_in_a_writer_is_not_hidden_but_cleaned_up(tmp_path: Path) -> None:
    from pendolo.io import OutputPlan

    plan = OutputPlan()
    a = plan.file("--csv", tmp_path / "a.csv")
    assert a is not None
    plan.add(a, "x")
    plan.add(a.with_name("b.csv"), lambda p: 1 / 0, option="--csv")
    with pytest.raises(ZeroDivisionError):
        plan.commit()
    assert _files(tmp_path) == []


def test_a_failed_rename_removes_what_this_commit_renamed(tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    import pendolo.io as io_module
    from pendolo.errors import InputError

    plan = io_module.OutputPlan()
    first, second = plan.file("-o", tmp_path / "r.html"), plan.file("-o", tmp_path / "r.json")
    assert first is not None and second is not None
    plan.add(first, "html")
    plan.add(second, "json")
    calls = []
    real = os.replace

    def flaky(src: object, dst: object) -> None:
        calls.append(dst)
        if len(calls) == 2:
            raise OSError(16, "Device or resource busy")
        real(src, dst)  # type: ignore[arg-type]

    monkeypatch.setattr(io_module.os, "replace", flaky)
    with pytest.raises(InputError, match=r"r\.json' \(Device or resource busy\)"):
        plan.commit()
    assert _files(tmp_path) == []


@pytest.mark.parametrize(("value", "words"), [
    ("adir", "'adir' is a directory; name a file"),
    ("nowhere/x.csv", "output directory 'nowhere' does not exist"),
    ("file.txt/x.csv", "'file.txt' is not a directory"),
    ("x.txt", "--csv must name a .csv file, got 'x.txt'"),
    ("", "--csv must name a file, got ''"),
    ("/proc/x.csv", "cannot create files in directory '/proc'"),
])
def test_the_checks_of_an_output_path(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                      value: str, words: str) -> None:
    from pendolo.errors import InputError
    from pendolo.io import OutputPlan

    monkeypatch.chdir(tmp_path)
    (tmp_path / "adir").mkdir()
    (tmp_path / "adir.csv").mkdir()
    (tmp_path / "file.txt").write_text("x")
    before = _files(tmp_path)
    suffixes = () if value == "adir" else (".csv",)
    with pytest.raises(InputError) as info:
        OutputPlan().file("--csv", value, suffixes=suffixes)
    assert words in str(info.value) and str(info.value).startswith("--csv")
    assert _files(tmp_path) == before                  # the probe leaves nothing


def test_one_path_cannot_be_two_outputs(tmp_path: Path) -> None:
    from pendolo.errors import InputError
    from pendolo.io import OutputPlan

    plan = OutputPlan()
    plan.file("--csv", tmp_path / "a.csv")
    with pytest.raises(InputError, match=r"--plot: '.*a\.csv' is also the output of --csv"):
        plan.file("--plot", tmp_path / "." / "a.csv")
    with pytest.raises(ValueError, match="was not declared"):
        plan.add(tmp_path / "elsewhere.csv", "x")


# ---------------------------------------------------------------- the CLI explains itself


def test_plain_pendolo_prints_the_help_and_exits_0(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "pendolo"], cwd=tmp_path, capture_output=True,
                          text=True, env=ENV, stdin=subprocess.DEVNULL, timeout=TIMEOUT_S)
    assert proc.returncode == 0 and proc.stderr == ""
    assert proc.stdout.startswith("usage: pendolo") and "simulate" in proc.stdout


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs Linux's /dev/full")
@pytest.mark.parametrize("argv", [["params", "--rules"], ["model", "--json"]])
def test_a_full_standard_output_is_one_line_and_exit_2(tmp_path: Path, argv: list[str]) -> None:
    # a short text fails at the flush, a long one while it is printed: both one line
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "pendolo", *argv], cwd=tmp_path,
                              stdout=full, stderr=subprocess.PIPE, text=True, env=ENV,
                              stdin=subprocess.DEVNULL, timeout=TIMEOUT_S)
    assert proc.returncode == 2
    assert proc.stderr == (f"pendolo {argv[0]}: error: the standard output could not be "
                           "written (No space left on device)\n")


def test_every_gains_option_offers_tuned() -> None:
    from pendolo.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    with_gains = {name for name, p in sub.choices.items()
                  for a in p._actions if a.dest == "gains"}
    assert with_gains == {"simulate", "animate", "loops"}
    for name in with_gains:
        action = next(a for a in sub.choices[name]._actions if a.dest == "gains")
        assert action.metavar == "theory|practical|tuned|FILE"
        assert "tuned" in (action.help or "")


@pytest.mark.parametrize(("gains", "noted"), [("theory", True), ("practical", True),
                                              ("tuned", False)])
def test_the_thesis_gains_fault_with_a_note(capsys: pytest.CaptureFixture[str], gains: str,
                                            noted: bool) -> None:
    import json

    from pendolo.cli import main

    # docs/simulation.md: both thesis sets run the cart into a limit switch after the tap
    assert main(["simulate", "--gains", gains]) == 0
    text = capsys.readouterr().out
    notes = [line for line in text.splitlines() if line.startswith("note:")]
    assert len(notes) == int(noted)
    if noted:
        assert "final mode FAULT" in text
        assert "docs/tuning.md" in notes[0] and "--gains tuned" in notes[0]
    assert main(["simulate", "--gains", gains, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert ("note" in doc) == noted
    assert (doc["final_mode"] == "FAULT") == noted


def test_params_rules_lists_every_range(capsys: pytest.CaptureFixture[str]) -> None:
    from pendolo.cli import main
    from pendolo.params import fields_of, preset

    assert main(["params", "--rules"]) == 0
    out = capsys.readouterr().out
    for f in fields_of(preset()):
        assert f"{f.section}.{f.name}" in out
    assert "cartpole.M             >= 0.01 kg and <= 50 kg" in out
    assert "timing.T_s             >= 0.0001 s and <= 0.1 s" in out
    assert "switch_inset < sensors.rail_length / 2" in out


def test_params_describes_a_files_values_as_the_files(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    from pendolo.cli import main

    path = tmp_path / "p.toml"
    path.write_text("[motor]\nR_a = 10\n")
    assert main(["params", "--params", str(path), "--preset", "consistent-rod"]) == 0
    out = capsys.readouterr().out
    r_a = next(line for line in out.splitlines() if "motor.R_a" in line)
    rod = next(line for line in out.splitlines() if "cartpole.I" in line)
    assert r_a.endswith(f"armature resistance (from {path})") and "inferred" not in r_a
    assert rod.endswith("(preset consistent-rod)")
    assert out.startswith(f"Parameters ({path} over preset consistent-rod)")
