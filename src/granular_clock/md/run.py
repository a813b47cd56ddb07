"""Running a configured simulation to its end: sampling, snapshots, checkpoints,
progress, interruption and resume.

:func:`simulate` is the one entry point; the CLI's ``granular-clock simulate``
calls it as a notebook would::

    result = simulate(SimulationConfig(gamma=0.58, duration=2000.0), out="run.h5")
    result.timeseries["n_left"]        # [samples, species]

Observables are sampled on the uniform grid ``t_k = k * sample_interval``
(``t_0 = 0`` is the initial state).  Sampling never changes the trajectory
(flights are lazy), and a checkpoint holds all of the engine's state (in its saved
form, :mod:`granular_clock.md.state`), so a run stopped and resumed gives exactly
the trajectory of the uninterrupted run.
"""

from __future__ import annotations

import logging
import math
import os
import shlex
import signal
import sys
import threading
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from granular_clock import __version__
from granular_clock.config import SimulationConfig
from granular_clock.errors import FileFormatError, OutputError, UserInputError
from granular_clock.md.simulation import (
    EVENT_KINDS,
    STOPPED_BY_COLLISIONS,
    STOPPED_BY_TIME,
    Simulation,
)

log = logging.getLogger("granular_clock.run")

#: Wall seconds one call into the compiled loop aims at: the event budget of the
#: next call is set from the rate of the last one, so progress, Ctrl-C, SIGTERM
#: and checkpoints are served within about this time whatever the dynamics (a
#: call never exceeds 0.5 s unless the event rate drops fivefold from one call
#: to the next).
CALL_SECONDS = 0.1
#: Event budget of the first call, and the bounds of the adapted budget.
FIRST_CALL_EVENTS = 50_000
MIN_CALL_EVENTS = 1_000
MAX_CALL_EVENTS = 50_000_000

#: Config fields a resumed run may change: they do not alter the trajectory.
RESUMABLE_CHANGES = ("duration", "collisions", "checkpoint_interval")

ProgressCallback = Callable[[float, int], None]


class RunInterrupted(KeyboardInterrupt):
    """Raised by :func:`simulate` after SIGINT/SIGTERM, once the checkpoint is saved."""

    def __init__(self, message: str, signum: int, path: Path | None) -> None:
        super().__init__(message)
        self.signum = signum
        self.path = path


@dataclass
class RunResult:
    """What a run produced (also what its file holds).

    Attributes
    ----------
    config : SimulationConfig
    timeseries : dict
        ``t`` [k], ``n_left`` [k, S] (the first compartment's occupancy),
        ``temperature`` [k, S], ``occupancy``, ``compartment_temperature`` and
        ``compartment_height`` [k, S, K], ``mean_height`` [k, S, 2] (two
        compartments only), ``collisions`` [k], ``events`` [k, kinds] and
        ``event_kinds``.
    final : dict
        Final state: ``x, y, vx, vy, diameter, mass, species`` [N], ``t``.
    snapshots : dict or None
        ``t`` [j], ``x, y, vx, vy`` [j, N].
    stopped_by : str
        ``"duration"`` or ``"collisions"``.
    path : Path or None
        The run file, if one was written.
    wall_seconds : float
        Wall-clock time of the simulation (this session only).
    """

    config: SimulationConfig
    timeseries: dict[str, Any]
    final: dict[str, np.ndarray]
    snapshots: dict[str, np.ndarray] | None
    stopped_by: str
    path: Path | None = None
    wall_seconds: float = 0.0
    collisions_this_session: int = 0
    event_counts: dict[str, int] = field(default_factory=dict)
    history: list[dict[str, Any]] = field(default_factory=list)

    @property
    def collisions(self) -> int:
        """Disc--disc collisions at the end of the run (not at the last sample)."""
        return int(self.event_counts.get(EVENT_KINDS[0], 0))

    @property
    def collisions_per_second(self) -> float:
        """Disc--disc collisions per wall-clock second in this session."""
        return self.collisions_this_session / self.wall_seconds if self.wall_seconds else math.nan

    @property
    def species_names(self) -> list[str]:
        return [s.name for s in self.config.species]

    def to_xarray(self):
        """The time series as an :class:`xarray.Dataset` (dims sample, species, side)."""
        import xarray as xr

        ts = self.timeseries
        coords = {
            "t": ("sample", ts["t"]),
            "species": self.species_names,
            "kind": list(ts["event_kinds"]),
        }
        data = {
            "n_left": (("sample", "species"), ts["n_left"]),
            "temperature": (("sample", "species"), ts["temperature"]),
            "collisions": (("sample",), ts["collisions"]),
            "events": (("sample", "kind"), ts["events"]),
        }
        if "mean_height" in ts:  # two compartments
            coords["side"] = ["L", "R"]
            data["mean_height"] = (("sample", "species", "side"), ts["mean_height"])
        for key in ("occupancy", "compartment_temperature", "compartment_height"):
            if key in ts:
                coords["compartment"] = list(range(self.config.n_compartments))
                data[key] = (("sample", "species", "compartment"), ts[key])
        return xr.Dataset(data, coords=coords, attrs={"config": self.config.to_json()})

    def plot(self, ax=None):
        """``n_left`` of every species against time."""
        from granular_clock.plots.run import plot_n_left

        return plot_n_left(self.timeseries["t"], self.timeseries["n_left"], self.species_names,
                           ax=ax, title=f"gamma = {self.config.gamma:g}")


