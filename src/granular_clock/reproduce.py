"""Reproduce every figure of the paper in one call: runs, sweep, model, PNGs, data.

[`reproduce`][granular_clock.reproduce.reproduce] runs what each figure needs and writes the figures
and their data into one folder::

    reproduce("paper-quick", preset="quick")   # about 6-7 min on 2 cores
    reproduce("paper-full", preset="full")     # the paper's scale: hours

=====================  =========================================================
figure                 needs
=====================  =========================================================
Fig. 1                 one run at ``clock_gamma`` (0.58) with snapshots
Fig. 2a left a sweep in ``gamma`` ([`run_sweep`][granular_clock.analysis.sweep.run_sweep]) Fig. 2a
right one long run at ``spectrum_gamma`` (0.48) Fig. 2b the Fig. 1 run and the model at
``lam=0.1, R=3, A=1.67`` Fig. 3 the model's bifurcation and phase diagrams Fig. 3b curves the
model's two-parameter curves (full plan only) animation the Fig. 1 run (``clock.gif``)
=====================  =========================================================

Layout of the output folder ``DIR``::

    DIR/runs/clock_gamma=0.58.h5        run files (HDF5, docs/files.md)
    DIR/runs/spectrum_gamma=0.48.h5
    DIR/sweep/                          sweep folder: sweep.json + one run per point
    DIR/sweep.csv                       the sweep table (one row per point)
    DIR/fig1_snapshots.png, fig2a_bifurcation.png, fig2a_spectrum.png, fig2a.png,
    DIR/fig2b_timeseries.png, fig3_model.png, clock.gif
    DIR/fig3_curves.png, fig3_curves.json  the two-parameter curves (full plan)
    DIR/fig2a_spectrum.csv              frequency, power of each species
    DIR/fig2b_model.csv                 the model's t, n, m, s_L, s_R
    DIR/summary.json                    plan, timings, analyses, what each figure shows

Resumable: a complete run file in ``DIR`` whose configuration matches the plan is
read back instead of being run again, one with only a checkpoint is resumed
(kill the command at any time and start it again).  Runs are spread over
``workers`` processes, longest first.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import json
import math
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from granular_clock.analysis.ratio_search import BOXES as RATIO_BOXES
from granular_clock.analysis.ratio_search import Box as RatioBox
from granular_clock.config import SimulationConfig, Species
from granular_clock.errors import UserInputError

#: Names of the figure files [`reproduce`][granular_clock.reproduce.reproduce] writes (without the
#: animation).
FIGURE_FILES = (
    "fig1_snapshots.png",
    "fig2a_bifurcation.png",
    "fig2a_spectrum.png",
    "fig2a.png",
    "fig2b_timeseries.png",
    "fig3_model.png",
)
ANIMATION_FILE = "clock.gif"
#: The two-parameter curves of the model (the full plan only, ``ReproducePlan.curves``).
CURVES_FILE = "fig3_curves.png"
#: Formats of the figures (``figure_format``, ``granular-clock reproduce --format``).
FIGURE_FORMATS = ("png", "pdf", "svg")
SUMMARY_FILE = "summary.json"
SWEEP_CSV = "sweep.csv"


@dataclass(frozen=True)
class ReproducePlan:
    """What [`reproduce`][granular_clock.reproduce.reproduce] runs.  Times in ``sqrt(sigma1/g)``.

    Parameters
    ----------
    name : str
        Label of the plan (``"quick"``, ``"full"``...), recorded in the summary.
    base : SimulationConfig
        The system of every run (species, box, ``alpha``...); ``gamma``, ``seed``,
        ``duration``, ``collisions`` and the intervals are set per run from the
        fields below.  Default: the README's system, 500 small + 100 big discs
        of size ratio 8 in a 200 x 185 box.
    sweep_gammas : tuple of float
        ``gamma`` values of the Fig. 2a bifurcation sweep.
    sweep_replicas : int
        Runs (seeds) per ``gamma`` value.
    sweep_duration : float
        Length of each sweep run.
    clock_gamma, clock_duration : float
        The run of Figs. 1 and 2b and of the animation.
    snapshot_interval : float
        Interval between snapshots of that run.
    spectrum_gamma : float
        The long run of Fig. 2a right.
    spectrum_duration : float or None
        Its length in time ...
    spectrum_collisions : int or None
        ... or in disc--disc collisions (the paper: ``5e8``); whichever comes first.
    sample_interval : float
        Sampling interval of every run's time series.
    model_t_end : float
        Length of the model's trajectory in Fig. 2b (model time units).
    fig3 : dict
        Keyword arguments of
        [`granular_clock.plots.paper.model_fig3`][granular_clock.plots.paper.model_fig3]:
        ``bifurcation`` (for
        [`bifurcation_diagram`][granular_clock.model.bifurcation.bifurcation_diagram]) and ``phase``
        (for [`phase_diagram`][granular_clock.model.phase_diagram.phase_diagram]) dicts; empty means
        the model's defaults (41 values of ``A``, a 100 x 100 ``(R, A)`` grid: about a minute).
    curves : dict or None
        The two-parameter curves of the model over its raster phase diagram
        (``fig3_curves.png``, [`model_curves`][granular_clock.reproduce.model_curves]): keyword
        arguments of [`model_curves`][granular_clock.reproduce.model_curves] (``{}`` its defaults:
        23 values of ``R``, a 60 x 60 raster, several minutes); ``None`` skips the figure (the quick
        plan: the fold of cycles is continued value by value and is slow).
    one_component_gammas : tuple of float
        ``gamma`` values of the one-component demon (paper, section 2: 300 equal
        discs in a 40 x 40 box, random start; ``()`` skips it), drawn beside the
        Eggers model's pitchfork in ``one_component.png``.
    one_component_duration : float
        Simulated time of each one-component run.
    ratio_boxes : tuple of Box
        Boxes of the size-ratio search (``ratio_search.png``:
        [`granular_clock.analysis.ratio_search`][granular_clock.analysis.ratio_search]); ``()``
        skips it.
    ratio_gammas, ratio_seeds, ratio_duration
        Its ``gamma`` values, seeds a point and run length.
    rates_bootstrap : int
        Bootstrap resamples of each sweep run's escape-rate fit in
        ``model_from_rates.png`` (the model fitted to each run's crossings beside
        the run: [`granular_clock.analysis.bridge`][granular_clock.analysis.bridge]); -1 skips that
        figure.
    animation : bool
        Also write ``clock.gif`` of the Fig. 1 run.
    animation_frames : int
        At most this many frames in the animation.
    workers : int
        Processes running the simulations at once.
    seed : int
        Seed of the first run; the others count up from it.
    """

    name: str
    base: SimulationConfig = field(default_factory=lambda: SimulationConfig())
    sweep_gammas: tuple[float, ...] = (0.3, 0.36, 0.4, 0.48, 0.58, 0.7, 0.85, 1.0, 1.2)
    sweep_replicas: int = 1
    sweep_duration: float = 40000.0
    clock_gamma: float = 0.58
    clock_duration: float = 20000.0
    snapshot_interval: float = 50.0
    spectrum_gamma: float = 0.48
    spectrum_duration: float | None = 100000.0
    spectrum_collisions: int | None = None
    sample_interval: float = 5.0
    model_t_end: float = 600.0
    fig3: dict = field(default_factory=dict)
    curves: dict | None = None
    one_component_gammas: tuple[float, ...] = (0.4, 0.6, 0.8, 0.9, 1.0, 1.1, 1.3, 1.6)
    one_component_duration: float = 2000.0
    ratio_boxes: tuple[Any, ...] = ()
    ratio_gammas: tuple[float, ...] = (0.3, 0.4, 0.5, 0.6, 0.8, 1.0)
    ratio_seeds: int = 2
    ratio_duration: float = 40000.0
    rates_bootstrap: int = 20
    animation: bool = True
    animation_frames: int = 200
    workers: int = 2
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.sweep_gammas:
            raise UserInputError("sweep_gammas must list at least one gamma, got none")
        for key in ("sweep_replicas", "workers", "animation_frames"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise UserInputError(f"{key} must be a positive integer, got {value!r}")
        if self.spectrum_duration is None and self.spectrum_collisions is None:
            raise UserInputError("give spectrum_duration or spectrum_collisions; got neither")

    def replace(self, **changes: Any) -> ReproducePlan:
        """A copy with some fields changed."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise UserInputError(f"unknown plan fields: {sorted(unknown)}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["base"] = self.base.to_dict()
        out["sweep_gammas"] = list(self.sweep_gammas)
        out["one_component_gammas"] = list(self.one_component_gammas)
        out["ratio_boxes"] = [dataclasses.asdict(b) for b in self.ratio_boxes]
        out["ratio_gammas"] = list(self.ratio_gammas)
        return out

    # -- the runs ---------------------------------------------------------------------
    def _run_config(self, gamma: float, seed: int, **changes: Any) -> SimulationConfig:
        fields = {"gamma": float(gamma), "seed": int(seed),
                  "sample_interval": self.sample_interval, "checkpoint_interval": 30.0,
                  "snapshot_interval": None, "collisions": None}
        fields.update(changes)
        return self.base.replace(**fields)

    def clock_config(self) -> SimulationConfig:
        """The run of Figs. 1 and 2b: Fig. 1a start, with snapshots."""
        return self._run_config(self.clock_gamma, self.seed, duration=self.clock_duration,
                                snapshot_interval=self.snapshot_interval)

    def spectrum_config(self) -> SimulationConfig:
        """The long run of Fig. 2a right."""
        return self._run_config(self.spectrum_gamma, self.seed + 1,
                                duration=self.spectrum_duration,
                                collisions=self.spectrum_collisions)

    def sweep_base(self) -> SimulationConfig:
        """The shared configuration of the sweep points."""
        return self._run_config(self.sweep_gammas[0], self.seed + 100,
                                duration=self.sweep_duration)

    def sweep_values_and_seeds(self) -> tuple[list[float], list[int]]:
        """``gamma`` and seed of each sweep point (replicas get consecutive seeds)."""
        values, seeds = [], []
        for i, gamma in enumerate(self.sweep_gammas):
            for r in range(self.sweep_replicas):
                values.append(float(gamma))
                seeds.append(self.seed + 100 + i * self.sweep_replicas + r)
        return values, seeds


