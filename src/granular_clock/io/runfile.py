"""The run file: one self-describing HDF5 file per event-driven run.

The layout is documented in ``docs/files.md``; in short::

    /                     attrs: format, format_version, package_version, config,
                          complete, units, species_names, created, <config scalars>,
                          <extra attributes>
    /timeseries/t         [t]                       float64   (the dimension t)
    /timeseries/n_left    [t, species]              float64
    /timeseries/temperature [t, species]            float64
    /timeseries/mean_height [t, species, side]      float64   (two compartments)
    /timeseries/occupancy, compartment_temperature, compartment_height
                          [t, species, compartment] float64
    /timeseries/collisions  [t]                     int64
    /timeseries/events      [t, kind]               int64   (attr kinds)
    /snapshots/t, x, y, vx, vy   [t], [t, disc]              (optional)
    /snapshots/species, diameter [disc]             per-disc constants (from /final)
    /final/x, y, vx, vy, diameter, mass  [disc] float64; species [disc] int32; attr t
    /checkpoint/<name>    engine state, stored bit for bit; attr meta (optional)

Dimensions are HDF5 dimension scales in the netCDF-4 convention, and the file
carries the CF conventions ([`granular_clock.io.conventions`][granular_clock.io.conventions]), so
``xarray.open_dataset(path, group="timeseries")`` gives named dimensions with ``t`` as the index
(cf_xarray's T axis), ``species``, ``side``, ``kind``, and units that ``granular_clock.units.ureg``
parses. (Files written before the conventions have a value-less ``sample`` and ``frame`` dimension
instead of ``t``; every reader here reads both.) The first axis of the layouts below, named
``sample``, is the dimension ``t`` in the file.

Every write goes through
[`granular_clock.io.atomic.atomic_write`][granular_clock.io.atomic.atomic_write]: a crash at any
instant leaves the previous complete file or the new complete file.

Units: lengths in ``sigma1``, masses in ``m``, times in ``sqrt(sigma1/g)``,
energies (and temperatures) in ``m g sigma1``.
"""

from __future__ import annotations

import json
import logging
import zlib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

import h5py
import numpy as np

from granular_clock import __version__
from granular_clock.config import SimulationConfig
from granular_clock.errors import DamagedFileError, FileFormatError
from granular_clock.io.atomic import atomic_write
from granular_clock.io.conventions import SNAPSHOT_CONSTANTS, stamp_conventions

if TYPE_CHECKING:  # pragma: no cover
    import xarray

#: Value of the root attribute ``format`` of every run file.
FORMAT = "granular_clock.run"
#: Newest layout version this code reads; files with a larger one are refused.
#: Both writers write version 3: `write_run` (the whole file at once) and
#: the append-only files ([`granular_clock.io.appender`][granular_clock.io.appender]), told apart by
#: ``/checkpoint/commit``.  Version 3 adds the checksum of the pieces that define
#: the system (`seal_static`); files of version 1 (``write_run``) and 2
#: (append-only) of earlier versions have none and are read with a warning.
FORMAT_VERSION = 3
WHOLE_FILE_FORMAT_VERSION = 3
#: The first format version with the checksum of `seal_static`.
STATIC_CRC_FORMAT_VERSION = 3

UNITS = {
    "length": "sigma1 (small-disc diameter)",
    "mass": "m (disc mass)",
    "time": "sqrt(sigma1/g)",
    "velocity": "sqrt(g sigma1)",
    "energy": "m g sigma1",
    "temperature": "m g sigma1",
}

SIDES = ("L", "R")

# The netCDF-4 marker of a dimension that has no coordinate variable.
_PURE_DIMENSION = "This is a netCDF dimension but not a netCDF variable."

#: Known time series: dimensions, dtype, units, description.
TIMESERIES_LAYOUT: dict[str, tuple[tuple[str, ...], type, str, str]] = {
    "t": (("sample",), np.float64, "sqrt(sigma1/g)", "simulated time of each sample"),
    "n_left": (
        ("sample", "species"),
        np.float64,
        "1",
        "fraction of each species in box L (x < W/2)",
    ),
    "temperature": (
        ("sample", "species"),
        np.float64,
        "m g sigma1",
        "granular temperature of each species",
    ),
    "mean_height": (
        ("sample", "species", "side"),
        np.float64,
        "sigma1",
        "mean height y of each species in each box (side 0 = L, x < W/2; 1 = R)",
    ),
    "occupancy": (
        ("sample", "species", "compartment"),
        np.float64,
        "1",
        "fraction of each species in each compartment (0 = leftmost; by the centre's x)",
    ),
    "compartment_temperature": (
        ("sample", "species", "compartment"),
        np.float64,
        "m g sigma1",
        "granular temperature of each species in each compartment (NaN if none there)",
    ),
    "compartment_height": (
        ("sample", "species", "compartment"),
        np.float64,
        "sigma1",
        "mean height y of each species in each compartment (NaN if none there)",
    ),
    "collisions": (("sample",), np.int64, "1", "cumulative number of disc-disc collisions"),
    "events": (
        ("sample", "kind"),
        np.int64,
        "1",
        "cumulative number of events of each kind (kind names in attribute kinds)",
    ),
}

SNAPSHOT_LAYOUT: dict[str, tuple[str, str]] = {
    "t": ("sqrt(sigma1/g)", "simulated time of each snapshot"),
    "x": ("sigma1", "disc centre x, 0 <= x <= W"),
    "y": ("sigma1", "disc centre y, 0 <= y <= H"),
    "vx": ("sqrt(g sigma1)", "disc velocity along x"),
    "vy": ("sqrt(g sigma1)", "disc velocity along y"),
}

FINAL_LAYOUT: dict[str, tuple[type, str, str]] = {
    "x": (np.float64, "sigma1", "disc centre x, 0 <= x <= W"),
    "y": (np.float64, "sigma1", "disc centre y, 0 <= y <= H"),
    "vx": (np.float64, "sqrt(g sigma1)", "disc velocity along x"),
    "vy": (np.float64, "sqrt(g sigma1)", "disc velocity along y"),
    "diameter": (np.float64, "sigma1", "disc diameter"),
    "mass": (np.float64, "m", "disc mass"),
    "species": (np.int32, "1", "species index of each disc (names: root attribute species_names)"),
}

