"""``granular-clock sweep``: a parameter sweep on local processes or a Dask cluster.

Example::

    granular-clock sweep --param gamma --range 0.4 0.7 7 --duration 5000 --out sweep/
    granular-clock sweep --param gamma --values 0.5,0.6 --scheduler tcp://host:8786 --out s/

Writes ``DIR/sweep.csv``, ``DIR/sweep.json`` and ``DIR/bifurcation.png`` and
prints the table (or JSON with ``--json``).  Rerunning the same command resumes
an interrupted sweep.  See ``docs/sweeps.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from granular_clock.errors import UserInputError

#: Columns printed by default (those present in the table).
_SHOWN = ("seed", "status", "regime", "asymmetry_", "oscillation_", "period", "phase_lag_",
          "temperature_ratio_", "collisions", "wall_seconds")


def register(subparsers: Any) -> None:
    """Add the ``sweep`` sub-command."""
    p = subparsers.add_parser(
        "sweep",
        help="parameter sweep: one run per value, in parallel, tabulated",
        description=(
            "Run one simulation per value of a configuration parameter (gamma by default), "
            "each into its own file of --out, on local processes or a Dask cluster "
            "(--scheduler), analyse each run and tabulate regime, amplitudes, period, "
            "phase lag and temperature ratio. Rerun the same command to resume an "
            "interrupted sweep. Writes DIR/sweep.csv, DIR/sweep.json, DIR/bifurcation.png."
        ),
    )
    p.add_argument("--param", default="gamma", metavar="NAME",
                   help="configuration field to sweep (default gamma)")
    group = p.add_mutually_exclusive_group(required=True)
    group.add_argument("--values", metavar="V1,V2,...", help="comma-separated values")
    group.add_argument("--range", nargs=3, metavar=("START", "STOP", "NUM"),
                       help="NUM evenly spaced values from START to STOP (inclusive)")
    p.add_argument("--out", required=True, metavar="DIR", help="sweep folder")
    p.add_argument("--seeds", type=int, default=1, metavar="K",
                   help="independent replicas per value (seeds seed, seed + 1, ... in point "
                   "order); K > 1 adds standard errors, error bars and the onset's interval")
    from granular_clock.md.commands import add_config_arguments

    add_config_arguments(p, per_run=" of each run")
    p.add_argument("--t-min", type=float, default=None, metavar="T",
                   help="start of the stationary part of each run (default: automatic)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="Dask scheduler address (tcp://host:port) or scheduler file (.json)")
    p.add_argument("--workers", type=int, metavar="K",
                   help="local worker processes (default: number of CPUs)")
    p.add_argument("--json", action="store_true", help="print the sweep as one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no table")
    p.add_argument("--format", choices=("png", "pdf", "svg"), default="png",
                   help="format of the figure bifurcation.<format>: png (default), or pdf "
                   "or svg (vector)")
    p.set_defaults(handler=sweep_command, snapshot_interval=None)


def _number(text: str, what: str) -> int | float:
    text = text.strip()
    try:
        return int(text)
    except ValueError:
        pass
    try:
        value = float(text)
    except ValueError as exc:
        raise UserInputError(f"{what}: {text!r} is not a number") from exc
    if not math.isfinite(value):
        raise UserInputError(f"{what}: {text!r} is not a finite number")
    return value


def parse_values(args: argparse.Namespace, base) -> list[Any]:
    """The swept values of ``--values`` or ``--range``, typed like the field."""
    if args.values is not None:
        items = [v for v in args.values.split(",") if v.strip()]
        if not items:
            raise UserInputError(f"--values: no values in {args.values!r}")
        field_value = getattr(base, args.param, None)
        if isinstance(field_value, str):
            return [v.strip() for v in items]
        return [_number(v, "--values") for v in items]
    start, stop, num = args.range
    start, stop = float(_number(start, "--range START")), float(_number(stop, "--range STOP"))
    count = _number(num, "--range NUM")
    if not isinstance(count, int) or count < 1:
        raise UserInputError(f"--range NUM must be a positive integer, got {num!r}")
    import numpy as np

    values = [float(v) for v in np.linspace(start, stop, count)]
    if isinstance(getattr(base, args.param, None), int) and not isinstance(
        getattr(base, args.param, None), bool
    ):
        values = [round(v) for v in values]
    return [round(v, 12) for v in values] if not isinstance(values[0], int) else values


def _format(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def format_table(result) -> str:
    """Text table of a [`SweepResult`][granular_clock.analysis.sweep.SweepResult]."""
    if not result.rows:
        return "(no rows)"
    columns = [result.parameter] + [
        c for c in result.rows[0]
        if c != result.parameter and any(c == s or (s.endswith("_") and c.startswith(s))
                                         for s in _SHOWN)
    ]
    return _text_table([[_format(row.get(c)) for c in columns] for row in result.rows],
                       columns)


def _text_table(cells: list[list[str]], columns: list[str]) -> str:
    """Cells (already formatted) under their column names, right-aligned (pandas)."""
    import pandas as pd

    if not cells:  # pandas would print "Empty DataFrame"
        return "  ".join(columns)
    return str(pd.DataFrame(cells, columns=columns).to_string(index=False))


def format_summary(result) -> str:
    """Means +- standard errors over the replicas, and the onset of the oscillation."""
    rows = result.summary
    names = result.species_names
    columns = ["period"] + [f"oscillation_{n}" for n in names] + [f"asymmetry_{n}"
                                                                  for n in names]
    head = [result.parameter, "n", "regime (agree)"] + columns
    cells = []
    for row in rows:
        cell = [_format(row[result.parameter]), str(row["replicas"]),
                f"{row['regime']} ({row['regime_agreement']:.0%})"]
        for c in columns:
            mean, se = row.get(c), row.get(f"{c}_se")
            cell.append("-" if mean is None else _format(mean) + (
                "" if se is None else " +- " + _format(se)))
        cells.append(cell)
    lines = ["means over replicas +- standard errors:", _text_table(cells, head)]
    for name, onset in result.onset().items():
        if onset["estimate"] is None:
            lines.append(f"onset of the oscillation ({name}): not estimated: {onset['reason']}")
        else:
            ci = onset["ci95"]
            lines.append(f"onset of the oscillation ({name}): {result.parameter}* = "
                         f"{onset['estimate']:.4g}" + (f", 95 % interval [{ci[0]:.4g}, "
                                                     f"{ci[1]:.4g}]" if ci else ""))
    freezing = result.freezing()
    if freezing and freezing.get("estimate") is not None:
        ci = freezing["ci95"]
        lines.append(f"freezing into an asymmetric state: {result.parameter}** = "
                     f"{freezing['estimate']:.4g}" + (f", 95 % interval [{ci[0]:.4g}, "
                                                     f"{ci[1]:.4g}]" if ci else ""))
    elif freezing:
        lines.append(f"freezing into an asymmetric state: not estimated: {freezing['reason']}")
    return "\n".join(lines)


def sweep_command(args: argparse.Namespace) -> int:
    from granular_clock.analysis.sweep import run_sweep, sweepable_parameters
    from granular_clock.md.commands import config_from_args

    if args.param not in sweepable_parameters():
        raise UserInputError(
            f"--param {args.param!r}: must be one of {', '.join(sweepable_parameters())}"
        )
    if args.workers is not None and args.workers < 1:
        raise UserInputError(f"--workers must be a positive integer, got {args.workers}")
    if args.seeds < 1:
        raise UserInputError(f"--seeds must be a positive integer, got {args.seeds}")
    base = config_from_args(args)
    values = [v for v in parse_values(args, base) for _ in range(args.seeds)]
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UserInputError(f"--out {str(out)!r} exists and is not a folder")
    analyze_kwargs = {"t_min": args.t_min} if args.t_min is not None else None
    from granular_clock.analysis.sweep import SweepInterrupted

    if not args.quiet:
        from granular_clock.md.warmup import notice_if_cold

        notice_if_cold(sys.stderr)
    try:
        result = run_sweep(
            base, args.param, values, out_dir=out, scheduler=args.scheduler,
            max_workers=args.workers, progress=not args.quiet, analyze_kwargs=analyze_kwargs,
        )
    except SweepInterrupted as exc:
        print(f"granular-clock: {exc}; the points in progress saved checkpoints; rerun the "
              "same command to resume", file=sys.stderr)
        return 128 + int(exc.signum)
    result.to_csv(out / "sweep.csv")
    replicas = args.seeds > 1
    if replicas:
        import pandas as pd

        pd.DataFrame(result.summary).to_csv(out / "sweep_summary.csv", index=False)
    import matplotlib.pyplot as plt

    ax = result.plot()
    figure = out / f"bifurcation.{args.format}"
    ax.figure.savefig(figure, dpi=120)
    plt.close(ax.figure)
    if args.json:
        print(json.dumps(result.to_dict(), allow_nan=False))
    elif not args.quiet:
        print(format_table(result))
        if replicas:
            print(format_summary(result))
        print(f"wrote {out / 'sweep.csv'}, {out / 'sweep.json'}, {figure}"
              + (f", {out / 'sweep_summary.csv'}" if replicas else ""))
    return 0
