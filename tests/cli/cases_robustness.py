"""Mistakes given to pendolo compare and pendolo roa: caught before any sweep."""

from __future__ import annotations

from .cases import Case, case

CASES: list[Case] = [
    case("compare", "--rigs", "0", expect="--rigs must be between 1 and 100000, got 0"),
    case("compare", "--rigs", "1e3", expect="--rigs"),
    case("compare", "--spread", "80", expect="--spread must be >= 0 % and <= 50 %, got 80.0"),
    case("compare", "--spread", "nan", expect="--spread must be"),
    case("compare", "--duration", "1", expect="--duration must be >= 2 s"),
    case("compare", "--duration", "1e9", expect="--duration must be"),
    case("compare", "--noise", "-1", expect="--noise"),
    case("compare", "--seed", "-3", expect="--seed"),
    case("compare", "--scenario", "spin", expect="--scenario must be one of"),
    case("compare", "--controllers", "lqg,,cascade", expect="--controllers must be specs"),
    case("compare", "--controllers", "pid", expect=("--controllers", "unknown law 'pid'")),
    case("compare", "--controllers", "cascade:best", expect=("--controllers", "best")),
    case("compare", "--controllers", "lqg:none.toml", expect=("--controllers", "none.toml")),
    case("compare", "--scheduler", " ", expect="--scheduler must be an address"),
    case("compare", "--scheduler", "bad", expect=("--scheduler must be an address", "'bad'")),
    case("compare", "--scheduler", "tcp://127.0.0.1", expect="PORT 1 to 65535"),
    case("compare", "--scheduler", "udp://127.0.0.1:8786", expect="SCHEME tcp"),
    case("compare", "--scheduler", "tcp://127.0.0.1:99999", expect="--scheduler must be"),
    case("roa", "--scheduler", "tcp://:8786", expect="--scheduler must be an address"),
    case("compare", "--controllers", "lqg,lqg", expect=("each controller once", "'lqg'")),
    case("compare", "--plot", "adir", expect="--plot"),
    case("compare", "--plot", "out.txt", expect=("--plot", ".png")),
    case("compare", "--plot", "file.txt/x.png", expect="--plot"),
    case("roa", "--grid", "20x21", expect="--grid must be NxM with N and M odd"),
    case("roa", "--grid", "big", expect="--grid must be NxM"),
    case("roa", "--phi-max", "0", expect="--phi-max must be >= 1 deg"),
    case("roa", "--rate-max", "100", expect="--rate-max must be"),
    case("roa", "--duration", "-1", expect="--duration must be"),
    case("roa", "--controller", "lqr", expect=("--controller", "unknown law 'lqr'")),
    case("roa", "--controller", "swingup:none.toml", expect=("--controller", "none.toml")),
    case("roa", "--plot", "adir", expect="--plot"),
    case("compare", "--params", "la.toml", files={"la.toml": "[motor]\nL_a = 0.002\n"},
         expect=("the default controllers", "choose with --controllers", "L_a")),
    case("roa", "--params", "bad.toml", files={"bad.toml": "[cartpole]\nM = -1\n"},
         expect="cartpole.M must be"),
]
