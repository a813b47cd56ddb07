"""CF conventions for the run files:
[`stamp_conventions`][granular_clock.io.conventions.stamp_conventions].

Both writers of run files ([`granular_clock.io.write_run`][granular_clock.io.runfile.write_run] and
``granular_clock.io.appender.RunAppender``) build ``t`` as the dimension of ``/timeseries`` and
``/snapshots`` and call [`stamp_conventions`][granular_clock.io.conventions.stamp_conventions] on
the open ``h5py.File`` once its groups are written (the appender before the file goes into SWMR
mode, so nothing is added while it is appended to). The function only adds or rewrites attributes,
plus the two per-disc tables of the snapshots (and, on a file of the layout before the conventions,
makes ``t`` the dimension), so it can be called again on a file already stamped and leaves the data
untouched. What it stamps, for the readers of the CF conventions (xarray, cf_xarray, pint-xarray,
netCDF-C through netCDF4):

- root: ``Conventions = "CF-1.10"``, ``title``, ``institution``, ``source``
  (``granular_clock <version>``), ``references`` (the paper); no boolean
  attribute, because netCDF-C drops them: ``complete`` is an ``int8`` 0/1, any
  other boolean JSON ``true``/``false`` named in ``json_attrs`` (``read_run``
  reads every form).
- every dataset of ``/timeseries``, ``/snapshots`` and ``/final``: ``long_name``
  (from its ``description``), ``units = "1"`` (a number in the reduced units: udunits, cf_xarray's
  pint registry and any other read it right) and ``reduced_units``, the reduced unit in pint's
  syntax, which ``granular_clock.units.ureg`` parses (``sqrt(sigma1/g)`` becomes
  ``(sigma1/g)**0.5``, ``m g sigma1`` becomes ``m*g*sigma1``; the table is ``UNITS``) and
  [`granular_clock.units.quantify`][granular_clock.units.quantify] reads.
- the time ``t`` of ``/timeseries`` and ``/snapshots``: ``axis = "T"`` (no
  ``standard_name = "time"``, which CF gives time units only; stamping a file of an earlier version
  removes it), and the dimension of its group (a netCDF coordinate variable, so xarray makes it an
  index: ``ds.sel(t=...)``, ``ds.cf.sel(T=...)``). Files of the layout before the conventions had
  the value-less dimensions ``sample`` and ``frame`` instead; with ``index_time=True`` (the default)
  stamping such a file replaces them by ``t``.
- ``/changes`` (append-only files) on a named dimension ``change``.
- species as CF flags: ``/final/species`` gets ``flag_values`` (``0 .. S-1``)
  and ``flag_meanings`` (the species names, whitespace replaced by ``_``), and
  ``/snapshots`` gets ``species`` and ``diameter`` along ``disc`` (copied from
  ``/final``: species and sizes do not change during a run), named in the
  ``coordinates`` of every ``[t, disc]`` field, so that every snapshot says
  which disc is what.  They are not rows of the snapshots: the appender grows
  only ``t`` and the ``[t, disc]`` fields, and the readers read only those as
  rows.

Reduced units: ``UNITS``; lengths in ``sigma1``, masses in ``m``, times in ``(sigma1/g)**0.5``.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import h5py
import numpy as np

from granular_clock._version import __version__
from granular_clock.units import REDUCED_UNITS, UNIT_STRINGS, ureg

if TYPE_CHECKING:  # pragma: no cover
    import xarray

CONVENTIONS = "CF-1.10"

#: Per-disc constants of ``/snapshots`` (``[disc]``, copied from ``/final``):
#: auxiliary coordinates of every snapshot field.
SNAPSHOT_CONSTANTS = ("species", "diameter")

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
        If the result does not parse with ``granular_clock.units.ureg``.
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


def cf_attrs(name: str, attrs: Mapping[str, Any]) -> dict[str, Any]:
    """The CF attributes of variable ``name`` with attributes ``attrs``:
    ``long_name`` (from ``description``), ``units = "1"`` with the reduced unit in ``reduced_units``
    (pint syntax, ``granular_clock.units.ureg``) and, for ``t``, ``axis = "T"``.

    Every quantity of a run is a number in the reduced units (lengths in ``sigma1``, times in
    ``sqrt(sigma1/g)``, ...), a pure number for CF: its ``units`` say ``1``, which udunits
    (cf_units) and every pint registry read right, where ``sigma1`` is unknown to udunits and
    ``m*g*sigma1`` is metre x gram x Stefan-Boltzmann to cf_xarray's registry. ``t`` therefore has
    no ``standard_name = "time"`` (CF asks time units of it); ``axis = "T"`` makes it the time axis.
    The reduced unit is read from ``reduced_units`` (or, in files stamped before it, from
    ``units``).

    Raises
    ------
    ValueError
        If the reduced unit does not parse with ``granular_clock.units.ureg``.
    """
    out: dict[str, Any] = {}
    if "description" in attrs and "long_name" not in attrs:
        out["long_name"] = _text(attrs["description"])
    source = attrs.get(REDUCED_UNITS, attrs.get("units"))
    if source is not None:
        out[REDUCED_UNITS] = cf_units(_text(source))
        out["units"] = "1"
    if name == "t":
        out["axis"] = "T"
    return out


#: Attributes earlier versions stamped that are wrong with ``units = "1"``.
_OBSOLETE = {"t": ("standard_name",)}


def cf_dataset(dataset: xarray.Dataset) -> xarray.Dataset:
    """``dataset`` (a time series in memory) with the CF attributes of
    [`cf_attrs`][granular_clock.io.conventions.cf_attrs] on every variable, in place; returned for
    chaining."""
    for name, variable in dataset.variables.items():
        variable.attrs.update(cf_attrs(str(name), variable.attrs))
        for key in _OBSOLETE.get(str(name), ()):
            variable.attrs.pop(key, None)
    return dataset


def stamp_conventions(h5file: h5py.File, *, index_time: bool = True) -> None:
    """Stamp the CF attributes onto an open run file (mode ``"w"`` or ``"r+"``).

    Parameters
    ----------
    h5file : h5py.File
        A run file with its ``/timeseries`` and ``/final`` groups written
        (``/snapshots`` optional), open for writing.
    index_time : bool
        Make ``t`` the dimension of ``/timeseries`` and ``/snapshots`` (an index
        coordinate) instead of ``sample`` and ``frame`` (the layout before the
        CF conventions; the writers of today build ``t`` so).

    Raises
    ------
    ValueError
        If a dataset's ``units`` do not parse with ``granular_clock.units.ureg``.
    """
    f = h5file
    f.attrs["Conventions"] = CONVENTIONS
    f.attrs["title"] = "granular_clock event-driven run"
    f.attrs["institution"] = "granular_clock"
    f.attrs["source"] = f"granular_clock {__version__}"
    f.attrs["references"] = REFERENCES
    _no_boolean_root_attributes(f)
    names = _species_names(f)
    for group_name in _GROUPS:
        if group_name not in f:
            continue
        group = f[group_name]
        for key, dataset in group.items():
            if not isinstance(dataset, h5py.Dataset) or _is_pure_dimension(dataset):
                continue
            attrs = {k: dataset.attrs[k] for k in ("description", "units", REDUCED_UNITS)
                     if k in dataset.attrs}
            for name, value in cf_attrs(key, attrs).items():
                dataset.attrs[name] = value
            for name in _OBSOLETE.get(key, ()):
                if name in dataset.attrs:
                    del dataset.attrs[name]
    if "final" in f and "species" in f["final"] and names is not None:
        species = f["final/species"]
        species.attrs["flag_values"] = np.arange(len(names), dtype=species.dtype)
        species.attrs["flag_meanings"] = flag_meanings(names)
        species.attrs.pop("units", None)  # CF: flags carry no units
        species.attrs.pop(REDUCED_UNITS, None)
        if "snapshots" in f:
            _per_disc_tables(f)
    _changes_dimension(f)
    if index_time:
        for group_name, dimension in (("timeseries", "sample"), ("snapshots", "frame")):
            if group_name in f and "t" in f[group_name]:
                _time_as_dimension(f[group_name], dimension)


def _changes_dimension(f: h5py.File) -> None:
    """``/changes`` on a named unlimited dimension ``change`` (without values), so
    that netCDF readers need no dimension of their own ("phony") for it."""
    if "changes" not in f or "change" in f or len(f["changes"].dims[0]):
        return
    dimension = f.create_dataset("change", shape=(0,), maxshape=(None,), chunks=(1024,),
                                 dtype="f4")
    dimension.make_scale(_PURE_DIMENSION + b"         0")
    f["changes"].dims[0].attach_scale(dimension)


def _no_boolean_root_attributes(f: h5py.File) -> None:
    """netCDF-C drops boolean attributes: ``complete`` becomes ``int8`` 0/1, any
    other boolean JSON ``true``/``false``, named in ``json_attrs`` (so ``read_run``
    decodes it to a bool again)."""
    json_names = json.loads(_text(f.attrs.get("json_attrs", "[]")))
    changed = False
    for key in list(f.attrs):
        value = f.attrs[key]
        if not isinstance(value, bool | np.bool_):
            continue
        if key == "complete":
            f.attrs[key] = np.int8(bool(value))
        else:
            f.attrs[key] = json.dumps(bool(value))
            if key not in json_names:
                json_names.append(key)
                changed = True
    if changed:
        f.attrs["json_attrs"] = json.dumps(json_names)


def _species_names(f: h5py.File) -> list[str] | None:
    if "species_names" not in f.attrs:
        return None
    return list(json.loads(_text(f.attrs["species_names"])))


def _coordinates(dataset: h5py.Dataset, *, add: tuple[str, ...] = (),
                 remove: tuple[str, ...] = ()) -> None:
    """Add and remove names of the CF attribute ``coordinates`` of ``dataset``."""
    names = _text(dataset.attrs.get("coordinates", "")).split()
    names = [n for n in names if n not in remove] + [n for n in add if n not in names]
    if names:
        dataset.attrs["coordinates"] = " ".join(names)
    elif "coordinates" in dataset.attrs:
        del dataset.attrs["coordinates"]


def _per_disc_tables(f: h5py.File) -> None:
    """``/snapshots/species`` and ``/snapshots/diameter`` along ``disc``, from
    ``/final`` (species and sizes do not change during a run), named in the
    ``coordinates`` of every ``[frame, disc]`` field.  They are not rows: the
    appender grows only the fields, and the readers read only ``t`` and the
    two-dimensional datasets of ``/snapshots`` as rows."""
    snapshots, final = f["snapshots"], f["final"]
    if "disc" not in snapshots:
        return
    disc = snapshots["disc"]
    present = []
    for key in SNAPSHOT_CONSTANTS:
        if key not in final:
            continue
        present.append(key)
        if key in snapshots:
            continue
        source = final[key]
        dataset = snapshots.create_dataset(key, data=source[()])
        for name, value in source.attrs.items():
            if name not in ("DIMENSION_LIST", "REFERENCE_LIST"):
                dataset.attrs[name] = value
        dataset.dims[0].attach_scale(disc)
    for dataset in snapshots.values():
        if isinstance(dataset, h5py.Dataset) and dataset.ndim == 2:
            _coordinates(dataset, add=tuple(present))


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
        _coordinates(dataset, remove=("t",))
    if old is not None:
        del group[dimension]
