"""Parameter sweeps: many independent runs, one per parameter value, in parallel.

[`run_sweep`][granular_clock.analysis.sweep.run_sweep] runs one event-driven simulation per point (a
parameter value and a seed), each into its own file of ``out_dir``, through the
``concurrent.futures`` interface: local processes by default (``ProcessPoolExecutor``), or a Dask
cluster when given the scheduler's address. Each worker simulates, analyses the run with
[`analyze_signal`][granular_clock.analysis.summary.analyze_signal] and returns one row of
the sweep's table::

    base = SimulationConfig(duration=5000.0)
    result = run_sweep(base, "gamma", [0.45, 0.5, 0.55, 0.6], out_dir="sweep")
    result.table            # pandas DataFrame, one row per point
    result.plot()           # bifurcation diagram (paper, Fig. 2a left)

A sweep folder holds ``sweep.json`` (the manifest: parameter, values, seeds,
base configuration; plus the rows once known) and one run file per point,
``<parameter>=<value>_seed<seed>.h5``.  Running the same sweep again resumes it:
finished points are read back, points with a checkpoint are resumed, the others
are started.  A different sweep in the same folder is refused.  See
``docs/sweeps.md``.

[`one_component_sweep`][granular_clock.analysis.sweep.one_component_sweep] is the one-component
Maxwell demon (paper, section 2): a single species, swept in ``gamma``, whose asymmetry
``|n - 1/2|`` is the order parameter of the Eggers pitchfork.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import dataclasses
import json
import math
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from granular_clock.config import SimulationConfig, Species
from granular_clock.errors import FileFormatError, UserInputError

#: Name of the manifest in a sweep folder.
MANIFEST = "sweep.json"
MANIFEST_FORMAT = "granular_clock.sweep"
MANIFEST_VERSION = 1

#: Fields that cannot be swept: ``species`` is not a scalar, ``seed`` is per point.
NOT_SWEEPABLE = ("species", "seed")

#: Seconds to wait for a Dask scheduler to answer.
CONNECT_TIMEOUT = 30.0

#: Config fields allowed to differ between a sweep's manifest and a rerun.
IGNORED_ON_RESUME = ("checkpoint_interval",)


def sweepable_parameters() -> list[str]:
    """Names of the [`SimulationConfig`][granular_clock.config.SimulationConfig] fields
    [`run_sweep`][granular_clock.analysis.sweep.run_sweep] accepts."""
    return [f.name for f in dataclasses.fields(SimulationConfig) if f.name not in NOT_SWEEPABLE]


def format_value(value: Any) -> str:
    """The text of a parameter value in file names (``0.5``, ``1e-05``, ``None``)."""
    if value is None:
        return "None"
    if isinstance(value, float):
        return format(value, ".12g")
    return str(value)


def point_filename(parameter: str, value: Any, seed: int) -> str:
    """``<parameter>=<value>_seed<seed>.h5``; characters of the value other than
    letters, digits and ``. + - _`` become ``_`` (a swept ``initial_file``'s
    ``/`` never makes a folder)."""
    text = re.sub(r"[^A-Za-z0-9.+_-]", "_", format_value(value))
    return f"{parameter}={text}_seed{seed}.h5"


def _plain(value: Any) -> Any:
    """A numpy scalar as the Python scalar (JSON-able)."""
    return value.item() if hasattr(value, "item") and not isinstance(value, str) else value


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


# ---------------------------------------------------------------------------- results
@dataclass
class SweepResult:
    """The outcome of a sweep: one row per point.

    Attributes
    ----------
    parameter : str
        The swept [`SimulationConfig`][granular_clock.config.SimulationConfig] field.
    values : list
        Parameter value of each point, in the order given.
    seeds : list of int
        Seed of each point.
    base : SimulationConfig
        The configuration every point shares apart from ``parameter`` and ``seed``.
    out_dir : Path
        The sweep folder.
    rows : list of dict
        JSON-able row of each point (see [`run_sweep`][granular_clock.analysis.sweep.run_sweep]), in
        point order.
    """

    parameter: str
    values: list[Any]
    seeds: list[int]
    base: SimulationConfig
    out_dir: Path
    rows: list[dict[str, Any]] = field(default_factory=list)

    @property
    def species_names(self) -> list[str]:
        return [s.name for s in self.base.species]

    @property
    def table(self):
        """The rows as a ``pandas.DataFrame`` (``None`` cells are NaN)."""
        import pandas as pd

        return pd.DataFrame(self.rows)

    def to_csv(self, path: str | Path) -> Path:
        """Write [`table`][granular_clock.analysis.sweep.SweepResult.table] as CSV; returns the
        path."""
        path = Path(path)
        self.table.to_csv(path, index=False)
        return path

    def manifest(self) -> dict[str, Any]:
        """The JSON-able description of the sweep (without the rows)."""
        return {
            "format": MANIFEST_FORMAT,
            "version": MANIFEST_VERSION,
            "parameter": self.parameter,
            "values": list(self.values),
            "seeds": list(self.seeds),
            "files": [point_filename(self.parameter, v, s)
                      for v, s in zip(self.values, self.seeds, strict=True)],
            "base": self.base.to_dict(),
        }

    @property
    def summary(self) -> list[dict[str, Any]]:
        """One row per value over its replicas: means, standard errors (``*_se``)
        and counts (``*_n``); see
        [`granular_clock.analysis.replicas.summarize`][granular_clock.analysis.replicas.summarize]."""
        from granular_clock.analysis.replicas import summarize

        return summarize(self.rows, self.parameter) if self.rows else []

    def onset(self) -> dict[str, Any]:
        """The onset of the oscillation (``gamma*`` for a sweep of ``gamma``) per
        species, with a 95 % interval from the replicas
        ([`granular_clock.analysis.replicas.oscillation_onset`][granular_clock.analysis.replicas.oscillation_onset])."""
        from granular_clock.analysis.replicas import oscillation_onset

        return {name: oscillation_onset(self.rows, self.parameter, name)
                for name in self.species_names} if self.rows else {}

    def freezing(self) -> dict[str, Any]:
        """Where the replicas freeze in an asymmetric state (``gamma**`` for a sweep
        of ``gamma``), with a 95 % interval from the replicas
        ([`granular_clock.analysis.replicas.freezing_point`][granular_clock.analysis.replicas.freezing_point])."""
        from granular_clock.analysis.replicas import freezing_point

        return freezing_point(self.rows, self.parameter) if self.rows else {}

    def to_dict(self) -> dict[str, Any]:
        out = {**self.manifest(), "rows": list(self.rows)}
        if self.rows and len(self.summary) < len(self.rows):  # replicas
            out["summary"] = [{k: _finite(v) for k, v in row.items()} for row in self.summary]
            out["onset"] = self.onset()
            out["freezing"] = self.freezing()
        return out

    def to_json(self) -> str:
        """Manifest and rows as one JSON object (NaN written as ``null``)."""
        return json.dumps(self.to_dict(), indent=1, allow_nan=False)

    def plot(self, ax=None, **kwargs: Any):
        """Bifurcation diagram: oscillation amplitude and ``A_asym`` against the parameter.

        See [`plot_bifurcation`][granular_clock.plots.sweep.plot_bifurcation]; returns the axes.
        """
        from granular_clock.plots.sweep import plot_bifurcation

        return plot_bifurcation(self, ax=ax, **kwargs)

    @classmethod
    def load(cls, out_dir: str | Path) -> SweepResult:
        """Read a sweep folder's ``sweep.json`` (rows known so far)."""
        out_dir = Path(out_dir)
        data = _read_manifest(out_dir / MANIFEST)
        if data is None:
            raise UserInputError(f"{str(out_dir)!r} holds no {MANIFEST}: not a sweep folder")
        return cls(
            parameter=data["parameter"],
            values=list(data["values"]),
            seeds=[int(s) for s in data["seeds"]],
            base=SimulationConfig.from_dict(data["base"]),
            out_dir=out_dir,
            rows=[r for r in data.get("rows", []) if r is not None],
        )