# Datasets in /timeseries that hold dimensions rather than data.
_TIMESERIES_DIMENSIONS = ("sample", "species", "side", "compartment", "kind")

# Root attributes with a fixed meaning (never taken from extra_attrs).
_RESERVED_ROOT_ATTRS = (
    "format",
    "format_version",
    "package_version",
    "config",
    "complete",
    "units",
    "species_names",
    "created",
    "json_attrs",
    "checksum_covers",
    "static_crc",
)

#: Datasets that define the system, covered by the checksum where the file has
#: them: the per-disc constants and the labels of the time series' axes.
STATIC_DATASETS = (
    "final/species", "final/diameter", "final/mass",
    "snapshots/species", "snapshots/diameter",
    "timeseries/species", "timeseries/side", "timeseries/compartment", "timeseries/kind",
)
#: Root attributes that define the system (with every scalar copy of a config
#: field, ``gamma``, ``floor_amplitude``, ...): what the run is and its physics.
STATIC_ROOT_ATTRS = ("format", "format_version", "config", "species_names", "units")

log = logging.getLogger("granular_clock.io")


@dataclass
class RunData:
    """Everything a run file holds, in memory.

    Attributes
    ----------
    path : Path
        The file read.
    config : SimulationConfig
        The run's configuration.
    package_version : str
        ``granular_clock.__version__`` of the writer.
    complete : bool
        Whether the run reached its stop condition (``False`` for a checkpoint of
        a run still going, or one that was killed).
    species_names : list of str
        Name of each species, indexed like the ``species`` axis.
    timeseries : dict
        ``t`` [samples] float64, ``n_left`` and ``temperature`` [samples, species]
        float64, ``mean_height`` [samples, species, 2] float64, ``collisions``
        [samples] int64, ``events`` [samples, kinds] int64, any other series the
        writer stored; plus ``event_kinds`` (list of str) when ``events`` is there.
    snapshots : dict, LazySnapshots or None
        ``t`` [k], ``x``, ``y``, ``vx``, ``vy`` [k, N] float64, or ``None``
        (a [`LazySnapshots`][granular_clock.io.runfile.LazySnapshots] with
        ``read_run(..., load_snapshots=False)``). The per-disc ``species`` and ``diameter`` of the
        file's snapshots are ``final["species"]`` and ``final["diameter"]``.
    final : dict
        ``x``, ``y``, ``vx``, ``vy``, ``diameter``, ``mass`` [N] float64,
        ``species`` [N] int32 and ``t`` (0-d float64, time of that state).
    checkpoint : dict or None
        Engine state arrays, bit for bit as written; only with
        ``read_run(..., load_checkpoint=True)``.
    checkpoint_meta : dict or None
        The JSON dict saved with the checkpoint (read whenever there is one).
    attrs : dict
        Other root attributes: ``created``, ``units`` (dict) and the writer's
        extra attributes (JSON-encoded ones decoded).
    """

    path: Path
    config: SimulationConfig
    package_version: str
    complete: bool
    species_names: list[str]
    timeseries: dict[str, Any]
    snapshots: Mapping[str, np.ndarray] | None
    final: dict[str, np.ndarray]
    checkpoint: dict[str, np.ndarray] | None = None
    checkpoint_meta: dict | None = None
    attrs: dict = field(default_factory=dict)

    @property
    def n_samples(self) -> int:
        """Number of time-series samples."""
        return int(np.shape(self.timeseries["t"])[0])

    def __enter__(self) -> RunData:
        """``with open_run(path) as run:``.  `read_run` has read what the
        run holds and closed the file already (snapshots read with
        ``load_snapshots=False`` open it for each field they read), so nothing
        is left to close: the block only scopes the run, and the file may be
        written by others meanwhile."""
        return self

    def __exit__(self, *exc_info: object) -> None:
        return None

    def to_xarray(self) -> xarray.Dataset:
        """The time series as an `xarray.Dataset`, made from the rows in
        memory, as `open_timeseries` gives them from the file: dimension
        ``t`` (an index coordinate, the T axis for cf_xarray), ``species``,
        ``side``, ``compartment`` and ``kind`` with their labels, CF ``units``
        (pint syntax) and ``long_name`` on every variable of the layout; other
        series with their own axes ``<name>_dim<k>`` (without units: the file's
        are in `open_timeseries`).  Attributes: ``config`` (JSON),
        ``package_version`` and ``complete`` (0/1)."""
        return timeseries_dataset(self.timeseries, self.config, attrs={
            "config": self.config.to_json(), "package_version": self.package_version,
            "complete": int(self.complete)})

    def _repr_html_(self) -> str:
        from granular_clock.notebook import run_html

        return run_html(self)


def timeseries_dataset(timeseries: Mapping[str, Any], config: SimulationConfig, *,
                       attrs: Mapping[str, Any] | None = None,
                       observable_attrs: Mapping[str, Mapping[str, Any]] | None = None,
                       ) -> xarray.Dataset:
    """Time series in memory (``t`` [S], the series of `TIMESERIES_LAYOUT`,
    others with the sample axis first, ``event_kinds``) as the
    `xarray.Dataset` that `open_timeseries` reads from a file (see
    `RunData.to_xarray` and `RunResult.to_xarray`); ``observable_attrs`` gives the
    attributes (``units``, ``description``) of series outside the layout."""
    import xarray as xr

    from granular_clock.io.conventions import cf_dataset

    # the label dimensions of the file's /timeseries (kind only with events),
    # with the descriptions the writers give them
    labels = _labels(config, list(timeseries.get("event_kinds") or ()))
    coords: dict[str, Any] = {"t": ("t", np.asarray(timeseries["t"]))}
    for dim, (values, description) in labels.items():
        if dim != "kind" or "event_kinds" in timeseries:
            coords[dim] = (dim, values, {"description": description})
    data = {}
    for key, value in timeseries.items():
        if key in ("t", "event_kinds"):
            continue
        value = np.asarray(value)
        if key in TIMESERIES_LAYOUT:
            dims = ("t", *TIMESERIES_LAYOUT[key][0][1:])
            var_attrs = {"units": TIMESERIES_LAYOUT[key][2],
                         "description": TIMESERIES_LAYOUT[key][3]}
        else:
            dims = ("t", *(f"{key}_dim{k}" for k in range(1, value.ndim)))
            var_attrs = dict((observable_attrs or {}).get(key, {}))
        data[key] = xr.Variable(dims, value, var_attrs)
    dataset = xr.Dataset(data, coords=coords, attrs=dict(attrs or {}))
    units, description = TIMESERIES_LAYOUT["t"][2:]
    dataset["t"].attrs.update(units=units, description=description)
    return cf_dataset(dataset)


