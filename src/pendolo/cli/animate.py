"""``pendolo animate``: a closed-loop run as a GIF or MP4."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from pendolo.cli._common import add_json, check_png, load, print_json, write_atomic
from pendolo.errors import InputError

NAME = "animate"
HELP = "animate a closed-loop run (GIF, or MP4 with ffmpeg): the rig to scale, phi(t), x(t)"
ORDER = 45

DEFAULT_OUTPUT = Path("out") / "animation.gif"
MAX_FPS = 100


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--gains", default="theory", metavar="theory|practical|FILE",
                        help="gain preset or TOML gain file (default: theory)")
    parser.add_argument("--scenario", default="tap", metavar="tap[:NS]|tilt:DEG|pulse:N:S|start",
                        help="what happens when the rod is let go (default: tap, 1 N s)")
    parser.add_argument("--duration", type=float, default=10.0, metavar="S",
                        help="simulated time after the release [s] (default 10)")
    parser.add_argument("--fps", type=int, default=25, metavar="N",
                        help=f"frames per second, 1 to {MAX_FPS} (default 25: 250 frames for "
                             "10 s)")
    parser.add_argument("--dpi", type=int, default=80, metavar="N",
                        help="pixels per inch of the 8 x 4 inch frame (default 80: 640 x 320)")
    parser.add_argument("-o", "--output", default=None, metavar="F.gif|F.mp4",
                        help=f"animation file (default {DEFAULT_OUTPUT}); .mp4 needs ffmpeg")
    parser.add_argument("--filmstrip", metavar="F.png",
                        help="also draw --frames instants side by side into a PNG file")
    parser.add_argument("--frames", type=int, default=6, metavar="N",
                        help="instants in the filmstrip, 1 to 24 (default 6)")
    add_json(parser)


def _output(args: argparse.Namespace) -> Path:
    """The animation's path, checked before any work."""
    from pendolo.viz.animation import check_animation_path

    path = Path(args.output) if args.output else DEFAULT_OUTPUT
    check_animation_path(path)
    if args.output is None:
        path.parent.mkdir(parents=True, exist_ok=True)
    elif not path.parent.exists():
        raise InputError(f"-o: output directory {str(path.parent)!r} does not exist")
    return path


def _check(args: argparse.Namespace) -> None:
    if not 1 <= args.fps <= MAX_FPS:
        raise InputError(f"--fps must be >= 1 and <= {MAX_FPS}, got {args.fps!r}")
    if not 10 <= args.dpi <= 600:
        raise InputError(f"--dpi must be >= 10 and <= 600, got {args.dpi!r}")
    if not 1 <= args.frames <= 24:
        raise InputError(f"--frames must be >= 1 and <= 24, got {args.frames!r}")
    check_png("--filmstrip", args.filmstrip)


def _filmstrip_png(traj: Any, params: Any, frames: int) -> bytes:
    from pendolo.viz.animation import filmstrip
    from pendolo.viz.plots import figure_png

    fig, _ = filmstrip(traj, frames, params=params)
    return figure_png(fig)


def run(args: argparse.Namespace) -> int:
    params = load(args)
    _check(args)
    output = _output(args)
    from pendolo.controllers.gains import load_gains
    from pendolo.sim import simulate
    from pendolo.viz.animation import save_animation

    gains = load_gains(args.gains)
    traj = simulate(params, gains=gains, scenario=args.scenario, duration=args.duration)
    traj.meta["gains"] = args.gains
    result = save_animation(traj, output, params=params, fps=args.fps, dpi=args.dpi)
    doc: dict[str, Any] = {"animation": result.as_dict(), "scenario": traj.meta["scenario"],
                           "gains": args.gains, "final_mode": traj.meta["final_mode"],
                           "metrics": traj.metrics().as_dict()}
    if args.filmstrip is not None:
        write_atomic(args.filmstrip, _filmstrip_png(traj, params, args.frames))
        doc["filmstrip"] = {"path": args.filmstrip, "frames": args.frames}
    if args.json:
        print_json(doc)
        return 0
    print(f"wrote {result.path}: {result.frames} frames at {result.fps} fps, "
          f"{result.size_bytes / 1e6:.2f} MB ({result.format})")
    if args.filmstrip is not None:
        print(f"wrote {args.filmstrip}: {args.frames} instants")
    return 0