# ---------------------------------------------------------------------------- manifest
def _read_manifest(path: Path) -> dict[str, Any] | None:
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise FileFormatError(f"{str(path)!r} is not a readable sweep manifest: {exc}") from exc
    if not isinstance(data, dict) or data.get("format") != MANIFEST_FORMAT:
        raise FileFormatError(f"{str(path)!r} is not a granular_clock sweep manifest")
    return data


def _comparable(manifest: Mapping[str, Any]) -> dict[str, Any]:
    # through SimulationConfig, so that fields added since the manifest was written
    # take their defaults
    try:
        config = SimulationConfig.from_dict(manifest["base"])
    except UserInputError as exc:
        raise FileFormatError(f"the sweep manifest's base configuration is invalid: {exc}") from exc
    base = {k: v for k, v in config.to_dict().items() if k not in IGNORED_ON_RESUME}
    return {
        "parameter": manifest["parameter"],
        "values": [_plain(v) for v in manifest["values"]],
        "seeds": [int(s) for s in manifest["seeds"]],
        "base": json.loads(json.dumps(base)),
    }


def _check_manifest(old: Mapping[str, Any], new: Mapping[str, Any], path: Path) -> None:
    a, b = _comparable(old), _comparable(new)
    if a == b:
        return
    diffs = []
    for key in ("parameter", "values", "seeds"):
        if a[key] != b[key]:
            diffs.append(f"{key}: folder {a[key]!r} vs asked {b[key]!r}")
    missing = "<missing>"
    for key in sorted(set(a["base"]) | set(b["base"])):
        if a["base"].get(key, missing) != b["base"].get(key, missing):
            diffs.append(f"base {key}: folder {a['base'].get(key, missing)!r} vs asked "
                         f"{b['base'].get(key, missing)!r}")
    raise UserInputError(
        f"{str(path)!r} belongs to a different sweep ({'; '.join(diffs[:3])}); "
        "use another --out folder or the same sweep parameters"
    )


