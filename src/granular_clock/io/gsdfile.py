"""GSD export of a run's snapshots (the HOOMD-blue schema), read by gsd, freud and OVITO.

One frame per snapshot (or the final state if the run has no snapshots), in the
``hoomd`` schema of the ``gsd`` package:

- ``configuration/dimensions = 2`` and ``configuration/box = [W, H, 0, 0, 0, 0]``.
  HOOMD boxes are centred on the origin, so a disc at ``(x, y)`` of the run is
  stored at ``(x - W/2, y - H/2, 0)``; add ``W/2`` and ``H/2`` back to get the run's
  coordinates.  The box is not periodic (the run has walls), which the schema
  cannot say; freud's neighbour queries need a periodic box, so give freud a
  box twice as large, ``freud.box.Box(2 * W, 2 * H, is2D=True)``: periodic images
  are then at least ``W`` away. A g(r) from freud's ``RDF`` in that box must then be multiplied by
  ``W H / (2W 2H) = 1/4`` (freud divides by the density of the box it is given; ``docs/files.md``
  shows how).
- ``particles/types`` = the species names, ``typeid`` the species of each disc,
  ``diameter``, ``mass``, ``velocity`` (``(vx, vy, 0)``); positions and velocities
  are float32 as the schema has them (a relative rounding of about 6e-8).
- ``configuration/step`` is the index of the snapshot in the run (GSD steps are
  integers); the simulated time of a frame is ``log/granular_clock/t``.
- The box's walls have no place in the schema, so they go in the frame's log
  (OVITO shows log entries as global attributes):
  ``log/granular_clock/partitions`` ``[P, 3]`` float64 rows ``(x, bottom, top)``
  in run coordinates (the partition segments; absent if the box has none),
  ``log/granular_clock/floor_y`` (height of the floor at the frame's time: ``0``
  for the thermal and elastic floors, ``a sin(2 pi f t)`` for the vibrating
  plate), and
  ``log/granular_clock/offset`` = ``[W/2, H/2]``, the shift applied to positions.

Units as everywhere: lengths in ``sigma1``, masses in ``m``, velocities in
``sqrt(g sigma1)``, time in ``sqrt(sigma1/g)``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from granular_clock.io.atomic import atomic_write
from granular_clock.io.frames import floor_height, partition_table, xyz_frames
from granular_clock.io.runfile import RunData


def write_gsd(run: RunData, path: str | Path, *, every: int = 1) -> int:
    """Write a run's snapshots (or its final state) as a GSD file (HOOMD schema).

    Parameters
    ----------
    run : RunData
        A run read with [`granular_clock.io.read_run`][granular_clock.io.runfile.read_run].
    path : str or Path
        Output file (replaced atomically if it exists).
    every : int
        Write one snapshot in ``every``, >= 1 (the first is always written).

    Returns
    -------
    int
        Number of frames written.

    Raises
    ------
    ValueError
        If ``every`` is not a positive integer.
    granular_clock.errors.UserInputError
        If the ``gsd`` package (the ``gsd`` extra) is not installed.
    OSError
        If the file cannot be written.
    """
    try:
        import gsd.hoomd
    except ImportError as exc:  # the `gsd` extra is not installed
        from granular_clock.errors import UserInputError

        raise UserInputError(
            "the GSD export needs the 'gsd' package, which is not installed: "
            "pip install 'granular_clock[gsd]'") from exc

    frames = xyz_frames(run, every=every)
    config = run.config
    n = config.n_discs
    offset = np.array([config.W / 2, config.H / 2])
    typeid = np.asarray(run.final["species"], dtype=np.uint32)
    diameter = np.asarray(run.final["diameter"], dtype=np.float32)
    mass = np.asarray(run.final["mass"], dtype=np.float32)
    partitions = partition_table(config)
    has_snapshots = run.snapshots is not None and len(run.snapshots["t"]) > 0
    with atomic_write(path) as tmp:
        with gsd.hoomd.open(tmp, mode="w") as out:
            for k, (t, position, velocity) in enumerate(frames):
                frame = gsd.hoomd.Frame()
                frame.configuration.step = k * every if has_snapshots else 0
                frame.configuration.dimensions = 2
                frame.configuration.box = [config.W, config.H, 0.0, 0.0, 0.0, 0.0]
                frame.particles.N = n
                frame.particles.types = list(run.species_names)
                frame.particles.typeid = typeid
                frame.particles.diameter = diameter
                frame.particles.mass = mass
                xyz = np.zeros((n, 3), dtype=np.float32)
                xyz[:, :2] = position - offset
                frame.particles.position = xyz
                vel = np.zeros((n, 3), dtype=np.float32)
                vel[:, :2] = velocity
                frame.particles.velocity = vel
                frame.log["granular_clock/t"] = np.array([t], dtype=np.float64)
                frame.log["granular_clock/floor_y"] = np.array([floor_height(config, t)])
                frame.log["granular_clock/offset"] = offset.copy()
                if len(partitions):
                    frame.log["granular_clock/partitions"] = partitions
                out.append(frame)
    return len(frames)
