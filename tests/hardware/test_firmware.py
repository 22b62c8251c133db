"""The firmware's main loop on the simulated rig: commands, refusals, safety, the log."""

from __future__ import annotations

import ast
import math
import struct

import pytest

from pendolo.controllers import build
from pendolo.controllers.pid import SCALINGS
from pendolo.hardware import protocol as proto
from pendolo.hardware.firmware import SERVICE_BYTES, RigConfig
from pendolo.hardware.image import FIRMWARE_DIR
from pendolo.hardware.laws import LAWS, describe
from pendolo.hardware.simulated import SimulatedHardware
from pendolo.hardware.virtual import PtyLink
from pendolo.params import preset

from .bench import Bench

OK, REFUSED, INVALID, UNKNOWN = (proto.ACK_OK, proto.ACK_REFUSED, proto.ACK_INVALID,
                                 proto.ACK_UNKNOWN)
IDLE, CALIBRATE, RUN, FAULT = range(4)          # the first mode codes (INFO's names)
PHI_TICKS_PER_DEG = 2000 / 360


def f32(x: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", x))[0])


def running_bench(spec: str = "cascade:tuned", samples: int = 600) -> Bench:
    bench = Bench()
    assert bench.load(spec)[0] == OK
    assert bench.command(proto.START)[0] == OK
    bench.run(samples)
    return bench


# ---------------------------------------------------------------- the start sequence


def test_without_a_law_start_is_refused_and_the_duty_stays_0() -> None:
    bench = Bench()
    code, reason = bench.command(proto.START)
    assert code == REFUSED and "no law loaded" in reason
    bench.run(10)
    tel = bench.telemetry()
    assert {t[4] for t in tel} == {IDLE} and {t[3] for t in tel} == {0.0}
    assert bench.info()[3:5] == ("", [])


def test_start_calibrates_lets_go_and_balances() -> None:
    bench = running_bench(samples=1000)
    tel = bench.telemetry()
    modes = [t[4] for t in tel]
    first_run = modes.index(RUN)
    assert modes[first_run - 1] == CALIBRATE and set(modes[first_run:]) == {RUN}
    assert tel[first_run - 1][6] & proto.FLAG_START            # START reached the supervisor
    # the hand let go 2 degrees off upright (11 ticks); 5 s later the rod is up, the cart near
    assert max(abs(t[2]) for t in tel[first_run:first_run + 20]) >= 10
    assert max(abs(t[2]) for t in tel[-200:]) <= 2
    assert max(abs(t[1]) for t in tel[-200:]) <= 400                # 4 mm
    ks = [t[0] for t in tel]
    assert ks == list(range(ks[0], ks[0] + len(ks)))                # one frame per sample
    seqs = [s for _, s, _ in bench.frames]
    assert seqs == list(range(len(seqs)))
    T_s, divider, capacity, law, names, modes_ = bench.info()
    assert (T_s, divider, law, names) == (f32(0.005), 1, "cascade", ["phi_setpoint_ticks"])
    assert modes_[:4] == ["IDLE", "CALIBRATE", "RUN", "FAULT"] and capacity == 1024


def test_what_is_unsafe_in_run_is_refused_with_a_reason() -> None:
    bench = running_bench()
    for msg_type, body in ((proto.LAW, proto.pack_law("cascade", 11)),
                           (proto.PERIOD, proto.pack_period(0.01))):
        code, reason = bench.command(msg_type, body)
        assert code == REFUSED and "RUN" in reason and "RESET first" in reason
    assert bench.command(proto.REPL) == (REFUSED, "this board has no REPL to leave for")
    assert bench.command(proto.START)[0] == REFUSED
    # what is safe goes on: the telemetry rate, staging, INFO
    assert bench.command(proto.RATE, proto.pack_rate(2))[0] == OK
    assert bench.command(proto.PARAMS, proto.pack_params(0, [1.0]))[0] == OK
    assert bench.fw.sup.mode == "RUN"
    assert bench.command(proto.RESET)[0] == OK
    bench.run(2)
    assert bench.fw.sup.mode == "IDLE"
    assert bench.load("cascade:practical") == (OK, "cascade loaded from 11 floats")
    assert bench.command(proto.PERIOD, proto.pack_period(0.01))[0] == OK


def test_stop_is_at_once_and_latched_until_reset() -> None:
    bench = running_bench()
    assert bench.hw.duty != 0.0
    seq = bench.send(proto.STOP)
    bench.fw.service()                        # between two samples
    assert bench.hw.duty == 0.0 and bench.fw.sup.mode == "IDLE"
    bench.run(3)
    assert bench.ack(seq)[2] == OK
    assert all(t[6] & proto.FLAG_STOPPED and t[3] == 0.0 for t in bench.telemetry()[-3:])
    code, reason = bench.command(proto.START)
    assert code == REFUSED and reason == "STOP is latched: RESET first"
    assert bench.command(proto.RESET)[0] == OK
    assert bench.command(proto.START)[0] == OK   # the hand puts the rod back first
    bench.run(400)
    assert bench.fw.sup.mode == "RUN" and abs(bench.telemetry()[-1][2]) <= 3


def test_reset_then_start_in_one_read_presses_start_after_the_reset() -> None:
    bench = running_bench()
    bench.send(proto.RESET)
    bench.send(proto.START)
    bench.run(4)                               # served after the first of these samples
    tel = bench.telemetry()[-3:]
    assert tel[0][6] & proto.FLAG_RESET and tel[0][4] == IDLE
    assert tel[1][6] & proto.FLAG_START and tel[1][4] == CALIBRATE
    assert tel[2][4] == RUN


# ---------------------------------------------------------------- safety


def _fault_sample(bench: Bench) -> tuple[int, tuple]:
    tel = bench.telemetry()
    i = next(i for i, t in enumerate(tel) if t[4] == FAULT)
    return i, tel[i]


def _chatty(bench: Bench) -> None:
    """A host that sends something every sample: commands, garbage, broken frames."""
    for _ in range(400):
        bench.send(proto.REQUEST_INFO)
        bench.send(proto.LAW, proto.pack_law("cascade", 11))
        bench.link.inbox += b"\x07\x00garbage\x00" + proto.encode_frame(proto.RATE, 1, b"\x01")[:5]
        bench.run(1)


@pytest.mark.parametrize("chatty", [False, True])
def test_a_limit_switch_faults_on_the_sample_that_reads_it(chatty: bool) -> None:
    bench = running_bench(samples=200)
    bench.hw.rig.tap(2.0)                      # a push the loop answers by running into an end
    if chatty:
        _chatty(bench)
    else:
        bench.run(400)
    i, fault = _fault_sample(bench)
    assert fault[6] & (proto.FLAG_LEFT | proto.FLAG_RIGHT)
    assert fault[5] == proto.FAULT_CODES.index("limit_switch")
    assert fault[3] == 0.0                     # the duty of that very sample
    assert not any(t[6] & (proto.FLAG_LEFT | proto.FLAG_RIGHT) for t in bench.telemetry()[:i])


def test_the_host_changes_nothing_the_safety_sees() -> None:
    quiet, chatty = running_bench(samples=200), running_bench(samples=200)
    for bench in (quiet, chatty):
        bench.hw.rig.tap(2.0)
    quiet.run(400)
    _chatty(chatty)
    qi, qf = _fault_sample(quiet)
    ci, cf = _fault_sample(chatty)
    assert qf[:3] == cf[:3] and qf[4:6] == cf[4:6]       # same sample, counts, fault
    assert [t[3] for t in quiet.telemetry()[:qi]] == [t[3] for t in chatty.telemetry()[:ci]]


def test_a_flood_is_served_a_bounded_part_each_sample() -> None:
    bench = running_bench(samples=10)
    flood = b"".join(proto.encode_frame(proto.REQUEST_INFO, i) for i in range(1000))
    bench.link.inbox += flood
    served = []
    for _ in range(25):
        before = bench.fw.decoder.frames
        bench.run(1)
        served.append(bench.fw.decoder.frames - before)
    per_frame = len(flood) / 1000
    assert max(served) <= SERVICE_BYTES / per_frame + 1 and sum(served) == 1000
    assert bench.telemetry()[-1][4] == RUN and not bench.fw.backlog


def test_the_fall_check_stops_a_law_that_lets_the_rod_go() -> None:
    bench = Bench(tilt_deg=5.0)
    none = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 100.0, 1.0, 0.0, 0.0]   # every gain 0
    assert bench.load_values("cascade", none)[0] == OK
    assert bench.command(proto.START)[0] == OK
    bench.run(400)
    i, fault = _fault_sample(bench)
    assert fault[5] == proto.FAULT_CODES.index("fall") and fault[3] == 0.0
    assert abs(fault[2]) > 30 * PHI_TICKS_PER_DEG >= abs(bench.telemetry()[i - 1][2])


