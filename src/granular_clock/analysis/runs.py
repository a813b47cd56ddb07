"""Analysis of a whole run: [`analyze`][granular_clock.analysis.runs.analyze] (what
``granular-clock analyze`` prints)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from granular_clock.errors import UserInputError


def analyze(run: Any, *, t_min: float | None = None) -> dict[str, Any]:
    """Analyse a run: regime, amplitudes, period, phase lag, temperatures, box.

    Parameters
    ----------
    run : str, Path, RunData or RunResult
        A run file, a run read with
        [`granular_clock.io.read_run`][granular_clock.io.runfile.read_run], or the result of
        [`granular_clock.md.run.simulate`][granular_clock.md.run.simulate].
    t_min : float, optional
        Discard samples before this simulated time (in ``sqrt(sigma1/g)``) as
        transient; by default the transient is detected (``docs/analysis.md``).

    Returns
    -------
    dict
        [`granular_clock.analysis.analyze_signal`][granular_clock.analysis.summary.analyze_signal]'s
        summary of the run's ``n_left`` [samples, species] series, plus ``run`` (``path``,
        ``complete``, ``gamma``), ``box`` (compartments, boundaries, floor) and, for more than two
        compartments, ``clusters``. JSON-able; the same dict ``granular-clock analyze --json``
        prints.

    Raises
    ------
    UserInputError
        If the run has no ``n_left`` series.
    FileFormatError
        If ``run`` is a path that is not a readable run file.
    """
    from granular_clock.analysis.commands import cluster_summary
    from granular_clock.analysis.summary import analyze_signal
    from granular_clock.io.commands import box_summary

    if isinstance(run, str | Path):
        from granular_clock.io import read_run

        run = read_run(run)
    series = run.timeseries
    path = getattr(run, "path", None)
    if "n_left" not in series:
        raise UserInputError(f"run file '{path}' has no 'timeseries/n_left' to analyse")
    species_names = list(run.species_names)
    result = analyze_signal(
        series["t"],
        series["n_left"],
        temperature=series.get("temperature"),
        mean_height=series.get("mean_height"),
        species_names=species_names,
        t_min=t_min,
        counts=[sp.count for sp in run.config.species],
    )
    complete = getattr(run, "complete", None)
    if complete is None:  # a RunResult: it ran to its stop condition
        complete = True
    result["run"] = {"path": None if path is None else str(path), "complete": bool(complete),
                     "gamma": run.config.gamma}
    result["box"] = box_summary(run.config)
    if "occupancy" in series and run.config.n_compartments > 2:
        result["clusters"] = cluster_summary(series["t"], series["occupancy"], species_names,
                                             t_min=t_min)
    return result
