"""Mistakes around the swing-up: its scenarios, its spec, its settings files."""

from __future__ import annotations

from .cases import Case, case

_RUN = ("simulate", "--duration", "1")
_ANIMATE = ("animate", "--duration", "1")

CASES: list[Case] = [
    *[case(*cmd, "--scenario", spec, expect=words)
      for cmd in (_RUN, _ANIMATE)
      for spec, words in (
          ("hanging:3", "--scenario must be one of"),
          ("hanging:3:1:2", "--scenario must be one of"),
          ("hanging:x:0", "the offset [deg] must be a number, got 'x'"),
          ("hanging:400:0", "the offset [deg] must be between -180 and 180, got 400"),
          ("hanging:0:1e400", "the rate [rad/s] must be between -50 and 50, got inf"),
          ("hanging:0:", "the rate [rad/s] must be a number, got ''"),
          ("tilt:1:60", "the rate [rad/s] must be between -50 and 50, got 60"),
          ("tilt:1:2:3", "--scenario must be one of"))],
    case(*_RUN, "--controller", "swingup:", expect="nothing after ':'"),
    case(*_RUN, "--controller", "swingup:none.toml", expect=("none.toml",)),
    case(*_RUN, "--controller", "swingup:adir", expect=("adir",)),
    case(*_RUN, "--controller", "swingup:su.toml", files={"su.toml": "speed = 3\n"},
         expect=("su.toml", "unknown key 'speed'")),
    case(*_RUN, "--controller", "swingup:su.toml", files={"su.toml": "catch_bryson = 1\n"},
         expect=("su.toml", "catch_bryson must be a list of 5 numbers")),
    case(*_RUN, "--controller", "swingup:su.toml", files={"su.toml": 'balance = "no.toml"\n'},
         expect=("no.toml",)),
    case(*_RUN, "--controller", "swingup:su.toml", files={"su.toml": b"\xff\xfe = 1\n"},
         expect=("su.toml", "UTF-8")),
    case(*_ANIMATE, "--controller", "swingup:su.toml", files={"su.toml": "[x\n"},
         expect=("su.toml", "not valid TOML")),
]
