"""``granular-clock simulate``: one event-driven run from flags or a TOML file."""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import time
from pathlib import Path

from granular_clock.errors import UserInputError
from granular_clock.progress import ProgressBar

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
    p.add_argument("--out", metavar="FILE", default=None,
                   help="run file (run.h5); with --resume FILE: continue FILE's run into this "
                   "new file (a fork; FILE is not changed)")
    p.add_argument("--resume", nargs="?", const=True, default=False, metavar="FILE",
                   help="continue the run saved in FILE (default: --out) from its checkpoint; "
                   "only --duration, --collisions and --checkpoint-interval may differ from "
                   "the file")
    p.add_argument("--overwrite", action="store_true",
                   help="replace existing output files (otherwise refused)")
    p.add_argument("--plot", metavar="PNG", help="also draw n_left against time")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar, no log lines, no warning of a large projected "
                   "file size (errors are still printed)")
    p.add_argument("--json", action="store_true",
                   help="print a JSON summary of the run (path, t, collisions, samples, "
                   "rate after compilation, ...) instead of the summary line")
    p.add_argument("--log-interval", dest="log_interval", type=float, default=60.0,
                   metavar="S", help="when stderr is not a terminal, a progress line every "
                   "S wall seconds through logging (default 60; 0: none)")
    p.set_defaults(handler=simulate_command)


def add_config_arguments(p: argparse.ArgumentParser, *, per_run: str = "") -> None:
    """The flags that build a [`SimulationConfig`][granular_clock.config.SimulationConfig] (read by
    [`config_from_args`][granular_clock.md.commands.config_from_args]); ``per_run`` qualifies the
    run-length flags' help (e.g. ``" of each run"``)."""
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


#: SimulationConfig field -> the flag that sets it (named in error messages).
FLAG_NAMES = {
    "gamma": "--gamma", "alpha": "--alpha", "duration": "--duration",
    "collisions": "--collisions", "seed": "--seed", "t_c": "--t-c", "W": "--W", "H": "--H",
    "sample_interval": "--sample-interval", "snapshot_interval": "--snapshot-interval",
    "checkpoint_interval": "--checkpoint-interval", "initial": "--initial",
    "initial_file": "--initial-state", "floor": "--floor",
    "compartments": "--compartments", "partition_height": "--partition-height",
    "floor_amplitude": "--floor-amplitude", "floor_frequency": "--floor-frequency",
    "floor_restitution": "--floor-restitution",
}
#: Settings a resume may change (the stop criteria and the wall-clock checkpoint
#: interval: none of them changes the trajectory).
RESUMABLE = ("duration", "collisions", "checkpoint_interval")


def flag_settings(args: argparse.Namespace) -> dict[str, object]:
    """The configuration fields the command line sets explicitly (flags only)."""
    out: dict[str, object] = {}
    for key in _FLAGS:
        value = getattr(args, key, None)
        if value is not None:
            out[key] = value
    if getattr(args, "initial_file", None) is not None:
        if getattr(args, "initial", None) not in (None, "file"):
            raise UserInputError(
                f"--initial {args.initial} contradicts --initial-state {args.initial_file}: "
                "--initial-state starts from that run file's final state; give one of the two"
            )
        out["initial"] = "file"
    return out


def config_from_args(args: argparse.Namespace):
    """The [`SimulationConfig`][granular_clock.config.SimulationConfig] given by the flags,
    ``--config`` and the defaults.

    Precedence: a flag over the TOML file over the defaults.  The stop criteria
    are a pair: the default ``duration`` applies only when neither the flags nor
    the file give ``duration`` or ``collisions``, so ``--collisions`` alone (or a
    file with only ``collisions``) means no duration limit.
    """
    from granular_clock.config import (
        FLOOR_KEYS,
        SimulationConfig,
        _species_from_mapping,
        paper_species,
        read_toml,
    )

    data = read_toml(args.config) if args.config else {}
    flags = flag_settings(args)
    if "initial" in flags and "initial_file" not in flags:
        data.pop("initial_file", None)  # --initial over a file's initial_file
    if "compartments" in flags:
        data.pop("partitions", None)  # --compartments replaces the file's [[partitions]]
    if flags.get("floor", "vibrating") != "vibrating":
        # --floor thermal/elastic over a file's vibrating floor drops its plate keys
        for key in FLOOR_KEYS:
            data.pop(key, None)
    data.update(flags)
    if "collisions" in flags and "duration" not in flags and "duration" not in data:
        data["duration"] = None
    # the species of --n-small/--n-big/--size-ratio go in before the one validation,
    # which checks them against the box (the file's or default species may not fit it)
    given = data.get("species")
    if (args.n_small is not None or args.n_big is not None or args.size_ratio is not None) \
            and (given is None or isinstance(given, list | tuple)):
        current = (paper_species() if given is None
                   else tuple(_species_from_mapping(s) for s in given))
        data["species"] = _species_from_flags(args, current)
    return SimulationConfig.from_dict(data)