def _write_json(path: Path, data: Mapping[str, Any]) -> None:
    from granular_clock.io import atomic_write

    text = json.dumps(data, indent=1, allow_nan=False)
    with atomic_write(path) as tmp:
        tmp.write_text(text + "\n")


# ---------------------------------------------------------------------------- worker
def sweep_row(
    analysis: Mapping[str, Any],
    *,
    parameter: str,
    value: Any,
    seed: int,
    file: str,
    species_names: Sequence[str],
    collisions: int,
    t_end: float,
    status: str,
    wall_seconds: float | None,
) -> dict[str, Any]:
    """The flat, JSON-able table row of one analysed point.

    Columns: ``<parameter>``, ``seed``, ``file``, ``status``, ``regime``
    (``"too short to classify"`` when the record cannot tell), ``reason`` (why
    not classified, else ``None``),
    ``asymmetry_<species>``, ``oscillation_<species>``, ``mean_<species>``,
    ``period`` (spectral period of species 0), ``phase_lag_<species>`` (cycles
    behind species 0, for the other species), ``temperature_ratio_<species>``
    (over species 0), ``collisions``, ``t_end``, ``wall_seconds``.
    """
    row: dict[str, Any] = {
        parameter: _plain(value),
        "seed": int(seed),
        "file": file,
        "status": status,
        "regime": analysis["regime"],
        "reason": analysis.get("reason"),
    }
    for name in species_names:
        row[f"asymmetry_{name}"] = analysis["asymmetry_amplitude"][name]
    for name in species_names:
        row[f"oscillation_{name}"] = analysis["oscillation_amplitude"][name]
    for name in species_names:
        row[f"mean_{name}"] = analysis["mean"][name]
    row["period"] = analysis["period"][species_names[0]]
    for name in species_names[1:]:
        lag = analysis.get("phase_lag", {}).get(name)
        row[f"phase_lag_{name}"] = None if lag is None else lag["cycles"]
    for name in species_names[1:]:
        row[f"temperature_ratio_{name}"] = analysis.get("temperature_ratio", {}).get(name)
    row["collisions"] = int(collisions)
    row["t_end"] = float(t_end)
    row["wall_seconds"] = None if wall_seconds is None else float(wall_seconds)
    return {k: _finite(v) for k, v in row.items()}


#: Set in each local worker process by [`_init_worker`][granular_clock.analysis.sweep._init_worker]:
#: once set, the sweep is stopping and a worker starts no new point.
_STOP: Any = None


class SweepStopped(Exception):
    """A point not started because the sweep is stopping."""


