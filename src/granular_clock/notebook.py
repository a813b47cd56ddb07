"""HTML views for notebooks: what ``_repr_html_`` of a configuration and a run shows.

[`config_html`][granular_clock.notebook.config_html] renders a
[`SimulationConfig`][granular_clock.config.SimulationConfig] (its scalar fields, the species and the
partition segments as tables); [`run_html`][granular_clock.notebook.run_html] a run (a
[`RunData`][granular_clock.io.runfile.RunData] read from a file or a
[`RunResult`][granular_clock.md.run.RunResult]): file, completeness, samples, simulated time,
collisions, snapshots, then its configuration. Every value is HTML-escaped.
"""

from __future__ import annotations

import html
from typing import Any

_STYLE = "border-collapse:collapse;text-align:left"


def _table(rows: list[tuple[str, Any]], caption: str | None = None) -> str:
    head = f"<caption style='text-align:left'><b>{html.escape(caption)}</b></caption>" \
        if caption else ""
    body = "".join(
        f"<tr><th style='padding:0 1em 0 0'>{html.escape(str(key))}</th>"
        f"<td>{html.escape(str(value))}</td></tr>"
        for key, value in rows
    )
    return f"<table style='{_STYLE}'>{head}{body}</table>"


def _grid(records: list[dict[str, Any]], caption: str) -> str:
    if not records:
        return ""
    keys = list(records[0])
    head = "".join(f"<th style='padding:0 1em 0 0'>{html.escape(k)}</th>" for k in keys)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(str(r[k]))}</td>" for k in keys) + "</tr>"
        for r in records
    )
    return (f"<table style='{_STYLE}'><caption style='text-align:left'><b>"
            f"{html.escape(caption)}</b></caption><tr>{head}</tr>{body}</table>")


def config_html(config: Any) -> str:
    """HTML of a [`SimulationConfig`][granular_clock.config.SimulationConfig].

    Parameters
    ----------
    config : SimulationConfig

    Returns
    -------
    str
        A ``<div>`` with a table of the set scalar fields (``None`` ones left
        out), one of the species and one of the partition segments.
    """
    data = config.to_dict()
    scalars = [(k, v) for k, v in data.items()
               if k not in ("species", "partitions") and v is not None]
    scalars.append(("discs", config.n_discs))
    scalars.append(("compartments", config.n_compartments))
    partitions = [{"x": p.x, "bottom": p.bottom, "top": p.top} for p in config.layout]
    return ("<div><b>SimulationConfig</b>" + _table(scalars)
            + _grid([dict(s) for s in data["species"]], "species")
            + _grid(partitions, "partitions") + "</div>")


def run_html(run: Any) -> str:
    """HTML of a run: a [`RunData`][granular_clock.io.runfile.RunData] or a ``RunResult``.

    Parameters
    ----------
    run : RunData or RunResult

    Returns
    -------
    str
        A ``<div>`` with the file, completeness, number of samples, simulated
        time, collisions and snapshots, then [`config_html`][granular_clock.notebook.config_html] of
        its configuration.
    """
    ts = run.timeseries
    t = ts["t"]
    collisions = getattr(run, "collisions", None)
    if not isinstance(collisions, int):
        collisions = getattr(run, "attrs", {}).get("final_collisions")
    if collisions is None and "collisions" in ts and len(ts["collisions"]):
        collisions = int(ts["collisions"][-1])
    complete = getattr(run, "complete", None)
    rows: list[tuple[str, Any]] = [
        ("file", getattr(run, "path", None) or "-"),
        ("complete", "yes" if complete or complete is None else "no"),
        ("samples", f"{len(t)} (t = {float(t[0]):g} .. {float(t[-1]):g})" if len(t) else 0),
        ("simulated time", f"{float(run.final['t']):g}"),
        ("collisions", "-" if collisions is None else f"{int(collisions):,}"),
        ("snapshots", 0 if run.snapshots is None else len(run.snapshots["t"])),
        ("species", ", ".join(s.name for s in run.config.species)),
    ]
    if getattr(run, "stopped_by", None):
        rows.append(("stopped by", run.stopped_by))
    name = type(run).__name__
    return f"<div><b>{html.escape(name)}</b>{_table(rows)}{config_html(run.config)}</div>"
