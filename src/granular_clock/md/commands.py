"""``granular-clock simulate``: one event-driven run from flags or a TOML file."""

from __future__ import annotations

import argparse
import math
import signal
import sys
import time
from pathlib import Path

from granular_clock.errors import UserInputError

#: flag name -> SimulationConfig field for the common parameters
_FLAGS = {
    "gamma": float,
    "alpha": float,
    "duration": float,
    "collisions": int,
    "seed": int,
    "t_c": float,
    "W": float,
    "H": float,
    "sample_interval": float,
    "snapshot_interval": float,
    "checkpoint_interval": float,
    "initial": str,
    "initial_file": str,
    "floor": str,
    "compartments": int,
    "partition_height": float,
    "floor_amplitude": float,
    "floor_frequency": float,
    "floor_restitution": float,
}


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "simulate",
        help="run the event-driven simulation",
        description=(
            "Run the event-driven simulation of the granular clock. Defaults: the "
            "paper's 500 small + 100 big discs (size ratio 8) at gamma = 0.58 in a "
            "200 x 185 box. Parameters come from --config (TOML), then the flags."
        ),
    )
    add_config_arguments(p)
    p.add_argument("--snapshot-interval", dest="snapshot_interval", type=float,
                   help="interval between full snapshots (none)")
    p.add_argument("--out", metavar="FILE", default="run.h5", help="run file (run.h5)")
    p.add_argument("--resume", nargs="?", const=True, default=False, metavar="FILE",
                   help="continue the run saved in FILE (default: --out) from its checkpoint")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing run file (otherwise refused)")
    p.add_argument("--plot", metavar="PNG", help="also draw n_left against time")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=simulate_command)


def add_config_arguments(p: argparse.ArgumentParser, *, per_run: str = "") -> None:
    """The flags that build a :class:`SimulationConfig` (read by
    :func:`config_from_args`); ``per_run`` qualifies the run-length flags' help
    (e.g. ``" of each run"``)."""
    p.add_argument("--config", metavar="TOML", help="configuration file (see README)")
    p.add_argument("--gamma", type=float, help="energy input T_G/(m g H) (default 0.58)")
    p.add_argument("--alpha", type=float, help="restitution coefficient in (0, 1] (0.95)")
    p.add_argument("--duration", type=float, help=f"simulated time to run{per_run}")
    p.add_argument("--collisions", type=int, help=f"disc-disc collisions to run{per_run}")
    p.add_argument("--seed", type=int, help="random seed (0)")
    p.add_argument("--t-c", dest="t_c", type=float, help="TC-model time t_c (1e-5)")
    p.add_argument("--W", "--width", dest="W", type=float, help="box width (200)")
    p.add_argument("--H", "--height", dest="H", type=float, help="box height (185)")
    p.add_argument("--size-ratio", type=float, help="diameter of the big discs (8)")
    p.add_argument("--n-small", type=int, help="number of small discs (500)")
    p.add_argument("--n-big", type=int, help="number of big discs (100)")
    p.add_argument("--sample-interval", dest="sample_interval", type=float,
                   help="interval of the sampling time grid (5)")
    p.add_argument("--checkpoint-interval", dest="checkpoint_interval", type=float,
                   help="wall-clock seconds between checkpoints (60)")
    p.add_argument("--initial", choices=["segregated", "random"],
                   help="initial state (segregated: the paper's Fig. 1a)")
    p.add_argument("--initial-state", dest="initial_file", metavar="RUN.h5",
                   help="start from the final state of this run file")
    p.add_argument("--floor", choices=["thermal", "elastic", "vibrating"],
                   help="floor type (thermal)")
    p.add_argument("--compartments", type=int,
                   help="K compartments: K - 1 equally spaced partitions (2)")
    p.add_argument("--partition-height", dest="partition_height", type=float,
                   help="height of the partitions (H/2; 0: none)")
    p.add_argument("--floor-amplitude", dest="floor_amplitude", type=float,
                   help="amplitude a of the vibrating floor a sin(2 pi f t), in sigma1")
    p.add_argument("--floor-frequency", dest="floor_frequency", type=float,
                   help="frequency f of the vibrating floor, in sqrt(g/sigma1)")
    p.add_argument("--floor-restitution", dest="floor_restitution", type=float,
                   help="restitution of the vibrating floor in [0, 1] (1)")