def test_a_host_that_reads_nothing_changes_nothing() -> None:
    params = preset()
    pty = PtyLink(queue_bytes=4096)
    duties = []
    name, values = describe(build("cascade:tuned").law)
    for hw in (SimulatedHardware(params), SimulatedHardware(params, link=pty)):
        bench = Bench(hw=hw, law=name, values=values)
        bench.fw.command(proto.START, 0, b"")    # as if it came over the link
        record = []
        for _ in range(3000):
            bench.fw.step(hw.wait())
            bench.fw.service()
            record.append(hw.duty)
        duties.append(record)
    assert pty.dropped > 0                     # the frames nobody read were dropped ...
    assert duties[0] == duties[1]              # ... and the loop never noticed
    assert max(abs(d) for d in duties[0][-200:]) < 0.2
    pty.close()


# ---------------------------------------------------------------- the other commands


def test_the_log_dump_is_the_last_samples_as_the_telemetry_told_them() -> None:
    bench = running_bench(samples=1500)
    seq = bench.send(proto.REQUEST_LOG)
    bench.run(80)
    assert bench.ack(seq)[3] == "1024 records follow"
    records = []
    for t, _, body in bench.frames:
        if t == proto.LOG:
            first, chunk = proto.unpack_log(body)
            assert first == len(records)
            records += chunk
        elif t == proto.LOG_END:
            assert proto.unpack_log_end(body) == len(records) == 1024
    by_k = {t[0]: t for t in bench.telemetry()}
    ks = [r[0] for r in records]
    assert ks == list(range(ks[0], ks[0] + 1024))
    assert ks[-1] == max(k for k in by_k if k <= ks[-1])     # ends where it was asked
    for k, x, phi, duty, mode, flags in records:
        t = by_k[k]
        assert (x, phi, mode, flags) == (t[1], t[2], t[4], t[6])
        assert abs(duty - t[3]) <= 1 / 32767


