"""``pendolo animate``: a closed-loop run as a GIF or MP4."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from pendolo.cli._common import (
    PNG,
    add_controller,
    add_json,
    add_scenario,
    controller_option,
    load,
    outputs,
    print_json,
    scenario_option,
    thesis_gains_note,
)
from pendolo.errors import InputError

NAME = "animate"
HELP = "animate a closed-loop run (GIF, or MP4 with ffmpeg): the rig to scale, phi(t), x(t)"
ORDER = 45

DEFAULT_OUTPUT = Path("out") / "animation.gif"
MAX_FPS = 100
FRAMES = 6
"""Instants in a filmstrip when ``--frames`` is not given."""
MAX_PIXEL_BYTES = 1e9
"""Largest animation rendered: frames x (8 dpi x 4 dpi) pixels x 3 bytes, 1 GB (a GIF holds
all its frames in memory until it is written). The default, 10 s at 25 fps and 80 dpi, is
0.15 GB."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_controller(parser)
    add_scenario(parser)
    parser.add_argument("--duration", type=float, default=10.0, metavar="S",
                        help="simulated time after the release [s], >= T_s (default 10)")
    parser.add_argument("--fps", type=int, default=25, metavar="N",
                        help=f"frames per second, 1 to {MAX_FPS} (default 25: 250 frames for "
                             "10 s)")
    parser.add_argument("--dpi", type=int, default=80, metavar="N",
                        help="pixels per inch of the 8 x 4 inch frame, 10 to 600 (default 80: "
                             "640 x 320); frames x pixels x 3 bytes must stay within 1 GB")
    parser.add_argument("-o", "--output", default=None, metavar="F.gif|F.mp4",
                        help=f"animation file (default {DEFAULT_OUTPUT}: "
                             f"{DEFAULT_OUTPUT.parent}/ is made if missing; a file you name "
                             "must be in an existing directory); .mp4 needs ffmpeg")
    parser.add_argument("--filmstrip", metavar="F.png",
                        help="also draw --frames instants side by side into a PNG file (its "
                             "directory must exist)")
    parser.add_argument("--frames", type=int, default=None, metavar="N",
                        help=f"instants in the filmstrip, 1 to 24 (default {FRAMES}); needs "
                             "--filmstrip")
    parser.add_argument("--filmstrip-span", metavar="T0:T1",
                        help="times [s] of the filmstrip's first and last instants (default: "
                             "where the motion is, from the release to the fall or settling); "
                             "needs --filmstrip")
    add_json(parser)


def _check(args: argparse.Namespace) -> None:
    """Validate the options before any work; one line naming option, rule and value."""
    if not 1 <= args.fps <= MAX_FPS:
        raise InputError(f"--fps must be >= 1 and <= {MAX_FPS}, got {args.fps!r}")
    if not 10 <= args.dpi <= 600:
        raise InputError(f"--dpi must be >= 10 and <= 600, got {args.dpi!r}")
    for option, value in (("--frames", args.frames), ("--filmstrip-span", args.filmstrip_span)):
        if value is not None and args.filmstrip is None:
            raise InputError(f"{option} needs --filmstrip F.png, got only {option} {value!r}")
    if args.frames is None:
        args.frames = FRAMES
    if not 1 <= args.frames <= 24:
        raise InputError(f"--frames must be >= 1 and <= 24, got {args.frames!r}")
    if args.filmstrip_span is not None:
        from pendolo.viz.animation import parse_span

        parse_span(args.filmstrip_span, "--filmstrip-span")


def _check_size(args: argparse.Namespace) -> None:
    """The pixels to render within :data:`MAX_PIXEL_BYTES` (a finite duration given)."""
    frames = int(args.duration * args.fps) + 1
    size = frames * (8 * args.dpi) * (4 * args.dpi) * 3
    if size > MAX_PIXEL_BYTES:
        raise InputError(f"--duration {args.duration:g} s at --fps {args.fps} and --dpi "
                         f"{args.dpi} is {frames} frames of {8 * args.dpi} x {4 * args.dpi} "
                         f"pixels, {size / 1e9:.2g} GB; at most {MAX_PIXEL_BYTES / 1e9:g} GB: "
                         "lower --duration, --fps or --dpi")


def _filmstrip_png(traj: Any, params: Any, frames: int, span: str | None
                   ) -> tuple[bytes, tuple[float, float]]:
    """The filmstrip over ``--filmstrip-span``, or where the motion is; and that span."""
    from pendolo.viz.animation import filmstrip, parse_span
    from pendolo.viz.plots import figure_png

    t_range = traj.motion_span() if span is None else parse_span(span, "--filmstrip-span")
    end = float(traj.t[-1])
    if t_range[1] > end + 1e-9:
        raise InputError(f"--filmstrip-span must end by the end of the run, t = {end:g} s, "
                         f"got {span!r}")
    fig, _ = filmstrip(traj, frames, params=params, t_range=t_range)
    return figure_png(fig), t_range


def run(args: argparse.Namespace) -> int:
    params = load(args)
    _check(args)
    from pendolo.sim import simulate
    from pendolo.sim.limits import check_run
    from pendolo.viz.animation import check_animation_path, save_animation

    check_run(T_s=params.timing.T_s, duration=args.duration, names={"duration": "--duration"})
    _check_size(args)
    scenario_option(args.scenario)
    chosen = controller_option(args, params)
    plan = outputs(args)
    output = plan.file("-o", args.output, suffixes=(".gif", ".mp4"), default=DEFAULT_OUTPUT)
    assert output is not None
    try:
        check_animation_path(output)                 # .mp4 needs ffmpeg
    except InputError as exc:
        raise InputError(f"-o: {exc}") from None
    strip = plan.file("--filmstrip", args.filmstrip, suffixes=PNG)
    traj = simulate(params, controller=chosen.controller, scenario=args.scenario,
                    duration=args.duration)
    traj.meta["controller"] = chosen.spec
    results: list[Any] = []

    def animate(tmp: Path) -> None:
        results.append(save_animation(traj, tmp, params=params, fps=args.fps, dpi=args.dpi))

    span = (0.0, 0.0)
    if strip is not None:
        png, span = _filmstrip_png(traj, params, args.frames, args.filmstrip_span)
        plan.add(strip, png)
    plan.add(output, animate)
    plan.commit()
    result = results[0]
    size = output.stat().st_size
    note = thesis_gains_note(chosen.spec, traj.meta["final_mode"])
    doc: dict[str, Any] = {"animation": {**result.as_dict(), "path": str(output),
                                         "size_bytes": size},
                           "scenario": traj.meta["scenario"], "controller": chosen.spec,
                           "final_mode": traj.meta["final_mode"],
                           "metrics": traj.metrics().as_dict()}
    if strip is not None:
        doc["filmstrip"] = {"path": str(strip), "frames": args.frames, "span_s": list(span)}
    if note:
        doc["note"] = note
    if args.json:
        print_json(doc)
        return 0
    print(f"wrote {output}: {result.frames} frames at {result.fps} fps, "
          f"{size / 1e6:.2f} MB ({result.format})")
    if strip is not None:
        print(f"wrote {strip}: {args.frames} instants from t = {span[0]:.2f} to "
              f"{span[1]:.2f} s")
    if note:
        print(f"note: {note}")
    return 0
