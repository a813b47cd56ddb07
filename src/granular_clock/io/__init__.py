"""Files: run files (HDF5), checkpoints, exports.

[`write_run`][granular_clock.io.runfile.write_run] writes a run file atomically,
[`read_run`][granular_clock.io.runfile.read_run] reads it back into a
[`RunData`][granular_clock.io.runfile.RunData],
[`open_timeseries`][granular_clock.io.runfile.open_timeseries] gives its time series as an
``xarray`` dataset, and [`write_xyz`][granular_clock.io.xyz.write_xyz] and
[`write_gsd`][granular_clock.io.gsdfile.write_gsd] export snapshots as extended XYZ (ASE, OVITO) and
GSD (gsd, freud, OVITO, HOOMD-blue). The layout is documented in ``docs/files.md``;
[`stamp_conventions`][granular_clock.io.conventions.stamp_conventions] adds the attributes of the CF
conventions.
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
