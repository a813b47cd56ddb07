"""``granular-clock fluxes RUN.h5 [RUN.h5 ...]``: escape rates and the model fitted
to them ([`granular_clock.analysis.fluxes`][granular_clock.analysis.fluxes])."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

import numpy as np


def register(subparsers: Any) -> None:
    """Add the ``fluxes`` sub-command."""
    parser = subparsers.add_parser(
        "fluxes",
        help="escape rates per disc from the crossing record; the model fitted to them",
        description=(
            "Measure the escape rate per disc of each species out of a compartment as a "
            "function of the compartment's fractions (n, m) (and of its vertical "
            "segregation index), pooled over compartments and runs, with Poisson error "
            "bars; fit the model's A, R, time unit k0, segregation strength beta and "
            "relaxation lam, with bootstrap errors over time blocks.  Definitions: "
            "docs/analysis.md, 'Escape rates'."
        ),
    )
    parser.add_argument("runs", nargs="+", metavar="RUN.h5",
                        help="run files with a crossing record (pooled)")
    parser.add_argument("--t-min", type=float, default=None, metavar="T",
                        help="drop the transient before T (default: the first 10 %% of "
                             "each run)")
    parser.add_argument("--bins", type=int, default=8, help="bins of n and of m (8)")
    parser.add_argument("--sigma-bins", type=int, default=1,
                        help="bins of the segregation index (1: pooled)")
    parser.add_argument("--blocks", type=int, default=10,
                        help="time blocks of each run for the bootstrap (10)")
    parser.add_argument("--bootstrap", type=int, default=100,
                        help="bootstrap resamples of the fit (100; 0: none)")
    parser.add_argument("--no-segregation", action="store_true",
                        help="fit F(n, m) alone (beta = 0, no lam)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the bootstrap")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--plot", default=None, metavar="FILE",
                        help="save the measured rate surfaces beside the fitted model's")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace an existing --plot file")
    parser.add_argument("--compare", action="store_true",
                        help="fit each run on its own: the candidate rate laws compared by "
                             "held-out likelihood, each run as the Markov process of the "
                             "disc numbers (and the paper's law deterministically), their "
                             "regime, period, phase lag and spectrum beside the run's; "
                             "'model': the law selected (docs/rates.md)")
    parser.add_argument("--realisations", type=int, default=5,
                        help="with --compare: realisations of each Markov candidate (5)")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="with --compare: write model_from_rates.csv, .json and .png and "
                             "model_spectra.png")
    parser.set_defaults(handler=fluxes_command)


def _check(args: argparse.Namespace) -> None:
    from granular_clock.errors import UserInputError

    for name in ("bins", "sigma_bins", "blocks", "realisations"):
        if getattr(args, name) < 1:
            raise UserInputError(f"--{name.replace('_', '-')} must be >= 1, "
                                 f"got {getattr(args, name)}")
    if args.compare and args.blocks < 2:
        raise UserInputError(f"--blocks must be >= 2 with --compare (the held-out likelihoods "
                             f"leave one block out at a time: at least 2 time blocks), "
                             f"got {args.blocks}")
    if args.bootstrap < 0:
        raise UserInputError(f"--bootstrap must be >= 0, got {args.bootstrap}")
    if args.t_min is not None and not math.isfinite(args.t_min):
        raise UserInputError(f"--t-min must be a finite number, got {args.t_min}")


def measure(paths: list[str], *, t_min: float | None = None, bins: int = 8,
            sigma_bins: int = 1, blocks: int = 10, bootstrap: int = 100,
            segregation: bool = True, seed: int = 0) -> dict[str, Any]:
    """What ``granular-clock fluxes`` prints, as a dict (``table``: the
    [`RateTable`][granular_clock.analysis.fluxes.RateTable], ``fit``: the
    [`ModelFit`][granular_clock.analysis.fluxes.ModelFit], ``data``)."""
    from granular_clock.analysis.fluxes import load_run

    return measure_runs([(str(path), *load_run(path)) for path in paths], t_min=t_min,
                        bins=bins, sigma_bins=sigma_bins, blocks=blocks, bootstrap=bootstrap,
                        segregation=segregation, seed=seed)


def measure_runs(loaded: list[tuple[str, Any, Any]], *, t_min: float | None = None,
                 bins: int = 8, sigma_bins: int = 1, blocks: int = 10, bootstrap: int = 100,
                 segregation: bool = True, seed: int = 0) -> dict[str, Any]:
    """[`measure`][granular_clock.analysis.flux_cli.measure] of runs already read:
    ``(path, RunData, crossings)`` each ([`load_run`][granular_clock.analysis.fluxes.load_run])."""
    from granular_clock.analysis.fluxes import escape_rates, fit_model, join, run_escape_data
    from granular_clock.errors import UserInputError

    datas = []
    for k, (path, run, crossings) in enumerate(loaded):
        t = run.timeseries["t"]
        if len(t) < 3:
            raise UserInputError(f"{path}: only {len(t)} samples: too short to measure rates")
        start = float(t[0] + 0.1 * (t[-1] - t[0])) if t_min is None else float(t_min)
        if start >= float(t[-1]):
            raise UserInputError(f"{path}: --t-min {start:g} is not before the end of the "
                                 f"run (t = {float(t[-1]):g})")
        datas.append(run_escape_data(run, t_min=start, blocks=blocks, index=k,
                                     crossings=crossings))
    data = join(datas)
    table = escape_rates(data, bins=bins, sigma_bins=sigma_bins)
    fit = fit_model(data, segregation=segregation, bootstrap=bootstrap, seed=seed)
    return {"data": data, "table": table, "fit": fit}


def compare_command(args: argparse.Namespace) -> int:
    """``granular-clock fluxes --compare``: each run against its fitted model."""
    from pathlib import Path

    from granular_clock.analysis.bridge import (
        compare_run,
        comparison_table,
        plot_comparison,
        plot_spectra,
        write_comparison,
    )

    rows = []
    for k, path in enumerate(args.runs, 1):
        if not args.json:
            print(f"[{k}/{len(args.runs)}] {path}", file=sys.stderr, flush=True)
        rows.append(compare_run(path, t_min=args.t_min, bootstrap=args.bootstrap,
                                blocks=args.blocks, seed=args.seed,
                                spectra=bool(args.out), realisations=args.realisations))
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        write_comparison(rows, out)
        plot_comparison(rows, out / "model_from_rates.png")
        plot_spectra(rows, out / "model_spectra.png")
    rows = [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows]
    if args.json:
        print(json.dumps({"runs": rows}, sort_keys=True, allow_nan=False, default=lambda v: None))
    else:
        print(comparison_table(rows))
    return 0


def fluxes_command(args: argparse.Namespace) -> int:
    """Handler of ``granular-clock fluxes``."""
    _check(args)
    if args.compare:
        return compare_command(args)
    if args.out:
        from granular_clock.errors import UserInputError

        raise UserInputError("--out goes with --compare (use --plot FILE for one figure)")
    if args.plot is not None:  # checked before any work: one line, nothing replaced
        from granular_clock.io.preflight import check_plot

        check_plot(args.plot, overwrite=args.overwrite)
    out = measure(args.runs, t_min=args.t_min, bins=args.bins, sigma_bins=args.sigma_bins,
                  blocks=args.blocks, bootstrap=args.bootstrap,
                  segregation=not args.no_segregation, seed=args.seed)
    data, table, fit = out["data"], out["table"], out["fit"]
    if args.plot:
        from granular_clock.plots.fluxes import plot_rate_surfaces

        plot_rate_surfaces(table, fit, path=args.plot)
    if args.json:
        print(json.dumps({"runs": list(args.runs), "escapes": data.escapes,
                          "duration": data.duration, "fit": fit.to_dict(),
                          "rates": table.to_dict()}, sort_keys=True, allow_nan=False,
                         default=lambda v: None))
        return 0
    print(f"runs: {len(args.runs)}, {data.escapes} escapes over {data.duration:.6g} time "
          f"units, {data.n_compartments} compartments")
    print(format_fit(fit))
    print(format_table(table))
    return 0


def format_fit(fit: Any) -> str:
    """The fitted parameters, one per line, with their bootstrap errors."""
    lines = ["fit (maximum likelihood of every escape; errors: bootstrap over "
             f"{fit.bootstrap} resamples of time blocks):"]
    names = [("A", "energy input of F"), ("R", "weight of the big discs in F"),
             ("k0", "rate unit, per time unit"), ("beta", "s = beta sigma"),
             ("lam_sim", "segregation relaxation, per time unit"),
             ("lam", "the model's lam (lam_sim / k0)")]
    for key, what in names:
        value = getattr(fit, key)
        if not fit.segregation and key in ("beta", "lam_sim", "lam"):
            continue
        error = fit.errors.get(key, math.nan)
        err = f" +- {error:.3g}" if math.isfinite(error) else ""
        lines.append(f"  {key:8s} = {value:.5g}{err}   ({what})")
    rel = fit.relaxation
    if rel and math.isfinite(rel.get("slope", math.nan)):
        lines.append(f"  segregation index against the relaxed n m: sigma = "
                     f"{rel['offset']:.3g} + {rel['slope']:.3g} s (r2 = {rel['r2']:.2f}; the "
                     f"model: 0 + {1 / fit.beta if fit.beta else math.inf:.3g} s)")
    lines += [f"  note: {n}" for n in fit.notes]
    return "\n".join(lines)


def format_table(table: Any, min_escapes: int = 1) -> str:
    """The measured rates by species and ``(n, m)`` bin (``sigma`` pooled or its
    first bin), bins with an escape only."""
    lines = ["escape rate per disc (per time unit) by the compartment's fractions:"]
    header = f"  {'species':8s} {'n':>11s} {'m':>11s} {'rate':>10s} {'error':>9s} {'escapes':>8s}"
    lines.append(header)
    edges = table.n_edges
    for s, name in enumerate(table.species_names):
        for i in range(edges.size - 1):
            for j in range(edges.size - 1):
                for k in range(table.rate.shape[3]):
                    if table.escapes[s, i, j, k] < min_escapes:
                        continue
                    lines.append(
                        f"  {name[:8]:8s} {edges[i]:5.3f}-{edges[i + 1]:5.3f} "
                        f"{edges[j]:5.3f}-{edges[j + 1]:5.3f} "
                        f"{table.rate[s, i, j, k]:10.4g} {table.error[s, i, j, k]:9.3g} "
                        f"{int(table.escapes[s, i, j, k]):8d}")
    return "\n".join(lines)


def model_surface(table: Any, fit: Any) -> np.ndarray:
    """The fitted model's rate at each bin's mean state, ``[S, nb, nb, ns]``."""
    from granular_clock.analysis.fluxes import model_rate

    out = np.full(table.rate.shape, np.nan)
    for s in range(min(table.rate.shape[0], 2)):
        sigma = np.nan_to_num(table.mean_sigma[s], nan=0.0)
        out[s] = model_rate(table.mean_n[s], table.mean_m[s], fit.beta * sigma, s,
                            fit.A, fit.R, fit.k0)
    return out