def _tiny_species() -> tuple[Species, Species]:
    return (Species("small", 60, 1.0), Species("big", 12, 4.0))


#: The plans of ``granular-clock reproduce``: ``quick`` (default), ``full`` (the
#: paper's scale) and ``tiny`` (a seconds-long test of the pipeline, not physics).
PRESETS: dict[str, ReproducePlan] = {
    "quick": ReproducePlan("quick"),
    "full": ReproducePlan(
        "full",
        sweep_gammas=tuple(round(0.30 + 0.05 * i, 2) for i in range(19)),  # 0.30 .. 1.20
        sweep_replicas=2,
        sweep_duration=100000.0,
        clock_duration=40000.0,
        snapshot_interval=25.0,
        spectrum_duration=None,
        spectrum_collisions=500_000_000,
        model_t_end=800.0,
        rates_bootstrap=50,
        ratio_boxes=RATIO_BOXES,
        curves={},
        animation_frames=600,
    ),
    "tiny": ReproducePlan(
        "tiny",
        base=SimulationConfig(species=_tiny_species(), W=40.0, H=40.0),
        sweep_gammas=(0.5, 1.0),
        sweep_duration=100.0,
        clock_duration=120.0,
        snapshot_interval=10.0,
        spectrum_duration=200.0,
        sample_interval=1.0,
        model_t_end=200.0,
        fig3={"bifurcation": {"n_A": 6, "locate_transition": False},
              "phase": {"n_R": 6, "n_A": 6, "t_end": 600.0, "window": 200.0}},
        one_component_gammas=(0.5, 2.0),
        one_component_duration=100.0,
        rates_bootstrap=0,
        ratio_boxes=(RatioBox("tiny_r4", 4.0, 40.0, 60, 12),),
        ratio_gammas=(0.5,),
        ratio_seeds=1,
        ratio_duration=60.0,
        animation_frames=5,
        workers=1,
    ),
}


