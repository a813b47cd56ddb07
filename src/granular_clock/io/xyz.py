"""Extended-XYZ export of a run's snapshots, read by ASE and OVITO.

One frame per snapshot (or the final state if the run has no snapshots); the
comment line (one line in the file, wrapped here) holds the cell, the columns
and the walls::

    600
    Lattice="200.0 0 0 0 185.0 0 0 0 1" \\
        Properties=type:S:1:pos:R:3:velo:R:3:momenta:R:3:masses:R:1:radius:R:1 \\
        Time=5.0 pbc="F F F" dimensions=2 floor=thermal floor_y=0.0 \\
        partitions="100.0 0.0 92.5"
    small 12.5 0.5 0 0.31 -1.2 0 0.31 -1.2 0 1.0 0.5
    ...

Decisions, made for the two readers:

- The species name is the column ``type``, not ``species``: ASE reads a
  ``species`` column as chemical symbols (``KeyError: 'Small'``), while OVITO maps
  ``type`` to its named particle types (and ASE keeps it as
  ``atoms.arrays["type"]``; its symbols are ``X``).
- Velocities twice: ``velo`` is OVITO's velocity column, ``momenta`` and
  ``masses`` are where ASE looks (``atoms.get_velocities()``, ``get_masses()``).
- The discs live in the plane ``z = 0`` of a ``W x H x 1`` cell with its origin
  at ``(0, 0, 0)``; ``dimensions=2`` says it is 2-D (the format has no standard
  key for that: ASE puts it in ``atoms.info``, OVITO in its global attributes
  and still builds a 3-D cell; the GSD export is 2-D for OVITO).
- The walls: ``partitions`` lists the partition segments as ``x bottom top``
  triples (absent without partitions), ``floor`` is the floor kind and
  ``floor_y`` its height at the frame's time (``a sin(2 pi f t)`` for the
  vibrating plate, else 0).

``radius`` is half the diameter.  Units as everywhere: lengths in ``sigma1``,
velocities in ``sqrt(g sigma1)``, masses in ``m``, momenta in ``m sqrt(g
sigma1)``, ``Time`` in ``sqrt(sigma1/g)``.  Numbers are written with all their
digits (``repr``), so they read back exactly.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from granular_clock.io.atomic import atomic_write
from granular_clock.io.frames import floor_height, partition_table, xyz_frames
from granular_clock.io.runfile import RunData

PROPERTIES = "type:S:1:pos:R:3:velo:R:3:momenta:R:3:masses:R:1:radius:R:1"


def _species_label(name: str) -> str:
    # The format splits columns on whitespace, so a name may not contain any.
    return re.sub(r"\s+", "_", name.strip()) or "_"


def write_xyz(run: RunData, path: str | Path, *, every: int = 1) -> int:
    """Write a run's snapshots (or its final state) as an extended-XYZ file.

    Parameters
    ----------
    run : RunData
        A run read with [`granular_clock.io.read_run`][granular_clock.io.runfile.read_run].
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
    mass = np.asarray(run.final["mass"], dtype=np.float64)
    lattice = f'Lattice="{config.W!r} 0 0 0 {config.H!r} 0 0 0 1"'
    walls = f"floor={config.floor}"
    segments = partition_table(config)
    partitions = (' partitions="' + " ".join(repr(v) for v in segments.ravel().tolist()) + '"'
                  if len(segments) else "")
    n = len(species)
    with atomic_write(path) as tmp, open(tmp, "w", encoding="utf-8") as out:
        for t, position, velocity in frames:
            out.write(f"{n}\n")
            out.write(f'{lattice} Properties={PROPERTIES} Time={t!r} pbc="F F F" dimensions=2 '
                      f"{walls} floor_y={floor_height(config, t)!r}{partitions}\n")
            momenta = velocity * mass[:, None]
            rows = [
                f"{label} {x!r} {y!r} 0 {vx!r} {vy!r} 0 {px!r} {py!r} 0 {m!r} {r!r}\n"
                for label, (x, y), (vx, vy), (px, py), m, r in zip(
                    species, position.tolist(), velocity.tolist(), momenta.tolist(),
                    mass.tolist(), radius.tolist(), strict=True
                )
            ]
            out.writelines(rows)
    return len(frames)
