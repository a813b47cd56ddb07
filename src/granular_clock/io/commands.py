"""Sub-commands ``granular-clock info`` and ``granular-clock export``.

Both call the public functions of ``granular_clock.io``; bad files raise
[`FileFormatError`][granular_clock.errors.FileFormatError], which the command line prints as one
line with exit status 2.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from granular_clock.errors import UserInputError

EXPORT_FORMATS = ("xyz", "gsd")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``info`` and ``export`` to the ``granular-clock`` command."""
    info = subparsers.add_parser(
        "info",
        help="describe a run file",
        description="Print a run file's configuration, completeness, samples, "
        "simulated time and collisions.",
    )
    info.add_argument("run", type=Path, metavar="RUN.h5", help="run file")
    info.add_argument("--json", action="store_true", help="print one JSON object instead")
    info.set_defaults(handler=info_command)

    export = subparsers.add_parser(
        "export",
        help="export a run's snapshots (extended XYZ for ASE/OVITO, GSD for freud/OVITO)",
        description="Write a run's snapshots (or its final state if it has none) "
        "in another format.",
    )
    export.add_argument("run", type=Path, metavar="RUN.h5", help="run file")
    export.add_argument(
        "--format", choices=EXPORT_FORMATS, default="xyz", help="output format (default xyz)"
    )
    export.add_argument(
        "--out", type=Path, default=None, metavar="FILE",
        help="output file (default RUN.xyz or RUN.gsd)",
    )
    export.add_argument(
        "--every", type=int, default=1, metavar="K", help="write one snapshot in K (default 1)"
    )
    export.add_argument("--overwrite", action="store_true",
                        help="replace an existing output file (otherwise refused)")
    export.add_argument("--json", action="store_true",
                        help="print a JSON summary of what was written instead")
    export.set_defaults(handler=export_command)


def run_summary(path: str | Path) -> dict[str, Any]:
    """JSON-able summary of a run file (what ``granular-clock info --json`` prints).

    Keys: ``path``, ``format_version``, ``package_version``, ``created``,
    ``complete``, ``n_samples``, ``t_first``, ``t_last`` (sample times),
    ``final_time``, ``collisions`` (at the end of the run: the writer's
    ``final_collisions`` attribute; for older files, at the last sample; or ``None``),
    ``history`` (list of the file's writers: package version, command line...),
    ``n_snapshots``, ``has_checkpoint``, ``checkpoint_meta``, ``config`` (dict),
    ``box`` (``compartments``, ``boundaries``, ``floor``, and for a vibrating
    floor ``floor_gamma`` = ``a (2 pi f)^2 / g`` and ``floor_shaking`` = ``(2 pi f
    a)^2 / (g sigma1)``).
    """
    from granular_clock.io.runfile import read_root_attrs, read_run

    run = read_run(path)
    t = run.timeseries["t"]
    collisions = run.timeseries.get("collisions")
    return {
        "path": str(run.path),
        "format_version": read_root_attrs(path).get("format_version"),
        "package_version": run.package_version,
        "created": run.attrs.get("created"),
        "complete": run.complete,
        "n_samples": int(len(t)),
        "t_first": float(t[0]) if len(t) else None,
        "t_last": float(t[-1]) if len(t) else None,
        "final_time": float(run.final["t"]),
        "collisions": _final_collisions(run, collisions),
        "n_snapshots": 0 if run.snapshots is None else int(len(run.snapshots["t"])),
        "has_checkpoint": run.checkpoint_meta is not None,
        "checkpoint_meta": run.checkpoint_meta,
        "config": run.config.to_dict(),
        "box": box_summary(run.config),
        "history": run.attrs.get("history", []),
    }


def _final_collisions(run, collisions) -> int | None:
    value = run.attrs.get("final_collisions")
    if value is not None:
        return int(value)
    return int(collisions[-1]) if collisions is not None and len(collisions) else None


def box_summary(config: Any) -> dict[str, Any]:
    """The box of a configuration: compartments, their boundaries, the floor and,
    vibrating, its ``Gamma`` and ``S`` (``floor_gamma``, ``floor_shaking``)."""
    out: dict[str, Any] = {"compartments": config.n_compartments,
                           "boundaries": list(config.boundaries), "floor": config.floor}
    if config.floor == "vibrating":
        out["floor_gamma"] = config.floor_gamma
        out["floor_shaking"] = config.floor_shaking
    return out


