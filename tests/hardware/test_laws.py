"""The law table's swing-up and learned policy: flattened, sent as f32, rebuilt on the board.

A law survives the table when the board's law, made from the floats as the wire carries
them (f32), gives the same duties to the last bit as a host law built independently from
the same f32-rounded numbers (the rig's own T_s and scales, which the board takes from its
RigConfig), on the counts of a recorded closed-loop run; and stays within the f32
rounding of the host's double-precision law. Every mistake is refused with its reason,
and no list of floats makes the table raise anything but ValueError or TypeError (the
firmware acknowledges those as invalid).
"""

from __future__ import annotations

import contextlib
import functools
import itertools
import math
import random
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pendolo.controllers import build
from pendolo.controllers.lqg import LQGLaw
from pendolo.controllers.policy import N_INPUTS, PolicyLaw
from pendolo.controllers.policy_file import PolicyFile, policy_bytes
from pendolo.controllers.swingup import DEFAULTS, SwingUpLaw
from pendolo.controllers.swingup_file import SwingUpSettings, swingup_law
from pendolo.hardware import protocol as proto
from pendolo.hardware.firmware import MAX_STAGED, RigConfig
from pendolo.hardware.laws import LAWS, SWINGUP_TUNING, describe, starts_hanging
from pendolo.params import preset

from .bench import Bench, duties, record_counts

RIG = RigConfig()
PARAMS = preset()
OK, INVALID = proto.ACK_OK, proto.ACK_INVALID


@pytest.fixture(scope="module")
def counts() -> list[tuple[int, int]]:
    """What the swing-up is stepped with from hanging to balancing (3000 samples, 15 s)."""
    return record_counts(build("swingup").law)


def f32(values: list[float]) -> list[float]:
    return proto.as_sent(values)


def f32_rows(rows: list[list[float]]) -> list[list[float]]:
    return [f32(row) for row in rows]


def swingup_from_f32(host: SwingUpLaw) -> SwingUpLaw:
    """``host`` rebuilt with the constructors, every number the wire carries rounded to f32
    and the rig's numbers the board's (not through the law table)."""
    b = host.balance
    assert isinstance(b, LQGLaw)
    balance = LQGLaw(f32_rows(b.A), f32(b.B), f32_rows(b.M), f32(b.K), RIG.T_s,
                     m_per_tick=RIG.m_per_tick, rad_per_tick=RIG.rad_per_tick,
                     C=f32_rows(b.C), K_i=f32([b.K_i])[0], duty_limit=f32([b.duty_limit])[0])
    tuning = {name: f32([getattr(host, name)])[0] for name in DEFAULTS}
    J, mgL, F_max, c, M_eff = f32([host.J, host.mgL, host.F_max, host.c, host.M_eff])
    return SwingUpLaw(balance, RIG.T_s, RIG.m_per_tick, RIG.rad_per_tick,
                      RIG.ticks_per_rev // 2, J, mgL, F_max, c, M_eff,
                      catch_K=None if host.catch_K is None else f32(host.catch_K), **tuning)


def policy_file(hidden: tuple[int, ...], seed: int, env: str = "pendolo/SwingUp-v0"
                ) -> PolicyFile:
    """A policy of random weights (the table does not care what they learnt)."""
    rng = np.random.default_rng(seed)
    widths = (N_INPUTS, *hidden, 1)
    layers = [(rng.normal(0.0, 0.5, (o, i)).tolist(), rng.normal(0.0, 0.1, o).tolist())
              for i, o in itertools.pairwise(widths)]
    s = PARAMS.sensors
    return PolicyFile(env=env, T_s=PARAMS.timing.T_s, m_per_tick=1.0 / s.ticks_per_m,
                      rad_per_tick=1.0 / s.ticks_per_rad,
                      scale=[5.0, 2.0, 1.0, 0.3, 1.0, 1.0], tau_f=[0.01, 0.005, 0.02],
                      duty_limit=0.9, layers=layers)