def test_the_telemetry_rate_divides_the_samples() -> None:
    bench = running_bench(samples=10)
    assert bench.command(proto.RATE, proto.pack_rate(5)) == (OK, "telemetry every 5 samples")
    before = len(bench.telemetry())
    bench.run(100)
    ks = [t[0] for t in bench.telemetry()[before:]]
    assert len(ks) == 20 and all(k % 5 == 0 for k in ks)
    assert bench.command(proto.RATE, proto.pack_rate(0)) == (OK, "telemetry off")
    before = len(bench.telemetry())
    bench.run(50)
    assert len(bench.telemetry()) == before
    assert bench.info()[1] == 0


def test_a_new_sample_period_rebuilds_the_law_and_the_rig() -> None:
    bench = Bench()
    assert bench.load("cascade:tuned")[0] == OK
    code, reason = bench.command(proto.PERIOD, proto.pack_period(0.01))
    assert code == OK and "sample count restarted" in reason
    assert bench.fw.sup.law.T_s == f32(0.01) == bench.hw.rig.T_s and bench.fw.k == 0
    assert bench.info()[0] == f32(0.01)
    code, reason = bench.command(proto.PERIOD, proto.pack_period(0.5))
    assert code == INVALID and reason == "T_s must be >= 0.0001 s and <= 0.1 s, got 0.5"


def test_the_lqg_balances_and_refuses_another_period() -> None:
    bench = Bench()
    assert bench.load("lqg") == (OK, "lqg loaded from 61 floats")
    assert bench.command(proto.START)[0] == OK
    bench.run(800)
    tel = bench.telemetry()
    assert tel[-1][4] == RUN and max(abs(t[2]) for t in tel[-200:]) <= 2
    assert len(tel[-1][8]) == 5                 # the estimate: x, x_dot, phi, phi_dot, zero
    assert bench.command(proto.RESET)[0] == OK
    code, reason = bench.command(proto.PERIOD, proto.pack_period(0.01))
    assert code == INVALID and "the design's T_s" in reason and "redesign" in reason
    assert bench.fw.rig.T_s == 0.005


