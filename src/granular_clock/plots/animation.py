"""Animation of a run's snapshots: the box with both species and ``n_i^L(t)``.

[`animate_run`][granular_clock.plots.animation.animate_run] writes a GIF (matplotlib's Pillow
writer, always available) or an MP4 (ffmpeg, only when ``ffmpeg`` is on the ``PATH``). Each frame
shows the box with the discs to scale (as
[`plot_snapshot`][granular_clock.plots.snapshots.plot_snapshot]), a time label with the fractions in
box L, and below it the run's ``n_i^L(t)`` with a cursor at the frame's time.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from granular_clock.errors import UserInputError
from granular_clock.plots.snapshots import (
    GID_FLOOR,
    _format_box_axes,
    _run_parts,
    draw_box,
    draw_discs,
    n_left_of,
    species_color,
)

#: File suffixes [`animate_run`][granular_clock.plots.animation.animate_run] can write.
FORMATS = (".gif", ".mp4")


def frame_indices(n_snapshots: int, every: int = 1, max_frames: int | None = None) -> np.ndarray:
    """Snapshot indices drawn: every ``every``-th, at most ``max_frames`` of them.

    Parameters
    ----------
    n_snapshots : int
        Snapshots in the run.
    every : int
        Keep one snapshot in ``every``, >= 1.
    max_frames : int, optional
        If more frames remain, thin them further (evenly) to this many.

    Returns
    -------
    ndarray of int
    """
    if isinstance(every, bool) or int(every) != every or every < 1:
        raise UserInputError(f"every must be an integer >= 1, got {every!r}")
    indices = np.arange(0, n_snapshots, int(every))
    if max_frames is not None and indices.size > max_frames:
        if max_frames < 1:
            raise UserInputError(f"max_frames must be >= 1, got {max_frames!r}")
        indices = indices[np.linspace(0, indices.size - 1, max_frames).round().astype(int)]
    return indices


def animate_run(
    run: Any,
    path: str | Path,
    fps: float = 10.0,
    every: int = 1,
    *,
    max_frames: int | None = None,
    dpi: float = 80.0,
    progress: bool = False,
) -> Path:
    """Write an animation of the run's snapshots.

    Parameters
    ----------
    run : RunResult or RunData
        A run with snapshots (``config.snapshot_interval`` set).
    path : path
        Output file, ``.gif`` (Pillow) or ``.mp4`` (needs ``ffmpeg``).
    fps : float
        Frames per second, > 0.
    every : int
        Use every ``every``-th snapshot, >= 1.
    max_frames : int, optional
        Cap on the number of frames (thinned evenly after ``every``).
    dpi : float
        Resolution of the frames.
    progress : bool
        Show a tqdm bar over the frames.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    UserInputError
        If the run has no snapshots, the format is unknown, MP4 is asked for
        without ffmpeg, or ``fps``/``every`` are invalid.
    """
    import matplotlib.pyplot as plt
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter

    config, ts, snaps, final = _run_parts(run)
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise UserInputError(f"animation file must end in one of {FORMATS}, got {str(path)!r}")
    if not (isinstance(fps, int | float) and not isinstance(fps, bool) and fps > 0):
        raise UserInputError(f"fps must be a positive number, got {fps!r}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise UserInputError("writing MP4 needs ffmpeg on the PATH; write a .gif instead")
    if not path.parent.exists():
        raise UserInputError(f"output folder {str(path.parent)!r} does not exist")
    frames = frame_indices(len(snaps["t"]), every, max_frames)
    species = np.asarray(final["species"])
    diameter = np.asarray(final["diameter"])
    names = [s.name for s in config.species]

    width = 5.0
    box_height = width * config.H / config.W
    fig = plt.figure(figsize=(width, box_height + 1.9), dpi=dpi)
    grid = fig.add_gridspec(2, 1, height_ratios=[box_height, 1.2], hspace=0.1,
                            left=0.13, right=0.97, top=0.95, bottom=0.1)
    ax_box = fig.add_subplot(grid[0])
    ax_n = fig.add_subplot(grid[1])

    first = frames[0]
    draw_box(ax_box, config, float(snaps["t"][first]))
    # a vibrating floor moves from frame to frame
    floor_line = next(line for line in ax_box.lines if line.get_gid() == GID_FLOOR)
    collections = draw_discs(ax_box, snaps["x"][first], snaps["y"][first], diameter, species,
                             config)
    _format_box_axes(ax_box, config, labels=False)
    ax_box.set_xticks([])
    ax_box.set_yticks([])
    label = ax_box.set_title("", fontsize=9, family="monospace")

    t_series = np.asarray(ts["t"])
    n_series = np.asarray(ts["n_left"])
    for s, name in enumerate(names):
        ax_n.plot(t_series, n_series[:, s], color=species_color(s), lw=0.9,
                  label=rf"$n_{s + 1}^L$ ({name}, $\sigma_{s + 1} = "
                        rf"{config.species[s].diameter:g}$)")
    ax_n.axhline(0.5, color="0.6", lw=0.6, ls=":")
    cursor = ax_n.axvline(float(snaps["t"][first]), color="k", lw=0.8)
    ax_n.set_xlim(0, max(float(t_series[-1]) if t_series.size else 0.0,
                         float(snaps["t"][-1]), 1e-9))
    ax_n.set_ylim(-0.02, 1.02)
    ax_n.set_xlabel(r"time $t$ [$\sqrt{\sigma_1/g}$]", fontsize=8)
    ax_n.set_ylabel(r"$n_i^L$", fontsize=8)
    ax_n.tick_params(labelsize=7)
    ax_n.legend(loc="upper right", fontsize=6, ncol=2, framealpha=0.85, borderpad=0.3)

    def update(k: int) -> list[Any]:
        j = frames[k]
        x, y = snaps["x"][j], snaps["y"][j]
        for s, collection in enumerate(collections):
            mine = species == s
            collection.set_offsets(np.column_stack([x[mine], y[mine]]))
        fractions = n_left_of(x, species, config)
        text = f"t = {float(snaps['t'][j]):6.0f}   " + "   ".join(
            f"n{s + 1}^L = {f:.2f}" for s, f in enumerate(fractions)
        )
        label.set_text(text)
        cursor.set_xdata([float(snaps["t"][j])] * 2)
        if config.floor == "vibrating":
            level = float(config.floor_amplitude or 0.0) * math.sin(
                2 * math.pi * float(config.floor_frequency or 0.0) * float(snaps["t"][j]))
            floor_line.set_ydata([level, level])
        return [*collections, label, cursor, floor_line]

    animation = FuncAnimation(fig, update, frames=len(frames), blit=False)
    # matplotlib's writers take a float frame rate, whatever their stubs say
    writer = (PillowWriter(fps=fps) if suffix == ".gif"  # type: ignore[arg-type]
              else FFMpegWriter(fps=fps))  # type: ignore[arg-type]
    bar = None
    callback = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(frames), unit="frame")

        def callback(i: int, n: int) -> None:
            bar.update(1)

    try:
        animation.save(path, writer=writer, dpi=dpi, progress_callback=callback)
    finally:
        if bar is not None:
            bar.close()
        plt.close(fig)
    return path