def _init_worker(stop: Any) -> None:
    """Initializer of the local worker processes.

    Ctrl-C reaches every process of the terminal's group: a worker ignores it
    between runs (the parent decides), and during a run the run's own handler
    saves a checkpoint and stops.  SIGTERM (sent by the parent when it stops)
    does the same during a run and ends an idle worker.
    """
    global _STOP
    _STOP = stop
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def run_point(task: Mapping[str, Any]) -> dict[str, Any]:
    """Run (or resume, or read back) one sweep point and analyse it: the worker.

    Parameters
    ----------
    task : mapping
        ``config`` (dict of the point's
        [`SimulationConfig`][granular_clock.config.SimulationConfig]), ``path`` (its run file),
        ``parameter``, ``value``, ``seed``, ``analyze_kwargs``. Plain data only, so that it pickles
        to any worker; the run file's folder must be visible from the worker.

    Returns
    -------
    dict
        The table row ([`sweep_row`][granular_clock.analysis.sweep.sweep_row]); ``status`` is
        ``"run"`` (started fresh), ``"resumed"`` (continued from a checkpoint) or ``"read"`` (the
        file was already complete; ``wall_seconds`` is then ``None``).
    """
    from granular_clock.analysis.summary import analyze_signal
    from granular_clock.md.run import run_or_read

    if _STOP is not None and _STOP.is_set():
        raise SweepStopped(f"{task['path']}: not started, the sweep is stopping")
    config = SimulationConfig.from_dict(task["config"])
    path = Path(task["path"])
    started = time.perf_counter()
    # signals are caught (checkpoint, then stop) only in a process's main thread:
    # a local worker process; a Dask worker's threads leave them to Dask
    status, run = run_or_read(config, path,
                              handle_signals=threading.current_thread() is threading.main_thread(),
                              command=task.get("command"))
    wall = None if status == "read" else time.perf_counter() - started
    timeseries, final_t = run.timeseries, float(run.final["t"])
    if status == "read":
        collisions = run.attrs.get("final_collisions",  # type: ignore[union-attr]
                                   timeseries["collisions"][-1])
    else:
        collisions = run.collisions
    names = [s.name for s in config.species]
    analysis = analyze_signal(
        timeseries["t"],
        timeseries["n_left"],
        temperature=timeseries["temperature"],
        mean_height=timeseries["mean_height"],
        species_names=names,
        counts=[s.count for s in config.species],
        **dict(task.get("analyze_kwargs") or {}),
    )
    return sweep_row(
        analysis,
        parameter=task["parameter"],
        value=task["value"],
        seed=task["seed"],
        file=path.name,
        species_names=names,
        collisions=int(collisions),
        t_end=final_t,
        status=status,
        wall_seconds=wall,
    )


# ---------------------------------------------------------------------------- sweep
def _validate(
    base: SimulationConfig, parameter: str, values: Iterable[Any], seeds: Sequence[int] | None
) -> tuple[list[Any], list[int], list[SimulationConfig]]:
    if not isinstance(base, SimulationConfig):
        raise UserInputError(f"base must be a SimulationConfig, got {type(base).__name__}")
    allowed = sweepable_parameters()
    if parameter not in allowed:
        raise UserInputError(
            f"cannot sweep {parameter!r}: the parameter must be one of {', '.join(allowed)}"
        )
    if isinstance(values, str | bytes):
        raise UserInputError(f"values must be a sequence of {parameter} values, got {values!r}")
    values = [_plain(v) for v in values]
    if not values:
        raise UserInputError("values must list at least one parameter value, got none")
    if seeds is None:
        seeds = [base.seed + i for i in range(len(values))]
    else:
        seeds = [_plain(s) for s in seeds]
        if len(seeds) != len(values):
            raise UserInputError(
                f"seeds must give one seed per value ({len(values)}), got {len(seeds)}"
            )
    pairs = [(format_value(v), s) for v, s in zip(values, seeds, strict=True)]
    if len(set(pairs)) != len(pairs):
        raise UserInputError(
            f"each (value, seed) pair must be distinct, got {pairs}; give other seeds "
            "for repeated values"
        )
    names = [point_filename(parameter, v, s) for v, s in zip(values, seeds, strict=True)]
    clashes = sorted({n for n in names if names.count(n) > 1})
    if clashes:
        raise UserInputError(
            f"values {parameter} give the same file name {clashes[0]!r} (characters other "
            "than letters, digits and . + - _ become _); give other seeds or values"
        )
    configs = [base.replace(**{parameter: v, "seed": s}) for v, s in zip(values, seeds,
                                                                       strict=True)]
    return values, [int(s) for s in seeds], configs


#: Seconds the points in progress get to save their checkpoints when a sweep
#: stops, before their processes are killed.
STOP_GRACE = 30.0