class _Recorder:
    """Accumulates samples and snapshots; rebuilt from a file on resume.

    Per sample: ``occupancy``, ``compartment_temperature`` and
    ``compartment_height`` [S, K] for the ``K`` compartments; ``n_left`` [S] is
    the first compartment's occupancy, and ``mean_height`` [S, 2] (the two boxes)
    is written for two compartments only.
    """

    def __init__(self, n_species: int, n_compartments: int = 2) -> None:
        self.t: list[float] = []
        self.temperature: list[np.ndarray] = []
        self.occupancy: list[np.ndarray] = []
        self.compartment_temperature: list[np.ndarray] = []
        self.compartment_height: list[np.ndarray] = []
        self.collisions: list[int] = []
        self.events: list[np.ndarray] = []
        self.snap_t: list[float] = []
        self.snap: dict[str, list[np.ndarray]] = {k: [] for k in ("x", "y", "vx", "vy")}
        self.n_species = n_species
        self.n_compartments = n_compartments

    def sample(self, sim: Simulation) -> None:
        obs = sim.observe()
        self.t.append(sim.time)
        self.temperature.append(obs["temperature"])
        self.occupancy.append(obs["occupancy"])
        self.compartment_temperature.append(obs["compartment_temperature"])
        self.compartment_height.append(obs["mean_height"])
        self.collisions.append(sim.collisions)
        self.events.append(sim.state["counts"].copy())

    def snapshot(self, sim: Simulation) -> None:
        snap = sim.snapshot()
        self.snap_t.append(sim.time)
        for k in self.snap:
            self.snap[k].append(snap[k])

    def timeseries(self) -> dict[str, Any]:
        S = self.n_species
        K = self.n_compartments

        def table(rows: list[np.ndarray]) -> np.ndarray:
            return np.array(rows, dtype=np.float64).reshape(-1, S, K)

        occupancy = table(self.occupancy)
        out = {
            "t": np.array(self.t, dtype=np.float64),
            "n_left": np.ascontiguousarray(occupancy[:, :, 0]),
            "temperature": np.array(self.temperature, dtype=np.float64).reshape(-1, S),
        }
        if K == 2:
            out["mean_height"] = table(self.compartment_height)
        out.update({
            "occupancy": occupancy,
            "compartment_temperature": table(self.compartment_temperature),
            "compartment_height": table(self.compartment_height),
            "collisions": np.array(self.collisions, dtype=np.int64),
            "events": np.array(self.events, dtype=np.int64).reshape(-1, len(EVENT_KINDS)),
            "event_kinds": list(EVENT_KINDS),
        })
        return out

    def snapshots(self) -> dict[str, np.ndarray] | None:
        if not self.snap_t:
            return None
        out = {"t": np.array(self.snap_t)}
        out.update({k: np.array(v) for k, v in self.snap.items()})
        return out

    def restore(self, timeseries: dict[str, Any], snapshots: dict[str, np.ndarray] | None) -> None:
        self.t = list(np.asarray(timeseries["t"], dtype=np.float64))
        self.temperature = list(np.asarray(timeseries["temperature"]))
        if "occupancy" in timeseries:
            self.occupancy = list(np.asarray(timeseries["occupancy"]))
            self.compartment_temperature = list(
                np.asarray(timeseries["compartment_temperature"]))
            self.compartment_height = list(np.asarray(timeseries["compartment_height"]))
        else:  # a file written before the compartment series: two boxes
            left = np.asarray(timeseries["n_left"], dtype=np.float64)
            self.occupancy = list(np.stack([left, 1.0 - left], axis=-1))
            self.compartment_temperature = list(np.full((left.shape[0], self.n_species, 2),
                                                        np.nan))
            self.compartment_height = list(np.asarray(timeseries["mean_height"]))
        self.collisions = list(np.asarray(timeseries["collisions"], dtype=np.int64))
        self.events = list(np.asarray(timeseries["events"], dtype=np.int64))
        if snapshots is not None:
            self.snap_t = list(np.asarray(snapshots["t"]))
            for k in self.snap:
                self.snap[k] = list(np.asarray(snapshots[k]))


