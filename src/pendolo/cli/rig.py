"""``pendolo rig``: the board over its serial port, and a virtual rig to try it on.

``virtual`` runs the firmware's main loop on the simulated rig in real time behind a
pseudo-terminal; ``send``, ``set``, ``log`` and ``monitor`` talk to a board (or to the
virtual rig) over pyserial; ``flash`` copies the firmware built by ``make firmware``.
A port that is missing, busy or silent is one line and exit 2, as is a command the board
refuses (with its reason). docs/hardware.md describes the protocol and the tools.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

from pendolo.cli._common import (
    CONTROLLER_METAVAR,
    GAINS_METAVAR,
    add_json,
    check_number,
    load,
    load_gains_option,
    outputs,
    print_json,
)
from pendolo.errors import InputError

NAME = "rig"
HELP = "the board over its serial port: a virtual rig, commands, gains, logs, flashing"
ORDER = 70

ACTIONS = ("start", "reset", "stop")
MAX_LOG_S = 3600.0
MAX_MONITOR_S = 1e6
DEFAULT_IMAGE = Path("out") / "firmware"


def _params_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", metavar="FILE", default=argparse.SUPPRESS,
                        help="TOML parameter file of the rig (default preset: thesis)")


def _port_options(parser: argparse.ArgumentParser) -> None:
    from pendolo.hardware.link import DEFAULT_BAUD, DEFAULT_TIMEOUT

    parser.add_argument("--port", required=True, metavar="PORT",
                        help="the board's serial port (e.g. /dev/ttyACM0), or a virtual "
                             "rig's --link")
    parser.add_argument("--baud", type=int, default=DEFAULT_BAUD, metavar="B",
                        help=f"baud rate of the board's UART (default {DEFAULT_BAUD})")
    parser.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT, metavar="S",
                        help=f"seconds without an answer before the board counts as "
                             f"silent, 0.1 to 60 (default {DEFAULT_TIMEOUT:g})")


def _controller_options(parser: argparse.ArgumentParser, default: str) -> None:
    parser.add_argument("--controller", default=None, metavar=CONTROLLER_METAVAR,
                        help="the law, as a spec as in pendolo simulate --controller "
                             f"(default {default})")
    parser.add_argument("--gains", default=None, metavar=GAINS_METAVAR,
                        help="the cascade's gains: a preset or a TOML file (--gains X is "
                             "--controller cascade:X)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    p = sub.add_parser("virtual", help="the firmware on the simulated rig, on a serial port",
                       description="Run the firmware's main loop on the simulated rig in "
                                   "real time, speaking the protocol on a pseudo-terminal, "
                                   "until Ctrl-C or SIGTERM. The rig starts as the operator "
                                   "leaves it (thesis ch. 17): the rod held upright, the cart "
                                   "centred, IDLE; START calibrates and the hand lets go. For "
                                   "a law that starts hanging (a swing-up) the rod hangs at "
                                   "rest instead, and loading a law puts the rod where it "
                                   "starts.")
    p.add_argument("--link", metavar="PATH",
                   help="make PATH a symbolic link to the pseudo-terminal (removed at the "
                        "end); without it, the device's name is printed")
    _controller_options(p, "cascade:tuned")
    p.add_argument("--tilt", type=float, default=2.0, metavar="DEG",
                   help="the rod's tilt when the hand lets go [deg], within +-20 (default 2); "
                        "a hanging rod is let go at rest")
    p.add_argument("--noise", type=float, default=0.0, metavar="TICKS",
                   help="encoder edge jitter [ticks], 0 to 100 (default 0)")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="seed of the encoder noise, 0 <= N < 2**32 (default 0)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="stop after S seconds (default: run until stopped)")
    _params_option(p)

    p = sub.add_parser("send", help="START, RESET or STOP",
                       description="Send START, RESET or STOP (the duty to 0 at once, IDLE, "
                                   "and START refused until RESET) and wait for the board's "
                                   "acknowledgement.")
    p.add_argument("button", metavar="command", choices=ACTIONS, help="start, reset or stop")
    _port_options(p)
    add_json(p)

    p = sub.add_parser("set", help="load a law (gains, a design), the telemetry rate, T_s",
                       description="Load a law on the board (refused while it runs: RESET "
                                   "first), set the telemetry rate or the sample period.")
    _port_options(p)
    _controller_options(p, "none")
    p.add_argument("--rate", type=int, default=None, metavar="N",
                   help="telemetry every N-th sample, 0 (none) to 65535")
    p.add_argument("--ts", type=float, default=None, metavar="S",
                   help="the board's sample period [s], 0.0001 to 0.1 (refused while it runs)")
    _params_option(p)
    add_json(p)

    p = sub.add_parser("log", help="record the telemetry into a CSV file",
                       description="Record the board's telemetry for a while (or its log of "
                                   "the last samples, --dump) into a CSV file that pendolo "
                                   "identify rig reads (t, duty, bridge, x_ticks, phi_ticks, "
                                   "then mode, flags and the law's telemetry), and report "
                                   "what the link lost.")
    _port_options(p)
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help=f"seconds to record, > 0 and <= {MAX_LOG_S:g} (required unless "
                        "--dump)")
    p.add_argument("--dump", action="store_true",
                   help="the board's own log of its last samples instead of live telemetry")
    p.add_argument("-o", "--output", metavar="F.csv",
                   help="CSV file to write; without it only the link's counts are printed "
                        "(a check of the link), the samples are not kept")
    add_json(p)

    p = sub.add_parser("monitor", help="live telemetry as text, or a live plot",
                       description="Print the telemetry ten times a second (or plot it live "
                                   "with --plot, which needs a display) until Ctrl-C.")
    _port_options(p)
    p.add_argument("--plot", action="store_true",
                   help="a live matplotlib plot of phi, x and the duty (needs a display)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="stop after S seconds (default: until Ctrl-C)")

    p = sub.add_parser("flash", help="copy the firmware (make firmware) to the board",
                       description="Copy the firmware image built by make firmware to the "
                                   "board with mpremote, and reset it.")
    p.add_argument("port", metavar="PORT", help="the board's serial port")
    p.add_argument("--image", default=str(DEFAULT_IMAGE), metavar="DIR",
                   help=f"the image's directory (default {DEFAULT_IMAGE})")
    p.add_argument("--baud", type=int, default=None, metavar="B",
                   help="baud rate of a running firmware (default: the board's)")


# ---------------------------------------------------------------- checks


def _check_port_options(args: argparse.Namespace) -> None:
    if args.port == "":
        raise InputError("--port must name a serial port, got ''")
    if not 1 <= args.baud <= 20_000_000:
        raise InputError(f"--baud must be >= 1 and <= 20000000, got {args.baud!r}")
    check_number("--timeout", args.timeout, lo=0.1, hi=60.0, unit="s")


def _spec(args: argparse.Namespace, default: str | None) -> str | None:
    if args.controller is not None and args.gains is not None:
        raise InputError(f"--gains and --controller: give one (--gains {args.gains} is "
                         f"--controller cascade:{args.gains}), got both")
    if args.gains is not None:
        if not args.gains:
            raise InputError("--gains must be a preset or a TOML file, got ''")
        return f"cascade:{args.gains}"
    return args.controller if args.controller is not None else default


def _law(args: argparse.Namespace, spec: str, params: Any) -> tuple[str, list[float], bool]:
    """The law a spec names, as the board's table takes it, and whether it starts from the
    rod hanging; errors name the option."""
    from pendolo.controllers.build import build
    from pendolo.hardware.firmware import MAX_STAGED
    from pendolo.hardware.laws import describe, starts_hanging

    if args.gains is not None:
        load_gains_option(args.gains)            # "--gains must be ..."
    try:
        controller = build(spec, params)
    except InputError as exc:
        raise InputError(f"--controller: {exc}") from None
    try:
        name, values = describe(controller.law)
    except ValueError as exc:                    # a law the board's table does not have yet
        raise InputError(f"--controller {spec}: {exc} (docs/hardware.md, \"The law table\")"
                         ) from None
    if len(values) > MAX_STAGED:
        raise InputError(f"--controller {spec}: the {name} law takes {len(values)} floats "
                         f"and the board stages at most {MAX_STAGED}: make it smaller")
    return name, values, starts_hanging(controller.law)


def _open(args: argparse.Namespace) -> Any:
    from pendolo.hardware.link import BoardLink

    return BoardLink(args.port, baudrate=args.baud, timeout=args.timeout)


# ---------------------------------------------------------------- the actions


def _virtual(args: argparse.Namespace) -> int:
    from pendolo.hardware.protocol import as_sent
    from pendolo.hardware.virtual import run_virtual

    check_number("--tilt", args.tilt, lo=-20.0, hi=20.0, unit="deg")
    check_number("--noise", args.noise, lo=0.0, hi=100.0, unit="ticks")
    check_number("--duration", args.duration, lo=0.0, hi=MAX_MONITOR_S, unit="s",
                 lo_open=True)
    if not 0 <= args.seed < 2**32:
        raise InputError(f"--seed must be an integer >= 0 and < 2**32, got {args.seed!r}")
    if args.link == "":
        raise InputError("--link must name a path, got ''")
    params = load(args)
    spec = _spec(args, "cascade:tuned")
    assert spec is not None
    name, values, hanging = _law(args, spec, params)
    rest = "hanging at rest" if hanging else "held upright"

    def announce(device: str) -> None:
        where = f"{args.link} -> {device}" if args.link else device
        print(f"pendolo rig virtual: {where}; law {spec}, T_s = "
              f"{1e3 * params.timing.T_s:g} ms; IDLE, the rod {rest}; Ctrl-C stops",
              flush=True)

    # the law as a board holds it after `rig set`: each number rounded to the wire's f32
    run_virtual({"law": name, "values": as_sent(values)}, params, args.link,
                tilt_deg=args.tilt,
                seed=args.seed, noise=args.noise, duration=args.duration, announce=announce)
    return 0


def _send(args: argparse.Namespace) -> int:
    from pendolo.hardware import protocol as proto

    _check_port_options(args)
    code = {"start": proto.START, "reset": proto.RESET, "stop": proto.STOP}[args.button]
    with _open(args) as link:
        ack = link.command(code)
    if args.json:
        print_json({"command": args.button, "port": args.port, "reason": ack.reason})
    else:
        print(f"{args.button}: {ack.reason}")
    return 0


def _set(args: argparse.Namespace) -> int:
    from pendolo.hardware import protocol as proto
    from pendolo.hardware.firmware import T_S_RANGE

    _check_port_options(args)
    spec = _spec(args, None)
    if spec is None and args.rate is None and args.ts is None:
        raise InputError("give --gains, --controller, --rate or --ts: nothing to set")
    if args.rate is not None and not 0 <= args.rate <= 0xFFFF:
        raise InputError(f"--rate must be >= 0 and <= 65535, got {args.rate!r}")
    check_number("--ts", args.ts, lo=T_S_RANGE[0], hi=T_S_RANGE[1], unit="s")
    params = load(args)
    law = None if spec is None else _law(args, spec, params)
    done: dict[str, str] = {}
    with _open(args) as link:
        if args.ts is not None:
            done["ts"] = link.command(proto.PERIOD, proto.pack_period(args.ts)).reason
        if law is not None:
            name, values, _ = law
            done["law"] = link.load_law(name, values).reason
        if args.rate is not None:
            done["rate"] = link.command(proto.RATE, proto.pack_rate(args.rate)).reason
    if args.json:
        print_json({"port": args.port, "controller": spec, **done})
    else:
        for key, reason in done.items():
            print(f"{key}: {reason}")
    return 0


def _log(args: argparse.Namespace) -> int:
    from pendolo.hardware.link import collect, dump_log, records_csv, samples_csv

    _check_port_options(args)
    if args.dump:
        if args.duration is not None:
            raise InputError("--duration and --dump: a dump is the board's log as it is, "
                             "give one")
    elif args.duration is None:
        raise InputError("--duration S is required (or --dump for the board's own log)")
    else:
        check_number("--duration", args.duration, lo=0.0, hi=MAX_LOG_S, unit="s",
                     lo_open=True)
    plan = outputs()
    csv = plan.file("-o", args.output, suffixes=(".csv",))
    with _open(args) as link:
        if args.dump:
            info, records = dump_log(link)
            doc: dict[str, Any] = {"port": args.port, "law": info.law, "T_s": info.T_s,
                                   "records": len(records)}
            if csv is not None:
                plan.add(csv, records_csv(records, info, port=args.port))
        else:
            info, samples, stats = collect(link, args.duration)
            doc = _log_doc(args.port, info, samples, stats)
            if csv is not None:
                plan.add(csv, samples_csv(samples, info, port=args.port))
    written = plan.commit()
    if not args.dump and stats.gone is not None:
        raise _gone(args.port, stats, written)
    if args.json:
        print_json({**doc, "wrote": [str(p) for p in written]})
        return 0
    if args.dump:
        print(f"{doc['records']} records of the board's log, law {doc['law'] or 'none'}")
    else:
        print(f"{doc['telemetry_frames']} telemetry frames in {doc['wall_s']:.2f} s "
              f"({doc['rate_hz']:.1f} frames/s of the board's clock), "
              f"{doc['lost_frames']} lost, {doc['crc_errors']} CRC errors, "
              f"{doc['framing_errors']} framing errors")
        final = doc["final"]
        if final:
            print(f"  last: t = {final['t']:.3f} s, {final['mode']}, x {final['x_ticks']} "
                  f"ticks, phi {final['phi_ticks']} ticks, duty {final['duty']:+.4f}")
    for path in written:
        print(f"wrote {path}")
    return 0


def _gone(port: str, stats: Any, written: list[Any]) -> InputError:
    """The error of a port that went away mid-collection, with what was kept of it."""
    kept = (f"wrote {', '.join(map(str, written))} with what arrived" if written
            else "nothing was kept")
    return InputError(f"--port {port!r}: the board went away after {stats.telemetry} "
                      f"telemetry frames ({stats.gone}); {kept}")


def _log_doc(port: str, info: Any, samples: list[Any], stats: Any) -> dict[str, Any]:
    modes: dict[str, int] = {}
    for s in samples:
        modes[s.mode] = modes.get(s.mode, 0) + 1
    last = samples[-1] if samples else None
    final = None if last is None else {
        "t": last.t, "mode": last.mode, "fault": last.fault, "x_ticks": last.x_ticks,
        "phi_ticks": last.phi_ticks, "duty": last.duty, "values": last.values}
    return {"port": port, "law": info.law, "T_s": info.T_s, **stats.as_dict(),
            "modes": modes, "final": final}


def _check_display() -> None:
    """A live plot needs a display and an interactive backend: say so, else."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                 or os.environ.get("WAYLAND_DISPLAY")):
        raise InputError("--plot needs a display and there is none (DISPLAY is not set); "
                         "record with pendolo rig log -o run.csv instead")
    import matplotlib
    from matplotlib.backends import BackendFilter, backend_registry

    backend = matplotlib.get_backend().lower()
    if backend in backend_registry.list_builtin(BackendFilter.NON_INTERACTIVE):
        raise InputError(f"--plot needs an interactive matplotlib backend, got {backend!r} "
                         "(MPLBACKEND?)")


