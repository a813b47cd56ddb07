"""Extended-XYZ export of a run's snapshots, readable by OVITO and ASE.

One frame per snapshot (or the final state if the run has no snapshots); the
comment line (one line in the file, wrapped here) holds the cell and the columns::

    600
    Lattice="200.0 0 0 0 185.0 0 0 0 1" Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1 \\
        Time=5.0 pbc="F F F"
    small 12.5 0.5 0 0.31 -1.2 0 0.5
    ...

The discs live in the plane ``z = 0`` of a ``W x H x 1`` cell with its origin at
``(0, 0, 0)``; ``radius`` is half the diameter.  Units as everywhere: lengths in
``sigma1``, velocities in ``sqrt(g sigma1)``, ``Time`` in ``sqrt(sigma1/g)``.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from granular_clock.io.atomic import atomic_write
from granular_clock.io.runfile import RunData

PROPERTIES = "species:S:1:pos:R:3:velo:R:3:radius:R:1"


def _species_label(name: str) -> str:
    # The format splits columns on whitespace, so a name may not contain any.
    return re.sub(r"\s+", "_", name.strip()) or "_"


def xyz_frames(run: RunData, *, every: int = 1) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """The frames :func:`write_xyz` writes: ``(t, positions [N, 2], velocities [N, 2])``.

    Parameters
    ----------
    run : RunData
        A run read with :func:`granular_clock.io.read_run`.
    every : int
        Keep one snapshot in ``every`` (the first is always kept), >= 1.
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
    return [
        (
            float(f["t"]),
            np.column_stack((f["x"], f["y"])),
            np.column_stack((f["vx"], f["vy"])),
        )
    ]


def write_xyz(run: RunData, path: str | Path, *, every: int = 1) -> int:
    """Write a run's snapshots (or its final state) as an extended-XYZ file.

    Parameters
    ----------
    run : RunData
        A run read with :func:`granular_clock.io.read_run`.
    path : str or Path
        Output file (replaced atomically if it exists).
    every : int
        Write one snapshot in ``every``, >= 1.

    Returns
    -------
    int
        Number of frames written.

    Raises
    ------
    ValueError
        If ``every`` is not a positive integer.
    OSError
        If the file cannot be written.
    """
    frames = xyz_frames(run, every=every)
    config = run.config
    labels = np.array([_species_label(name) for name in run.species_names], dtype=object)
    species = labels[np.asarray(run.final["species"], dtype=np.intp)]
    radius = np.asarray(run.final["diameter"], dtype=np.float64) / 2
    lattice = f'Lattice="{config.W!r} 0 0 0 {config.H!r} 0 0 0 1"'
    n = len(species)
    with atomic_write(path) as tmp, open(tmp, "w", encoding="utf-8") as out:
        for t, position, velocity in frames:
            out.write(f"{n}\n")
            out.write(f'{lattice} Properties={PROPERTIES} Time={t!r} pbc="F F F"\n')
            rows = [
                f"{label} {x!r} {y!r} 0 {vx!r} {vy!r} 0 {r!r}\n"
                for label, (x, y), (vx, vy), r in zip(
                    species, position.tolist(), velocity.tolist(), radius.tolist(), strict=True
                )
            ]
            out.writelines(rows)
    return len(frames)