def policy_from_f32(host: PolicyLaw) -> PolicyLaw:
    return PolicyLaw([(f32_rows(W), f32(b)) for W, b in host.layers], RIG.T_s,
                     m_per_tick=RIG.m_per_tick, rad_per_tick=RIG.rad_per_tick,
                     scale=f32(host.scale), tau_f=f32(host.tau_f),
                     duty_limit=f32([host.duty_limit])[0], swing_up=host.swing_up)


# ---------------------------------------------------------------- the swing-up


def test_the_swingup_travels_every_tuning_keyword() -> None:
    assert sorted(SWINGUP_TUNING) == sorted(DEFAULTS)
    law = build("swingup").law
    name, values = describe(law)
    # 9 rig numbers, 14 tuning, k = 4 and the catch gain, the LQG of n = 5 (61)
    assert (name, len(values), values[23]) == ("swingup", 9 + 14 + 1 + 4 + 61, 4.0)
    assert values[9:23] == [float(DEFAULTS[k]) for k in SWINGUP_TUNING]
    assert values[28:] == describe(law.balance)[1]
    assert starts_hanging(law) and not starts_hanging(law.balance)
    frames = math.ceil(len(values) / proto.PARAMS_PER_FRAME)
    assert (proto.PARAMS_PER_FRAME, frames) == (60, 2)        # 89 floats: two PARAMS frames


@pytest.mark.parametrize("catch", [True, False], ids=["catch_K", "no_catch_K"])
def test_the_swingup_survives_the_table_bit_for_bit(catch: bool,
                                                    counts: list[tuple[int, int]]) -> None:
    settings_ = None if catch else SwingUpSettings(catch_bryson=None)
    host = swingup_law(PARAMS, settings_)
    name, values = describe(host)
    assert len(values) == (89 if catch else 85)
    board = LAWS[name].make(f32(values), RIG)
    got, modes = duties(board, counts)
    want, want_modes = duties(swingup_from_f32(host), counts)
    assert got == want and modes == want_modes                   # to the last bit
    assert {"SWING_UP", "CATCH"} <= set(modes) and ("BALANCE" in modes or not catch)
    # and the f32 rounding is all that separates it from the host's double-precision law
    exact, exact_modes = duties(host, counts)
    assert exact_modes == modes and exact != got
    assert max(abs(a - b) for a, b in zip(got, exact, strict=True)) < 1e-4


def test_the_swingups_mistakes_are_refused_with_a_reason() -> None:
    values = f32(describe(build("swingup").law)[1])
    make = LAWS["swingup"].make
    for bad, words in (
            (values[:-1], "swingup with k = 4 and n = 5 takes 89 floats, got 88"),
            (values + [0.0], "takes 89 floats, got 90"),
            (values[:20], "swingup takes 24 + k + 6 + 6 n + n n floats, got 20"),
            (values[:23] + [3.0] + values[24:], "the catch gain's size k must be 0 or 4"),
            (values[:23] + [math.nan] + values[24:], "the catch gain's size k must be 0 or 4"),
            (values[:28] + [math.inf] + values[29:], "swingup: n must be an integer >= 4"),
            (values[:3] + [999.0] + values[4:], "the design's half_rev_ticks = 999.0"),
            (values[:4] + [-1.0] + values[5:], "J must be a finite number > 0"),
            (values[:9] + [math.nan] + values[10:], "a_max must be a finite number > 0"),
            (values[:24] + [math.inf] + values[25:], "catch_K[0] must be a finite number")):
        with pytest.raises(ValueError, match=re.escape(words)):
            make(bad, RIG)
    with pytest.raises(ValueError, match=r"the design's T_s = .* redesign for this rig"):
        make(values, RIG.with_period(0.01))
    with pytest.raises(ValueError, match="balance law is an LQGLaw, got CascadeLaw"):
        describe(SwingUpLaw(build("cascade:tuned").law, 0.005, 1e-5, 0.00314, 1000, 0.01,
                            0.2, 17.0, 13.0, 1.0))


# ---------------------------------------------------------------- the learned policy


