"""The frames and walls the exports ([`xyz`][granular_clock.io.xyz],
[`gsdfile`][granular_clock.io.gsdfile]) write, taken from a
[`RunData`][granular_clock.io.runfile.RunData]."""

from __future__ import annotations

import math

import numpy as np

from granular_clock.errors import FileFormatError
from granular_clock.io.runfile import RunData


def xyz_frames(run: RunData, *, every: int = 1) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """The frames [`write_xyz`][granular_clock.io.xyz.write_xyz] writes:
    ``(t, positions [N, 2], velocities [N, 2])``.

    Parameters
    ----------
    run : RunData
        A run read with [`granular_clock.io.read_run`][granular_clock.io.runfile.read_run].
    every : int
        Keep one snapshot in ``every`` (the first is always kept), >= 1.

    Raises
    ------
    FileFormatError
        If the run has no snapshot and no state (a run file whose writer was
        stopped before its first checkpoint: its final state is NaN until then),
        so there is nothing to export.
    """
    if isinstance(every, bool) or not isinstance(every, int | np.integer) or every < 1:
        raise ValueError(f"every must be a positive integer, got {every!r}")
    if run.snapshots is not None and len(run.snapshots["t"]) > 0:
        s = run.snapshots
        return [
            (
                float(s["t"][k]),
                np.column_stack((s["x"][k], s["y"][k])),
                np.column_stack((s["vx"][k], s["vy"][k])),
            )
            for k in range(0, len(s["t"]), every)
        ]
    f = run.final
    if not (np.isfinite(f["t"]) and all(np.isfinite(f[k]).all() for k in ("x", "y", "vx", "vy"))):
        raise FileFormatError(
            f"run file '{run.path}' has nothing to export: no snapshot and no committed "
            "state (its writer was stopped before its first checkpoint)")
    return [
        (
            float(f["t"]),
            np.column_stack((f["x"], f["y"])),
            np.column_stack((f["vx"], f["vy"])),
        )
    ]


def floor_height(config, t: float) -> float:
    """Height of the floor at time ``t``: ``a sin(2 pi f t)`` for a vibrating plate, else 0."""
    if config.floor != "vibrating":
        return 0.0
    return float(config.floor_amplitude) * math.sin(2 * math.pi * float(config.floor_frequency)
                                                    * t)


def partition_table(config) -> np.ndarray:
    """The partition segments as a ``[P, 3]`` float64 array of rows ``(x, bottom, top)``."""
    return np.array([(p.x, p.bottom, p.top) for p in config.layout],
                    dtype=np.float64).reshape(-1, 3)