class _SignalFlag:
    """Turns SIGINT/SIGTERM into a flag checked between chunks of compiled work."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._old: dict[int, Any] = {}

    def __enter__(self) -> _SignalFlag:
        if threading.current_thread() is threading.main_thread():
            for signum in (signal.SIGINT, signal.SIGTERM):
                self._old[signum] = signal.signal(signum, self._handle)
        return self

    def _handle(self, signum: int, frame: Any) -> None:
        if self.signum is not None and signum == signal.SIGINT:
            raise KeyboardInterrupt  # a second Ctrl-C: stop now
        self.signum = signum

    def __exit__(self, *exc: Any) -> None:
        for signum, handler in self._old.items():
            signal.signal(signum, handler)


def _check_resumable(saved: SimulationConfig, wanted: SimulationConfig, path: Path) -> None:
    a = saved.to_dict()
    b = wanted.to_dict()
    diffs = [k for k in a if k not in RESUMABLE_CHANGES and a[k] != b[k]]
    if diffs:
        detail = ", ".join(f"{k}: file {a[k]!r} vs asked {b[k]!r}" for k in diffs[:4])
        raise UserInputError(
            f"cannot resume {str(path)!r}: its run has a different configuration ({detail}); "
            "only duration, collisions and checkpoint_interval may change on resume"
        )


def _check_extends(config: SimulationConfig, sim: Simulation, path: Path) -> None:
    """A resume must have somewhere to go: the stop criteria lie ahead."""
    if config.duration is not None and sim.time > config.duration:
        raise UserInputError(
            f"cannot resume {str(path)!r} to duration {config.duration:g}: the run is "
            f"already at t = {sim.time:.6g}"
        )
    if config.collisions is not None and sim.collisions > config.collisions:
        raise UserInputError(
            f"cannot resume {str(path)!r} to {config.collisions} collisions: the run is "
            f"already at {sim.collisions} collisions"
        )
    if (config.duration is not None and sim.time >= config.duration) or (
        config.collisions is not None and sim.collisions >= config.collisions
    ):
        raise UserInputError(
            f"{str(path)!r} is finished (t = {sim.time:.6g}, {sim.collisions} collisions); "
            "extend it with a larger --duration or --collisions"
        )


#: Bytes of memory a sample and a snapshot's disc take while the run keeps them,
#: rounded up from tracemalloc (two species): a sample 670 kept, 840 at the
#: peak of a checkpoint's copy; a disc of a snapshot 36 kept, twice that while
#: a checkpoint copies the snapshots.
SAMPLE_BYTES = 1000
SNAPSHOT_DISC_BYTES = 80
#: Share of this machine's memory a run's samples and snapshots may take; a
#: run that reaches it stops with its checkpoint saved and a clear error.
MEMORY_FRACTION = 0.5


def physical_memory() -> int:
    """Bytes of RAM of this machine (0 if unknown)."""
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return 0


def memory_budget(config: SimulationConfig) -> tuple[int, int]:
    """``(samples, snapshots)`` a run may keep in memory: together at most
    :data:`MEMORY_FRACTION` of this machine's memory (estimated with
    :data:`SAMPLE_BYTES` and :data:`SNAPSHOT_DISC_BYTES`; unbounded if the
    memory is unknown).  The snapshots get the share their interval asks for."""
    limit = physical_memory() * MEMORY_FRACTION
    if not limit:
        return np.iinfo(np.int64).max, np.iinfo(np.int64).max
    frame = config.n_discs * SNAPSHOT_DISC_BYTES
    if config.snapshot_interval is None:
        return int(limit // SAMPLE_BYTES), 0
    # samples and frames grow in the ratio of their intervals
    per_time = SAMPLE_BYTES / config.sample_interval + frame / config.snapshot_interval
    span = limit / per_time
    return int(span / config.sample_interval), int(span / config.snapshot_interval)


def _memory_full(config: SimulationConfig, samples: int, frames: int, sim: Simulation,
                 path: Path | None) -> OutputError:
    kept = "its checkpoint is saved in " + str(path) if path is not None else "nothing saved"
    return OutputError(
        f"stopped at t = {sim.time:.6g}: the run keeps {samples} samples "
        f"(sample_interval = {config.sample_interval:g}, --sample-interval)"
        + (f" and {frames} snapshots of {config.n_discs} discs (--snapshot-interval)"
           if frames else "")
        + f" in memory, {MEMORY_FRACTION:.0%} of this machine's; {kept}; sample less "
        "often (a new run) or continue it in a fork"
    )


def default_command() -> str:
    """The command line of this process, as the shell would show it."""
    argv = list(sys.argv)
    if argv and argv[0].endswith("granular-clock"):
        argv[0] = "granular-clock"
    return shlex.join(argv) if argv else "python"


def history_entry(action: str, *, command: str | None, sim: Simulation,
                  source: Path | None = None) -> dict[str, Any]:
    """One writer of a run file: ``action`` (``start``, ``resume``, ``fork``),
    ``package_version``, ``command``, ``started`` (UTC, ISO 8601), ``host``,
    ``pid``, the run's ``t`` and ``collisions`` when it took over, and for a
    fork the ``source`` file."""
    from datetime import UTC, datetime

    entry: dict[str, Any] = {
        "action": action,
        "package_version": __version__,
        "command": default_command() if command is None else command,
        "started": datetime.now(UTC).isoformat(timespec="seconds"),
        "host": os.uname().nodename,
        "pid": os.getpid(),
        "t": sim.time,
        "collisions": sim.collisions,
    }
    if source is not None:
        entry["source"] = str(source)
    return entry


def simulate(
    config: SimulationConfig,
    *,
    out: str | Path | None = None,
    resume: bool | str | Path = False,
    progress: ProgressCallback | None = None,
    handle_signals: bool = True,
    overwrite: bool = True,
    command: str | None = None,
) -> RunResult:
    """Run ``config`` to its stop condition (``duration`` and/or ``collisions``).

    The run's life (documented in ``docs/files.md``, "Run lifecycle"): the
    output is checked before the first collision (folder, name, permission,
    :func:`granular_clock.io.preflight.check_output`), the run file is locked
    for the whole run (a second writer is refused), it is rewritten atomically
    at every checkpoint, on interruption and at the end, and every writer adds an
    entry to its ``history`` (package version and command line).

    Parameters
    ----------
    config : SimulationConfig
    out : path, optional
        Run file (HDF5, layout in ``docs/files.md``).  Written atomically at every
        checkpoint (every ``config.checkpoint_interval`` wall seconds), on
        interruption and at the end; a kill never corrupts what was written.
    resume : bool or path
        ``True``: continue the run saved in ``out`` from its checkpoint.  A path
        other than ``out``: continue the run saved there into ``out`` (a fork;
        the source is not changed).  The saved configuration must equal
        ``config`` except for ``duration``, ``collisions`` and
        ``checkpoint_interval``, and the stop criteria must lie ahead of the
        saved state (so a finished run can be extended, not rewritten).
    progress : callable, optional
        Called as ``progress(time, collisions)`` after each call into the
        compiled loop (at least every ~0.5 s of wall time).
    handle_signals : bool
        Catch SIGINT/SIGTERM, save a checkpoint, then raise :class:`RunInterrupted`.
    overwrite : bool
        Whether a new run may replace an existing ``out`` (the command line's
        ``--overwrite``; ``True`` for the Python API).
    command : str, optional
        Command line recorded in the file's history (default: this process's).

    Returns
    -------
    RunResult

    Raises
    ------
    UserInputError
        Before any work: a bad output, a locked file, a resume that contradicts
        the file or goes nowhere.
    OutputError
        A checkpoint that cannot be written (full disk...); the file keeps its
        last good state.
    """
    from granular_clock.io.preflight import OutputLock, check_output

    path = None if out is None else Path(out)
    if resume is not False and resume is not True:
        source: Path | None = Path(resume)
    elif resume:
        if path is None:
            raise UserInputError("resume needs the run file (out) to continue from")
        source = path
    else:
        source = None
    forking = False
    if source is not None and path is not None and source != path:
        forking = not (path.exists() and source.exists() and os.path.samefile(source, path))
    if path is not None:
        check_output(path, overwrite=overwrite or (source is not None and not forking),
                     must_exist=source is not None and not forking)
    lock = OutputLock(path) if path is not None else None
    if lock is not None:
        lock.acquire()
    try:
        return _simulate_locked(config, path, source, forking, progress, handle_signals,
                                command)
    finally:
        if lock is not None:
            lock.release()


def _simulate_locked(
    config: SimulationConfig,
    path: Path | None,
    source: Path | None,
    forking: bool,
    progress: ProgressCallback | None,
    handle_signals: bool,
    command: str | None,
) -> RunResult:
    recorder = _Recorder(len(config.species), config.n_compartments)
    if source is not None:
        from granular_clock.io import read_run

        saved = read_run(source, load_checkpoint=True)
        if saved.checkpoint is None or saved.checkpoint_meta is None:
            raise FileFormatError(f"{str(source)!r} holds no checkpoint to resume from")
        _check_resumable(saved.config, config, source)
        sim = Simulation(config, state=saved.checkpoint)
        _check_extends(config, sim, source)
        recorder.restore(saved.timeseries, saved.snapshots)
        next_sample = int(saved.checkpoint_meta["next_sample"])
        next_snapshot = int(saved.checkpoint_meta["next_snapshot"])
        history = list(saved.attrs.get("history") or [])
        if not history:  # a file from before the history: its writer as far as known
            history = [{"action": "start", "package_version": saved.package_version,
                        "command": None}]
        if saved.package_version != __version__:
            log.warning("%s was written by granular_clock %s; continuing it with %s "
                        "(recorded in its history)", source, saved.package_version,
                        __version__)
        history.append(history_entry("fork" if forking else "resume", command=command, sim=sim,
                                     source=source if forking else None))
    else:
        sim = Simulation(config)
        next_sample = 0
        next_snapshot = 0
        history = [history_entry("start", command=command, sim=sim)]

    dt = config.sample_interval
    t_end = math.inf if config.duration is None else config.duration
    budget = config.collisions if config.collisions is not None else np.iinfo(np.int64).max
    start_collisions = sim.collisions
    started = _time.perf_counter()
    last_checkpoint = started

    def save(complete: bool) -> None:
        if path is None:
            return
        from granular_clock.io import write_run

        try:
            write_run(
                path,
                config=config,
                timeseries=recorder.timeseries(),
                final={**sim.final_arrays(), "t": sim.time},
                snapshots=recorder.snapshots(),
                checkpoint=sim.state_dict(),
                checkpoint_meta={"next_sample": next_sample, "next_snapshot": next_snapshot,
                                 "package_version": __version__},
                complete=complete,
                extra_attrs={"history": history, "final_collisions": sim.collisions,
                             **({"stopped_by": stopped_by} if complete else {})},
            )
        except OSError as exc:
            kept = "its last checkpoint is kept" if path.exists() else "nothing was written"
            raise OutputError(
                f"cannot write the run file {str(path)!r} ({exc.strerror or exc}); {kept}"
            ) from exc

    stopped_by = ""
    events = FIRST_CALL_EVENTS
    max_samples, max_frames = memory_budget(config)
    flag = _SignalFlag() if handle_signals else None
    try:
        if flag is not None:
            flag.__enter__()
        while True:
            t_sample = next_sample * dt
            t_snap = (
                next_snapshot * config.snapshot_interval
                if config.snapshot_interval is not None
                else math.inf
            )
            target = min(t_sample, t_snap)
            if target > t_end:
                target = t_end
            # run to the target in calls of bounded wall time
            out_of_budget = False
            while sim.time < target:
                call_started = _time.perf_counter()
                status = sim.step(target, max_collisions=budget, max_events=events)
                now = _time.perf_counter()
                if status != STOPPED_BY_TIME and status != STOPPED_BY_COLLISIONS:
                    # the whole budget was used: aim the next call at CALL_SECONDS
                    rate = events / max(now - call_started, 1e-6)
                    events = int(min(max(rate * CALL_SECONDS, MIN_CALL_EVENTS),
                                     MAX_CALL_EVENTS))
                if progress is not None:
                    progress(sim.time, sim.collisions)
                if flag is not None and flag.signum is not None:
                    save(False)
                    raise RunInterrupted(
                        f"interrupted at t = {sim.time:.6g} after {sim.collisions} collisions",
                        flag.signum, path,
                    )
                if path is not None and now - last_checkpoint >= config.checkpoint_interval:
                    save(False)
                    last_checkpoint = _time.perf_counter()
                if status == STOPPED_BY_COLLISIONS:
                    out_of_budget = True
                    break
                if status == STOPPED_BY_TIME:
                    break
            if out_of_budget:
                stopped_by = "collisions"
                break
            if target == t_sample and t_sample <= t_end:
                if len(recorder.t) >= max_samples:
                    save(False)
                    raise _memory_full(config, len(recorder.t), len(recorder.snap_t), sim,
                                       path)
                recorder.sample(sim)
                next_sample += 1
            if target == t_snap and t_snap <= t_end:
                if len(recorder.snap_t) >= max_frames:
                    save(False)
                    raise _memory_full(config, len(recorder.t), len(recorder.snap_t), sim,
                                       path)
                recorder.snapshot(sim)
                next_snapshot += 1
            if sim.time >= t_end:
                stopped_by = "duration"
                break
    finally:
        if flag is not None:
            flag.__exit__()
    wall = _time.perf_counter() - started
    save(True)
    return RunResult(
        config=config,
        timeseries=recorder.timeseries(),
        final={**sim.final_arrays(), "t": np.float64(sim.time)},
        snapshots=recorder.snapshots(),
        stopped_by=stopped_by,
        path=path,
        wall_seconds=wall,
        collisions_this_session=sim.collisions - start_collisions,
        event_counts=sim.event_counts,
        history=history,
    )


#: Config fields that may differ between a planned run and its file when
#: :func:`run_or_read` picks the file up (wall-clock only).
IGNORED_WHEN_PICKING_UP = ("checkpoint_interval",)


def file_state(path: Path, config: SimulationConfig) -> str:
    """``"complete"``, ``"checkpoint"`` or ``"missing"`` for a planned run file.

    A torn or unreadable file (the first write of a killed run) counts as
    missing; a file of another configuration is refused (:class:`UserInputError`),
    never overwritten.
    """
    if not path.exists():
        return "missing"
    from granular_clock.io import read_root_attrs

    try:
        attrs = read_root_attrs(path)
        saved = SimulationConfig.from_json(attrs["config"])
    except (FileFormatError, OSError, KeyError, ValueError):
        return "missing"
    a = {k: v for k, v in saved.to_dict().items() if k not in IGNORED_WHEN_PICKING_UP}
    b = {k: v for k, v in config.to_dict().items() if k not in IGNORED_WHEN_PICKING_UP}
    if a != b:
        diffs = [k for k in a if a[k] != b.get(k)]
        raise UserInputError(
            f"{str(path)!r} holds a run of another configuration ({', '.join(diffs[:4])} "
            "differ); remove it or use another output folder"
        )
    return "complete" if bool(attrs.get("complete")) else "checkpoint"


def run_or_read(
    config: SimulationConfig,
    path: str | Path,
    *,
    progress: ProgressCallback | None = None,
    handle_signals: bool = True,
    command: str | None = None,
) -> tuple[str, RunResult | Any]:
    """The one run-or-resume of sweeps and ``reproduce``: bring ``path`` to the end
    of ``config``'s run.

    A complete file of this configuration is read back, one with only a
    checkpoint is resumed, a missing (or torn) one is started; a file of another
    configuration is refused.  Runs go through :func:`simulate`, so they have its
    preflight, lock, history and signal handling.

    Returns
    -------
    (status, run)
        ``status`` is ``"read"`` (``run`` a :class:`~granular_clock.io.RunData`),
        ``"resumed"`` or ``"run"`` (``run`` a :class:`RunResult`).
    """
    path = Path(path)
    state = file_state(path, config)
    if state == "complete":
        from granular_clock.io import read_run

        return "read", read_run(path)
    result = simulate(config, out=path, resume=state == "checkpoint", progress=progress,
                      handle_signals=handle_signals, overwrite=True, command=command)
    return ("resumed" if state == "checkpoint" else "run"), result
