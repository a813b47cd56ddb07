"""``granular-clock analyze RUN.h5 [--json] [--t-min T] [--plot FILE]``."""

from __future__ import annotations

import argparse
import json
from typing import Any


def register(subparsers: Any) -> None:
    """Add the ``analyze`` sub-command."""
    parser = subparsers.add_parser(
        "analyze",
        help="regime, amplitudes, period, phase lag of a run file",
        description=(
            "Analyse the time series of a run file: stationary part, regime, asymmetry "
            "and oscillation amplitudes, spectral period, cycle-to-cycle spread, phase "
            "lag of the big discs behind the small ones, temperature ratio and mean "
            "heights.  Definitions: docs/analysis.md."
        ),
    )
    parser.add_argument("run", metavar="RUN.h5", help="run file written by granular-clock")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--t-min", type=float, default=None, metavar="T",
        help="start of the stationary part (default: automatic)",
    )
    parser.add_argument(
        "--plot", default=None, metavar="FILE", help="save a figure of signal and spectra"
    )
    parser.add_argument("--overwrite", action="store_true",
                        help="replace an existing --plot file")
    parser.set_defaults(handler=analyze_command)


def _format(value: Any, digits: int = 4) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def _label_table(table: dict[str, list[str]], columns: list[str]) -> str:
    """Rows of formatted cells under the column names, labels on the left (pandas)."""
    import pandas as pd

    frame = pd.DataFrame.from_dict(table, orient="index", columns=columns)
    return str(frame.to_string(justify="right"))


def format_summary(result: dict[str, Any]) -> str:
    """Human-readable text of an [`analyze_signal`][granular_clock.analysis.summary.analyze_signal]
    result."""
    names = result["species_names"]
    st = result["stationary"]
    how = "automatic" if st["automatic"] else "given"
    lines = [
        f"regime: {result['regime']}" + (f" ({result['reason']})" if result.get("reason")
                                          else ""),
        f"stationary part: t = {_format(st['t_min'], 6)} .. {_format(st['t_max'], 6)} "
        f"({st['samples']} samples, dt = {_format(st['dt'])}, start {how})",
    ]
    rows = [
        ("mean n_left", "mean"),
        ("asymmetry amplitude", "asymmetry_amplitude"),
        ("oscillation amplitude", "oscillation_amplitude"),
        ("spectral period", "period"),
        ("frequency", "frequency"),
    ]
    spread = result["period_spread"]
    table = {label: [_format(result[key][n]) for n in names] for label, key in rows}
    table["cycle period"] = [_format(spread[n]["mean_cycle_period"]) + " +- "
                             + _format(spread[n]["std"], 3) for n in names]
    table["cycles (CV)"] = [f"{spread[n]['cycles']} ({_format(spread[n]['cv'], 2)})"
                            for n in names]
    lines.append(_label_table(table, names))
    for name, lag in result["phase_lag"].items():
        if lag is None:
            lines.append(f"phase lag of {name}: - (no spectral peak)")
            continue
        lines.append(
            f"phase lag of {name} behind {lag['reference']}: {_format(lag['cycles'], 3)} "
            f"cycles ({_format(lag['time'])}); of 1 - {name}: "
            f"{_format(lag['antiphase_cycles'], 3)} cycles ({_format(lag['antiphase_time'])}), "
            f"coherence {_format(lag['coherence'], 3)}"
        )
    if "temperature_ratio" in result:
        for name, ratio in result["temperature_ratio"].items():
            lines.append(f"temperature ratio {name}/{names[0]}: {_format(ratio)}")
    if "vertical_segregation" in result:
        for name, boxes in result["vertical_segregation"].items():
            lines.append(
                f"mean height of {name} above {names[0]}: L {_format(boxes['L'])}, "
                f"R {_format(boxes['R'])}"
            )
    return "\n".join(lines)


def cluster_summary(t, occupancy, species_names, t_min: float | None = None) -> dict:
    """For K > 2 compartments: per species, the fullest compartment of each sample
    (``occupancy`` [samples, species, K], samples from ``t_min`` on), its mean
    share ``mean_share``, the compartment that is the fullest most often
    (``mostly``, and the fraction of samples it is, ``mostly_fraction``), and how
    often the fullest compartment changes (``moves``, ``moves_per_time``)."""
    import numpy as np

    t = np.asarray(t, dtype=float)
    occ = np.asarray(occupancy, dtype=float)
    keep = t >= (t_min if t_min is not None else -np.inf)
    t, occ = t[keep], occ[keep]
    out = {}
    for s, name in enumerate(species_names):
        if t.size == 0:
            break
        fullest = np.argmax(occ[:, s, :], axis=1)
        counts = np.bincount(fullest, minlength=occ.shape[2])
        moves = int(np.count_nonzero(np.diff(fullest)))
        span = float(t[-1] - t[0]) if t.size > 1 else 0.0
        out[name] = {
            "mean_share": float(np.mean(np.max(occ[:, s, :], axis=1))),
            "mostly": int(np.argmax(counts)),
            "mostly_fraction": float(counts.max() / fullest.size),
            "moves": moves,
            "moves_per_time": moves / span if span > 0 else 0.0,
        }
    return out


def analyze_command(args: argparse.Namespace) -> int:
    """Handler of ``granular-clock analyze``."""
    from granular_clock.analysis.runs import analyze
    from granular_clock.io import read_run
    from granular_clock.io.preflight import check_plot

    if args.plot is not None:  # checked before any work: one line, nothing replaced
        check_plot(args.plot, overwrite=args.overwrite)
    run = read_run(args.run)
    series = run.timeseries
    result = analyze(run, t_min=args.t_min)
    result["run"]["path"] = str(args.run)
    if args.plot:
        from granular_clock.analysis.figure import plot_signal_analysis

        plot_signal_analysis(
            series["t"], series["n_left"], t_min=args.t_min,
            species_names=run.species_names, path=args.plot,
        )
    if args.json:
        print(json.dumps(result, sort_keys=True, allow_nan=False))
    else:
        print(f"run: {args.run} (gamma = {run.config.gamma:g}, complete = {run.complete})")
        box = result["box"]
        if box["floor"] == "vibrating":
            print(f"vibrating floor: Gamma = {box['floor_gamma']:.6g}, "
                  f"S = {box['floor_shaking']:.6g}")
        if box["compartments"] != 2:
            print(f"compartments: {box['compartments']} (n_left: the leftmost one)")
        for name, c in result.get("clusters", {}).items():
            print(f"{name}: fullest compartment mostly {c['mostly']} "
                  f"(share {c['mean_share']:.3f} on average, the fullest "
                  f"{100 * c['mostly_fraction']:.0f} % of the time); the cluster moved "
                  f"{c['moves']} times ({c['moves_per_time']:.3g} per unit time)")
        print(format_summary(result))
    return 0
