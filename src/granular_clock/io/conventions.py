"""CF conventions for the run files: :func:`stamp_conventions`.

The run file's writer calls :func:`stamp_conventions` on the open
:class:`h5py.File` once its groups are written; the function only adds or
rewrites attributes (and the two per-disc tables of the snapshots), so it can
be called again on a file already stamped and leaves the data untouched.
What it stamps, for the readers of the CF conventions (xarray, cf_xarray,
pint-xarray, netCDF-C through netCDF4):

- root: ``Conventions = "CF-1.10"``, ``title``, ``institution``, ``source``
  (``granular_clock <version>``), ``references`` (the paper); the root
  attribute ``complete`` is rewritten as an ``int8`` 0/1, because netCDF-C
  drops boolean attributes (``read_run`` reads both forms).
- every dataset of ``/timeseries``, ``/snapshots`` and ``/final``: ``long_name``
  (from its ``description``) and ``units`` in pint's syntax, which
  :data:`granular_clock.units.ureg` parses (``sqrt(sigma1/g)`` becomes
  ``(sigma1/g)**0.5``, ``m g sigma1`` becomes ``m*g*sigma1``; the table is
  :data:`UNITS`).
- the time ``t`` of ``/timeseries`` and ``/snapshots``: ``axis = "T"``,
  ``standard_name = "time"``.  With ``index_time=True`` it also becomes the
  dimension of its group (a netCDF coordinate variable, so xarray makes it an
  index: ``ds.sel(t=...)``, ``ds.cf.sel(T=...)``), in place of the value-less
  ``sample`` and ``frame`` dimensions; the default keeps those (the layout of
  ``docs/files.md``, whose readers select by ``sample``).
- species as CF flags: ``/final/species`` gets ``flag_values`` (``0 .. S-1``)
  and ``flag_meanings`` (the species names, whitespace replaced by ``_``), and
  ``/snapshots`` gets ``species`` and ``diameter`` along ``disc`` (copied from
  ``/final``: species and sizes do not change during a run), so that every
  snapshot says which disc is what.

Units: :data:`UNITS`; lengths in ``sigma1``, masses in ``m``, times in
``(sigma1/g)**0.5``.
"""

from __future__ import annotations

import re
from typing import Any

import h5py
import numpy as np

from granular_clock._version import __version__
from granular_clock.units import UNIT_STRINGS, ureg

CONVENTIONS = "CF-1.10"

#: Unit strings of the layout (``docs/files.md``) -> what is stamped (pint syntax).
UNITS: dict[str, str] = {
    "sigma1": UNIT_STRINGS["length"],
    "m": UNIT_STRINGS["mass"],
    "sqrt(sigma1/g)": UNIT_STRINGS["time"],
    "sqrt(g sigma1)": UNIT_STRINGS["velocity"],
    "m g sigma1": UNIT_STRINGS["energy"],
    "1": UNIT_STRINGS["dimensionless"],
}

REFERENCES = (
    "R. Lambiotte, J. M. Salazar, L. Brenig, From particle segregation to the granular "
    "clock, Physics Letters A 343 (2005) 224-230"
)

_GROUPS = ("timeseries", "snapshots", "final")
# netCDF-4's mark of a dimension without values (see io/runfile.py)
_PURE_DIMENSION = b"This is a netCDF dimension but not a netCDF variable."


def _text(value: Any) -> str:
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def _is_pure_dimension(dataset: h5py.Dataset) -> bool:
    name = dataset.attrs.get("NAME", b"")
    name = name if isinstance(name, bytes) else str(name).encode()
    return dataset.attrs.get("CLASS") == b"DIMENSION_SCALE" and name.startswith(_PURE_DIMENSION)


def cf_units(units: str) -> str:
    """The stamped form of a layout unit string (pint syntax, parsed by ``ureg``).

    Raises
    ------
    ValueError
        If the result does not parse with :data:`granular_clock.units.ureg`.
    """
    out = UNITS.get(units.strip(), units.strip())
    try:
        ureg.parse_units(out)
    except Exception as exc:  # pint raises several kinds
        raise ValueError(f"units {units!r} do not parse with granular_clock.units: {exc}") \
            from exc
    return out