def _labels(config: SimulationConfig, event_kinds: list[str]
            ) -> dict[str, tuple[list[str], str]]:
    """The label dimensions of ``/timeseries``: name -> (labels, description)."""
    return {
        "species": ([s.name for s in config.species], "species names"),
        "side": (list(SIDES), "box: L = left (x < W/2), R = right (x > W/2)"),
        "compartment": ([str(k) for k in range(config.n_compartments)],
                        "compartment, 0 = leftmost: the regions between consecutive "
                        f"partition positions {list(config.boundaries)}"),
        "kind": (list(event_kinds), "event kinds"),
    }


# ---------------------------------------------------------------------------- writing


def write_run(
    path: str | Path,
    *,
    config: SimulationConfig,
    timeseries: Mapping[str, Any],
    final: Mapping[str, Any],
    snapshots: Mapping[str, Any] | None = None,
    checkpoint: Mapping[str, Any] | None = None,
    checkpoint_meta: Mapping[str, Any] | None = None,
    complete: bool = False,
    extra_attrs: Mapping[str, Any] | None = None,
) -> None:
    """Write (or atomically replace) a run file.

    The file is written to ``.<name>.tmp-<pid>`` in the same folder, fsynced and
    renamed onto ``path``, so a crash at any moment leaves either the previous
    complete file or the new one.

    Parameters
    ----------
    path : str or Path
        Destination (conventionally ``*.h5``); its folder must exist.
    config : SimulationConfig
        Configuration of the run.
    timeseries : mapping
        ``t`` [S] (required), and optionally ``n_left``, ``temperature`` [S,
        n_species], ``mean_height`` [S, n_species, 2], ``collisions`` [S]
        (integers), ``events`` [S, n_kinds] (integers) with ``event_kinds`` (list
        of n_kinds str, the column names).  Other keys are stored as they are,
        with the first axis the sample axis.
    final : mapping
        The last state: ``x``, ``y``, ``vx``, ``vy``, ``diameter``, ``mass`` [N],
        ``species`` [N] (integer index into ``config.species``) and ``t`` (scalar,
        simulated time of that state).  ``N`` must be ``config.n_discs``.
    snapshots : mapping, optional
        ``t`` [k] and ``x``, ``y``, ``vx``, ``vy`` [k, N]; other [k, N] keys are
        stored too.
    checkpoint : mapping of str to array, optional
        Opaque engine state; each array is stored bit for bit (dtype and shape
        kept, no compression).
    checkpoint_meta : mapping, optional
        JSON-able dict stored with the checkpoint (attribute ``meta``).
    complete : bool
        Whether the run reached its stop condition.
    extra_attrs : mapping, optional
        More root attributes; numbers and strings are stored as they are,
        anything else (bools too: netCDF-C drops boolean attributes)
        JSON-encoded, and decoded again by [`read_run`][granular_clock.io.runfile.read_run].

    Raises
    ------
    ValueError
        If an array has the wrong shape or type, a required key is missing, or an
        extra attribute clashes with a reserved name.
    """
    path = Path(path)
    n_species = len(config.species)
    n_discs = config.n_discs
    prepared_series, event_kinds = _prepare_timeseries(timeseries, n_species,
                                                       config.n_compartments)
    prepared_final, final_time = _prepare_final(final, n_discs, n_species)
    prepared_snapshots = None if snapshots is None else _prepare_snapshots(snapshots, n_discs)
    prepared_checkpoint = None if checkpoint is None else _prepare_checkpoint(checkpoint)
    meta_json = None
    if checkpoint_meta is not None:
        if prepared_checkpoint is None:
            prepared_checkpoint = {}
        meta_json = _to_json(dict(checkpoint_meta), "checkpoint_meta")
    root_attrs, json_names = _prepare_root_attrs(config, complete, extra_attrs)

    with atomic_write(path) as tmp:
        with h5py.File(tmp, "w") as f:
            for key, value in root_attrs.items():
                f.attrs[key] = value
            f.attrs["json_attrs"] = json.dumps(json_names)
            _write_timeseries(f, prepared_series, event_kinds, config)
            if prepared_snapshots is not None:
                _write_snapshots(f, prepared_snapshots)
            _write_final(f, prepared_final, final_time)
            if prepared_checkpoint is not None:
                _write_checkpoint(f, prepared_checkpoint, meta_json)
            stamp_conventions(f)
            f.attrs["static_crc"] = np.int64(seal_static(f))