@pytest.mark.parametrize(("msg_type", "body", "code", "words"), [
    (0x7F, b"", UNKNOWN, "unknown command type 0x7f"),
    (proto.START, b"x", INVALID, "this command takes no body, got 1 bytes"),
    (proto.LAW, proto.pack_law("swing", 3), UNKNOWN, "unknown law 'swing'; the board has "
                                                     "cascade, lqg, policy, swingup"),
    (proto.LAW, proto.pack_law("cascade", 11), INVALID, "needs 11 floats, 0 are staged"),
    (proto.PARAMS, proto.pack_params(5, [1.0]), INVALID, "offset 5 leaves a gap after 0"),
    (proto.PARAMS, b"\x00", INVALID, "PARAMS body must be 2 + 4 n bytes"),
    (proto.RATE, b"", INVALID, "RATE body must be 2 bytes, got 0"),
])
def test_a_bad_command_gets_its_reason(msg_type: int, body: bytes, code: int,
                                       words: str) -> None:
    got = Bench().command(msg_type, body)
    assert got[0] == code and words in got[1], got


def test_a_law_the_table_refuses_is_invalid_and_changes_nothing() -> None:
    bench = Bench()
    assert bench.load("cascade:tuned")[0] == OK
    bad = describe(build("cascade:tuned").law)[1]
    bad[8] = 2.0                                # duty_limit > 1
    code, reason = bench.load_values("cascade", bad)
    assert code == INVALID and reason == "duty_limit must be <= 1, got 2.0"
    assert bench.fw.sup.law.pid_phi.output_limits == (-1.0, 1.0)


# ---------------------------------------------------------------- the law table


@pytest.mark.parametrize("scaling", SCALINGS)
def test_a_cascade_survives_the_table(scaling: str) -> None:
    from dataclasses import replace

    from pendolo.controllers.gains import build_cascade, gain_preset

    gains = replace(gain_preset("tuned"), scaling=scaling, ki_x=-0.0001,
                    phi_setpoint_limit_ticks=80.0, duty_limit=0.9)
    if scaling == "berk":
        gains = replace(gains, ki_phi=0.01)
    law = build_cascade(gains).law
    name, values = describe(law)
    again = LAWS[name].make(values, RigConfig())
    assert describe(again) == (name, values) and again.scaling == scaling


def test_an_lqg_survives_the_table_and_refuses_another_rig() -> None:
    law = build("lqg").law
    name, values = describe(law)
    again = LAWS[name].make(values, RigConfig())
    assert (again.A, again.B, again.C, again.M, again.K) == (law.A, law.B, law.C, law.M, law.K)
    assert math.isclose(again.m_per_tick, law.m_per_tick, rel_tol=1e-12)
    with pytest.raises(ValueError, match="the design's m_per_tick"):
        LAWS[name].make(values, RigConfig(rail_length=0.5))
    with pytest.raises(ValueError, match=r"lqg with n = 5 takes 61 floats, got 60"):
        LAWS[name].make(values[:-1], RigConfig())
    with pytest.raises(ValueError, match="n must be an integer >= 4"):
        LAWS[name].make([3.5, *values[1:]], RigConfig())


def test_a_law_the_table_lacks_is_named() -> None:
    from pendolo.controllers.base import Law

    class Other(Law):
        pass

    with pytest.raises(ValueError, match=r"the board's law table \(cascade, lqg, policy, "
                                         r"swingup\) has no entry for Other"):
        describe(Other())


def test_the_boards_default_law_is_the_tuned_preset() -> None:
    tree = ast.parse((FIRMWARE_DIR / "main.py").read_text(encoding="utf-8"))
    default = next(node.value for node in ast.walk(tree) if isinstance(node, ast.Assign)
                   and getattr(node.targets[0], "id", None) == "DEFAULT_LAW")
    assert ast.literal_eval(default) == describe(build("cascade:tuned").law)
    assert math.isclose(describe(build("cascade:tuned").law)[1][0], 0.01414)