def _monitor(args: argparse.Namespace) -> int:
    from pendolo.hardware.link import collect

    _check_port_options(args)
    check_number("--duration", args.duration, lo=0.0, hi=MAX_MONITOR_S, unit="s",
                 lo_open=True)
    if args.plot:
        _check_display()
    with _open(args) as link:
        show = _LivePlot() if args.plot else _LiveText()
        _, _, stats = collect(link, args.duration, on_sample=show, keep=False)
        show.close()
    if stats.gone is not None:
        raise _gone(args.port, stats, [])
    print(f"{stats.telemetry} telemetry frames, {stats.lost_frames} lost, "
          f"{stats.crc_errors} CRC errors")
    return 0


class _LiveText:
    """One line of telemetry every 0.1 s of the board's clock."""

    def __init__(self) -> None:
        self.next_t = -math.inf

    def __call__(self, s: Any) -> None:
        if s.t < self.next_t:
            return
        self.next_t = s.t + 0.1
        values = "  ".join(f"{k} {v:+.4g}" for k, v in s.values.items())
        fault = f" ({s.fault})" if s.fault else ""
        print(f"t {s.t:9.3f} s  {s.mode:<9}{fault}  x {s.x_ticks:7d}  phi {s.phi_ticks:6d}  "
              f"duty {s.duty:+.4f}  {values}", flush=True)

    def close(self) -> None:
        pass