def _species_from_flags(args: argparse.Namespace, current) -> tuple | None:
    """The species after ``--n-small/--n-big/--size-ratio`` applied to ``current``
    (a configuration or its species; ``None``: unchanged)."""
    from granular_clock.config import Species

    if args.n_small is None and args.n_big is None and args.size_ratio is None:
        return None
    species = tuple(getattr(current, "species", current))
    if len(species) != 2:
        raise UserInputError("--n-small/--n-big/--size-ratio need a two-species system")
    small, big = species
    return (
        Species(small.name, args.n_small if args.n_small is not None else small.count,
                small.diameter, small.mass),
        Species(big.name, args.n_big if args.n_big is not None else big.count,
                args.size_ratio if args.size_ratio is not None else big.diameter, big.mass),
    )


def resume_config(args: argparse.Namespace, saved, source: Path):
    """The configuration of ``--resume``: the file's, with the stop criteria and the
    checkpoint interval of the command line.

    The resume rule (``docs/files.md``): a flag or ``--config`` key that
    contradicts the file is an error naming it; one that repeats the file's value
    is accepted.  ``--duration`` and ``--collisions`` are the run's new stop
    criteria, counted from its start: given either, the pair is replaced (the
    one not given is no limit), so ``--collisions K`` continues a run that
    stopped by duration up to ``K`` collisions; given neither, the file's stand.
    """
    from granular_clock.config import read_toml

    file_config = saved.config
    current = file_config.to_dict()
    asked: list[tuple[str, str, object]] = []
    if args.config:
        asked += [(f"--config {args.config} ({key})", key, value)
                  for key, value in read_toml(args.config).items()]
    asked += [(FLAG_NAMES[key], key, value) for key, value in flag_settings(args).items()]
    stops: dict[str, object] = {}
    for name, key, value in asked:
        if key in RESUMABLE:
            stops[key] = value
            continue
        if key not in current:
            raise UserInputError(f"{name}: unknown configuration key {key!r}")
        try:
            same = file_config.replace(**{key: value}) == file_config
        except UserInputError:
            same = False
        if not same:
            raise UserInputError(
                f"{name} {value!r} contradicts the run file {str(source)!r} "
                f"({key} = {current[key]!r}); a resume may change only --duration, "
                "--collisions and --checkpoint-interval"
            )
    species = _species_from_flags(args, file_config)
    if species is not None and tuple(species) != file_config.species:
        flags = [f"{f} {v:g}" for f, v in (("--n-small", args.n_small), ("--n-big", args.n_big),
                                          ("--size-ratio", args.size_ratio)) if v is not None]
        have = ", ".join(f"{s.count} {s.name} of diameter {s.diameter:g}"
                         for s in file_config.species)
        raise UserInputError(
            f"{' '.join(flags)} contradicts the run file {str(source)!r} ({have}); a resume "
            "may change only --duration, --collisions and --checkpoint-interval"
        )
    changes: dict[str, object] = {}
    if "duration" in stops or "collisions" in stops:
        changes["duration"] = stops.get("duration")
        changes["collisions"] = stops.get("collisions")
    if "checkpoint_interval" in stops:
        changes["checkpoint_interval"] = stops["checkpoint_interval"]
    return file_config.replace(**changes)


class TerminalProgress(ProgressBar):
    """The terminal's bar:
    [`granular_clock.progress.ProgressBar`][granular_clock.progress.ProgressBar] (``tqdm.auto``, so
    the text bar on a terminal).

    A resumed run's bar starts at the saved state (tqdm's ``initial``), so its
    rate and ETA count this session's work only.
    """


