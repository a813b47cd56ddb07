"""Running a configured simulation to its end: sampling, snapshots, checkpoints,
progress, interruption and resume.

[`simulate`][granular_clock.md.run.simulate] is the one entry point; the CLI's
``granular-clock simulate`` calls it as a notebook would::

    result = simulate(SimulationConfig(gamma=0.58, duration=2000.0), out="run.h5")
    result.timeseries["n_left"]        # [samples, species]

Observables are sampled on the uniform grid ``t_k = k * sample_interval``
(``t_0 = 0`` is the initial state).  Sampling never changes the trajectory
(flights are lazy), and a checkpoint holds all of the engine's state (in its saved
form, ``granular_clock.md.state``), so a run stopped and resumed gives exactly the trajectory of the
uninterrupted run.
"""

from __future__ import annotations

import json
import logging
import math
import os
import shlex
import signal
import sys
import threading
import time as _time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from granular_clock import __version__
from granular_clock.config import SimulationConfig
from granular_clock.errors import DamagedFileError, FileFormatError, OutputError, UserInputError
from granular_clock.md.crossings import rows_to_commit
from granular_clock.md.simulation import (
    EVENT_KINDS,
    STOPPED_BY_COLLISIONS,
    STOPPED_BY_TIME,
    Simulation,
)
from granular_clock.md.triggers import NEVER_COLLISIONS, EveryCall, Trigger