def _prepare_root_attrs(
    config: SimulationConfig, complete: bool, extra_attrs: Mapping[str, Any] | None
) -> tuple[dict[str, Any], list[str]]:
    config_dict = config.to_dict()
    attrs: dict[str, Any] = {
        "format": FORMAT,
        "format_version": np.int64(WHOLE_FILE_FORMAT_VERSION),
        "package_version": __version__,
        "config": config.to_json(),
        # int8, not bool: netCDF-C drops boolean attributes
        "complete": np.int8(bool(complete)),
        "units": json.dumps(UNITS),
        "species_names": json.dumps([s.name for s in config.species]),
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    # Convenience copies of the scalar config fields; None (unset) is left out.
    for key, value in config_dict.items():
        if isinstance(value, bool):
            attrs[key] = np.int8(value)  # netCDF-C drops boolean attributes
        elif isinstance(value, int | float | str):
            attrs[key] = value
    json_names: list[str] = []
    for key, value in (extra_attrs or {}).items():
        if not isinstance(key, str) or not key or "/" in key:
            raise ValueError(
                f"extra attribute names must be non-empty str without '/', got {key!r}"
            )
        if key in _RESERVED_ROOT_ATTRS or key in config_dict:
            raise ValueError(
                f"extra attribute {key!r} clashes with a reserved root attribute; "
                f"reserved: {sorted(set(_RESERVED_ROOT_ATTRS) | set(config_dict))}"
            )
        if isinstance(value, str):
            attrs[key] = value
        elif isinstance(value, bool | np.bool_):
            # JSON true/false (decoded to bool by read_run): netCDF-C drops bools
            attrs[key] = json.dumps(bool(value))
            json_names.append(key)
        elif isinstance(value, int | float | np.integer | np.floating):
            attrs[key] = value
        else:
            if isinstance(value, np.ndarray):
                value = value.tolist()
            attrs[key] = _to_json(value, f"extra attribute {key!r}")
            json_names.append(key)
    return attrs, json_names


def _to_json(value: Any, what: str) -> str:
    try:
        return json.dumps(value, sort_keys=True, allow_nan=True)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} must be JSON-serialisable: {exc}") from exc


def _as_real_array(value: Any, key: str, dtype: type) -> np.ndarray:
    array = np.asarray(value)
    if dtype is np.int64 or dtype is np.int32:
        if array.size and array.dtype.kind not in "iu":
            raise ValueError(f"{key} must hold integers, got dtype {array.dtype}")
    elif array.size and array.dtype.kind not in "iuf":
        raise ValueError(f"{key} must hold real numbers, got dtype {array.dtype}")
    return np.ascontiguousarray(array, dtype=dtype)


def _check_shape(array: np.ndarray, expected: tuple[int, ...], key: str, dims: str) -> None:
    if array.shape != expected:
        raise ValueError(f"{key} must have shape {dims} = {expected}, got {array.shape}")


def _prepare_timeseries(
    timeseries: Mapping[str, Any], n_species: int, n_compartments: int = 2
) -> tuple[dict[str, np.ndarray], list[str] | None]:
    if "t" not in timeseries:
        raise ValueError("timeseries must contain 't' (sample times)")
    t = _as_real_array(timeseries["t"], "timeseries['t']", np.float64)
    if t.ndim != 1:
        raise ValueError(f"timeseries['t'] must be 1-D [samples], got shape {t.shape}")
    n_samples = t.shape[0]
    event_kinds = timeseries.get("event_kinds")
    if event_kinds is not None:
        event_kinds = [str(kind) for kind in event_kinds]
    if ("events" in timeseries) != (event_kinds is not None):
        raise ValueError("timeseries 'events' and 'event_kinds' must be given together")
    out: dict[str, np.ndarray] = {}
    for key, value in timeseries.items():
        if key == "event_kinds":
            continue
        if not isinstance(key, str) or not key or "/" in key:
            raise ValueError(f"timeseries keys must be non-empty str without '/', got {key!r}")
        if key in _TIMESERIES_DIMENSIONS:
            raise ValueError(
                f"timeseries key {key!r} is reserved for a dimension; "
                f"reserved: {list(_TIMESERIES_DIMENSIONS)}"
            )
        name = f"timeseries[{key!r}]"
        if key in TIMESERIES_LAYOUT:
            dims, dtype, _, _ = TIMESERIES_LAYOUT[key]
            array = _as_real_array(value, name, dtype)
            sizes = {
                "sample": n_samples,
                "species": n_species,
                "side": 2,
                "compartment": n_compartments,
                "kind": len(event_kinds or ()),
            }
            _check_shape(array, tuple(sizes[d] for d in dims), name, f"[{', '.join(dims)}]")
        else:
            array = np.asarray(value)
            if array.dtype.kind not in "biuf":
                raise ValueError(f"{name} must be a numeric or bool array, got {array.dtype}")
            if array.ndim == 0 or array.shape[0] != n_samples:
                raise ValueError(
                    f"{name} must have the sample axis first, length {n_samples}, "
                    f"got shape {array.shape}"
                )
        out[key] = array
    return out, event_kinds


def _prepare_final(
    final: Mapping[str, Any], n_discs: int, n_species: int
) -> tuple[dict[str, np.ndarray], float]:
    missing = sorted((set(FINAL_LAYOUT) | {"t"}) - set(final))
    if missing:
        raise ValueError(
            f"final is missing {missing}; it needs {sorted(FINAL_LAYOUT)} and 't' "
            "(simulated time of the final state)"
        )
    final_time = float(np.asarray(final["t"]))
    out: dict[str, np.ndarray] = {}
    for key, value in final.items():
        if key == "t":
            continue
        name = f"final[{key!r}]"
        if key in FINAL_LAYOUT:
            array = _as_real_array(value, name, FINAL_LAYOUT[key][0])
        else:
            array = np.asarray(value)
            if array.dtype.kind not in "biuf":
                raise ValueError(f"{name} must be a numeric or bool array, got {array.dtype}")
        _check_shape(array, (n_discs,), name, "[N]")
        out[key] = array
    species = out["species"]
    if species.size and (species.min() < 0 or species.max() >= n_species):
        raise ValueError(
            f"final['species'] must be species indices in [0, {n_species}), "
            f"got values in [{species.min()}, {species.max()}]"
        )
    return out, final_time


def _prepare_snapshots(snapshots: Mapping[str, Any], n_discs: int) -> dict[str, np.ndarray]:
    missing = sorted(set(SNAPSHOT_LAYOUT) - set(snapshots))
    if missing:
        raise ValueError(f"snapshots is missing {missing}; it needs {sorted(SNAPSHOT_LAYOUT)}")
    t = _as_real_array(snapshots["t"], "snapshots['t']", np.float64)
    if t.ndim != 1:
        raise ValueError(f"snapshots['t'] must be 1-D [frames], got shape {t.shape}")
    out = {"t": t}
    for key, value in snapshots.items():
        if key == "t":
            continue
        if (not isinstance(key, str) or not key or "/" in key
                or key in ("frame", "disc", *SNAPSHOT_CONSTANTS)):
            raise ValueError(f"bad snapshots key {key!r} (species and diameter are "
                             "taken from final)")
        name = f"snapshots[{key!r}]"
        if key in SNAPSHOT_LAYOUT:
            array = _as_real_array(value, name, np.float64)
        else:
            array = np.asarray(value)
            if array.dtype.kind not in "biuf":
                raise ValueError(f"{name} must be a numeric or bool array, got {array.dtype}")
        _check_shape(array, (t.shape[0], n_discs), name, "[frames, N]")
        out[key] = array
    return out


