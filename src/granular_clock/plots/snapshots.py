"""Snapshots of the box: walls, partition, discs to scale (paper, Fig. 1).

[`plot_snapshot`][granular_clock.plots.snapshots.plot_snapshot] draws one configuration;
[`plot_fig1`][granular_clock.plots.snapshots.plot_fig1] the paper's four panels of one run (the Fig.
1a start and three moments of the first oscillation), chosen from the run's ``n_left`` series by
[`fig1_times`][granular_clock.plots.snapshots.fig1_times].

Discs are drawn as an ``EllipseCollection`` per species in data units, so a disc of diameter
``sigma`` covers ``sigma`` on both axes whatever the figure size (the axes have an equal aspect
ratio). Lengths are in ``sigma1`` (small-disc diameters).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granular_clock.config import SimulationConfig
from granular_clock.errors import UserInputError

#: Face colours of the species, indexed by species number (small, big, ...).
SPECIES_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd")
#: Colour of the walls and of the partition.
WALL_COLOR = "0.15"
#: Colour of the thermal floor.
FLOOR_COLOR = "#d62728"
#: ``gid`` of the artists, so that tests and callers can find them.
GID_PARTITION = "partition"
GID_CORNER = "partition-corner"
GID_WALLS = "walls"
GID_FLOOR = "floor"
GID_DISCS = "discs-{}"


def species_color(index: int) -> str:
    """Face colour of species ``index``."""
    return SPECIES_COLORS[index % len(SPECIES_COLORS)]


def species_label(config: SimulationConfig, index: int) -> str:
    """Legend label of species ``index``: name, count and diameter."""
    s = config.species[index]
    return rf"{s.name} ($N_{index + 1}={s.count}$, $\sigma_{index + 1}={s.diameter:g}$)"


def n_left_of(x: ArrayLike, species: ArrayLike, config: SimulationConfig) -> NDArray[np.float64]:
    """Fraction of each species in box L (the first compartment: centre at ``x <
    W/2`` for the paper's box), shape (S,)."""
    x = np.asarray(x, dtype=float)
    species = np.asarray(species)
    out = np.empty(len(config.species))
    for s in range(len(config.species)):
        mine = species == s
        out[s] = np.mean(x[mine] < config.boundaries[0]) if np.any(mine) else math.nan
    return out


def draw_box(ax: Any, config: SimulationConfig, t: float | None = None) -> None:
    """Draw the walls, the floor and every partition segment with its corners.

    Parameters
    ----------
    ax : matplotlib Axes
    config : SimulationConfig
        Supplies ``W``, ``H``, the partition segments and the floor.
    t : float, optional
        Time of the picture: a vibrating floor is drawn where it is then, at
        ``a sin(2 pi f t)`` (at its mean height 0 without ``t``).
    """
    W, H = config.W, config.H
    ax.plot([0, 0, W, W], [0, H, H, 0], color=WALL_COLOR, lw=1.5, gid=GID_WALLS,
            solid_joinstyle="miter", zorder=3)
    floor_y = 0.0
    if config.floor == "vibrating" and t is not None:
        floor_y = float(config.floor_amplitude or 0.0) * math.sin(
            2 * math.pi * float(config.floor_frequency or 0.0) * t)
    floor_label = {"thermal": "thermal floor", "vibrating": "vibrating floor"}.get(
        config.floor, "floor")
    ax.plot([0, W], [floor_y, floor_y],
            color=FLOOR_COLOR if config.floor != "elastic" else WALL_COLOR,
            lw=2.5, gid=GID_FLOOR, label=floor_label, zorder=3, solid_capstyle="butt")
    for p in config.layout:
        bottom = min(p.bottom, floor_y) if p.bottom == 0 else p.bottom
        ax.plot([p.x, p.x], [bottom, p.top], color=WALL_COLOR, lw=1.5, gid=GID_PARTITION,
                zorder=3)
        for end in (p.bottom, p.top):
            if 0 < end < H:
                ax.plot([p.x], [end], "o", color=WALL_COLOR, ms=3, gid=GID_CORNER, zorder=3)
    edges = [0.0, *config.boundaries, W]
    names = ["L", "R"] if len(edges) == 3 else [str(k) for k in range(len(edges) - 1)]
    for k, name in enumerate(names):
        ax.text(0.5 * (edges[k] + edges[k + 1]), 0.97 * H, name, ha="center", va="top",
                fontsize=14, color="0.75", fontweight="bold", zorder=1)


def draw_discs(
    ax: Any,
    x: ArrayLike,
    y: ArrayLike,
    diameter: ArrayLike,
    species: ArrayLike,
    config: SimulationConfig,
) -> list[Any]:
    """Add one ``EllipseCollection`` of discs per species, to scale.

    Parameters
    ----------
    ax : matplotlib Axes
    x, y : array_like, shape (N,)
        Centres, in ``sigma1``.
    diameter : array_like, shape (N,)
        Diameters, in ``sigma1``.
    species : array_like of int, shape (N,)
        Species index of each disc.
    config : SimulationConfig
        For the species' names (labels).

    Returns
    -------
    list of EllipseCollection
        One per species (``gid`` ``"discs-<index>"``), in species order.
    """
    from matplotlib.collections import EllipseCollection

    x, y, diameter = (np.asarray(a, dtype=float) for a in (x, y, diameter))
    species = np.asarray(species)
    if not x.shape == y.shape == diameter.shape == species.shape or x.ndim != 1:
        raise UserInputError(
            "x, y, diameter and species must be 1-d arrays of one length, got shapes "
            f"{x.shape}, {y.shape}, {diameter.shape}, {species.shape}"
        )
    collections = []
    for s in range(len(config.species)):
        mine = species == s
        d = diameter[mine]
        collection = EllipseCollection(
            d, d, np.zeros(d.size), units="xy",
            offsets=np.column_stack([x[mine], y[mine]]), offset_transform=ax.transData,
            facecolors=species_color(s), edgecolors="k", linewidths=0.3 if s else 0.15,
            label=species_label(config, s), gid=GID_DISCS.format(s), zorder=2,
        )
        ax.add_collection(collection)
        collections.append(collection)
    return collections


def legend_handles(config: SimulationConfig) -> list[Any]:
    """Legend handles (round markers) for the species of ``config``."""
    from matplotlib.lines import Line2D

    return [
        Line2D([], [], ls="", marker="o", ms=4 + 2 * min(s, 2), markerfacecolor=species_color(s),
               markeredgecolor="k", markeredgewidth=0.5, label=species_label(config, s))
        for s in range(len(config.species))
    ]


def _format_box_axes(ax: Any, config: SimulationConfig, labels: bool = True) -> None:
    pad = 0.01 * max(config.W, config.H)
    ax.set_xlim(-pad, config.W + pad)
    ax.set_ylim(-pad, config.H + pad)
    ax.set_aspect("equal")
    for spine in ax.spines.values():  # the walls are drawn as lines
        spine.set_visible(False)
    if labels:
        ax.set_xlabel(r"$x$ [$\sigma_1$]")
        ax.set_ylabel(r"$y$ [$\sigma_1$]")


def plot_snapshot(
    x: ArrayLike,
    y: ArrayLike,
    diameter: ArrayLike,
    species: ArrayLike,
    config: SimulationConfig,
    ax: Any = None,
    time: float | None = None,
    *,
    legend: bool = True,
    title: str | None = None,
) -> Any:
    """Draw the box and one configuration of discs, to scale.

    Parameters
    ----------
    x, y : array_like, shape (N,)
        Disc centres, in ``sigma1``.
    diameter : array_like, shape (N,)
        Disc diameters, in ``sigma1``.
    species : array_like of int, shape (N,)
        Species index of each disc (0 small, 1 big).
    config : SimulationConfig
        The run's configuration (box, partition, species).
    ax : matplotlib Axes, optional
        Axes to draw on; ``None`` makes a new figure.
    time : float, optional
        Simulated time of the snapshot, shown in the title with ``n_i^L``.
    legend : bool
        Add a legend of the species.
    title : str, optional
        Title; default the time and the fractions in box L.

    Returns
    -------
    matplotlib Axes
    """
    if ax is None:
        import matplotlib.pyplot as plt

        width = 5.0
        _, ax = plt.subplots(figsize=(width, width * config.H / config.W + 0.8),
                             constrained_layout=True)
    draw_box(ax, config, time)
    draw_discs(ax, x, y, diameter, species, config)
    _format_box_axes(ax, config)
    if title is None:
        fractions = n_left_of(x, species, config)
        parts = [rf"$n_{s + 1}^L = {f:.2f}$" for s, f in enumerate(fractions)]
        if time is not None:
            parts.insert(0, rf"$t = {time:.0f}$")
        title = ",  ".join(parts)
    if title:
        ax.set_title(title, fontsize=10)
    if legend:
        ax.legend(handles=legend_handles(config), loc="upper center",
                  bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False, fontsize=8)
    return ax


# ------------------------------------------------------------------------------ Fig. 1


def _first_index(condition: NDArray[np.bool_], start: int = 0) -> int | None:
    hits = np.flatnonzero(condition[start:])
    return int(hits[0]) + start if hits.size else None


def _smooth(values: NDArray[np.float64], width: int) -> NDArray[np.float64]:
    if width <= 1:
        return values
    kernel = np.ones(width) / width
    padded = np.pad(values, (width // 2, width - 1 - width // 2), mode="edge")
    return np.convolve(padded, kernel, mode="valid")


def fig1_times(
    t: ArrayLike,
    n_left: ArrayLike,
    *,
    big_start: float = 0.15,
    smooth: float | None = None,
) -> tuple[float, float, float, float]:
    """The four moments of Fig. 1, from the fractions in box L of a Fig. 1a start.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times.
    n_left : array_like, shape (n, 2)
        Fractions of small (column 0) and big (column 1) discs in box L.
    big_start : float
        Rise of the big discs' fraction in box L, above its initial value, that
        counts as "the transfer of big discs into box L has started".
    smooth : float, optional
        Width (time units) of the moving average applied before the search;
        default 1 % of the record.

    Returns
    -------
    (t_a, t_b, t_c, t_d) : tuple of float
        ``t_a``: the start; ``t_b``: small discs have moved into R (the small
        fraction in L first reaches half-way between its start and its lowest
        value before ``t_c``), big discs still in R; ``t_c``: the big discs'
        fraction in L has risen by ``big_start``; ``t_d``: most big discs are in L
        (maximum of the big fraction after ``t_c``, during the first
        oscillation, i.e. before it falls back below 1/2).
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(n_left, dtype=float)
    if x.ndim != 2 or x.shape[0] != t.size or x.shape[1] < 2 or t.size < 4:
        raise UserInputError(
            f"fig1_times needs t [n >= 4] and n_left [n, 2], got {t.shape} and {x.shape}"
        )
    dt = float(np.median(np.diff(t)))
    width = max(1, int(round((0.01 * (t[-1] - t[0]) if smooth is None else smooth) / dt)))
    small = _smooth(x[:, 0], width)
    big = _smooth(x[:, 1], width)
    i_c = _first_index(big >= big[0] + big_start)
    if i_c is None:  # the big discs never move: segregated, take the largest rise
        i_c = int(np.argmax(big))
    i_c = max(i_c, 2)
    target = 0.5 * (small[0] + small[:i_c].min())
    i_b = _first_index(small <= target) or 1
    i_b = min(max(i_b, 1), i_c - 1)
    i_above = _first_index(big >= 0.5, i_c)
    i_end = None if i_above is None else _first_index(big < 0.5, i_above)
    stop = t.size if i_end is None else i_end
    i_d = i_c + int(np.argmax(big[i_c:stop])) if stop > i_c else t.size - 1
    return float(t[0]), float(t[i_b]), float(t[i_c]), float(t[i_d])


def _run_parts(run: Any) -> tuple[SimulationConfig, dict, dict, dict]:
    """Config, time series, snapshots and final state of a RunResult or RunData."""
    snapshots = getattr(run, "snapshots", None)
    if snapshots is None or len(np.atleast_1d(snapshots["t"])) == 0:
        raise UserInputError(
            "the run has no snapshots: simulate it with a snapshot interval "
            "(config.snapshot_interval, or --snapshot-interval on the command line)"
        )
    return run.config, run.timeseries, snapshots, run.final


def snapshot_indices(
    snapshot_times: ArrayLike, times: Sequence[float], *, distinct: bool = True
) -> list[int]:
    """Index of the snapshot closest to each of ``times`` (in increasing order).

    With ``distinct`` (and enough snapshots) two times never share a snapshot:
    a later time that would repeat the previous index takes the next snapshot.
    """
    st = np.asarray(snapshot_times, dtype=float)
    indices = [int(np.argmin(np.abs(st - float(time)))) for time in times]
    if distinct and st.size >= len(indices):
        for k in range(1, len(indices)):
            if indices[k] <= indices[k - 1] and times[k] >= times[k - 1]:
                indices[k] = min(indices[k - 1] + 1, st.size - len(indices) + k)
    return indices


def plot_fig1(run: Any, times: Sequence[float] | None = None, *, fig: Any = None) -> Any:
    """Paper Fig. 1: four snapshots of one run, (a) the start, (b)-(d) the first cycle.

    Parameters
    ----------
    run : RunResult or RunData
        A run with snapshots (``config.snapshot_interval`` set), started from the
        Fig. 1a state (small discs in box L, big in box R).
    times : sequence of 4 floats, optional
        Times of the panels; the snapshots closest to them are drawn.  Default
        [`fig1_times`][granular_clock.plots.snapshots.fig1_times] of the run's ``n_left``.
    fig : matplotlib Figure, optional
        Figure to draw on; ``None`` makes a new one.

    Returns
    -------
    matplotlib Figure
        With four box axes (``fig.axes[:4]``); ``fig.fig1_times`` holds the times
        of the snapshots drawn.
    """
    import matplotlib.pyplot as plt

    config, ts, snaps, final = _run_parts(run)
    if times is None:
        times = fig1_times(ts["t"], ts["n_left"])
    times = list(times)
    if len(times) != 4:
        raise UserInputError(f"plot_fig1 takes 4 times, got {len(times)}")
    indices = snapshot_indices(snaps["t"], times)
    if fig is None:
        width = 3.3
        fig = plt.figure(figsize=(4 * width, width * config.H / config.W + 1.3),
                         constrained_layout=True)
    axes = fig.subplots(1, 4, sharey=True)
    captions = (
        "initial condition",
        "small discs move into R",
        "big discs start to move into L",
        "most big discs in L",
    )
    for k, (ax, j) in enumerate(zip(axes, indices, strict=True)):
        x, y = snaps["x"][j], snaps["y"][j]
        fractions = n_left_of(x, final["species"], config)
        title = (
            f"({'abcd'[k]}) {captions[k]}\n"
            rf"$t = {float(snaps['t'][j]):.0f}$,  "
            + ",  ".join(rf"$n_{s + 1}^L = {f:.2f}$" for s, f in enumerate(fractions))
        )
        plot_snapshot(x, y, final["diameter"], final["species"], config, ax=ax,
                      legend=False, title=title)
        if k:
            ax.set_ylabel("")
    fig.legend(handles=legend_handles(config), loc="outside lower center", ncol=2,
               frameon=False)
    fig.suptitle(
        rf"Granular clock, $\gamma = {config.gamma:g}$, $\alpha = {config.alpha:g}$, "
        rf"box ${config.W:g} \times {config.H:g}$", fontsize=11,
    )
    fig.fig1_times = [float(snaps["t"][j]) for j in indices]
    return fig
