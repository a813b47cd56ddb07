"""``granular-clock animate`` and ``granular-clock reproduce``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any


def register(subparsers: Any) -> None:
    """Add the ``animate`` and ``reproduce`` sub-commands."""
    p = subparsers.add_parser(
        "animate",
        help="animate the snapshots of a run file (GIF, or MP4 with ffmpeg)",
        description=(
            "Write an animation of a run's snapshots: the box with its partition, both "
            "species to scale, a time label and n_i^L(t). The run must have been "
            "simulated with --snapshot-interval."
        ),
    )
    p.add_argument("run", metavar="RUN.h5", help="run file with snapshots")
    p.add_argument("--out", metavar="FILE", default=None,
                   help="output .gif (or .mp4 if ffmpeg is installed); default RUN.gif")
    p.add_argument("--fps", type=float, default=10.0, help="frames per second (10)")
    p.add_argument("--every", type=int, default=1, help="use every K-th snapshot (1)")
    p.add_argument("--max-frames", type=int, default=None,
                   help="thin the frames evenly to at most this many")
    p.add_argument("--dpi", type=float, default=80.0, help="resolution of the frames (80)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing output file (otherwise refused)")
    p.set_defaults(handler=animate_command)

    from granular_clock.reproduce import PRESETS

    p = subparsers.add_parser(
        "reproduce",
        help="run everything the paper's figures need and write them (PNG + data)",
        description=(
            "Reproduce Figs. 1, 2a, 2b and 3 of the paper and the one-component demon: "
            "the runs, the gamma sweep and the model, then every figure (PNG), its data "
            "(run files, sweep CSV, JSON summary) and an animation, into --out. "
            "Resumable: complete run files in the folder are reused, checkpointed ones "
            "resumed. --quick (default) takes about 7 minutes on 2 cores; --full is the "
            "paper's scale (about 2 hours on 2 cores). "
            "See docs/figures.md."
        ),
    )
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--quick", dest="preset", action="store_const", const="quick",
                      help="short runs, 7-point sweep (default)")
    mode.add_argument("--full", dest="preset", action="store_const", const="full",
                      help="the paper's scale: 19-point sweep x 2 seeds, 5e8-collision spectrum")
    mode.add_argument("--preset", dest="preset", choices=sorted(PRESETS),
                      help=argparse.SUPPRESS)
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    p.add_argument("--workers", type=int, default=None,
                   help="simulations run at once (default 2)")
    p.add_argument("--no-animation", dest="animation", action="store_false", default=None,
                   help="do not write clock.gif")
    p.add_argument("--quiet", action="store_true", help="no progress bar or log")
    p.add_argument("--format", choices=("png", "pdf", "svg"), default="png",
                   help="figure format: png (default), or pdf or svg (vector)")
    p.set_defaults(handler=reproduce_command, preset="quick")


def animate_command(args: argparse.Namespace) -> int:
    from granular_clock.errors import UserInputError
    from granular_clock.io import read_run
    from granular_clock.io.preflight import check_output
    from granular_clock.plots.animation import FORMATS, animate_run

    for flag, value, low in (("--dpi", args.dpi, 0.0), ("--fps", args.fps, 0.0)):
        if not value > low or value != value or value == float("inf"):
            raise UserInputError(f"{flag} must be a positive number, got {value}")
    if args.every < 1:
        raise UserInputError(f"--every must be a positive integer, got {args.every}")
    out = Path(args.out) if args.out else Path(args.run).with_suffix(".gif")
    check_output(args.out or out, overwrite=args.overwrite, suffixes=FORMATS)
    run = read_run(args.run)
    if run.snapshots is None or len(run.snapshots["t"]) == 0:
        raise UserInputError(
            f"{args.run!r} holds no snapshots; simulate it with --snapshot-interval "
            "(e.g. granular-clock simulate --snapshot-interval 50 ...)"
        )
    animate_run(run, out, fps=args.fps, every=args.every, max_frames=args.max_frames,
                dpi=args.dpi, progress=not args.quiet and sys.stderr.isatty())
    print(out)
    return 0


def reproduce_command(args: argparse.Namespace) -> int:
    from granular_clock.reproduce import reproduce

    summary = reproduce(
        args.out, args.preset, progress=not args.quiet,
        log_stream=None if args.quiet else sys.stderr,
        workers=args.workers, animation=args.animation, figure_format=args.format,
    )
    for name in summary["figures"]:
        print(Path(args.out) / name)
    for name, reason in summary["missing"].items():
        print(f"granular-clock: warning: {name} not written: {reason}", file=sys.stderr)
    return 0