class LogProgress:
    """A ``logging`` line every ``interval`` wall seconds (for batch jobs, whose
    stderr is a file): simulated time, collisions, collisions/s and ETA of this
    session.

    The rate and the ETA are measured from the end of the first call into the compiled loop (which
    compiles the kernels, or loads them from numba's cache), and the first line comes ``interval``
    seconds after it, so no line counts the compilation; a run over sooner logs its one line
    when it ends. Each line shows the run's bounds:
    ``t = 12.5 / 200`` for a duration, ``1,234 / 10,000 collisions`` for a collision count (both
    when the run has both).
    """

    def __init__(self, config, interval: float, start_time: float = 0.0,
                 start_collisions: int = 0) -> None:
        import logging

        self.log = logging.getLogger("granular_clock.progress")
        self.config = config
        self.interval = interval
        self.start: tuple[float, float, int] | None = None
        self.last = math.nan
        self.latest: tuple[float, int] | None = None
        self.logged = 0

    def __call__(self, t: float, collisions: int) -> None:
        now = time.perf_counter()
        self.latest = (t, collisions)
        if self.start is None:  # the end of the first call: compiled from here on
            self.start = (now, t, collisions)
            self.last = now
            return
        if now - self.last < self.interval:
            return
        self.last = now
        self._line(now, t, collisions)

    def _line(self, now: float, t: float, collisions: int) -> None:
        assert self.start is not None
        wall0, t0, c0 = self.start
        elapsed = max(now - wall0, 1e-9)
        rate = (collisions - c0) / elapsed
        eta = math.inf
        if self.config.duration is not None and t > t0:
            eta = (self.config.duration - t) * elapsed / (t - t0)
        if self.config.collisions is not None and collisions > c0:
            eta = min(eta, (self.config.collisions - collisions) * elapsed / (collisions - c0))
        where = f"t = {t:.6g}"
        if self.config.duration is not None:
            where += f" / {self.config.duration:g}"
        where += f", {collisions:,}"
        if self.config.collisions is not None:
            where += f" / {self.config.collisions:,}"
        self.logged += 1
        self.log.info("%s collisions, %.0f collisions/s, ETA %s", where, rate,
                      _duration_text(eta))

    def close(self) -> None:
        """A run over before its first line (shorter than ``interval`` after its first
        call) still logs one, where it ended: a batch log is never silent."""
        if self.logged == 0 and self.start is not None and self.latest is not None:
            self._line(time.perf_counter(), *self.latest)


class RateMeter:
    """The collision rate of a run without its compilation.

    Wraps the progress callback (or none) given to ``simulate``: the first call
    into the compiled loop compiles the kernels (or loads them from numba's
    cache), so the rate is measured from the end of that first call to the
    last one, ``(collisions_last - collisions_first) / (wall_last - wall_first)``.
    A run that ends within its first call has no such interval (``nan``).
    """

    def __init__(self, inner=None) -> None:
        self.inner = inner
        self.started = time.perf_counter()
        self.first: tuple[float, int] | None = None
        self.last: tuple[float, int] | None = None

    def __call__(self, t: float, collisions: int) -> None:
        now = time.perf_counter()
        if self.first is None:
            self.first = (now, collisions)
        self.last = (now, collisions)
        if self.inner is not None:
            self.inner(t, collisions)

    @property
    def first_call_seconds(self) -> float:
        """Wall seconds from this meter's creation (before ``simulate``) to the end
        of the first call: set-up and compilation (or loading numba's cache)."""
        return math.nan if self.first is None else self.first[0] - self.started

    @property
    def rate(self) -> float:
        """Collisions per wall second after the first call (``nan`` if none)."""
        if self.first is None or self.last is None or self.last[0] <= self.first[0]:
            return math.nan
        return (self.last[1] - self.first[1]) / (self.last[0] - self.first[0])

    def close(self) -> None:
        if self.inner is not None:
            self.inner.close()