def config_from_args(args: argparse.Namespace):
    """The :class:`SimulationConfig` given by ``--config`` and the flags."""
    from granular_clock.config import SimulationConfig, Species

    base = SimulationConfig.from_toml(args.config) if args.config else SimulationConfig()
    changes = {}
    for key in _FLAGS:
        value = getattr(args, key, None)
        if value is not None:
            changes[key] = value
    if getattr(args, "initial_file", None) is not None:
        changes["initial"] = "file"
    if changes.get("compartments") is not None and base.partitions is not None:
        changes["partitions"] = None  # --compartments replaces the file's [[partitions]]
    if changes.get("floor", base.floor) != "vibrating" and "floor" in changes:
        # --floor thermal/elastic over a file's vibrating floor drops its plate keys
        for key in ("floor_amplitude", "floor_frequency", "floor_restitution"):
            if key not in changes:
                changes[key] = None
    if args.collisions is not None and args.duration is None and not args.config:
        changes["duration"] = None  # --collisions alone: stop on collisions only
    species = list(base.species)
    if args.n_small is not None or args.n_big is not None or args.size_ratio is not None:
        if len(species) != 2:
            raise UserInputError("--n-small/--n-big/--size-ratio need a two-species system")
        small, big = species
        species = [
            Species(small.name, args.n_small if args.n_small is not None else small.count,
                    small.diameter, small.mass),
            Species(big.name, args.n_big if args.n_big is not None else big.count,
                    args.size_ratio if args.size_ratio is not None else big.diameter, big.mass),
        ]
        changes["species"] = tuple(species)
    return base.replace(**changes)


class TerminalProgress:
    """A tqdm bar over simulated time (or collisions) with collisions/s and ETA."""

    def __init__(self, config, start_time: float = 0.0, start_collisions: int = 0) -> None:
        from tqdm import tqdm

        self.by_time = config.duration is not None
        total = config.duration if self.by_time else config.collisions
        self.bar = tqdm(total=total, unit="t" if self.by_time else "coll",
                        unit_scale=not self.by_time, dynamic_ncols=True,
                        bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} [{elapsed}<{remaining}"
                        "{postfix}]")
        self.bar.update(start_time if self.by_time else start_collisions)
        self.last_collisions = start_collisions
        self.last_wall = time.perf_counter()

    def __call__(self, t: float, collisions: int) -> None:
        now = time.perf_counter()
        if now - self.last_wall > 0.5:
            rate = (collisions - self.last_collisions) / (now - self.last_wall)
            self.bar.set_postfix_str(f"{rate:,.0f} coll/s, {collisions:,} coll", refresh=False)
            self.last_collisions = collisions
            self.last_wall = now
        value = t if self.by_time else collisions
        self.bar.update(value - self.bar.n)

    def close(self) -> None:
        self.bar.close()


def simulate_command(args: argparse.Namespace) -> int:
    from granular_clock.md.run import RunInterrupted, simulate

    resume = args.resume
    out = Path(resume if isinstance(resume, str) else args.out)
    if resume:
        from granular_clock.io import read_run

        saved = read_run(out)
        config = saved.config
        changes = {}
        if args.duration is not None:
            changes["duration"] = args.duration
        if args.collisions is not None:
            changes["collisions"] = args.collisions
        if args.checkpoint_interval is not None:
            changes["checkpoint_interval"] = args.checkpoint_interval
        config = config.replace(**changes)
        start_t = float(saved.final["t"])
        start_c = int(saved.timeseries["collisions"][-1]) if saved.n_samples else 0
    else:
        config = config_from_args(args)
        start_t, start_c = 0.0, 0
        if not out.parent.exists():
            raise UserInputError(f"output folder {str(out.parent)!r} does not exist")
        if out.exists() and not args.overwrite:
            raise UserInputError(
                f"run file {str(out)!r} exists; continue it with --resume, replace it with "
                "--overwrite, or choose another --out"
            )
    show = not args.quiet and sys.stderr.isatty()
    progress = TerminalProgress(config, start_t, start_c) if show else None
    try:
        result = simulate(config, out=out, resume=bool(resume), progress=progress)
    except RunInterrupted as exc:
        if progress is not None:
            progress.close()
        print(f"granular-clock: {exc}; checkpoint saved in {out}; continue with "
              f"'granular-clock simulate --resume {out}'", file=sys.stderr)
        return 128 + int(exc.signum) if exc.signum != signal.SIGINT else 130
    if progress is not None:
        progress.close()
    rate = result.collisions_per_second
    ts = result.timeseries
    if not args.quiet:
        print(
            f"wrote {out}: t = {float(result.final['t']):.6g}, {int(ts['collisions'][-1]):,} "
            f"collisions, {len(ts['t'])} samples, "
            f"{rate:,.0f} collisions/s" if math.isfinite(rate) else f"wrote {out}"
        )
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        ax = result.plot()
        ax.figure.savefig(args.plot, dpi=120)
        if not args.quiet:
            print(f"wrote {args.plot}")
    return 0