def get_plan(preset: str | ReproducePlan, **changes: Any) -> ReproducePlan:
    """A preset by name (or a plan), with some fields changed."""
    if isinstance(preset, ReproducePlan):
        plan = preset
    else:
        if preset not in PRESETS:
            raise UserInputError(f"preset must be one of {sorted(PRESETS)}, got {preset!r}")
        plan = PRESETS[preset]
    changes = {k: v for k, v in changes.items() if v is not None}
    return plan.replace(**changes) if changes else plan


# ------------------------------------------------------------------------------- tasks
def _same_run(a: SimulationConfig, b: SimulationConfig) -> bool:
    da = {k: v for k, v in a.to_dict().items() if k != "checkpoint_interval"}
    db = {k: v for k, v in b.to_dict().items() if k != "checkpoint_interval"}
    return da == db


def run_state(path: Path, config: SimulationConfig) -> str:
    """``"complete"``, ``"checkpoint"`` or ``"missing"`` for a planned run file
    ([`granular_clock.md.run.file_state`][granular_clock.md.run.file_state]): a file of another
    configuration is refused ([`UserInputError`][granular_clock.errors.UserInputError]), never
    overwritten."""
    from granular_clock.md.run import file_state

    return file_state(path, config)


def run_single(task: Mapping[str, Any], progress: Any = None) -> dict[str, Any]:
    """Run, resume or read back one planned run (a process-pool worker).

    Parameters
    ----------
    task : mapping
        ``config`` (dict of a [`SimulationConfig`][granular_clock.config.SimulationConfig]),
        ``path``, ``label``.
    progress : dict-like, optional
        Shared mapping (a ``multiprocessing.Manager`` dict across processes) in which
        ``progress[label]`` is kept at the run's simulated time, updated every couple of wall
        seconds.

    Returns
    -------
    dict
        ``label``, ``path``, ``status`` (``run``, ``resumed``, ``read``),
        ``wall_seconds``, ``collisions``, ``t_end``.
    """
    from granular_clock.md.run import run_or_read

    config = SimulationConfig.from_dict(task["config"])
    path = Path(task["path"])
    label = task["label"]
    started = time.perf_counter()
    callback = None
    if progress is not None:
        last = [0.0]

        def callback(t: float, collisions: int) -> None:
            now = time.perf_counter()
            if now - last[0] > 2.0:
                last[0] = now
                progress[label] = t if config.duration is not None else collisions / 500.0

    status, result = run_or_read(config, path, progress=callback,
                                 handle_signals=threading.current_thread()
                                 is threading.main_thread())
    if status == "read":
        return {"label": label, "path": str(path), "status": "read", "wall_seconds": 0.0}
    return {
        "label": label,
        "path": str(path),
        "status": status,
        "wall_seconds": time.perf_counter() - started,
        "collisions": result.collisions,
        "t_end": float(result.final["t"]),
    }