def _prepare_checkpoint(checkpoint: Mapping[str, Any]) -> dict[str, np.ndarray]:
    out = {}
    for key, value in checkpoint.items():
        if not isinstance(key, str) or not key or "/" in key or key == ".":
            raise ValueError(f"checkpoint keys must be non-empty str without '/', got {key!r}")
        array = np.asarray(value)
        if array.dtype.hasobject:
            raise ValueError(f"checkpoint[{key!r}] must be a plain array, got dtype object")
        out[key] = array
    return out


def _pure_dimension(group: h5py.Group, name: str, size: int) -> h5py.Dataset:
    """A netCDF-4 dimension without a coordinate variable (no data is written)."""
    dataset = group.create_dataset(name, shape=(size,), dtype="f4")
    dataset.make_scale(f"{_PURE_DIMENSION}{size:10d}")
    return dataset


def _label_dimension(
    group: h5py.Group, name: str, labels: list[str], description: str
) -> h5py.Dataset:
    dataset = group.create_dataset(
        name, data=np.array(labels, dtype=object), dtype=h5py.string_dtype("utf-8")
    )
    dataset.make_scale(name)
    dataset.attrs["description"] = description
    return dataset


def _attach(dataset: h5py.Dataset, scales: list[h5py.Dataset]) -> None:
    for axis, scale in enumerate(scales):
        dataset.dims[axis].attach_scale(scale)


def _time_coordinate(dataset: h5py.Dataset) -> h5py.Dataset:
    """Make ``dataset`` (the group's ``t``) the group's first dimension: a netCDF-4
    coordinate variable, which xarray makes an index (``ds.sel(t=...)``)."""
    dataset.make_scale("t")
    return dataset


def _write_timeseries(
    f: h5py.File,
    series: dict[str, np.ndarray],
    event_kinds: list[str] | None,
    config: SimulationConfig,
) -> None:
    group = f.create_group("timeseries")
    group.attrs["description"] = "observables sampled every sample_interval of simulated time"
    t = group.create_dataset("t", data=series["t"])
    scales = {
        "sample": _time_coordinate(t),
        "species": _label_dimension(
            group, "species", [s.name for s in config.species], "species names"
        ),
        "side": _label_dimension(
            group, "side", list(SIDES), "box: L = left (x < W/2), R = right (x > W/2)"
        ),
        "compartment": _label_dimension(
            group, "compartment", [str(k) for k in range(config.n_compartments)],
            "compartment, 0 = leftmost: the regions between consecutive partition positions "
            f"{list(config.boundaries)}",
        ),
    }
    if event_kinds is not None:
        scales["kind"] = _label_dimension(group, "kind", event_kinds, "event kinds")
    for key, array in series.items():
        dataset = t if key == "t" else group.create_dataset(key, data=array)
        if key in TIMESERIES_LAYOUT:
            dims, _, units, description = TIMESERIES_LAYOUT[key]
            dataset.attrs["units"] = units
            dataset.attrs["description"] = description
        else:
            dims = ("sample",) + tuple(
                _extra_dimension(group, scales, f"{key}_dim{axis}", size)
                for axis, size in enumerate(array.shape[1:], start=1)
            )
        if key != "t":
            _attach(dataset, [scales[d] for d in dims])
        if key == "events":
            dataset.attrs["kinds"] = json.dumps(event_kinds)


def _extra_dimension(group: h5py.Group, scales: dict, name: str, size: int) -> str:
    scales[name] = _pure_dimension(group, name, size)
    return name


def _write_snapshots(f: h5py.File, snapshots: dict[str, np.ndarray]) -> None:
    """The snapshots along the dimension ``t`` (per-disc constants are added by
    [`stamp_conventions`][granular_clock.io.conventions.stamp_conventions] from ``/final``)."""
    group = f.create_group("snapshots")
    group.attrs["description"] = "full states every snapshot_interval of simulated time"
    n_discs = snapshots["x"].shape[1]
    frame = _time_coordinate(group.create_dataset("t", data=snapshots["t"]))
    disc = _pure_dimension(group, "disc", n_discs)
    for key, array in snapshots.items():
        dataset = frame if key == "t" else group.create_dataset(key, data=array)
        if key != "t":
            _attach(dataset, [frame, disc])
        if key in SNAPSHOT_LAYOUT:
            dataset.attrs["units"], dataset.attrs["description"] = SNAPSHOT_LAYOUT[key]


def _write_final(f: h5py.File, final: dict[str, np.ndarray], final_time: float) -> None:
    group = f.create_group("final")
    group.attrs["t"] = final_time
    group.attrs["description"] = "state of every disc at simulated time t (attribute)"
    disc = _pure_dimension(group, "disc", final["x"].shape[0])
    for key, array in final.items():
        dataset = group.create_dataset(key, data=array)
        _attach(dataset, [disc])
        if key in FINAL_LAYOUT:
            _, dataset.attrs["units"], dataset.attrs["description"] = FINAL_LAYOUT[key]


def _write_checkpoint(
    f: h5py.File, checkpoint: dict[str, np.ndarray], meta_json: str | None
) -> None:
    group = f.create_group("checkpoint")
    group.attrs["description"] = "engine state to resume the run (opaque, stored bit for bit)"
    group.attrs["meta"] = meta_json if meta_json is not None else "{}"
    for key, array in checkpoint.items():
        # No filters, no chunking: the bytes on disk are the array's bytes.
        group.create_dataset(key, data=array)


# ------------------------------------------------------------------ the static checksum