class SweepInterrupted(KeyboardInterrupt):
    """The sweep was stopped by SIGINT or SIGTERM (its points in progress saved
    checkpoints; rerunning the same sweep resumes them)."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"sweep stopped by signal {signal.Signals(signum).name}")
        self.signum = signum


class _TermAsInterrupt:
    """In the main thread: SIGTERM and SIGINT raise
    [`SweepInterrupted`][granular_clock.analysis.sweep.SweepInterrupted]
    in the parent (which then stops its workers)."""

    def __enter__(self) -> _TermAsInterrupt:
        self._old: dict[int, Any] = {}
        if threading.current_thread() is threading.main_thread():
            for signum in (signal.SIGINT, signal.SIGTERM):
                self._old[signum] = signal.signal(signum, self._raise)
        return self

    @staticmethod
    def _raise(signum: int, frame: Any) -> None:
        raise SweepInterrupted(signum)

    def __exit__(self, *exc: Any) -> None:
        for signum, handler in self._old.items():
            signal.signal(signum, handler)


def _shutdown(executor: Any, client: Any, stop: Any, *, graceful: bool) -> None:
    """End the workers.  Not ``graceful`` (an interruption): no new point starts,
    the points in progress get SIGTERM (they save a checkpoint and stop), and
    whatever is still alive after [`STOP_GRACE`][granular_clock.analysis.sweep.STOP_GRACE] seconds
    is killed, so no process is left behind."""
    if client is not None:
        executor.shutdown(wait=False)
        client.close()
        return
    if graceful:
        executor.shutdown(wait=True)
        return
    # block further interrupts while stopping: a second Ctrl-C must not leave
    # orphans behind
    old = {}
    if threading.current_thread() is threading.main_thread():
        for signum in (signal.SIGINT, signal.SIGTERM):
            old[signum] = signal.signal(signum, signal.SIG_IGN)
    try:
        if stop is not None:
            stop.set()
        processes = list(getattr(executor, "_processes", {}).values())
        executor.shutdown(wait=False, cancel_futures=True)
        # SIGTERM again every half second: a worker in a run saves its checkpoint
        # at the first and returns to waiting for work, where the next one ends
        # it (its handler is the default again); an idle worker ends at once
        deadline = time.monotonic() + STOP_GRACE
        while time.monotonic() < deadline:
            alive = [p for p in processes if p.is_alive()]
            if not alive:
                break
            for process in alive:
                with contextlib.suppress(OSError):
                    os.kill(process.pid, signal.SIGTERM)
            for process in alive:
                process.join(0.5 / len(alive))
        for process in processes:
            if process.is_alive():
                process.kill()
                process.join(5.0)
    finally:
        for signum, handler in old.items():
            signal.signal(signum, handler)


def _names_a_file(scheduler: str) -> bool:
    """Whether ``--scheduler`` names a scheduler file rather than an address: a
    ``*.json`` name, or a path (a folder separator and no ``scheme://``)."""
    return "://" not in scheduler and (scheduler.endswith(".json") or os.sep in scheduler)


def _executor(scheduler: str | None, max_workers: int | None, n_tasks: int, *,
              stop: Any = None):
    """``(executor, client)``: local processes (whose initializer gets the
    ``stop`` event), or a Dask cluster's executor."""
    if max_workers is not None and (isinstance(max_workers, bool)
                                    or not isinstance(max_workers, int) or max_workers < 1):
        raise UserInputError(f"max_workers must be a positive integer, got {max_workers!r}")
    if scheduler is None:
        workers = max_workers or os.cpu_count() or 1
        return cf.ProcessPoolExecutor(max_workers=max(1, min(workers, n_tasks)),
                                      initializer=_init_worker, initargs=(stop,)), None
    try:
        from distributed import Client
    except ImportError as exc:  # the `dask` extra is not installed
        raise UserInputError(
            f"--scheduler {scheduler!r} needs Dask's 'distributed' package, which is not "
            "installed: pip install 'granular_clock[dask]'") from exc
    if _names_a_file(scheduler) and not Path(scheduler).is_file():
        what = "is a folder, not a file" if Path(scheduler).is_dir() else "does not exist"
        raise UserInputError(
            f"the Dask scheduler file {scheduler!r} {what} (start the scheduler with "
            "--scheduler-file, or give its address tcp://host:port)")
    try:
        if _names_a_file(scheduler):
            client = Client(scheduler_file=scheduler, timeout=CONNECT_TIMEOUT)
        else:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as exc:
        raise UserInputError(f"cannot connect to the Dask scheduler {scheduler!r}: {exc}") from exc
    return client.get_executor(pure=False), client


def run_sweep(
    base: SimulationConfig,
    parameter: str = "gamma",
    values: Iterable[Any] = (),
    *,
    out_dir: str | Path,
    seeds: Sequence[int] | None = None,
    scheduler: str | None = None,
    max_workers: int | None = None,
    progress: bool = True,
    analyze_kwargs: Mapping[str, Any] | None = None,
) -> SweepResult:
    """Run one simulation per parameter value, in parallel, and tabulate the analysis.

    Parameters
    ----------
    base : SimulationConfig
        Shared configuration; each point changes ``parameter`` and ``seed``.
    parameter : str
        A [`SimulationConfig`][granular_clock.config.SimulationConfig] field (default ``"gamma"``);
        not ``species`` or ``seed`` (see
        [`sweepable_parameters`][granular_clock.analysis.sweep.sweepable_parameters]).
    values : iterable
        Parameter value of each point.  A value may repeat with distinct seeds
        (replicas).
    out_dir : path
        Sweep folder (created if missing): ``sweep.json`` plus one run file
        ``<parameter>=<value>_seed<seed>.h5`` per point.  With a Dask cluster it
        must be on a file system the workers see.
    seeds : sequence of int, optional
        Seed of each point; default ``base.seed + index``.
    scheduler : str, optional
        Address of a Dask scheduler (``"tcp://127.0.0.1:8786"``) or path of its
        scheduler file (``*.json``); default: local processes.
    max_workers : int, optional
        Local processes (default ``os.cpu_count()``); ignored with a scheduler.
    progress : bool
        A progress bar over the points on stderr (only if it is a terminal).
    analyze_kwargs : mapping, optional
        Extra keyword arguments of
        [`analyze_signal`][granular_clock.analysis.summary.analyze_signal] (``t_min``...).

    Returns
    -------
    SweepResult
        Rows in point order: ``<parameter>``, ``seed``, ``file``, ``status``
        (``run``, ``resumed`` or ``read``), ``regime``, ``asymmetry_<species>``,
        ``oscillation_<species>``, ``mean_<species>``, ``period``,
        ``phase_lag_<species>``, ``temperature_ratio_<species>``,
        ``collisions``, ``t_end``, ``wall_seconds`` (of this session; ``None``
        for points read back).

    Raises
    ------
    UserInputError
        Unknown parameter, bad values or seeds, ``out_dir`` holding another
        sweep, unreachable scheduler.  A failing point raises its error after
        the other points have finished (their rows are saved in the manifest).
    """
    values, seeds, configs = _validate(base, parameter, values, seeds)
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise UserInputError(f"out_dir {str(out_dir)!r} exists and is not a folder")
    analyze_kwargs = dict(analyze_kwargs or {})
    try:
        json.dumps(analyze_kwargs)
    except TypeError as exc:
        raise UserInputError(f"analyze_kwargs must be JSON-able, got {analyze_kwargs!r}") from exc

    result = SweepResult(parameter, values, seeds, base, out_dir)
    manifest_path = out_dir / MANIFEST
    manifest = result.manifest()
    old = _read_manifest(manifest_path)
    if old is not None:
        _check_manifest(old, manifest, manifest_path)
    from granular_clock.io.preflight import check_output
    from granular_clock.md.run import default_command

    # connect before anything is written: an unreachable scheduler changes nothing
    stop = None
    if scheduler is None:
        import multiprocessing

        stop = multiprocessing.get_context().Event()
    executor, client = _executor(scheduler, max_workers, len(values), stop=stop)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        for name in manifest["files"]:  # the names fit this file system
            check_output(out_dir / name, flag=f"sweep point {name!r}", overwrite=True)
        # rows already known are kept until their point reports again
        rows: list[dict[str, Any] | None] = [None] * len(values)
        if old is not None and isinstance(old.get("rows"), list) and len(old["rows"]) == len(
                values):
            rows = list(old["rows"])
        _write_json(manifest_path, {**manifest, "rows": rows})
    except BaseException:
        _shutdown(executor, client, stop, graceful=False)
        raise

    command = default_command()
    tasks = [
        {
            "config": config.to_dict(),
            "path": str((out_dir / name).resolve()),
            "parameter": parameter,
            "value": value,
            "seed": seed,
            "analyze_kwargs": analyze_kwargs,
            "command": command,
        }
        for config, name, value, seed in zip(configs, manifest["files"], values, seeds,
                                              strict=True)
    ]
    from tqdm import tqdm

    bar = tqdm(total=len(tasks), unit="run", desc=f"sweep {parameter}", dynamic_ncols=True,
               disable=not (progress and sys.stderr.isatty()))
    errors: list[tuple[int, BaseException]] = []
    graceful = False
    try:
        with _TermAsInterrupt():
            futures = {executor.submit(run_point, task): i for i, task in enumerate(tasks)}
            for future in cf.as_completed(futures):
                i = futures[future]
                try:
                    rows[i] = future.result()
                except Exception as exc:  # noqa: BLE001 - reported after the others
                    errors.append((i, exc))
                else:
                    _write_json(manifest_path, {**manifest, "rows": rows})
                bar.update(1)
        graceful = True
    finally:
        bar.close()
        _shutdown(executor, client, stop, graceful=graceful)
    if errors:
        first, first_error = errors[0]
        if isinstance(first_error, UserInputError):
            raise first_error
        raise RuntimeError(
            f"{len(errors)} sweep point(s) failed; first: {manifest['files'][first]}: "
            f"{type(first_error).__name__}: {first_error}"
        ) from first_error
    result.rows = [r for r in rows if r is not None]
    return result


# ---------------------------------------------------------------------------- demon
#: Default system of [`one_component_sweep`][granular_clock.analysis.sweep.one_component_sweep] (see
#: ``docs/sweeps.md``).
ONE_COMPONENT_SPECIES = Species("disc", 300, 1.0)


def one_component_config(
    *,
    species: Species = ONE_COMPONENT_SPECIES,
    W: float = 40.0,
    H: float = 40.0,
    alpha: float = 0.95,
    duration: float = 2000.0,
    sample_interval: float = 2.0,
    seed: int = 0,
    **changes: Any,
) -> SimulationConfig:
    """The one-component Maxwell demon: one species, started uniform over the box.

    ``initial="random"``, so any asymmetry is spontaneous (the ``segregated``
    start would put every disc in box L).  Extra keyword arguments are other
    [`SimulationConfig`][granular_clock.config.SimulationConfig] fields.
    """
    return SimulationConfig(
        species=(species,), W=W, H=H, alpha=alpha, duration=duration,
        sample_interval=sample_interval, seed=seed, initial="random", **changes,
    )


def one_component_sweep(
    gammas: Iterable[float],
    *,
    out_dir: str | Path,
    base: SimulationConfig | None = None,
    t_min: float | None = None,
    **kwargs: Any,
) -> SweepResult:
    """Sweep ``gamma`` for the one-component demon; asymmetry ``|n - 1/2|`` per point.

    Parameters
    ----------
    gammas : iterable of float
        Energy inputs.
    out_dir : path
        Sweep folder.
    base : SimulationConfig, optional
        Single-species configuration; default
        [`one_component_config`][granular_clock.analysis.sweep.one_component_config].
    t_min : float, optional
        Start of the stationary part; default half the run (the symmetry
        breaking's transient is slow and ``analyze_signal``'s automatic choice
        is tuned to the two-species clock).
    **kwargs
        Passed to [`run_sweep`][granular_clock.analysis.sweep.run_sweep] (``seeds``, ``scheduler``,
        ``max_workers``, ``progress``).

    Returns
    -------
    SweepResult
        Column ``asymmetry_<name>`` is ``A_asym = <|n - 1/2|>``; draw it beside
        the Eggers pitchfork with
        [`granular_clock.plots.sweep.plot_one_component`][granular_clock.plots.sweep.plot_one_component].
    """
    base = one_component_config() if base is None else base
    if len(base.species) != 1:
        raise UserInputError(
            f"the one-component demon needs a single species, got {len(base.species)}"
        )
    if t_min is None and base.duration is not None:
        # half the run, but at least 32 samples of stationary part when possible
        t_min = max(0.0, min(0.5 * base.duration, base.duration - 32 * base.sample_interval))
    analyze = dict(kwargs.pop("analyze_kwargs", None) or {})
    if t_min is not None:
        analyze["t_min"] = float(t_min)
    return run_sweep(base, "gamma", list(gammas), out_dir=out_dir, analyze_kwargs=analyze,
                     **kwargs)
