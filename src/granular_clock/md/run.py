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

import math
import signal
import threading
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from granular_clock import __version__
from granular_clock.config import SimulationConfig
from granular_clock.errors import FileFormatError, UserInputError
from granular_clock.md.simulation import EVENT_KINDS, Simulation

#: Disc--disc collisions per call into the compiled loop: bounds the latency of
#: progress updates, Ctrl-C and checkpoints (about 0.1--0.5 s of work).
CHUNK_COLLISIONS = 100_000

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


def simulate(
    config: SimulationConfig,
    *,
    out: str | Path | None = None,
    resume: bool = False,
    progress: ProgressCallback | None = None,
    handle_signals: bool = True,
) -> RunResult:
    """Run ``config`` to its stop condition (``duration`` and/or ``collisions``).

    Parameters
    ----------
    config : SimulationConfig
    out : path, optional
        Run file (HDF5, layout in the README).  Written atomically at every
        checkpoint (every ``config.checkpoint_interval`` wall seconds), on
        interruption and at the end; a kill never corrupts what was written.
    resume : bool
        Continue the run saved in ``out`` from its checkpoint.  Its configuration
        must equal ``config`` except for ``duration``, ``collisions`` and
        ``checkpoint_interval`` (so a finished run can also be extended).
    progress : callable, optional
        Called as ``progress(time, collisions)`` after each chunk of work.
    handle_signals : bool
        Catch SIGINT/SIGTERM, save a checkpoint, then raise :class:`RunInterrupted`.

    Returns
    -------
    RunResult
    """
    path = None if out is None else Path(out)
    recorder = _Recorder(len(config.species), config.n_compartments)
    if resume:
        if path is None:
            raise UserInputError("resume needs the run file (out) to continue from")
        from granular_clock.io import read_run

        saved = read_run(path, load_checkpoint=True)
        if saved.checkpoint is None or saved.checkpoint_meta is None:
            raise FileFormatError(f"{str(path)!r} holds no checkpoint to resume from")
        _check_resumable(saved.config, config, path)
        sim = Simulation(config, state=saved.checkpoint)
        recorder.restore(saved.timeseries, saved.snapshots)
        next_sample = int(saved.checkpoint_meta["next_sample"])
        next_snapshot = int(saved.checkpoint_meta["next_snapshot"])
        if config.duration is not None and sim.time > config.duration:
            raise UserInputError(
                f"cannot resume {str(path)!r} to duration {config.duration:g}: the run is "
                f"already at t = {sim.time:.6g}"
            )
    else:
        if path is not None and not path.parent.exists():
            raise UserInputError(f"output folder {str(path.parent)!r} does not exist")
        sim = Simulation(config)
        next_sample = 0
        next_snapshot = 0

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
            extra_attrs={"stopped_by": stopped_by} if complete else None,
        )

    stopped_by = ""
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
            # run to the target in chunks
            out_of_budget = False
            while sim.time < target:
                limit = min(budget, sim.collisions + CHUNK_COLLISIONS)
                hit = sim.advance(target, max_collisions=limit)
                if progress is not None:
                    progress(sim.time, sim.collisions)
                if flag is not None and flag.signum is not None:
                    save(False)
                    raise RunInterrupted(
                        f"interrupted at t = {sim.time:.6g} after {sim.collisions} collisions",
                        flag.signum, path,
                    )
                now = _time.perf_counter()
                if path is not None and now - last_checkpoint >= config.checkpoint_interval:
                    save(False)
                    last_checkpoint = now
                if hit and sim.collisions >= budget:
                    out_of_budget = True
                    break
                if not hit:
                    break
            if out_of_budget:
                stopped_by = "collisions"
                break
            if target == t_sample and t_sample <= t_end:
                recorder.sample(sim)
                next_sample += 1
            if target == t_snap and t_snap <= t_end:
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
    )