def static_items(f: h5py.File) -> list[str]:
    """What `seal_static` covers in ``f``: the root attributes of
    `STATIC_ROOT_ATTRS` and the scalar copies of the config fields
    (``"/@gamma"``...), the ``kinds`` of ``/timeseries/events``
    (``"/timeseries/events@kinds"``) and the datasets of `STATIC_DATASETS`
    the file has (``"/final/species"``...)."""
    config_keys = set(json.loads(_decode(f.attrs["config"])))
    names = [*STATIC_ROOT_ATTRS, *sorted(config_keys & set(f.attrs) - set(STATIC_ROOT_ATTRS))]
    items = [f"/@{name}" for name in names if name in f.attrs]
    if "timeseries/events" in f:
        items.append("/timeseries/events@kinds")
    items.extend(f"/{name}" for name in STATIC_DATASETS if name in f)
    return items


def seal_static(f: h5py.File) -> int:
    """Write the root attribute ``checksum_covers`` (JSON list of
    `static_items`) into a run file being written and return the CRC-32
    of those pieces (`static_crc`).  The writers store it: the
    append-only file in its commit record (field ``static_crc``, itself under
    the record's own CRC), `write_run` as the root attribute
    ``static_crc``."""
    f.attrs["checksum_covers"] = json.dumps(static_items(f))
    return static_crc(f)


def _value_bytes(value: Any) -> bytes:
    """The bytes of an attribute or dataset value as h5py reads it (the same for
    the writer, which reads back what it wrote, and every later reader)."""
    if isinstance(value, str):
        return b"s" + value.encode("utf-8", "surrogateescape")
    if isinstance(value, bytes):
        return b"b" + bytes(value)
    array = np.asarray(value)
    if array.dtype.kind == "O":  # variable-length strings
        return b"o" + b"\0".join(v.encode("utf-8", "surrogateescape") if isinstance(v, str)
                                  else bytes(v) for v in array.ravel())
    return (b"n" + array.dtype.str.encode() + repr(array.shape).encode()
            + np.ascontiguousarray(array).tobytes())


def static_crc(f: h5py.File) -> int:
    """CRC-32 of the list ``checksum_covers`` and of every piece it names, as
    stored.  Raises ``KeyError`` or ``ValueError`` if a piece is missing or
    unreadable."""
    covers = _decode(f.attrs["checksum_covers"])
    crc = zlib.crc32(b"checksum_covers\0" + _value_bytes(covers))
    for item in json.loads(covers):
        path, _, name = str(item).partition("@")
        if name:
            value = (f if path == "/" else f[path]).attrs[name]
        else:
            value = f[path][()]
        crc = zlib.crc32(str(item).encode() + b"\0" + _value_bytes(value), crc)
    return crc


def _sealed(f: h5py.File) -> bool:
    """Whether ``f`` carries what only files of `STATIC_CRC_FORMAT_VERSION` and later
    have: the root attributes ``static_crc`` or ``checksum_covers``, or a commit
    record with the ``static_crc`` field."""
    from granular_clock.io.appender import COMMIT_FIELDS

    if "static_crc" in f.attrs or "checksum_covers" in f.attrs:
        return True
    record = f.get("checkpoint/commit")
    return record is not None and record.shape == (len(COMMIT_FIELDS),)


#: Paths already warned about by `_check_static` (one warning a file).
_WARNED: set[str] = set()


def _check_static(f: h5py.File, path: Path) -> None:
    """Refuse a file whose static pieces do not match their checksum; warn once
    about a file of a version before the checksum (it cannot be checked)."""
    version = _decode(f.attrs.get("format_version"))
    if version < STATIC_CRC_FORMAT_VERSION:
        if _sealed(f):  # a version lowered by hand (or by damage) would turn the check off
            raise DamagedFileError(
                f"run file '{path}' is damaged: it says format_version {version}, older "
                "than the checksum of its configuration, but carries that checksum")
        key = str(path.resolve())
        if key not in _WARNED:
            _WARNED.add(key)
            log.warning("run file '%s' is of format_version %s, without the checksum of "
                        "its configuration: damage to it cannot be detected", path, version)
        return
    for group in ("timeseries", "final"):
        if group not in f:
            raise FileFormatError(f"run file '{path}' has no '{group}' group")
    from granular_clock.io.appender import read_commit

    try:
        commit = read_commit(f)
        expected = (int(commit["static_crc"]) if commit is not None
                    else int(_decode(f.attrs["static_crc"])))
    except (KeyError, ValueError, TypeError, OSError, RuntimeError) as exc:
        raise DamagedFileError(f"run file '{path}' is damaged: no good checksum of its "
                               f"configuration ({exc})") from exc
    try:
        actual = static_crc(f)
    except (KeyError, ValueError, TypeError, OSError, RuntimeError) as exc:
        raise DamagedFileError(f"run file '{path}' is damaged: its configuration cannot "
                               f"be checked against its checksum ({exc})") from exc
    if actual != expected:
        raise DamagedFileError(
            f"run file '{path}' is damaged: its configuration, species or layout do not "
            "match their checksum (static_crc)")


# ---------------------------------------------------------------------------- reading