@pytest.mark.parametrize(("hidden", "env", "size"), [
    ((), "pendolo/Balance-v0", 15 + 1 + 7),                    # linear
    ((16,), "pendolo/SwingUp-v0", 15 + 2 + 16 * 7 + 17),       # what pendolo learn makes
    ((64,), "pendolo/SwingUp-v0", 15 + 2 + 64 * 7 + 65),       # its largest (--hidden 64)
    ((12, 8), "pendolo/Balance-v0", 15 + 3 + 12 * 7 + 8 * 13 + 9),
], ids=["linear", "h16", "h64", "h12x8"])
def test_a_policy_survives_the_table_bit_for_bit(hidden: tuple[int, ...], env: str,
                                                 size: int,
                                                 counts: list[tuple[int, int]]) -> None:
    host = policy_file(hidden, seed=len(hidden) * 100 + sum(hidden), env=env).law()
    name, values = describe(host)
    assert (name, len(values)) == ("policy", size) and size <= MAX_STAGED
    board = LAWS[name].make(f32(values), RIG)
    assert starts_hanging(board) == (env == "pendolo/SwingUp-v0") == board.swing_up
    got, _ = duties(board, counts)
    want, _ = duties(policy_from_f32(host), counts)
    assert got == want                                          # to the last bit
    exact, _ = duties(host, counts)
    assert max(abs(a - b) for a, b in zip(got, exact, strict=True)) < 1e-4
    assert len(set(got)) > 100                                   # the network did work


def test_a_policy_file_goes_through_the_spec(tmp_path: Path) -> None:
    path = tmp_path / "p.npz"
    path.write_bytes(policy_bytes(policy_file((16,), seed=3)))
    name, values = describe(build(f"policy:{path}").law)
    assert (name, len(values)) == ("policy", 146)


def test_the_policys_mistakes_are_refused_with_a_reason() -> None:
    values = f32(describe(policy_file((16,), seed=1).law())[1])
    make = LAWS["policy"].make
    for bad, words in (
            (values[:-1], "policy with widths 6x16x1 takes 146 floats, got 145"),
            (values[:14], "policy takes 15 + L + the layers' floats, got 14"),
            (values[:14] + [0.0] + values[15:], "the layers L must be an integer >= 1"),
            (values[:14] + [math.inf] + values[15:], "the layers L must be an integer >= 1"),
            (values[:15] + [2.5] + values[16:], "layer 1's width must be an integer >= 1"),
            (values[:16] + [2.0] + values[17:], "widths 6x16x2 takes 163 floats, got 146"),
            (values[:4] + [0.5] + values[5:], "swing_up must be an integer >= 0 and <= 1"),
            (values[:3] + [1.5] + values[4:], "duty_limit must be <= 1"),
            (values[:11] + [-0.01] + values[12:], "tau_f must be >= 0 s"),
            (values[:20] + [math.nan] + values[21:], "must be a finite number")):
        with pytest.raises(ValueError, match=re.escape(words)):
            make(bad, RIG)
    last = values[:16] + [2.0] + values[17:]
    last += [0.0] * (163 - len(last))                # the right count: the law itself says
    with pytest.raises(ValueError, match="the last layer must have one output"):
        make(last, RIG)
    with pytest.raises(ValueError, match="the design's rad_per_tick"):
        make(values, RigConfig(ticks_per_rev=4000))


# ---------------------------------------------------------------- on the board's loop


def test_a_swingup_uploads_starts_hanging_and_balances_within_15_s() -> None:
    bench = Bench()
    assert bench.load("swingup") == (OK, "swingup loaded from 89 floats")
    bench.run(5)
    assert bench.telemetry()[-1][2] == -1000 and bench.telemetry()[-1][4] == 0  # hangs, IDLE
    assert bench.command(proto.START)[0] == OK
    bench.run(3000)                                  # 15 s of the simulated clock
    tel, modes = bench.telemetry(), bench.info()[5]
    seen = [modes[t[4]] for t in tel]
    first = {m: seen.index(m) for m in ("SWING_UP", "CATCH", "BALANCE")}
    assert first["SWING_UP"] < first["CATCH"] < first["BALANCE"]
    assert seen[-1] == "BALANCE" and set(seen[first["BALANCE"]:]) == {"BALANCE"}
    # the last second within 2 ticks of upright, half a turn from hanging (raw 0 mod 2000)
    assert max(abs((t[2] + 1000) % 2000 - 1000) for t in tel[-200:]) <= 2
    assert bench.command(proto.RESET)[0] == OK
    bench.run(2)
    assert bench.telemetry()[-1][2] == -1000                     # RESET: hanging again