def json_safe(value: Any) -> Any:
    """``value`` with every float that is not finite (NaN, infinities) replaced
    by ``None``, so that ``json.dumps(..., allow_nan=False)`` writes strict JSON
    (``null``, never the ``NaN`` token that JSON does not have)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: json_safe(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(item) for item in value]
    return value


def print_json(value: Any) -> None:
    """Print ``value`` as strict JSON (`json_safe`), indented, keys sorted."""
    print(json.dumps(json_safe(value), indent=2, sort_keys=True, allow_nan=False))


def history_line(entry: Mapping[str, Any]) -> str:
    """One entry of a run file's history as ``info`` prints it: a writer
    (``start``, ``resume``, ``fork``: when, package version, command line) or a
    change made to the running simulation (``change``: at which ``t`` and
    collision count, what was set to what, by whom)."""
    if entry.get("action") == "change":
        rest = {k: v for k, v in entry.items()
                if k not in ("action", "t", "collisions", "set", "value", "by")}
        what = (f"change {entry['set']} = {_format_value(entry.get('value'))}"
                if "set" in entry else "change")
        if rest:
            what += " " + ", ".join(f"{k} = {_format_value(v)}" for k, v in rest.items())
        at = (f"t = {_format_number(_as_float(entry.get('t')))} "
              f"({entry.get('collisions', '?')} collisions)")
        by = f" by {entry['by']}" if entry.get("by") else ""
        return f"{at}: {what}{by}"
    return (f"{entry.get('started') or '?'} {entry.get('action', '?')} "
            f"(granular_clock {entry.get('package_version') or '?'}): "
            f"{entry.get('command') or '?'}")


def _as_float(value: Any) -> float | None:
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) \
        else None


def _format_value(value: Any) -> str:
    if isinstance(value, float):
        return _format_number(value)
    return json.dumps(value) if not isinstance(value, str) else value


def _format_number(value: float | None) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.10g}"


def info_command(args: argparse.Namespace) -> int:
    """Handler of ``granular-clock info``."""
    from granular_clock.config import SimulationConfig

    summary = run_summary(args.run)
    if args.json:
        print_json(summary)
        return 0
    config = SimulationConfig.from_dict(summary["config"])
    stop = []
    if config.duration is not None:
        stop.append(f"duration {config.duration:g}")
    if config.collisions is not None:
        stop.append(f"{config.collisions} collisions")
    lines = [
        f"run file        {summary['path']}",
        f"written by      granular_clock {summary['package_version']} "
        f"(format {summary['format_version']}, {summary['created']})",
        f"complete        {'yes' if summary['complete'] else 'no'} (stop at {' or '.join(stop)})"
        + (", has a checkpoint" if summary["has_checkpoint"] else ""),
        f"samples         {summary['n_samples']} "
        f"(t = {_format_number(summary['t_first'])} .. {_format_number(summary['t_last'])})",
        f"simulated time  {_format_number(summary['final_time'])}",
        "collisions      " + ("-" if summary["collisions"] is None else str(summary["collisions"])),
        f"snapshots       {summary['n_snapshots']}",
        f"compartments    {config.n_compartments} (boundaries at x = "
        f"{', '.join(f'{b:g}' for b in config.boundaries) or '-'})",
    ]
    if config.floor == "vibrating":
        lines.append(f"vibrating floor Gamma = a (2 pi f)^2 / g = {config.floor_gamma:.6g}, "
                     f"S = (2 pi f a)^2 / (g sigma1) = {config.floor_shaking:.6g}")
    for k, entry in enumerate(summary["history"]):
        label = "history" if k == 0 else ""
        lines.append(f"{label:<16}{history_line(entry)}")
    lines.append("config:")
    lines.extend("  " + line if line else "" for line in config.to_toml().splitlines())
    print("\n".join(lines))
    return 0


def export_command(args: argparse.Namespace) -> int:
    """Handler of ``granular-clock export``.

    ``--json`` prints one object: ``path`` (the file written), ``format``,
    ``run`` (the run file), ``frames``, ``discs``, ``every``, ``t_first`` and
    ``t_last`` (simulated times of the first and last frame written),
    ``from_snapshots`` (false when the run had none and the final state was
    written) and ``bytes`` (size of the file written).
    """
    from granular_clock.io.frames import xyz_frames
    from granular_clock.io.gsdfile import write_gsd
    from granular_clock.io.runfile import read_run
    from granular_clock.io.xyz import write_xyz

    if args.every < 1:
        raise UserInputError(f"--every must be a positive integer, got {args.every}")
    from granular_clock.io.preflight import check_output

    out = args.out if args.out is not None else args.run.with_suffix(f".{args.format}")
    if out.exists() and args.run.exists() and out.resolve() == args.run.resolve():
        raise UserInputError(f"--out {str(out)!r} would overwrite the run file")
    check_output(out, overwrite=args.overwrite)
    run = read_run(args.run)
    writer = write_gsd if args.format == "gsd" else write_xyz
    try:
        frames = writer(run, out, every=args.every)
    except OSError as exc:
        raise UserInputError(f"cannot write {str(out)!r}: {exc.strerror or exc}") from exc
    if args.json:
        times = [t for t, _, _ in xyz_frames(run, every=args.every)]
        print_json({
            "path": str(out), "format": args.format, "run": str(args.run), "frames": frames,
            "discs": run.config.n_discs, "every": args.every,
            "t_first": times[0], "t_last": times[-1],
            "from_snapshots": run.snapshots is not None and len(run.snapshots["t"]) > 0,
            "bytes": out.stat().st_size,
        })
        return 0
    print(f"wrote {frames} frame(s) of {run.config.n_discs} discs to {out}")
    return 0