def _estimated_length(config: SimulationConfig) -> float:
    if config.duration is not None:
        return config.duration
    return float(config.collisions or 0) / 500.0  # ~500 collisions per time unit


# --------------------------------------------------------------------------- reproduce
class _Log:
    def __init__(self, stream: Any) -> None:
        self.stream = stream
        self.started = time.perf_counter()

    def __call__(self, message: str) -> None:
        if self.stream is not None:
            elapsed = time.perf_counter() - self.started
            print(f"[{elapsed:7.1f} s] {message}", file=self.stream, flush=True)


def _run_tasks(tasks: list[dict[str, Any]], workers: int, log: Callable[[str], None],
               progress: bool, log_every: float = 60.0) -> list[dict[str, Any]]:
    """Run the tasks, longest first, on ``workers`` processes (in-process if 1).

    A bar over the simulated time (on a terminal) and, every ``log_every`` wall
    seconds, a log line with the time done and an estimate of the time left.
    """
    import multiprocessing

    from tqdm import tqdm

    tasks = sorted(tasks, key=lambda t: -t["length"])
    done: list[dict[str, Any]] = []
    total = sum(t["length"] for t in tasks) or 1.0
    bar = tqdm(total=total, unit="t", desc="simulations", dynamic_ncols=True,
               disable=not (progress and sys.stderr.isatty()),
               bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} time units [{elapsed}<{remaining}]")
    finished_length = [0.0]
    started = time.perf_counter()
    last_log = [started]

    def report(live: Mapping[str, float]) -> None:
        current = finished_length[0] + sum(min(v, _length_of(tasks, k))
                                           for k, v in live.items())
        bar.update(current - bar.n)
        now = time.perf_counter()
        if now - last_log[0] >= log_every and current > 0:
            last_log[0] = now
            rate = current / (now - started)
            log(f"simulated {current:,.0f} / {total:,.0f} time units, "
                f"about {(total - current) / rate / 60:.1f} min left")

    def finished(task: Mapping[str, Any], info: dict[str, Any], live: dict) -> None:
        done.append(info)
        live.pop(task["label"], None)
        finished_length[0] += task["length"]
        report(live)
        log(f"{info['label']}: {info['status']} in {info['wall_seconds']:.0f} s")

    try:
        if workers == 1 or len(tasks) <= 1:
            live: dict[str, float] = {}
            for task in tasks:
                log(f"{task['label']}: starting")
                finished(task, run_single(task, live), live)
        else:
            n = min(workers, len(tasks))
            with multiprocessing.Manager() as manager, \
                    cf.ProcessPoolExecutor(max_workers=n) as pool:
                shared = manager.dict()
                futures = {pool.submit(run_single, task, shared): task for task in tasks}
                log(f"{len(tasks)} simulations on {n} processes")
                pending = set(futures)
                while pending:
                    complete, pending = cf.wait(pending, timeout=5.0,
                                                return_when=cf.FIRST_COMPLETED)
                    live_now = dict(shared)
                    for future in complete:
                        task = futures[future]
                        shared.pop(task["label"], None)
                        finished(task, future.result(), live_now)
                    report(live_now)
    finally:
        bar.close()
    return done