def test_loading_a_law_puts_the_rod_where_it_starts() -> None:
    bench = Bench()
    rods = []
    for spec in ("cascade:tuned", "swingup", "swingup", "lqg", "cascade:tuned"):
        assert bench.load(spec)[0] == OK
        bench.run(3)
        rods.append(bench.telemetry()[-1][2])
    assert rods == [0, -1000, -1000, 0, 0]           # raw counts: 0 is upright
    hanging = policy_file((16,), seed=2).law()
    upright = policy_file((), seed=2, env="pendolo/Balance-v0").law()
    for law, rod in ((hanging, -1000), (upright, 0)):
        assert bench.load_values(*describe(law))[0] == OK
        bench.run(3)
        assert bench.telemetry()[-1][2] == rod


def test_the_board_refuses_too_many_floats_and_a_wrong_count() -> None:
    bench = Bench()
    assert bench.load("cascade:tuned")[0] == OK
    step = proto.PARAMS_PER_FRAME
    for offset in range(0, MAX_STAGED, step):
        chunk = [0.0] * min(step, MAX_STAGED - offset)
        assert bench.command(proto.PARAMS, proto.pack_params(offset, chunk))[0] == OK
    code, reason = bench.command(proto.PARAMS, proto.pack_params(MAX_STAGED, [1.0]))
    assert (code, reason) == (INVALID, "at most 1024 staged floats, got 1025")
    lqg = describe(build("lqg").law)[1]
    code, reason = bench.load_values("swingup", describe(build("cascade").law)[1])
    assert (code, reason) == (INVALID, "swingup takes 24 + k + 6 + 6 n + n n floats, got 11")
    code, reason = bench.load_values("swingup", lqg)
    assert code == INVALID and reason.startswith("swingup: the catch gain's size k must be")
    code, reason = bench.load_values("policy", lqg)
    assert code == INVALID and "policy: the layers L must be an integer" in reason
    code, reason = bench.load_values("lqg", [math.inf] * 61)    # no OverflowError
    assert (code, reason) == (INVALID, "lqg: n must be an integer >= 4 and <= 64, got inf")
    assert bench.info()[3] == "cascade"                          # nothing changed


# ---------------------------------------------------------------- no list makes it raise


@functools.cache
def valid_values(name: str) -> tuple[float, ...]:
    specs = {"cascade": "cascade:tuned", "lqg": "lqg", "swingup": "swingup"}
    law = build(specs[name]).law if name in specs else policy_file((8,), seed=5).law()
    return tuple(f32(describe(law)[1]))


ODD = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1.0, -1.0, 4.0, 3.4e38,
                       -3.4e38, 1e-38, 0.5, 2.5, 1000.0, 6.0, 16.0, 1e9])


@settings(max_examples=300, deadline=None)
@given(name=st.sampled_from(sorted(LAWS)), seed=st.integers(0, 2**32 - 1),
       odd=st.lists(st.tuples(st.integers(0, 200), ODD), max_size=6),
       cut=st.integers(-3, 3))
def test_no_list_of_floats_makes_the_table_raise_anything_else(
        name: str, seed: int, odd: list[tuple[int, float]], cut: int) -> None:
    values = list(valid_values(name))
    for at, value in odd:
        values[at % len(values)] = value
    if cut < 0:
        values = values[:cut]
    else:
        values += [random.Random(seed).uniform(-2.0, 2.0) for _ in range(cut)]
    with contextlib.suppress(ValueError, TypeError):     # anything else fails the test
        LAWS[name].make(values, RIG)