def _duration_text(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "-"
    seconds = int(round(seconds))
    hours, rest = divmod(seconds, 3600)
    return f"{hours:d}:{rest // 60:02d}:{rest % 60:02d}"


def _progress(args: argparse.Namespace, config, start_t: float, start_c: int):
    """A bar on a terminal, log lines every ``--log-interval`` seconds otherwise."""
    if args.quiet:
        return None
    if sys.stderr.isatty():
        return TerminalProgress(config, start_t, start_c)
    if args.log_interval > 0:
        import logging

        logging.basicConfig(level=logging.INFO, stream=sys.stderr,
                            format="%(asctime)s granular-clock: %(message)s")
        return LogProgress(config, args.log_interval, start_t, start_c)
    return None


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def simulate_command(args: argparse.Namespace) -> int:
    from granular_clock.io.preflight import check_output, check_plot, size_warning
    from granular_clock.md.run import RunInterrupted, simulate

    if args.log_interval < 0 or not math.isfinite(args.log_interval):
        raise UserInputError(f"--log-interval must be >= 0 seconds, got {args.log_interval}")
    source = None
    default_out = args.out if args.out is not None else "run.h5"  # "" is refused below
    if args.resume is not False:
        given = args.resume if isinstance(args.resume, str) else default_out
        check_output(given, flag="--resume", must_exist=True)
        source = Path(given)
        out = Path(args.out) if args.out is not None else source
        from granular_clock.io import read_run

        saved = read_run(source)
        config = resume_config(args, saved, source)
        start_t = float(saved.final["t"])
        start_c = int(saved.attrs.get("final_collisions", saved.timeseries["collisions"][-1]
                                      if saved.n_samples else 0))
        forking = out != source and not (out.exists() and os.path.samefile(out, source))
        # continued in place: the file is replaced, so a read-only one needs --overwrite
        check_output(args.out if args.out is not None else out, overwrite=args.overwrite,
                     must_exist=not forking, in_place=not forking)
    else:
        config = config_from_args(args)
        start_t, start_c = 0.0, 0
        check_output(default_out, overwrite=args.overwrite,
                     exists_hint="continue it with --resume, replace it with --overwrite, "
                     "or choose another --out")
        out = Path(default_out)
        forking = False
    if args.plot is not None:
        # a resume in place draws its figure again; a fork's is a new output
        check_plot(args.plot, overwrite=args.overwrite or (source is not None and not forking))
    warning = None if args.quiet else size_warning(config)
    if warning is not None:
        print(f"granular-clock: warning: {warning}", file=sys.stderr)
    progress = RateMeter(_progress(args, config, start_t, start_c))
    from granular_clock.md import warmup

    warmup.announce_to(None if args.quiet else sys.stderr)  # before compiling, if cold
    try:
        result = simulate(config, out=out, resume=source if source is not None else False,
                          progress=progress, overwrite=args.overwrite,
                          command=getattr(args, "command_line", None))
    except RunInterrupted as exc:
        warmup.announce_to(None)
        progress.close()
        print(f"granular-clock: {exc}; checkpoint saved in {out}; continue with "
              f"'granular-clock simulate --resume {out}'", file=sys.stderr)
        return 128 + int(exc.signum) if exc.signum != signal.SIGINT else 130
    finally:
        warmup.announce_to(None)
        progress.close()
    rate = progress.rate
    ts = result.timeseries
    summary = {
        "path": str(out), "continued_from": str(source) if source is not None else None,
        "forked": forking, "t": float(result.final["t"]), "collisions": result.collisions,
        "collisions_this_session": result.collisions_this_session,
        "samples": int(len(ts["t"])), "stopped_by": result.stopped_by,
        "wall_seconds": result.wall_seconds,
        "first_call_seconds": _finite(progress.first_call_seconds),
        "collisions_per_second": _finite(rate),
        "collisions_per_second_with_compilation": _finite(result.collisions_per_second),
        "plot": str(args.plot) if args.plot else None,
    }
    if args.json:
        print(json.dumps(summary, indent=2, sort_keys=True))
    elif not args.quiet:
        what = f"wrote {out}" + (f" (continued from {source})" if forking else "")
        speed = (f"{rate:,.0f} collisions/s after compilation"
                 if math.isfinite(rate) else "too short to time without the compilation")
        print(f"{what}: t = {float(result.final['t']):.6g}, {result.collisions:,} "
              f"collisions, {len(ts['t'])} samples, {speed} (set-up and compilation: "
              f"{progress.first_call_seconds:.2f} s)")
    if args.plot:
        ax = result.plot()
        try:
            ax.figure.savefig(args.plot, dpi=120)
        except OSError as exc:
            raise UserInputError(f"--plot {args.plot!r}: cannot write ({exc})") from exc
        if not args.quiet and not args.json:
            print(f"wrote {args.plot}")
    return 0