def _length_of(tasks: Sequence[Mapping[str, Any]], label: str) -> float:
    for task in tasks:
        if task["label"] == label:
            return float(task["length"])
    return 0.0


def reproduce(
    out_dir: str | Path,
    preset: str | ReproducePlan = "quick",
    *,
    progress: bool = True,
    log_stream: Any = sys.stderr,
    figure_format: str = "png",
    **changes: Any,
) -> dict[str, Any]:
    """Run everything the paper's figures need and write figures and data to ``out_dir``.

    Parameters
    ----------
    out_dir : path
        Output folder (created); see the module docstring for its layout.
    preset : {"quick", "full", "tiny"} or ReproducePlan
        The plan ([`PRESETS`][granular_clock.reproduce.PRESETS]).
    progress : bool
        A progress bar over the simulations (on a terminal).
    log_stream : file or None
        Where one line per step goes (default stderr); ``None`` is silent.
    figure_format : {"png", "pdf", "svg"}
        Format of the figures (``--format``): the names of the module docstring with
        this suffix instead of ``.png`` (the animation stays a GIF).
    **changes
        Fields of [`ReproducePlan`][granular_clock.reproduce.ReproducePlan] to change
        (``workers=1``...).

    Returns
    -------
    dict
        The summary also written to ``summary.json``: ``plan``, ``timings``,
        ``runs``, ``figures`` (file names), ``missing`` (figures that could not be
        drawn, with the reason), and per-figure data.
    """
    import matplotlib.pyplot as plt  # figures are saved and closed, never shown

    plan = get_plan(preset, **changes)
    log = _Log(log_stream)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise UserInputError(f"output {str(out)!r} exists and is not a folder")
    (out / "runs").mkdir(parents=True, exist_ok=True)
    sweep_dir = out / "sweep"
    timings: dict[str, float] = {}
    started = time.perf_counter()
    log(f"reproduce ({plan.name}) into {out}")

    # -- simulations --------------------------------------------------------------------
    from granular_clock.analysis.sweep import point_filename, run_sweep

    clock_cfg, spectrum_cfg = plan.clock_config(), plan.spectrum_config()
    clock_path = out / "runs" / f"clock_gamma={plan.clock_gamma:g}.h5"
    spectrum_path = out / "runs" / f"spectrum_gamma={plan.spectrum_gamma:g}.h5"
    tasks: list[dict[str, Any]] = []
    reused: list[dict[str, Any]] = []
    for label, config, path in (
        (f"clock run gamma={plan.clock_gamma:g}", clock_cfg, clock_path),
        (f"spectrum run gamma={plan.spectrum_gamma:g}", spectrum_cfg, spectrum_path),
    ):
        if run_state(path, config) == "complete":
            reused.append({"label": label, "path": str(path), "status": "read",
                           "wall_seconds": 0.0})
            continue
        tasks.append({"label": label, "config": config.to_dict(),
                      "path": str(path.resolve()), "length": _estimated_length(config)})
    sweep_base = plan.sweep_base()
    values, seeds = plan.sweep_values_and_seeds()
    _check_sweep_folder(sweep_dir, sweep_base, values, seeds)
    sweep_dir.mkdir(exist_ok=True)
    for value, seed in zip(values, seeds, strict=True):
        config = sweep_base.replace(gamma=value, seed=seed)
        path = sweep_dir / point_filename("gamma", value, seed)
        if run_state(path, config) == "complete":
            reused.append({"label": f"sweep gamma={value:g} seed={seed}", "path": str(path),
                           "status": "read", "wall_seconds": 0.0})
            continue
        tasks.append({"label": f"sweep gamma={value:g} seed={seed}",
                      "config": config.to_dict(), "path": str(path.resolve()),
                      "length": _estimated_length(config)})
    if reused:
        log(f"{len(reused)} complete run files reused")
    runs = reused + (_run_tasks(tasks, plan.workers, log, progress) if tasks else [])
    timings["simulations"] = time.perf_counter() - started

    # the sweep's table: every point is complete now, so run_sweep reads them back and
    # analyses them (its own workers would give the same files)
    t0 = time.perf_counter()
    sweep = run_sweep(sweep_base, "gamma", values, out_dir=sweep_dir, seeds=seeds,
                      max_workers=1, progress=False)
    sweep.to_csv(out / SWEEP_CSV)
    timings["sweep_table"] = time.perf_counter() - t0
    log(f"sweep table: {len(sweep.rows)} points -> {SWEEP_CSV}")

    # -- figures ------------------------------------------------------------------------
    from granular_clock.analysis.summary import analyze_signal
    from granular_clock.io import read_run
    from granular_clock.plots import paper
    from granular_clock.plots.snapshots import plot_fig1

    figures: list[str] = []
    missing: dict[str, str] = {}
    summary: dict[str, Any] = {"plan": plan.to_dict(), "runs": runs, "figures": figures,
                               "missing": missing, "timings": timings}

    if figure_format not in FIGURE_FORMATS:
        raise UserInputError(f"figure_format must be one of {FIGURE_FORMATS}, got "
                             f"{figure_format!r}")

    def save(fig: Any, name: str) -> None:
        name = str(Path(name).with_suffix(f".{figure_format}"))
        fig.savefig(out / name, dpi=130)
        plt.close(fig)
        figures.append(name)
        log(f"wrote {name}")

    t0 = time.perf_counter()
    clock = read_run(clock_path)
    spectrum_run = read_run(spectrum_path)
    names = clock.species_names
    fig = plot_fig1(clock)
    summary["fig1"] = {"run": str(clock_path.relative_to(out)), "times": fig.fig1_times}
    save(fig, "fig1_snapshots.png")

    fig, ax = plt.subplots(figsize=(5.5, 4.2), constrained_layout=True)
    paper.plot_fig2a_bifurcation(sweep.table, ax=ax)
    save(fig, "fig2a_bifurcation.png")
    summary["fig2a_bifurcation"] = {"table": SWEEP_CSV, "sweep": "sweep/sweep.json"}

    ts = spectrum_run.timeseries
    collisions = int(ts["collisions"][-1])
    fig, ax = plt.subplots(figsize=(5.5, 4.2), constrained_layout=True)
    _, spec_summary = paper.plot_fig2a_spectrum(
        ts["t"], ts["n_left"], ax=ax, species_names=names, gamma=plan.spectrum_gamma,
        collisions=collisions)
    save(fig, "fig2a_spectrum.png")
    _write_spectrum_csv(out / "fig2a_spectrum.csv", ts["t"], ts["n_left"], names,
                        spec_summary["t_min"])
    summary["fig2a_spectrum"] = {"run": str(spectrum_path.relative_to(out)),
                                 "collisions": collisions, **spec_summary,
                                 "data": "fig2a_spectrum.csv"}

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.0), constrained_layout=True)
    paper.plot_fig2a_bifurcation(sweep.table, ax=axes[0])
    paper.plot_fig2a_spectrum(ts["t"], ts["n_left"], ax=axes[1], species_names=names,
                              gamma=plan.spectrum_gamma, collisions=collisions)
    save(fig, "fig2a.png")

    model_run = paper.model_fig2b(plan.model_t_end)
    fig = paper.plot_fig2b(clock.timeseries["t"], clock.timeseries["n_left"], model_run,
                           species_names=names, gamma=plan.clock_gamma)
    save(fig, "fig2b_timeseries.png")
    np.savetxt(out / "fig2b_model.csv", np.column_stack([model_run.t, model_run.y]),
               delimiter=",", header="t,n,m,s_L,s_R", comments="")
    summary["fig2b"] = {"run": str(clock_path.relative_to(out)), "model": paper.FIG2B_MODEL,
                        "model_data": "fig2b_model.csv"}
    timings["figures_1_2"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    try:
        fig = paper.plot_fig3(**plan.fig3)
    except ImportError as exc:  # the model's plots are not installed in this checkout
        missing["fig3_model.png"] = f"model plots not available: {exc}"
        log(f"fig3_model.png skipped: {exc}")
    else:
        bif, phase = fig.diagrams
        summary["fig3"] = {
            "options": plan.fig3,
            "bifurcation": {"R": bif.R, "lam": bif.lam,
                            "points": [{"kind": p.kind, "branch": p.branch, "A": p.A}
                                       for p in bif.points],
                            "lower_transition": None if bif.lower_transition is None
                            else {"A": bif.lower_transition.A,
                                  "kind": bif.lower_transition.kind}},
            "phase": {"lam": phase.lam, "R": [float(phase.R[0]), float(phase.R[-1])],
                      "A": [float(phase.A[0]), float(phase.A[-1])],
                      "shape": list(np.shape(phase.regime)),
                      "fractions": phase.fractions()},
        }
        save(fig, "fig3_model.png")
    timings["figure_3"] = time.perf_counter() - t0

    if plan.curves is not None:
        t0 = time.perf_counter()
        fig, summary["fig3_curves"] = model_curves(**plan.curves)
        save(fig, CURVES_FILE)
        (out / "fig3_curves.json").write_text(
            json.dumps(_jsonable(summary["fig3_curves"]), indent=1) + "\n")
        timings["figure_3_curves"] = time.perf_counter() - t0

    if plan.one_component_gammas:
        t0 = time.perf_counter()
        from granular_clock.analysis.sweep import one_component_config, one_component_sweep
        from granular_clock.plots.sweep import plot_one_component

        demon = one_component_sweep(
            plan.one_component_gammas, out_dir=out / "one_component",
            base=one_component_config(duration=plan.one_component_duration, seed=plan.seed),
            max_workers=plan.workers, progress=False,
        )
        demon.to_csv(out / "one_component.csv")
        fig, axes = plt.subplots(1, 2, figsize=(10, 4.0), constrained_layout=True)
        _, gamma_c = plot_one_component(demon, axes=axes)
        save(fig, "one_component.png")
        summary["one_component"] = {"table": "one_component.csv", "gamma_c": gamma_c}
        timings["one_component"] = time.perf_counter() - t0

    if plan.rates_bootstrap >= 0:
        t0 = time.perf_counter()
        from granular_clock.analysis.bridge import (
            compare_run,
            plot_comparison,
            write_comparison,
        )

        rows, skipped, done = [], [], set()
        for value, seed in zip(values, seeds, strict=True):
            if value in done:
                continue  # one replica a gamma: the first
            done.add(value)
            path = sweep_dir / point_filename("gamma", value, seed)
            try:
                rows.append(compare_run(path, bootstrap=plan.rates_bootstrap))
            except UserInputError as exc:  # too few crossings in a short run
                skipped.append(f"gamma={value:g}: {exc}")
        if rows:
            write_comparison(rows, out)
            fig = plot_comparison(rows)
            save(fig, "model_from_rates.png")
            summary["model_from_rates"] = {"table": "model_from_rates.csv",
                                           "rows": "model_from_rates.json",
                                           "bootstrap": plan.rates_bootstrap,
                                           "skipped": skipped}
        else:
            missing["model_from_rates.png"] = "; ".join(skipped) or "no sweep run"
        timings["model_from_rates"] = time.perf_counter() - t0

    if plan.ratio_boxes:
        t0 = time.perf_counter()
        from granular_clock.analysis.ratio_search import plot_search, run_search, search_table

        log(f"size-ratio search: {len(plan.ratio_boxes)} boxes x {len(plan.ratio_gammas)} "
            f"gammas x {plan.ratio_seeds} seeds")
        results = run_search(out / "ratio", boxes=plan.ratio_boxes, gammas=plan.ratio_gammas,
                             seeds=plan.ratio_seeds, duration=plan.ratio_duration,
                             max_workers=plan.workers,
                             base=plan.base.replace(sample_interval=plan.sample_interval))
        save(plot_search(results), "ratio_search.png")
        (out / "ratio_search.md").write_text(search_table(results) + "\n")
        summary["ratio_search"] = {"table": "ratio_search.md",
                                   "boxes": [b.name for b in plan.ratio_boxes]}
        timings["ratio_search"] = time.perf_counter() - t0

    if plan.animation:
        t0 = time.perf_counter()
        from granular_clock.plots.animation import animate_run

        animate_run(clock, out / ANIMATION_FILE, fps=10, max_frames=plan.animation_frames)
        figures.append(ANIMATION_FILE)
        timings["animation"] = time.perf_counter() - t0
        log(f"wrote {ANIMATION_FILE}")

    # -- analyses for the record ----------------------------------------------------------
    for key, run in (("clock", clock), ("spectrum", spectrum_run)):
        tsr = run.timeseries
        try:
            summary[f"analysis_{key}"] = analyze_signal(
                tsr["t"], tsr["n_left"], temperature=tsr["temperature"],
                mean_height=tsr["mean_height"], species_names=run.species_names,
                counts=[sp.count for sp in run.config.species])
        except UserInputError as exc:  # too short a record to analyse
            summary[f"analysis_{key}"] = {"error": str(exc)}
    summary["sweep_rows"] = sweep.rows
    timings["total"] = time.perf_counter() - started
    (out / SUMMARY_FILE).write_text(json.dumps(_jsonable(summary), indent=1) + "\n")
    log(f"done in {timings['total']:.0f} s: {len(figures)} figures, summary in {SUMMARY_FILE}")
    return summary


def model_curves(
    *, lam: float = 0.1, R_range: tuple[float, float] = (0.5, 6.0),
    A_range: tuple[float, float] = (0.8, 3.0), base: float = 3.0, n: int = 23,
    n_raster: int = 60,
) -> tuple[Any, dict[str, Any]]:
    """Fig. 3b with every boundary a computed curve: ``granular-clock model curves
    --parameter R`` (the symmetric state's Hopf and pitchfork curves, the asymmetric
    states' Hopf curve, the fold of cycles continued from ``R = base``, the
    codimension-two points) over the raster phase diagram at ``lam``.

    Returns
    -------
    (figure, dict)
        The figure and ``TwoParameterDiagram.to_dict`` without the raster (its size), plus the
        options.
    """
    import matplotlib.pyplot as plt

    from granular_clock.model.two_parameter import two_parameter_diagram
    from granular_clock.plots.model import plot_two_parameter

    values = np.unique(np.concatenate([np.linspace(*R_range, n), [base]]))
    raster = np.linspace(*R_range, n_raster) if n_raster else None
    diagram = two_parameter_diagram("R", values, {"lam": lam}, A_range, base=base,
                                    raster_n_A=n_raster, raster_values=raster)
    fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
    plot_two_parameter(diagram, ax)
    data = diagram.to_dict()
    data.pop("raster", None)
    data["options"] = {"lam": lam, "R_range": list(R_range), "A_range": list(A_range),
                       "base": base, "n": n, "n_raster": n_raster}
    return fig, data


def _check_sweep_folder(sweep_dir: Path, base: SimulationConfig, values: Sequence[float],
                        seeds: Sequence[int]) -> None:
    """Refuse, before any simulation, a sweep folder that holds another sweep."""
    from granular_clock.analysis.sweep import MANIFEST, SweepResult

    if not (sweep_dir / MANIFEST).exists():
        return
    old = SweepResult.load(sweep_dir)
    if (old.parameter != "gamma" or [float(v) for v in old.values] != list(values)
            or list(old.seeds) != list(seeds) or not _same_run(old.base, base)):
        raise UserInputError(
            f"{str(sweep_dir)!r} holds another sweep than this plan's; remove it or use "
            "another output folder"
        )


def _write_spectrum_csv(path: Path, t: Any, n_left: Any, names: Sequence[str],
                        t_min: float) -> None:
    from granular_clock.analysis import Spectrum, stationary_part

    ts, xs, _ = stationary_part(np.asarray(t), np.asarray(n_left), t_min=t_min)
    columns: list[np.ndarray] = []
    header = ["frequency"]
    for s, name in enumerate(names):
        spectrum = Spectrum().compute(ts, xs[:, s])
        if not columns:
            columns.append(spectrum.frequency)
        columns.append(spectrum.power)
        header.append(f"power_{name}")
    np.savetxt(path, np.column_stack(columns), delimiter=",", header=",".join(header),
               comments="")


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value