def flag_meanings(names: list[str]) -> str:
    """CF ``flag_meanings``: the names, blank-separated, inner whitespace as ``_``."""
    return " ".join(re.sub(r"\s+", "_", name.strip()) or "_" for name in names)


def stamp_conventions(h5file: h5py.File, *, index_time: bool = False) -> None:
    """Stamp the CF attributes onto an open run file (mode ``"w"`` or ``"r+"``).

    Parameters
    ----------
    h5file : h5py.File
        A run file with its ``/timeseries`` and ``/final`` groups written
        (``/snapshots`` optional), open for writing.
    index_time : bool
        Make ``t`` the dimension of ``/timeseries`` and ``/snapshots`` (an index
        coordinate) instead of ``sample`` and ``frame``.

    Raises
    ------
    ValueError
        If a dataset's ``units`` do not parse with :data:`granular_clock.units.ureg`.
    """
    f = h5file
    f.attrs["Conventions"] = CONVENTIONS
    f.attrs["title"] = "granular_clock event-driven run"
    f.attrs["institution"] = "granular_clock"
    f.attrs["source"] = f"granular_clock {__version__}"
    f.attrs["references"] = REFERENCES
    if "complete" in f.attrs:
        f.attrs["complete"] = np.int8(bool(f.attrs["complete"]))
    names = _species_names(f)
    for group_name in _GROUPS:
        if group_name not in f:
            continue
        group = f[group_name]
        for key, dataset in group.items():
            if not isinstance(dataset, h5py.Dataset) or _is_pure_dimension(dataset):
                continue
            if "description" in dataset.attrs:
                dataset.attrs["long_name"] = _text(dataset.attrs["description"])
            if "units" in dataset.attrs:
                dataset.attrs["units"] = cf_units(_text(dataset.attrs["units"]))
            if key == "t":
                dataset.attrs["axis"] = "T"
                dataset.attrs["standard_name"] = "time"
    if "final" in f and "species" in f["final"] and names is not None:
        species = f["final/species"]
        species.attrs["flag_values"] = np.arange(len(names), dtype=species.dtype)
        species.attrs["flag_meanings"] = flag_meanings(names)
        species.attrs.pop("units", None)  # CF: flags carry no units
        if "snapshots" in f:
            _per_disc_tables(f)
    if index_time:
        for group_name, dimension in (("timeseries", "sample"), ("snapshots", "frame")):
            if group_name in f and "t" in f[group_name]:
                _time_as_dimension(f[group_name], dimension)


def _species_names(f: h5py.File) -> list[str] | None:
    import json

    if "species_names" not in f.attrs:
        return None
    return list(json.loads(_text(f.attrs["species_names"])))


def _per_disc_tables(f: h5py.File) -> None:
    """``/snapshots/species`` and ``/snapshots/diameter`` along ``disc``, from ``/final``."""
    snapshots, final = f["snapshots"], f["final"]
    if "disc" not in snapshots:
        return
    disc = snapshots["disc"]
    for key in ("species", "diameter"):
        if key in snapshots or key not in final:
            continue
        source = final[key]
        dataset = snapshots.create_dataset(key, data=source[()])
        for name, value in source.attrs.items():
            if name not in ("DIMENSION_LIST", "REFERENCE_LIST"):
                dataset.attrs[name] = value
        dataset.dims[0].attach_scale(disc)


def _time_as_dimension(group: h5py.Group, dimension: str) -> None:
    """Make ``group/t`` the dimension its group's datasets have along axis 0."""
    t = group["t"]
    if t.is_scale:
        return
    old = group[dimension] if dimension in group else None
    users = []
    for key, dataset in group.items():
        if key == "t" or not isinstance(dataset, h5py.Dataset) or dataset.is_scale:
            continue
        if old is not None and dataset.ndim and old in list(dataset.dims[0].values()):
            users.append(dataset)
    if old is not None:
        t.dims[0].detach_scale(old)
    t.make_scale("t")
    for dataset in users:
        dataset.dims[0].detach_scale(old)
        dataset.dims[0].attach_scale(t)
        if _text(dataset.attrs.get("coordinates", "")) == "t":
            del dataset.attrs["coordinates"]
    if old is not None:
        del group[dimension]
