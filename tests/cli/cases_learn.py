"""``pendolo learn``'s mistakes: each is caught before any learning, with one line."""

from __future__ import annotations

from .cases import Case, case

OUT = ("-o", "p.npz")

CASES: list[Case] = [
    case("learn", "--env", "CartPole-v1", *OUT,
         expect="--env must be one of pendolo/Balance-v0, pendolo/SwingUp-v0, got "
                "'CartPole-v1'"),
    case("learn", "--budget-s", "0", *OUT,
         expect="--budget-s must be > 0 s and <= 86400 s, got 0.0"),
    case("learn", "--budget-s", "-inf", *OUT, expect="--budget-s must be > 0 s"),
    case("learn", "--budget-s", "nan", *OUT, expect="--budget-s must be > 0 s and <= 86400 s"),
    case("learn", "--budget-s", "1e9", *OUT, expect="got 1000000000.0"),
    case("learn", "--budget-s", "soon", *OUT, expect=("--budget-s", "invalid float value")),
    case("learn", "--seed=-1", *OUT,
         expect="--seed must be an integer >= 0 and < 2**32, got -1"),
    case("learn", "--hidden", "100", *OUT, expect="--hidden must be between 0 and 64, got 100"),
    case("learn", "--budget-s", "1", expect=("the following arguments are required",
                                             "-o/--output")),
    case("learn", "--budget-s", "1", "-o", "p.toml", expect=("-o", ".npz")),
    case("learn", "--budget-s", "1", "-o", "nodir/p.npz", expect=("-o", "nodir")),
    case("learn", "--budget-s", "1", "-o", "adir", expect=("-o", "adir")),
    case("learn", "--budget-s", "1", "-o", "file.txt/p.npz", expect=("-o", "file.txt")),
]
