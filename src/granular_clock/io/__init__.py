"""Files: run files (HDF5), checkpoints, exports.

:func:`write_run` writes a run file atomically, :func:`read_run` reads it back
into a :class:`RunData`, :func:`open_timeseries` gives its time series as an
:mod:`xarray` dataset, and :func:`write_xyz` and :func:`write_gsd` export
snapshots as extended XYZ (ASE, OVITO) and GSD (gsd, freud, OVITO, HOOMD-blue).
The layout is documented in ``docs/files.md``;
:func:`stamp_conventions` adds the attributes of the CF conventions.
"""

from granular_clock.io.atomic import atomic_write
from granular_clock.io.conventions import stamp_conventions
from granular_clock.io.gsdfile import write_gsd
from granular_clock.io.runfile import (
    FORMAT,
    FORMAT_VERSION,
    RunData,
    open_timeseries,
    read_root_attrs,
    read_run,
    write_run,
)
from granular_clock.io.xyz import write_xyz

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "RunData",
    "atomic_write",
    "open_timeseries",
    "read_root_attrs",
    "read_run",
    "stamp_conventions",
    "write_run",
    "write_gsd",
    "write_xyz",
]