class _LivePlot:
    """phi, x and the duty over the last 10 s, redrawn at most five times a second of wall
    time, so that reading the port keeps up however slow the drawing is."""

    WINDOW_S = 10.0
    REDRAW_S = 0.2

    def __init__(self) -> None:
        import matplotlib.pyplot as plt

        self.plt = plt
        plt.ion()
        self.fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 6))
        self.fig.suptitle("pendolo rig monitor")
        labels = ("rod phi [ticks]", "cart x [ticks]", "duty [-1, 1]")
        self.lines = []
        for ax, label in zip(axes, labels, strict=True):
            ax.set_ylabel(label)
            (line,) = ax.plot([], [])
            self.lines.append(line)
        axes[-1].set_xlabel("time t [s]")
        self.axes = axes
        self.data: list[tuple[float, int, int, float]] = []
        self.next_draw = -math.inf

    def __call__(self, s: Any) -> None:
        self.data.append((s.t, s.phi_ticks, s.x_ticks, s.duty))
        now = time.monotonic()
        if now < self.next_draw:
            return
        self.next_draw = now + self.REDRAW_S
        self.data = [d for d in self.data if d[0] >= s.t - self.WINDOW_S]
        t = [d[0] for d in self.data]
        for i, line in enumerate(self.lines):
            line.set_data(t, [d[i + 1] for d in self.data])
            self.axes[i].relim()
            self.axes[i].autoscale_view()
        if not self.plt.fignum_exists(self.fig.number):
            raise KeyboardInterrupt               # the window was closed: stop
        self.plt.pause(0.001)

    def close(self) -> None:
        self.plt.close(self.fig)


def _flash(args: argparse.Namespace) -> int:
    from pendolo.hardware.image import flash
    from pendolo.hardware.link import DEFAULT_BAUD

    if args.port == "":
        raise InputError("PORT must name a serial port, got ''")
    image = Path(args.image)
    if not (image / "main.py").is_file():
        raise InputError(f"--image {args.image!r}: no firmware image there; run make "
                         "firmware first")
    if not os.path.exists(args.port):
        raise InputError(f"PORT {args.port!r}: no such port")
    flash(args.port, image, baudrate=args.baud or DEFAULT_BAUD)
    print(f"flashed {image} to {args.port}; the board was reset")
    return 0


def run(args: argparse.Namespace) -> int:
    actions = {"virtual": _virtual, "send": _send, "set": _set, "log": _log,
               "monitor": _monitor, "flash": _flash}
    status: int = actions[args.action](args)
    return status