if TYPE_CHECKING:  # pragma: no cover
    import xarray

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
    """Raised by [`simulate`][granular_clock.md.run.simulate] after SIGINT/SIGTERM, once the
    checkpoint is saved."""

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
    engine_seconds : float
        Of ``wall_seconds``, the time spent in the compiled loop (the rest: the
        operations — sampling, snapshots, checkpoints, progress — and the
        crossing record's drains).
    crossings : dict or None
        Every passage of a disc's centre from one compartment to another up to the
        end (``t, disc, species, from, to`` [k], sorted by time: see
        [`granular_clock.md.crossings`][granular_clock.md.crossings]); of the whole run, earlier
        sessions included, when there is a file.
    observable_attrs : dict
        ``units`` and ``description`` of each observable added from Python
        ([`Run.add_observable`][granular_clock.md.run.Run.add_observable]), by name: what its
        dataset in the run file carries, and what
        [`to_xarray`][granular_clock.md.run.RunResult.to_xarray] puts on its variable.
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
    crossings: dict[str, np.ndarray] | None = None
    engine_seconds: float = 0.0
    observable_attrs: dict[str, dict[str, str]] = field(default_factory=dict)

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

    def to_xarray(self) -> xarray.Dataset:
        """The time series as an ``xarray.Dataset``, as
        [`granular_clock.io.open_timeseries`][granular_clock.io.runfile.open_timeseries] gives them
        from the run file: dimension ``t`` (an index coordinate, the T axis for cf_xarray),
        ``species``, ``side``, ``compartment`` and ``kind``; CF ``units`` (pint syntax,
        ``granular_clock.units.ureg``) and ``long_name`` on every variable of the layout; the other
        series with their own axes
        ``<name>_dim<k>``."""
        from granular_clock.io.runfile import timeseries_dataset

        return timeseries_dataset(self.timeseries, self.config,
                                  attrs={"config": self.config.to_json()},
                                  observable_attrs=self.observable_attrs)

    def _repr_html_(self) -> str:
        from granular_clock.notebook import run_html

        return run_html(self)

    def plot(self, ax=None):
        """``n_left`` of every species against time."""
        from granular_clock.plots.run import plot_n_left

        return plot_n_left(self.timeseries["t"], self.timeseries["n_left"], self.species_names,
                           ax=ax, title=f"gamma = {self.config.gamma:g}")


#: Name of the checkpoint array holding the operations' states (JSON, zero-padded
#: uint8), and the unit of its size.
OPERATIONS_STATE = "operations"
OPERATIONS_STATE_BYTES = 4096


def _read_source(f: Any, path: Path) -> Any:
    """`granular_clock.io.read_run` of the open file ``f`` (with its checkpoint,
    snapshots left in the file)."""
    from granular_clock.io.runfile import _read_open_run

    try:
        return _read_open_run(f, path, True, False)
    except FileFormatError:
        raise
    except (OSError, KeyError, ValueError, TypeError, RuntimeError) as exc:
        raise FileFormatError(f"run file '{path}' is damaged or incomplete: {exc}") from exc


class _OpenSnapshots(Mapping[str, np.ndarray]):
    """The first ``frames`` snapshots of an open run file's ``/snapshots``, a field
    read when asked (a resume copies them one field at a time)."""

    def __init__(self, group: Any, frames: int) -> None:
        from granular_clock.io.runfile import SNAPSHOT_LAYOUT

        self.group, self.frames = group, frames
        self._keys = [k for k in SNAPSHOT_LAYOUT if k in group]

    def __getitem__(self, key: str) -> np.ndarray:
        from granular_clock.io.appender import read_live

        if key not in self._keys:
            raise KeyError(key)
        dataset = self.group[key]
        return read_live(dataset, self.frames) if dataset.file.swmr_mode else dataset[
            : self.frames]

    def __iter__(self) -> Iterator[str]:
        return iter(self._keys)

    def __len__(self) -> int:
        return len(self._keys)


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
    ``MEMORY_FRACTION`` of this machine's memory (estimated with ``SAMPLE_BYTES`` and
    ``SNAPSHOT_DISC_BYTES``; unbounded if the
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


#: A run with a file commits a checkpoint early when the snapshots waiting to be
#: written reach this many bytes, or the samples this many rows: what a run
#: keeps in memory stays bounded whatever its length.
SNAPSHOT_BUFFER_BYTES = 64 << 20
SAMPLE_BUFFER_ROWS = 100_000


class Run:
    """A simulation plus the operations attached to it (the run's whole life).

    [`simulate`][granular_clock.md.run.simulate] builds one with the operations every run has — a
    [`Sampler`][granular_clock.md.operations.Sampler] on ``Periodic(config.sample_interval)``, a
    [`SnapshotWriter`][granular_clock.md.operations.SnapshotWriter] on
    ``Periodic(config.snapshot_interval)`` if set, a
    [`Checkpointer`][granular_clock.md.operations.Checkpointer] on
    ``WallClock(config.checkpoint_interval)`` when there is a file, and a
    [`Progress`][granular_clock.md.operations.Progress] for the ``progress``
    callback — and runs it.  Build one yourself to add observables or actions::

        run = Run(config, out="run.h5")
        run.add_observable(Observable("energy", lambda sim, obs: sim.energy()["total"]))
        run.add(Action(my_function, EveryCollisions(1_000_000)))
        result = run.run()

    The parameters are those of `simulate`.  The output is checked when
    the run is made; the file is locked, created (or, on resume, rebuilt from
    the source's committed prefix: time series, snapshots, crossings and state of
    one commit, read from one open file) when `run` starts.

    Attributes
    ----------
    sim : Simulation or None
        The simulation, once [`run`][granular_clock.md.run] has started.
    operations : list of Operation
    sampler : Sampler
    """

    def __init__(
        self,
        config: SimulationConfig,
        *,
        out: str | Path | None = None,
        resume: bool | str | Path = False,
        progress: ProgressCallback | None = None,
        handle_signals: bool = True,
        overwrite: bool = True,
        command: str | None = None,
    ) -> None:
        from granular_clock.io.preflight import check_output
        from granular_clock.md.operations import (
            Checkpointer,
            Progress,
            Sampler,
            SnapshotWriter,
            builtin_observables,
        )
        from granular_clock.md.triggers import Periodic, WallClock

        self.config = config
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
        in_place = source is not None and not forking
        if path is not None:
            check_output(path, overwrite=overwrite, must_exist=in_place, in_place=in_place)
        self.path, self.source, self.forking = path, source, forking
        self.handle_signals = handle_signals
        self.command = command
        self.sim: Simulation | None = None
        self.sampler = Sampler(Periodic(config.sample_interval),
                               builtin_observables(config.n_compartments))
        self.snapshot_writer = (SnapshotWriter(Periodic(config.snapshot_interval))
                                if config.snapshot_interval is not None else None)
        self.checkpointer = (Checkpointer(WallClock(config.checkpoint_interval))
                             if path is not None else None)
        self.operations: list[Any] = [self.sampler]
        for op in (self.snapshot_writer, self.checkpointer):
            if op is not None:
                self.operations.append(op)
        if progress is not None:
            self.operations.append(Progress(progress))
        self.history: list[dict[str, Any]] = []
        self.changes: list[dict[str, Any]] = []
        self._unwritten_changes: list[dict[str, Any]] = []
        self._writer = None
        #: Whether the run file holds a committed checkpoint (a resume's prefix is one).
        self._has_checkpoint = False
        #: Bytes of the checkpoint's operations state (fixed when the file is made).
        self._operations_bytes: int | None = None
        #: The crossings the last commit wrote while they were pending (see _commit).
        self._committed_pending: dict[str, np.ndarray] | None = None
        self._stop = False
        #: Wall seconds a call into the compiled loop aims at (the live view asks
        #: for shorter calls, to draw 25 frames a second).
        self.call_seconds = CALL_SECONDS

    # -- composing ---------------------------------------------------------------------
    def add(self, operation: Any) -> Any:
        """Attach an operation (an [`Operation`][granular_clock.md.operations.Operation]);
        returns it.

        Its trigger's state is saved with every checkpoint and restored when the
        run is resumed with the same operations added again (matched by ``repr``
        and rank: ``docs/files.md``, "Operations on triggers").  A
        [`Sampler`][granular_clock.md.operations.Sampler] or
        [`SnapshotWriter`][granular_clock.md.operations.SnapshotWriter] of one's own is
        refused (`UserInputError`): only the run's own are written to the
        run file; add observables with `add_observable`."""
        from granular_clock.md.operations import Operation, Sampler, SnapshotWriter

        if not isinstance(operation, Operation):
            raise UserInputError(f"Run.add: expected an Operation (Action, Progress...), "
                                 f"got {operation!r}")
        if isinstance(operation, Sampler | SnapshotWriter):
            # only the run's own sampler and snapshot writer are committed to the file
            raise UserInputError(
                f"Run.add: a {type(operation).__name__} of one's own would not be written "
                "to the run file (only the run's own are committed); sample more with "
                "run.add_observable(Observable(...)), take snapshots with snapshot_interval")
        self.operations.append(operation)
        return operation

    def add_observable(self, observable: Any) -> None:
        """Sample one more [`Observable`][granular_clock.md.operations.Observable] with the
        time series (before [`run`][granular_clock.md.run])."""
        if self.sim is not None:
            raise UserInputError("add observables before the run starts")
        self.sampler.add(observable)

    def record_change(self, what: dict[str, Any]) -> None:
        """Write a change of the running simulation (``what``: a JSON-able dict) into
        the run's history, with the time and collision count it was made at."""
        entry = {"action": "change", "t": self.sim.time if self.sim else 0.0,
                 "collisions": self.sim.collisions if self.sim else 0, **dict(what)}
        self.changes.append(entry)
        self._unwritten_changes.append(entry)

    def request_stop(self) -> None:
        """Stop after the current engine call, as if the run had reached its end
        (``stopped_by = "request"``)."""
        self._stop = True

    # -- running -----------------------------------------------------------------------
    def run(self) -> RunResult:
        """Run to the stop condition; see [`simulate`][granular_clock.md.run.simulate] for what is
        written."""
        from granular_clock.io.preflight import OutputLock

        lock = OutputLock(self.path) if self.path is not None else None
        if lock is not None:
            lock.acquire()
        try:
            self._start()
            return self._loop()
        finally:
            if self._writer is not None:
                try:
                    self._writer.close()
                except Exception:  # a file on a full disk may not close cleanly
                    log.debug("closing %s failed", self.path, exc_info=True)
            if lock is not None:
                lock.release()

    def _start(self) -> None:
        if self.source is None:
            sim = Simulation(self.config)
            self.sim = sim
            self.history = [history_entry("start", command=self.command, sim=sim)]
            self._shapes = self._observable_shapes()
            if self.path is not None:
                self._open_writer(None)
            return
        from granular_clock.io.runfile import _open

        # One open file, one commit: the time series, snapshots, crossings and state
        # the new file starts from are all those of the commit read first, whatever
        # the source's writer (still running, maybe) commits meanwhile.
        with _open(self.source) as f:
            saved = _read_source(f, self.source)
            sim = self._resumed(saved)
            prefix = self._prefix(saved, sim, f)
            self._restore_operations(saved, sim)
            self._shapes = self._observable_shapes()
            if self.path is not None:
                prefix["checkpoint"] = {**prefix["checkpoint"],
                                        OPERATIONS_STATE: self._operations_array()}
                self._open_writer(prefix)
                self._has_checkpoint = True

    def _resumed(self, saved: Any) -> Simulation:
        """The simulation of the checkpoint of ``saved`` (the source's), checked."""
        config = self.config
        if saved.checkpoint is None or saved.checkpoint_meta is None:
            raise FileFormatError(f"{str(self.source)!r} holds no checkpoint to resume from")
        _check_resumable(saved.config, config, self.source)
        if saved.attrs.get("changes"):
            raise UserInputError(
                f"cannot resume {str(self.source)!r}: its simulation was changed while "
                "it ran (the history lists the changes), so its configuration no longer "
                "describes it; start a new run from its final state with --initial-state"
            )
        sim = Simulation(config, state=saved.checkpoint)
        _check_extends(config, sim, self.source)
        meta = saved.checkpoint_meta
        self.sampler.trigger.index = int(meta["next_sample"])
        if self.snapshot_writer is not None:
            self.snapshot_writer.trigger.index = int(meta["next_snapshot"])
        history = [h for h in saved.attrs.get("history") or []
                   if h.get("action") != "change"]  # the changes are kept apart
        if not history:  # a file from before the history: its writer as far as known
            history = [{"action": "start", "package_version": saved.package_version,
                        "command": None}]
        if saved.package_version != __version__:
            log.warning("%s was written by granular_clock %s; continuing it with %s "
                        "(recorded in its history)", self.source, saved.package_version,
                        __version__)
        history.append(history_entry("fork" if self.forking else "resume",
                                     command=self.command, sim=sim,
                                     source=self.source if self.forking else None))
        self.changes = list(saved.attrs.get("changes") or [])
        self.sim = sim
        self.history = history
        return sim

    # -- the operations' state in the checkpoint ----------------------------------------
    def _keyed_operations(self) -> list[tuple[str, Any]]:
        """The operations whose state a checkpoint keeps (all but the sampler and the
        snapshot writer, whose places are in the commit record), each with its key:
        its ``repr`` (type, function name, trigger) and its rank among equals."""
        seen: dict[str, int] = {}
        out = []
        for op in self.operations:
            if op is self.sampler or op is self.snapshot_writer:
                continue
            name = repr(op)
            rank = seen.get(name, 0)
            seen[name] = rank + 1
            out.append((f"{name}#{rank}", op))
        return out

    def _operations_text(self) -> bytes:
        try:
            states = {key: op.state() for key, op in self._keyed_operations()}
            # stateless ones (wall-clock, every call: the checkpointer, progress) left out
            states = {key: state for key, state in states.items() if state}
            return json.dumps(states, sort_keys=True).encode()
        except (TypeError, ValueError) as exc:
            raise UserInputError(f"an operation's state() is not JSON ({exc})") from None

    def _operations_array(self) -> np.ndarray:
        """The operations' states (JSON) as the checkpoint's ``operations`` array:
        uint8, zero-padded to a size fixed when the file is made."""
        text = self._operations_text()
        if self._operations_bytes is None:
            self._operations_bytes = OPERATIONS_STATE_BYTES * (
                1 + (4 * len(text)) // OPERATIONS_STATE_BYTES)
        if len(text) > self._operations_bytes:
            raise OutputError(
                f"cannot write the run file {str(self.path)!r}: the operations' state "
                f"({len(text)} bytes of JSON) outgrew its {self._operations_bytes} bytes")
        out = np.zeros(self._operations_bytes, dtype=np.uint8)
        out[: len(text)] = np.frombuffer(text, dtype=np.uint8)
        return out

    def _restore_operations(self, saved: Any, sim: Simulation) -> None:
        """Each operation gets the state the source's checkpoint saved for it (matched
        by key); one without (added on this resume, or a file from before the
        states were saved) starts at the resume (``Trigger.resume_at``)."""
        array = saved.checkpoint.get(OPERATIONS_STATE)
        states: dict[str, Any] = {}
        if array is not None:
            try:
                states = json.loads(bytes(np.asarray(array, dtype=np.uint8)).rstrip(b"\0"))
            except ValueError as exc:
                raise FileFormatError(f"run file '{self.source}': its checkpoint's "
                                      f"operations state is damaged ({exc})") from None
        for key, op in self._keyed_operations():
            if key in states:
                op.restore(states[key])
            else:
                op.trigger.resume_at(sim.time, sim.collisions)

    def _prefix(self, saved: Any, sim: Simulation, f: Any) -> dict[str, Any]:
        """The committed content of the run being resumed, for the new file, read from
        the source's open file ``f`` at the commit ``saved`` was read at."""
        n = saved.n_samples
        series = dict(saved.timeseries)
        series.pop("event_kinds", None)
        declared = {o.name for o in self.sampler.observables}
        for name in series:
            if name not in declared:  # sampled by the run's first writer: keep it going
                from granular_clock.md.operations import Observable

                value = np.asarray(series[name])
                log.warning("%s: time series %r is not sampled by this run; its new "
                            "rows are NaN", self.source, name)
                fill = np.full(value.shape[1:], np.nan if value.dtype.kind == "f" else 0,
                               dtype=value.dtype)
                self.sampler.add(Observable(
                    name, lambda sim, observed, fill=fill: fill,
                    dims=tuple(f"{name}_dim{k}" for k in range(1, value.ndim)),
                    shape=value.shape[1:], dtype=value.dtype))
        for o in self.sampler.observables:
            if o.name not in series:
                log.warning("%s has no time series %r: NaN (or 0) for its %d earlier "
                            "samples", self.source, o.name, n)
                shape = self._observable_shape(o)
                series[o.name] = np.full((n, *shape), np.nan if np.dtype(o.dtype).kind == "f"
                                         else 0, dtype=o.dtype)
        snapshots = None
        if self.snapshot_writer is not None and saved.snapshots is not None:
            snapshots = _OpenSnapshots(f["snapshots"], int(saved.snapshots.frames))
        n_frames = 0 if snapshots is None else snapshots.frames
        meta = saved.checkpoint_meta
        crossings = None
        if "crossings" in f:
            from granular_clock.io.crossings import includes_pending, read_rows
            from granular_clock.md.crossings import concat_records

            crossings = read_rows(f, int(meta.get("n_crossings", 0)))
            pending = sim.pending_crossings()
            if not includes_pending(f):  # a file of rows recorded only: add the pending
                crossings = concat_records(crossings, pending)
            # written now (complete up to the checkpoint): not again when recorded
            self._committed_pending = pending
        return {
            "crossings": crossings,
            "timeseries": series,
            "snapshots": snapshots,
            "checkpoint": saved.checkpoint,
            "positions": sim.snapshot(),
            "changes": self.changes,
            "commit": {"n_samples": n, "n_frames": n_frames,
                       "next_sample": int(meta["next_sample"]),
                       "next_snapshot": int(meta["next_snapshot"]),
                       "generation": int(meta.get("generation", 0))},
        }

    def _observable_shape(self, o: Any) -> tuple[int, ...]:
        sizes = {"species": len(self.config.species), "side": 2,
                 "compartment": self.config.n_compartments, "kind": len(EVENT_KINDS)}
        if o.shape:
            return tuple(int(k) for k in o.shape)
        try:
            return tuple(sizes[d] for d in o.dims)
        except KeyError as exc:
            raise UserInputError(f"observable {o.name!r}: give the shape of its own axis "
                                 f"{exc.args[0]!r} (Observable(..., shape=...))") from None

    def _observable_shapes(self) -> dict[str, tuple[int, ...]]:
        return {o.name: self._observable_shape(o) for o in self.sampler.observables}

    def _open_writer(self, prefix: dict[str, Any] | None) -> None:
        from granular_clock.io.appender import RunAppender

        sizes: dict[str, int] = {}
        series = {}
        for o in self.sampler.observables:
            shape = self._shapes[o.name]
            for dim, size in zip(o.dims, shape, strict=True):
                if sizes.setdefault(dim, size) != size:
                    raise UserInputError(f"observable {o.name!r}: axis {dim!r} has size "
                                         f"{size} here and {sizes[dim]} elsewhere")
            series[o.name] = (o.dims, o.dtype, o.units, o.description)
        sim = self.sim
        try:
            self._writer = RunAppender(
                self.path, config=self.config, series=series, sizes=sizes,
                event_kinds=list(EVENT_KINDS),
                static={"diameter": sim.diameter, "mass": sim.mass, "species": sim.species},
                template={**sim.state_dict(), OPERATIONS_STATE: self._operations_array()},
                extra_attrs={"history": self.history},
                prefix=prefix,
            )
        except OSError as exc:
            raise OutputError(f"cannot write the run file {str(self.path)!r} "
                              f"({exc.strerror or exc})") from exc
        self._unwritten_changes = []

    def checkpoint(self) -> None:
        """Commit the engine state and everything sampled since the last checkpoint
        to the run file (nothing without a file)."""
        if self._writer is None:
            return
        self._commit(complete=False)

    def _commit(self, complete: bool, stopped_by: str = "") -> None:
        sim = self.sim
        writer = self._writer
        try:
            rows = self.sampler.drain(self._shapes)
            frames = (self.snapshot_writer.drain(self.config.n_discs)
                      if self.snapshot_writer is not None else None)
            # the crossings recorded since the last commit and those pending now
            # (found from the state, no flight advanced): the file's record is then
            # complete up to this commit, its rows in time order whatever the moments
            # of the commits; the pending rows written here are dropped when the
            # engine records them (md/crossings.py, rows_to_commit)
            pending = sim.pending_crossings()
            crossings = rows_to_commit(sim.take_crossings(), pending, self._committed_pending)
            state = {**sim.state_dict(), OPERATIONS_STATE: self._operations_array()}
            writer.ensure_space(writer.commit_bytes(rows, frames)
                                + sum(a.nbytes for a in crossings.values()))
            writer.append_samples(rows)
            writer.append_crossings(crossings)
            if frames is not None:
                writer.append_frames(frames)
            writer.append_changes(self._unwritten_changes)
            self._unwritten_changes = []
            next_snapshot = (self.snapshot_writer.trigger.index
                             if self.snapshot_writer is not None else 0)
            if complete:
                final = {**sim.snapshot(), "t": sim.time}
                writer.finish(state, final, next_sample=self.sampler.trigger.index,
                              next_snapshot=next_snapshot, stopped_by=stopped_by,
                              final_collisions=sim.collisions)
            else:
                writer.checkpoint(state, sim.snapshot(),
                                  next_sample=self.sampler.trigger.index,
                                  next_snapshot=next_snapshot, final_collisions=sim.collisions)
        except OSError as exc:
            kept = ("its last checkpoint is kept" if self._has_checkpoint else
                    "it holds no checkpoint yet (nothing to resume: start the run again)")
            raise OutputError(
                f"cannot write the run file {str(self.path)!r} ({exc.strerror or exc}); {kept}"
            ) from exc
        self._committed_pending = pending
        self._has_checkpoint = True

    def _loop(self) -> RunResult:

        config, sim = self.config, self.sim
        t_end = math.inf if config.duration is None else config.duration
        budget = config.collisions if config.collisions is not None else NEVER_COLLISIONS
        start_collisions = sim.collisions
        started = _time.perf_counter()
        operations = sorted(self.operations, key=lambda op: op.priority)
        for op in operations:
            op.trigger.reset_wall(started)
        # the triggers that stop the engine (the others are only asked after a call)
        time_triggers = [op.trigger for op in operations
                         if type(op.trigger).next_time is not Trigger.next_time]
        collision_triggers = [op.trigger for op in operations
                              if type(op.trigger).next_collisions is not Trigger.next_collisions]
        events = FIRST_CALL_EVENTS
        engine_seconds = 0.0
        max_samples, max_frames = memory_budget(config)
        stopped_by = ""
        flag = _SignalFlag() if self.handle_signals else None
        try:
            if flag is not None:
                flag.__enter__()
            self._fire(operations, sim.time, _time.perf_counter(), calls=False)
            while True:
                if sim.time >= t_end:
                    stopped_by = "duration"
                    break
                if sim.collisions >= budget:
                    stopped_by = "collisions"
                    break
                if self._stop:
                    stopped_by = "request"
                    break
                target = t_end
                for trigger in time_triggers:
                    next_time = trigger.next_time()
                    if next_time < target:
                        target = next_time
                limit = budget
                for trigger in collision_triggers:
                    next_count = trigger.next_collisions()
                    if next_count < limit:
                        limit = next_count
                call_started = _time.perf_counter()
                status = sim.step(max(target, sim.time), max_collisions=limit,
                                  max_events=events)
                now = _time.perf_counter()
                engine_seconds += now - call_started
                if status != STOPPED_BY_TIME and status != STOPPED_BY_COLLISIONS:
                    # the whole budget was used: aim the next call at CALL_SECONDS
                    rate = events / max(now - call_started, 1e-6)
                    events = int(min(max(rate * self.call_seconds, MIN_CALL_EVENTS),
                                     MAX_CALL_EVENTS))
                if self._writer is None and (
                        self.sampler.pending >= max_samples
                        or (self.snapshot_writer is not None
                            and self.snapshot_writer.pending >= max(max_frames, 1))):
                    raise _memory_full(config, self.sampler.pending,
                                       self.snapshot_writer.pending
                                       if self.snapshot_writer is not None else 0, sim, None)
                self._fire(operations, t_end, now, calls=True)
                if flag is not None and flag.signum is not None:
                    self.checkpoint()
                    raise RunInterrupted(
                        f"interrupted at t = {sim.time:.6g} after {sim.collisions} collisions",
                        flag.signum, self.path,
                    )
                if self._writer is not None and (
                        self.sampler.pending >= SAMPLE_BUFFER_ROWS
                        or (self.snapshot_writer is not None
                            and self.snapshot_writer.pending_bytes(config.n_discs)
                            >= SNAPSHOT_BUFFER_BYTES)):
                    self.checkpoint()
        finally:
            if flag is not None:
                flag.__exit__()
        wall = _time.perf_counter() - started
        return self._result(stopped_by, wall, sim.collisions - start_collisions, engine_seconds)

    def _fire(self, operations: list[Any], t_end: float, wall: float, calls: bool) -> None:
        sim = self.sim
        time, collisions = sim.time, sim.collisions
        for op in operations:
            trigger = op.trigger
            if not calls and isinstance(trigger, EveryCall):
                continue
            next_time = trigger.next_time()
            if next_time > t_end and math.isfinite(next_time):
                continue  # a grid point beyond the end is never reached
            if trigger.due(time, collisions, wall):
                op.act(self)
                trigger.fired(time, collisions, wall)

    def _result(self, stopped_by: str, wall: float, collisions: int,
                engine_seconds: float) -> RunResult:
        from granular_clock.io.runfile import TIMESERIES_LAYOUT

        sim = self.sim
        if self._writer is not None:
            self._commit(complete=True, stopped_by=stopped_by)
            from granular_clock.io import read_run

            saved = read_run(self.path, load_snapshots=False)
            timeseries = saved.timeseries
            snapshots = saved.snapshots
            from granular_clock.io.crossings import read_crossings

            crossings = read_crossings(self.path)
        else:
            from granular_clock.md.crossings import concat_records

            crossings = concat_records(sim.take_crossings(), sim.pending_crossings())
            timeseries = self.sampler.drain(self._shapes)
            timeseries["event_kinds"] = list(EVENT_KINDS)
            snapshots = None
            if self.snapshot_writer is not None and self.snapshot_writer.pending:
                snapshots = self.snapshot_writer.drain(self.config.n_discs)
        return RunResult(
            config=self.config,
            timeseries=timeseries,
            final={**sim.final_arrays(), "t": np.float64(sim.time)},
            snapshots=snapshots,
            stopped_by=stopped_by,
            path=self.path,
            wall_seconds=wall,
            collisions_this_session=collisions,
            event_counts=sim.event_counts,
            history=self.history + self.changes,
            crossings=crossings,
            engine_seconds=engine_seconds,
            observable_attrs={o.name: {"units": o.units, "description": o.description}
                              for o in self.sampler.observables
                              if o.name not in TIMESERIES_LAYOUT},
        )


def simulate(
    config: SimulationConfig,
    *,
    out: str | Path | None = None,
    resume: bool | str | Path = False,
    progress: ProgressCallback | None = None,
    handle_signals: bool = True,
    overwrite: bool = True,
    command: str | None = None,
    operations: list[Any] | tuple[Any, ...] = (),
) -> RunResult:
    """Run ``config`` to its stop condition (``duration`` and/or ``collisions``).

    The run's life (documented in ``docs/files.md``, "Run lifecycle"): the
    output is checked before the first collision (folder, name, permission,
    [`granular_clock.io.preflight.check_output`][granular_clock.io.preflight.check_output]), the run
    file is locked for the whole run (a second writer is refused), samples and snapshots are
    appended to it at every checkpoint (``granular_clock.io.appender``: a checkpoint's cost does not
    grow with the run, and a kill at any moment leaves a readable file holding everything up to the
    last checkpoint), and every writer adds an entry to its ``history`` (package version and command
    line). The run is a [`Run`][granular_clock.md.run.Run]; pass ``operations`` to attach more.

    Parameters
    ----------
    config : SimulationConfig
    out : path, optional
        Run file (HDF5, layout in ``docs/files.md``).  Checkpoints are committed
        every ``config.checkpoint_interval`` wall seconds, on interruption and at
        the end.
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
        Catch SIGINT/SIGTERM, save a checkpoint, then raise
        [`RunInterrupted`][granular_clock.md.run.RunInterrupted].
    overwrite : bool
        Whether a new run (or a fork) may replace an existing ``out``, and a
        resume in place a read-only one (the command line's ``--overwrite``;
        ``True`` for the Python API).
    command : str, optional
        Command line recorded in the file's history (default: this process's).
    operations : sequence of Operation
        More operations ([`granular_clock.md.operations`][granular_clock.md.operations]: actions,
        samplers...).

    Returns
    -------
    RunResult
        With a file, ``snapshots`` reads from the file when asked (they may not
        fit in memory).

    Raises
    ------
    UserInputError
        Before any work: a bad output, a locked file, a resume that contradicts
        the file or goes nowhere.
    OutputError
        A checkpoint that cannot be written (full disk...); the file keeps its
        last good state.
    """
    run = Run(config, out=out, resume=resume, progress=progress,
              handle_signals=handle_signals, overwrite=overwrite, command=command)
    for op in operations:
        run.add(op)
    return run.run()


#: Config fields that may differ between a planned run and its file when
#: [`run_or_read`][granular_clock.md.run.run_or_read] picks the file up (wall-clock only).
IGNORED_WHEN_PICKING_UP = ("checkpoint_interval",)


def file_state(path: Path, config: SimulationConfig) -> str:
    """``"complete"``, ``"checkpoint"`` or ``"missing"`` for a planned run file.

    A torn or unreadable file (the first write of a killed run) counts as
    missing; a damaged one (its configuration off its checksum:
    `granular_clock.errors.DamagedFileError`) and a file of another configuration are refused
    ([`UserInputError`][granular_clock.errors.UserInputError]), never overwritten.
    """
    if not path.exists():
        return "missing"
    from granular_clock.io import read_root_attrs

    try:
        attrs = read_root_attrs(path)
        saved = SimulationConfig.from_json(attrs["config"])
    except DamagedFileError:
        raise  # ours, and damaged: refused, never started again over it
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
    if bool(attrs.get("complete")):
        return "complete"
    from granular_clock.io.appender import read_commit
    from granular_clock.io.runfile import _open

    try:
        with _open(path) as f:
            commit = read_commit(f)
    except DamagedFileError:
        raise
    except (FileFormatError, OSError, ValueError):
        return "missing"
    if commit is not None and commit["complete"]:
        return "complete"  # killed after its last commit, before its attributes
    if commit is not None and commit["slot"] < 0:
        return "missing"  # killed before its first checkpoint: nothing to keep
    return "checkpoint"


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
    configuration is refused. Runs go through [`simulate`][granular_clock.md.run.simulate], so they
    have its preflight, lock, history and signal handling.

    Returns
    -------
    (status, run)
        ``status`` is ``"read"`` (``run`` a [`RunData`][granular_clock.io.runfile.RunData]),
        ``"resumed"`` or ``"run"`` (``run`` a [`RunResult`][granular_clock.md.run.RunResult]).
    """
    path = Path(path)
    state = file_state(path, config)
    if state == "complete":
        from granular_clock.io import read_run

        return "read", read_run(path)
    result = simulate(config, out=path, resume=state == "checkpoint", progress=progress,
                      handle_signals=handle_signals, overwrite=True, command=command)
    return ("resumed" if state == "checkpoint" else "run"), result