def _decode(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def _open(path: Path) -> h5py.File:
    """Open a run file for reading, raising FileFormatError for anything wrong."""
    if not path.exists():
        raise FileFormatError(f"run file '{path}' does not exist")
    if path.is_dir():
        raise FileFormatError(f"run file '{path}' is a directory, not an HDF5 file")
    try:
        try:
            f = h5py.File(path, "r")
        except OSError as exc:
            if "already open for write" not in str(exc):
                raise
            # an append-only file being written (or whose writer was killed)
            f = h5py.File(path, "r", swmr=True)
    except OSError as exc:
        raise FileFormatError(
            f"run file '{path}' is not a readable HDF5 file (corrupt or truncated?): {exc}"
        ) from exc
    try:
        _check_format(f, path)
        _check_static(f, path)
    except BaseException:
        f.close()
        raise
    return f


def _check_format(f: h5py.File, path: Path) -> None:
    fmt = _decode(f.attrs.get("format"))
    if fmt != FORMAT:
        found = "no 'format' attribute" if fmt is None else f"format {fmt!r}"
        raise FileFormatError(
            f"'{path}' is an HDF5 file but not a granular_clock run file "
            f"({found}; expected {FORMAT!r})"
        )
    version = _decode(f.attrs.get("format_version"))
    if isinstance(version, bool) or not isinstance(version, int):
        raise FileFormatError(f"run file '{path}' has a bad format_version {version!r}")
    if version > FORMAT_VERSION:
        raise FileFormatError(
            f"run file '{path}' has format_version {version}, newer than this "
            f"granular_clock {__version__} reads (up to {FORMAT_VERSION}); upgrade the package"
        )


def _snapshot_skip(group: h5py.Group) -> tuple[str, ...]:
    """The datasets of ``/snapshots`` that are not rows of snapshots: the
    dimensions ``frame`` (files before the CF conventions) and ``disc``, and the
    per-disc constants (``species``, ``diameter`` [disc]).  Rows are ``t``
    [frames] and the ``[frames, N]`` fields."""
    return tuple(key for key, item in group.items()
                 if isinstance(item, h5py.Dataset) and key != "t" and item.ndim < 2)


def _read_group(group: h5py.Group, skip: tuple[str, ...] = (),
                rows: int | None = None) -> dict[str, np.ndarray]:
    """Every dataset of ``group`` (but ``skip``), the first ``rows`` rows of each
    (the committed ones of an append-only file) if given."""
    from granular_clock.io.appender import read_live

    out = {}
    live = group.file.swmr_mode
    for key, item in group.items():
        if key in skip or not isinstance(item, h5py.Dataset):
            continue
        if live:  # a file being written: see the rows appended since it was opened
            out[key] = read_live(item, rows)
        else:
            out[key] = item[()] if rows is None or item.ndim == 0 else item[:rows]
    return out


def read_run(path: str | Path, *, load_checkpoint: bool = False,
             load_snapshots: bool = True) -> RunData:
    """Read a run file written by [`write_run`][granular_clock.io.runfile.write_run].

    Parameters
    ----------
    path : str or Path
        The run file.
    load_checkpoint : bool
        Also load the checkpoint arrays (needed to resume; can be large).
    load_snapshots : bool
        Load the snapshots (``False``: ``snapshots`` is a
        [`LazySnapshots`][granular_clock.io.runfile.LazySnapshots] that reads a field from the file
        when asked).

    Returns
    -------
    RunData

    Raises
    ------
    FileFormatError
        If the file is missing, not HDF5, corrupt or truncated, not a run file,
        of a newer format version, or lacks a checkpoint while
        ``load_checkpoint=True``.  The message names the path and the problem.
    """
    path = Path(path)
    f = _open(path)
    try:
        with f:
            return _read_open_run(f, path, load_checkpoint, load_snapshots)
    except FileFormatError:
        raise
    except (OSError, KeyError, ValueError, TypeError, RuntimeError) as exc:
        raise FileFormatError(f"run file '{path}' is damaged or incomplete: {exc}") from exc


def _read_open_run(f: h5py.File, path: Path, load_checkpoint: bool,
                   load_snapshots: bool = True) -> RunData:
    for group in ("timeseries", "final"):
        if group not in f:
            raise FileFormatError(f"run file '{path}' has no '{group}' group")
    attrs = {key: _decode(value) for key, value in f.attrs.items()}
    try:
        config = SimulationConfig.from_json(attrs["config"])
    except (KeyError, ValueError, TypeError) as exc:  # UserInputError is a ValueError
        raise FileFormatError(f"run file '{path}' has a bad 'config' attribute: {exc}") from exc

    from granular_clock.io.appender import read_commit_and_slot

    try:
        # a commit and the state it names, read together first: the rows it counts
        # never change afterwards (the file is append-only), whatever the writer does
        commit, slot = read_commit_and_slot(f, need_slot=load_checkpoint)
    except ValueError as exc:
        raise FileFormatError(f"run file '{path}': {exc}") from exc
    rows = None if commit is None else commit["n_samples"]
    frames = None if commit is None else commit["n_frames"]
    timeseries: dict[str, Any] = _read_group(f["timeseries"], skip=_TIMESERIES_DIMENSIONS,
                                             rows=rows)
    if "t" not in timeseries:
        raise FileFormatError(f"run file '{path}' has no 'timeseries/t' dataset")
    for key in list(timeseries):
        if _is_extra_dimension(f["timeseries"][key]):
            del timeseries[key]
    if "events" in timeseries:
        timeseries["event_kinds"] = json.loads(_decode(f["timeseries/events"].attrs["kinds"]))

    snapshots: Mapping[str, np.ndarray] | None = None
    if "snapshots" in f:
        if load_snapshots:
            snapshots = _read_group(f["snapshots"], skip=_snapshot_skip(f["snapshots"]),
                                    rows=frames)
            if frames == 0:  # an append-only file of a run without snapshots
                snapshots = None
        elif "t" in f["snapshots"] and (frames if frames is not None
                                        else f["snapshots/t"].shape[0]):
            snapshots = LazySnapshots(path, frames)

    final: dict[str, Any] = _read_group(f["final"], skip=("disc",))
    missing = sorted(set(FINAL_LAYOUT) - set(final))
    if missing:
        raise FileFormatError(f"run file '{path}' lacks final datasets {missing}")
    final["t"] = np.float64(f["final"].attrs["t"])

    checkpoint = checkpoint_meta = None
    if commit is not None:
        from granular_clock.io.appender import read_changes

        changes = read_changes(f, commit)
        if changes:
            attrs["changes"] = json.dumps(changes)
        complete = bool(commit["complete"])
        attrs["complete"] = complete
        if complete and not load_checkpoint:
            slot = None  # the final group holds the state
        attrs["final_collisions"] = commit["final_collisions"]
        stopped = str(attrs.pop("stopped_by", "")).strip()
        if complete and stopped:
            attrs["stopped_by"] = stopped
        if slot is not None and not complete:  # the state at the last checkpoint
            for key in ("x", "y", "vx", "vy"):
                final[key] = slot[f"final_{key}"]
            final["t"] = np.float64(slot["clock"][0])
        if slot is not None:
            checkpoint_meta = json.loads(_decode(f["checkpoint"].attrs.get("meta", "{}")))
            checkpoint_meta.update(next_sample=commit["next_sample"],
                                   next_snapshot=commit["next_snapshot"],
                                   generation=commit["generation"],
                                   n_crossings=commit["n_crossings"])
            if load_checkpoint:
                checkpoint = {k: v for k, v in slot.items() if not k.startswith("final_")}
        elif load_checkpoint:
            raise FileFormatError(
                f"run file '{path}' has no checkpoint to resume from (its writer was "
                "stopped before the first one)")
    elif "checkpoint" in f:
        checkpoint_meta = json.loads(_decode(f["checkpoint"].attrs.get("meta", "{}")))
        if load_checkpoint:
            checkpoint = _read_group(f["checkpoint"])
    elif load_checkpoint:
        raise FileFormatError(
            f"run file '{path}' has no checkpoint to resume from "
            f"(complete={bool(attrs.get('complete'))})"
        )

    json_names = json.loads(attrs.get("json_attrs", "[]")) + (["changes"] if "changes" in attrs
                                                                else [])
    config_keys = set(config.to_dict())
    other = {}
    for key, value in attrs.items():
        if key in config_keys or (key in _RESERVED_ROOT_ATTRS and key not in ("created", "units")):
            continue
        other[key] = json.loads(value) if key in json_names or key == "units" else value

    if "changes" in other:  # changes made to the running simulation, after the writers
        other["history"] = list(other.get("history") or []) + list(other["changes"])
    return RunData(
        path=path,
        config=config,
        package_version=str(attrs.get("package_version", "")),
        complete=bool(attrs.get("complete", False)),
        species_names=json.loads(attrs["species_names"]),
        timeseries=timeseries,
        snapshots=snapshots,
        final=final,
        checkpoint=checkpoint,
        checkpoint_meta=checkpoint_meta,
        attrs=other,
    )


class LazySnapshots(Mapping[str, np.ndarray]):
    """The snapshots of a run file, read field by field when asked (``x``,
    ``y``, ``vx``, ``vy`` [frames, N], ``t`` [frames]): a run's snapshots can be
    larger than memory.  Each access opens the file and reads one array."""

    def __init__(self, path: str | Path, frames: int | None = None) -> None:
        self.path = Path(path)
        self.frames = frames
        with _open(self.path) as f:
            skip = _snapshot_skip(f["snapshots"])
            self._keys = [k for k in f["snapshots"] if k not in skip]
            if self.frames is None:
                self.frames = int(f["snapshots/t"].shape[0])

    def __getitem__(self, key: str) -> np.ndarray:
        if key not in self._keys:
            raise KeyError(key)
        with _open(self.path) as f:
            return f["snapshots"][key][: self.frames]

    def __iter__(self) -> Iterator[str]:
        return iter(self._keys)

    def __len__(self) -> int:
        return len(self._keys)

    def __repr__(self) -> str:
        return f"LazySnapshots({str(self.path)!r}, frames={self.frames})"


def _is_extra_dimension(dataset: h5py.Dataset) -> bool:
    name = _decode(dataset.attrs.get("NAME", b""))
    return dataset.attrs.get("CLASS") == b"DIMENSION_SCALE" and str(name).startswith(
        _PURE_DIMENSION
    )


def read_root_attrs(path: str | Path) -> dict[str, Any]:
    """Root attributes of a run file (cheap: no arrays read), decoded to Python types."""
    path = Path(path)
    f = _open(path)
    with f:
        return {key: _decode(value) for key, value in f.attrs.items()}


def open_timeseries(path: str | Path) -> xarray.Dataset:
    """The ``/timeseries`` group as an in-memory ``xarray.Dataset``.

    Dimensions: ``t`` (the sample times, an index: ``ds.sel(t=...)``),
    ``species`` (coordinate: species names), ``side`` (coordinate ``["L",
    "R"]``), ``compartment`` and ``kind`` (event kind names).  Every variable
    has the CF attributes ``units`` (pint syntax, ``granular_clock.units.ureg``) and ``long_name``,
    ``t`` also ``axis = "T"``, for files written before the CF conventions too (their ``sample``
    dimension becomes ``t``). The root attributes of the file (format, package version, config JSON,
    ``complete`` as 0/1, ...) are the dataset's attributes. The data is loaded and the file closed.

    Parameters
    ----------
    path : str or Path
        A run file.

    Raises
    ------
    FileFormatError
        As [`read_run`][granular_clock.io.runfile.read_run].
    """
    import xarray

    from granular_clock.io.appender import read_commit
    from granular_clock.io.conventions import cf_dataset

    path = Path(path)
    root = read_root_attrs(path)
    with _open(path) as f:
        live = f.swmr_mode
        try:
            commit = read_commit(f)
        except ValueError as exc:
            raise FileFormatError(f"run file '{path}': {exc}") from exc
    options: dict[str, Any] = {"driver_kwds": {"swmr": True}} if live else {}
    try:
        with xarray.open_dataset(path, group="timeseries", engine="h5netcdf",
                                 phony_dims="access", **options) as dataset:
            dimension = str(dataset["t"].dims[0])  # "sample" before the CF conventions
            if commit is not None:  # only the committed rows of an append-only file
                dataset = dataset.isel({dimension: slice(0, commit["n_samples"])})
            dataset = dataset.load()
    except (OSError, KeyError, ValueError) as exc:
        raise FileFormatError(f"run file '{path}': cannot open /timeseries: {exc}") from exc
    if dimension != "t":
        dataset = dataset.swap_dims({dimension: "t"})
    dataset = cf_dataset(dataset)
    if commit is not None:
        root["complete"] = bool(commit["complete"])
        root["final_collisions"] = commit["final_collisions"]
        root["stopped_by"] = str(root.get("stopped_by", "")).strip()
    for key, value in root.items():
        if isinstance(value, bool):
            value = int(value)  # netCDF attributes cannot be bool
        dataset.attrs[key] = value
    return dataset
