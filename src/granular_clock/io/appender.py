"""Append-only run files: a run writes its samples and snapshots as they are made.

A `RunAppender` keeps the run file open for the run's whole life in
HDF5's single-writer/multiple-reader (SWMR) mode.  The layout is the run file's
(``docs/files.md``), with every time series and snapshot dataset chunked and
growing along its first axis, the dimension ``t`` (the dataset ``t`` of its
group, a netCDF coordinate variable), the CF attributes and the per-disc
constants of the snapshots (``species``, ``diameter`` [disc], which do not grow)
stamped by `granular_clock.io.conventions.stamp_conventions` before SWMR
mode starts, and the checkpoint in two slots:

    /checkpoint/slot0/<name>, /checkpoint/slot1/<name>
                              engine state arrays (bit for bit) and the state's
                              final_x, final_y, final_vx, final_vy [N]
    /checkpoint/commit        int64 [COMMIT_FIELDS]: which slot holds the last
                              good checkpoint, how many samples and snapshots it
                              covers, checksums (of the slot, of what defines
                              the system, of the record)

A checkpoint appends the rows made since the last one, writes the engine state
into the slot *not* named by the commit record, flushes, and only then rewrites
the commit record (one 80-byte chunk) and flushes again.  Its cost is the new rows
plus the state, whatever the length of the run.  Because SWMR orders HDF5's
metadata writes so that the file is consistent at every moment, a ``SIGKILL`` at
any instant leaves a file whose commit record names a complete checkpoint and
rows that all exist; rows written after the last commit are ignored by
`granular_clock.io.read_run` and made again, bit for bit, on resume.

Every chunked dataset carries HDF5's Fletcher-32 checksum, and the commit record
the CRC-32 of its slot and of the pieces that define the system (the
configuration's attributes, the per-disc constants, the axes' labels:
`granular_clock.io.runfile.seal_static`), so bytes damaged on disk give a
clear read error rather than wrong numbers or a resume with the wrong physics.

While the run goes on (or after it was killed) the file is marked as open for
writing: `granular_clock.io.read_run` opens it in SWMR-read mode; other
programs can do the same (``h5py.File(path, "r", swmr=True)``).  A run that ends
normally closes the file, which then opens in any HDF5 (1.10 or later) or
netCDF-4 reader: the object formats are bounded by `LIBVER`.  (A killed
file opens in others once ``h5clear -s`` has cleared its mark, on a copy.)
Resuming or forking a run builds a new file from the source's committed prefix
(one copy, written to a temporary name and renamed into place).
"""

from __future__ import annotations

import errno
import json
import os
import time
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from granular_clock.config import SimulationConfig
from granular_clock.errors import UserInputError
from granular_clock.io.atomic import fsync_path, remove_stale_temporaries, temporary_path
from granular_clock.io.conventions import cf_units, stamp_conventions
from granular_clock.io.runfile import (
    FINAL_LAYOUT,
    SNAPSHOT_LAYOUT,
    TIMESERIES_LAYOUT,
    _attach,
    _label_dimension,
    _labels,
    _prepare_root_attrs,
    seal_static,
)

#: Layout version of append-only files (``format_version`` root attribute): 3
#: since the commit record holds the checksum of the pieces that define the
#: system (``static_crc``, `granular_clock.io.runfile.seal_static`); 2
#: before.
APPEND_FORMAT_VERSION = 3

#: HDF5 object-format bounds of append-only files: the oldest that SWMR allows
#: (``v110``: SWMR needs superblock version 3 and the 1.10 chunk indexes), and no
#: newer, so that HDF5 1.10 and later (``h5dump``, ``ncdump`` of netCDF-C 4.7 and
#: later, h5py >= 3.10 whatever HDF5 it was built with) read the file, whatever
#: HDF5 writes it.  ``"latest"`` would let HDF5 2.0 write object formats that
#: HDF5 1.10 to 1.14 refuse (``docs/install.md``).
LIBVER = ("v110", "v110")

#: Fields of ``/checkpoint/commit``.
COMMIT_FIELDS = (
    "generation",      # number of checkpoints committed
    "slot",            # 0 or 1: the slot holding the committed state
    "n_samples",       # committed rows of every /timeseries dataset
    "n_frames",        # committed rows of every /snapshots dataset
    "next_sample",     # the sampler's next index (resume)
    "next_snapshot",   # the snapshot writer's next index (resume)
    "complete",        # 1 once the run reached its stop condition
    "slot_crc",        # CRC-32 of the committed slot's bytes
    "final_collisions",
    "n_changes",       # committed rows of /changes
    "n_crossings",     # committed rows of every /crossings dataset
    "static_crc",      # CRC-32 of what defines the system (runfile.seal_static)
    "commit_crc",      # CRC-32 of the fields above
)
_C = {name: k for k, name in enumerate(COMMIT_FIELDS)}
#: The commit record of format_version 2 (no ``static_crc``), spelt out: the
#: layouts of older files do not move when fields are added to COMMIT_FIELDS.
COMMIT_FIELDS_BEFORE_STATIC = (
    "generation", "slot", "n_samples", "n_frames", "next_sample", "next_snapshot",
    "complete", "slot_crc", "final_collisions", "n_changes", "n_crossings", "commit_crc",
)
#: The commit record of files written before the crossing record (no
#: ``n_crossings``): read as such, with ``n_crossings = 0``.
COMMIT_FIELDS_BEFORE_CROSSINGS = tuple(f for f in COMMIT_FIELDS_BEFORE_STATIC
                                       if f != "n_crossings")
#: The layouts of the commit record by their number of fields.
_COMMIT_LAYOUTS = {len(names): names for names in
                   (COMMIT_FIELDS, COMMIT_FIELDS_BEFORE_STATIC, COMMIT_FIELDS_BEFORE_CROSSINGS)}

#: Final-state columns kept in each checkpoint slot (positions at the checkpoint).
SLOT_FINAL = ("x", "y", "vx", "vy")

#: Free space a commit leaves on the disk beyond what it writes (HDF5 allocates
#: whole chunks and metadata blocks): a commit that would leave less is refused
#: before it writes anything, so the file keeps its last good state and closes
#: cleanly.  (HDF5 cannot recover from a write that fails half-way: the library
#: may crash when such a file is closed.)
SPACE_MARGIN = 1 << 20

#: Bytes of one record of ``/changes`` (a JSON object).
CHANGE_BYTES = 1024

#: Target bytes of a chunk of a growing dataset.
CHUNK_BYTES = 1 << 16
#: Compression of snapshot chunks: deflate (standard: netCDF-C and every HDF5
#: reader have it) at its fastest level, after byte shuffling.
SNAPSHOT_COMPRESSION = {"compression": "gzip", "compression_opts": 1, "shuffle": True}

#: The ``/crossings`` datasets: dtype, units, description.
CROSSING_LAYOUT = {
    "t": (np.float64, "sqrt(sigma1/g)", "time of the crossing (exact)"),
    "disc": (np.int64, "1", "index of the disc (as in /final)"),
    "species": (np.int64, "1", "species of the disc (index into the species list)"),
    "from": (np.int64, "1", "compartment left (0 = leftmost)"),
    "to": (np.int64, "1", "compartment entered"),
}

#: Attribute of ``/crossings``: 1 where every commit wrote, with the rows the engine
#: had recorded, the crossings pending at its time (so the committed rows are the
#: whole record up to the commit, in time order); files without it hold only the
#: recorded rows, and a reader adds the pending ones from the committed state.
PENDING_INCLUDED = "pending_included"

_PURE = b"This is a netCDF dimension but not a netCDF variable."


def _unlimited_dimension(group: h5py.Group, name: str) -> h5py.Dataset:
    """A netCDF-4 unlimited dimension without a coordinate variable (the crossings'
    times need not be unique, and files from before ``pending_included`` hold them in
    the order found): readers take its length from the variables attached to it."""
    dataset = group.create_dataset(name, shape=(0,), maxshape=(None,), chunks=(1024,),
                                   dtype="f4")
    dataset.make_scale(_PURE + b"         0")
    return dataset


def _fixed_dimension(group: h5py.Group, name: str, size: int) -> h5py.Dataset:
    dataset = group.create_dataset(name, shape=(size,), dtype="f4")
    dataset.make_scale(_PURE + f"{size:10d}".encode())
    return dataset


def _growing(group: h5py.Group, name: str, row_shape: tuple[int, ...], dtype: Any,
             data: np.ndarray | None, **filters: Any) -> h5py.Dataset:
    row_bytes = max(int(np.prod(row_shape, dtype=np.int64)) * np.dtype(dtype).itemsize, 1)
    rows = int(max(1, CHUNK_BYTES // row_bytes))
    initial = 0 if data is None else data.shape[0]
    dataset = group.create_dataset(
        name, shape=(initial, *row_shape), maxshape=(None, *row_shape),
        chunks=(rows, *row_shape), dtype=dtype, fletcher32=True, **filters,
    )
    if data is not None and initial:
        dataset[...] = data
    return dataset


def _crc(arrays: Mapping[str, np.ndarray]) -> int:
    crc = 0
    for key in sorted(arrays):
        crc = zlib.crc32(np.ascontiguousarray(arrays[key]).tobytes(), crc)
    return crc


def _commit_crc(fields: np.ndarray) -> int:
    """CRC-32 of a commit record's fields before its last, ``commit_crc`` (the last
    field of every layout, with ``n_crossings`` or without)."""
    return zlib.crc32(np.ascontiguousarray(fields[:-1]).tobytes())


def read_commit(f: h5py.File) -> dict[str, int] | None:
    """The commit record of an append-only file as a dict (``None`` if the file
    has none).  Raises ``ValueError`` if the record is damaged."""
    if "checkpoint/commit" not in f:
        return None
    record = f["checkpoint/commit"]
    if f.swmr_mode:  # a file being written: see the writer's latest commit
        record.refresh()
    fields = np.asarray(record[()], dtype=np.int64)
    names = _COMMIT_LAYOUTS.get(fields.shape[0]) if fields.ndim == 1 else None
    if names is None or _commit_crc(fields) != int(fields[-1]):
        raise ValueError("its checkpoint commit record is damaged (checksum mismatch)")
    out = {name: int(fields[k]) for k, name in enumerate(names)}
    out.setdefault("n_crossings", 0)
    return out


def read_changes(f: h5py.File, commit: Mapping[str, int]) -> list[dict[str, Any]]:
    """The committed change records of an append-only file."""
    if "changes" not in f or not commit.get("n_changes"):
        return []
    return [json.loads(bytes(row).rstrip(b"\0")) for row in f["changes"][: commit["n_changes"]]]


#: Attempts of a reader of a file being written at a consistent read (a chunk the
#: writer rewrites while it is read fails its checksum; a slot rewritten while
#: it is read fails its CRC): each failure is read again, with a short pause.
LIVE_READ_ATTEMPTS = 50


def read_live(dataset: h5py.Dataset, rows: int | None) -> np.ndarray:
    """``dataset[:rows]`` of a file being written: refreshed to the writer's latest
    extent first, read again when a chunk was caught half-rewritten (committed
    rows never change; only the last chunk of a growing dataset is rewritten,
    with the same committed values)."""
    for attempt in range(LIVE_READ_ATTEMPTS):
        try:
            dataset.refresh()
            return dataset[()] if rows is None or dataset.ndim == 0 else dataset[:rows]
        except OSError:
            if attempt == LIVE_READ_ATTEMPTS - 1:
                raise
            time.sleep(0.002 * (attempt + 1))
    raise AssertionError("unreachable")


def read_slot(f: h5py.File, commit: Mapping[str, int]) -> dict[str, np.ndarray]:
    """The arrays of the committed checkpoint slot, checked against its CRC-32."""
    if commit["slot"] < 0:
        raise ValueError("it holds no checkpoint yet (killed before its first one)")
    group = f[f"checkpoint/slot{commit['slot']}"]
    arrays = {key: (read_live(group[key], None) if f.swmr_mode else group[key][()])
              for key in group}
    if _crc(arrays) != commit["slot_crc"]:
        raise ValueError("its checkpoint is damaged (checksum mismatch)")
    return arrays


def read_commit_and_slot(f: h5py.File, *, need_slot: bool
                         ) -> tuple[dict[str, int] | None, dict[str, np.ndarray] | None]:
    """The commit record and the slot it names (``None`` where there is none; the
    slot only if ``need_slot`` or the run is not complete).  In a file being
    written the writer may commit again while the slot is read: the pair is read
    again until the slot's CRC matches a commit that did not move."""
    attempts = LIVE_READ_ATTEMPTS if f.swmr_mode else 1
    for attempt in range(attempts):
        commit = read_commit(f)
        if commit is None or commit["slot"] < 0 or (commit["complete"] and not need_slot):
            return commit, None
        try:
            return commit, read_slot(f, commit)
        except (ValueError, OSError):
            if attempt == attempts - 1 or read_commit(f) == commit:
                raise  # the commit did not move: the slot is damaged
            time.sleep(0.002)
    raise AssertionError("unreachable")


def _append(datasets: Mapping[str, h5py.Dataset], rows: Mapping[str, np.ndarray],
            start: int) -> int:
    """Grow every dataset by the ``k`` rows of ``rows[name]`` (``k`` from
    ``rows["t"]``) after row ``start``; returns the new row count."""
    k = int(np.shape(rows["t"])[0])
    if not k:
        return start
    for name, dataset in datasets.items():
        dataset.resize(start + k, axis=0)
        dataset[start:] = rows[name]
    return start + k


class RunAppender:
    """The writer of one append-only run file (see the module docstring).

    Parameters
    ----------
    path : Path
        The run file.  It is built under a temporary name in the same folder and
        renamed onto ``path`` once its structure (and any copied prefix) is
        written, so an existing file is replaced only by a readable one.
    config : SimulationConfig
    series : mapping
        Every time series (``t`` among them): ``name -> (dims, dtype)`` or
        ``(dims, dtype, units, description)``, with ``dims`` the axes after the
        sample axis ``t`` (names among ``species``, ``side``, ``compartment``,
        ``kind`` or ``<name>_dim<k>`` for others) and their sizes in ``sizes``.
        The units and descriptions of the series of ``docs/files.md`` are the
        layout's; the others' ``units`` must parse with
        `granular_clock.units.ureg`.
    sizes : mapping
        Size of each dimension named in ``series``.
    event_kinds : list of str
    static : mapping
        The constant final columns ``diameter``, ``mass``, ``species`` [N].
    template : mapping
        An engine state (``Simulation.state_dict()``): names, dtypes and shapes
        of the checkpoint arrays.
    extra_attrs : mapping
        More root attributes (``history``...), as for `write_run`.
    prefix : mapping, optional
        Rows to start from: ``timeseries`` (name -> array), ``snapshots``
        (name -> array) and ``checkpoint`` (state arrays), ``commit`` (dict), the
        committed content of the run being resumed or forked.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        config: SimulationConfig,
        series: Mapping[str, tuple[tuple[str, ...], Any]],
        sizes: Mapping[str, int],
        event_kinds: list[str],
        static: Mapping[str, np.ndarray],
        template: Mapping[str, np.ndarray],
        extra_attrs: Mapping[str, Any],
        prefix: Mapping[str, Any] | None = None,
    ) -> None:
        self.path = Path(path)
        self.config = config
        self.n_discs = config.n_discs
        remove_stale_temporaries(self.path)  # left by a writer killed while copying
        tmp = temporary_path(self.path)
        prefix = prefix or {}
        need = sum(np.asarray(a).nbytes for a in template.values()) * 2
        for part in ("timeseries", "snapshots"):
            data = prefix.get(part) or {}
            need += sum(np.asarray(data[k]).nbytes for k in data)
        self._check_free(self.path, need)
        self._f = h5py.File(tmp, "w", libver=LIBVER)
        try:
            self._build(config, series, sizes, event_kinds, static, template, extra_attrs,
                        prefix)
            self._f.flush()
            fsync_path(tmp)
            os.replace(tmp, self.path)
            fsync_path(self.path.parent if str(self.path.parent) else Path("."))
            self._f.swmr_mode = True
        except BaseException:
            self._f.close()
            tmp.unlink(missing_ok=True)
            raise

    # -- building ----------------------------------------------------------------------
    def _build(self, config, series, sizes, event_kinds, static, template, extra_attrs,
               prefix) -> None:
        f = self._f
        attrs, json_names = _prepare_root_attrs(config, False, extra_attrs)
        attrs["format_version"] = np.int64(APPEND_FORMAT_VERSION)
        for key, value in attrs.items():
            f.attrs[key] = value
        f.attrs["json_attrs"] = json.dumps(json_names)
        # the attributes finish() rewrites, created now with their final size
        f.attrs["stopped_by"] = np.bytes_("".ljust(16))
        f.attrs["final_collisions"] = np.int64(0)

        commit = prefix.get("commit")
        ts_prefix = prefix.get("timeseries") or {}
        group = f.create_group("timeseries")
        group.attrs["description"] = (
            "observables sampled every sample_interval of simulated time")
        scales: dict[str, h5py.Dataset] = {}  # "sample": the dataset t
        labels = _labels(config, list(event_kinds))
        self._series: dict[str, h5py.Dataset] = {}
        # t first: the dimension (netCDF coordinate variable) of every series
        names = ["t", *(name for name in series if name != "t")]
        for name in names:
            dims, dtype, *described = series[name]
            for dim in dims:
                if dim not in scales:
                    if dim in labels:
                        scales[dim] = _label_dimension(group, dim, *labels[dim])
                    else:
                        scales[dim] = _fixed_dimension(group, dim, int(sizes[dim]))
            row = tuple(int(sizes[d]) for d in dims)
            data = ts_prefix.get(name)
            if data is not None:
                data = np.asarray(data, dtype=dtype)[: commit["n_samples"]]
            dataset = _growing(group, name, row, dtype, data)
            if name == "t":
                dataset.make_scale("t")
                scales["sample"] = dataset
            else:
                _attach(dataset, [scales[d] for d in ("sample", *dims)])
            if name in TIMESERIES_LAYOUT:
                dataset.attrs["units"] = TIMESERIES_LAYOUT[name][2]
                dataset.attrs["description"] = TIMESERIES_LAYOUT[name][3]
            elif described:  # an observable of the user's
                units, description = described
                try:
                    cf_units(units)
                except ValueError as exc:
                    raise UserInputError(f"observable {name!r}: {exc}") from None
                dataset.attrs["units"] = units
                dataset.attrs["description"] = description or name
            if name == "events":
                dataset.attrs["kinds"] = json.dumps(list(event_kinds))
            self._series[name] = dataset
        self.n_samples = 0 if commit is None else commit["n_samples"]

        snaps = f.create_group("snapshots")
        snaps.attrs["description"] = "full states every snapshot_interval of simulated time"
        disc = _fixed_dimension(snaps, "disc", self.n_discs)
        sn_prefix = prefix.get("snapshots") or {}
        self._frames: dict[str, h5py.Dataset] = {}
        for name in SNAPSHOT_LAYOUT:  # t first: the dimension of the others
            data = sn_prefix.get(name)
            if data is not None:
                data = np.asarray(data, dtype=np.float64)[: commit["n_frames"]]
            if name == "t":
                dataset = frame = _growing(snaps, name, (), np.float64, data)
                frame.make_scale("t")
            else:
                dataset = _growing(snaps, name, (self.n_discs,), np.float64, data,
                                   **SNAPSHOT_COMPRESSION)
                _attach(dataset, [frame, disc])
            dataset.attrs["units"], dataset.attrs["description"] = SNAPSHOT_LAYOUT[name]
            self._frames[name] = dataset
        self.n_frames = 0 if commit is None else commit["n_frames"]

        final = f.create_group("final")
        final.attrs["t"] = np.float64(np.nan)
        final.attrs["description"] = (
            "state of every disc at simulated time t (attribute); positions and "
            "velocities are NaN until the run is complete")
        fdisc = _fixed_dimension(final, "disc", self.n_discs)
        self._final: dict[str, h5py.Dataset] = {}
        for name, (dtype, units, description) in FINAL_LAYOUT.items():
            if name in static:
                data = np.asarray(static[name], dtype=dtype)
            else:
                data = np.full(self.n_discs, np.nan, dtype=dtype)
            dataset = final.create_dataset(name, data=data, chunks=(max(self.n_discs, 1),),
                                           fletcher32=True)
            _attach(dataset, [fdisc])
            dataset.attrs["units"], dataset.attrs["description"] = units, description
            self._final[name] = dataset

        changes = f.create_dataset("changes", shape=(0,), maxshape=(None,), chunks=(64,),
                                   dtype=f"S{CHANGE_BYTES}", fletcher32=True)
        changes.attrs["description"] = (
            "changes made to a running simulation (user actions, the live view): one "
            "JSON record per row, also listed in the history by read_run")
        old_changes = [json.dumps(c).encode() for c in prefix.get("changes") or []]
        if old_changes:
            changes.resize((len(old_changes),))
            changes[...] = np.array(old_changes, dtype=f"S{CHANGE_BYTES}")
        self._changes = changes
        self.n_changes = len(old_changes)

        xg = f.create_group("crossings")
        xg.attrs["description"] = (
            "every passage of a disc's centre from one compartment to another, at its "
            "exact time, sorted by time; complete up to the time of the last commit "
            "(the crossings pending then, since each disc's last event, included)")
        xg.attrs[PENDING_INCLUDED] = np.int8(1)
        crossing = _unlimited_dimension(xg, "crossing")
        x_prefix = prefix.get("crossings")
        self._crossings: dict[str, h5py.Dataset] = {}
        for name, (dtype, units, description) in CROSSING_LAYOUT.items():
            data = None
            if x_prefix is not None and len(x_prefix["t"]):
                data = np.asarray(x_prefix[name], dtype=dtype)
            dataset = _growing(xg, name, (), dtype, data)
            _attach(dataset, [crossing])
            dataset.attrs["units"], dataset.attrs["description"] = units, description
            self._crossings[name] = dataset
        self.n_crossings = 0 if x_prefix is None else len(x_prefix["t"])

        ck = f.create_group("checkpoint")
        ck.attrs["description"] = (
            "engine state to resume the run, in two slots; /checkpoint/commit names the "
            "good one (fields: attribute fields)")
        ck.attrs["meta"] = json.dumps({"package_version": attrs["package_version"]})
        arrays = dict(template)
        for name in SLOT_FINAL:
            arrays[f"final_{name}"] = np.zeros(self.n_discs)
        self._slots = []
        self.slot_bytes = int(sum(np.asarray(a).nbytes for a in arrays.values()))
        for k in range(2):
            slot = ck.create_group(f"slot{k}")
            datasets = {}
            for name, array in arrays.items():
                array = np.asarray(array)
                datasets[name] = slot.create_dataset(
                    name, data=array, chunks=array.shape if array.size else None,
                    fletcher32=bool(array.size))
            self._slots.append(datasets)
        # CF attributes and the per-disc constants of /snapshots, before SWMR
        # mode (which allows no new objects or attributes); then the checksum of
        # what defines the system, which every commit record carries
        stamp_conventions(f)
        self.static_crc = seal_static(f)
        record = ck.create_dataset("commit", shape=(len(COMMIT_FIELDS),), dtype=np.int64,
                                   chunks=(len(COMMIT_FIELDS),))
        record.attrs["fields"] = json.dumps(list(COMMIT_FIELDS))
        self._commit = record
        self.generation = 0
        self.slot = 1  # the next checkpoint goes to slot 0
        if commit is not None:
            # the resumed state becomes slot 0's committed content
            state = dict(prefix["checkpoint"])
            for name in SLOT_FINAL:
                state[f"final_{name}"] = np.asarray(prefix["positions"][name])
            state = {name: np.asarray(state[name]) for name in self._slots[0]}
            self._write_slot(0, state)
            self.slot = 0
            self.generation = commit["generation"]
            self._write_commit(0, commit["next_sample"], commit["next_snapshot"], state, 0, 0)
        else:  # generation 0, slot -1: no checkpoint yet
            self._write_commit(-1, 0, 0, {}, 0, 0)

    # -- writing -----------------------------------------------------------------------
    def ensure_space(self, nbytes: int) -> None:
        """Raise ``OSError(ENOSPC)`` unless the disk has room for ``nbytes`` more plus
        `SPACE_MARGIN` (called before a commit writes anything)."""
        self._check_free(self.path, nbytes)

    @staticmethod
    def _check_free(path: Path, nbytes: int) -> None:
        try:
            st = os.statvfs(path.parent if str(path.parent) else ".")
        except OSError:
            return
        free = st.f_bavail * st.f_frsize
        if free < nbytes + SPACE_MARGIN:
            raise OSError(errno.ENOSPC, f"{os.strerror(errno.ENOSPC)}: {free} bytes free, a "
                          f"checkpoint needs about {nbytes + SPACE_MARGIN}")

    def commit_bytes(self, rows: Mapping[str, np.ndarray],
                     frames: Mapping[str, np.ndarray] | None) -> int:
        """Upper estimate of what a commit of ``rows`` and ``frames`` writes."""
        total = self.slot_bytes + sum(np.asarray(a).nbytes for a in rows.values())
        if frames is not None:
            total += sum(np.asarray(a).nbytes for a in frames.values())
        return total + CHUNK_BYTES * (len(self._series) + len(self._frames)
                                      + len(self._crossings))

    def append_samples(self, rows: Mapping[str, np.ndarray]) -> None:
        """Append ``k`` rows to every time series (``rows[name]`` has shape [k, ...])."""
        self.n_samples = _append(self._series, rows, self.n_samples)

    def append_frames(self, frames: Mapping[str, np.ndarray]) -> None:
        """Append ``j`` snapshots (``frames["t"]`` [j], the others [j, N])."""
        self.n_frames = _append(self._frames, frames, self.n_frames)

    def append_changes(self, changes: list[dict[str, Any]]) -> None:
        """Append change records (JSON-able dicts of at most `CHANGE_BYTES`)."""
        if not changes:
            return
        rows = []
        for change in changes:
            text = json.dumps(change, sort_keys=True).encode()
            if len(text) > CHANGE_BYTES:
                raise ValueError(f"a change record is longer than {CHANGE_BYTES} bytes: "
                                 f"{text[:80]!r}...")
            rows.append(text)
        start = self.n_changes
        self._changes.resize((start + len(rows),))
        self._changes[start:] = np.array(rows, dtype=f"S{CHANGE_BYTES}")
        self.n_changes = start + len(rows)

    def append_crossings(self, record: Mapping[str, np.ndarray]) -> None:
        """Append crossing rows (``t, disc, species, from, to`` [k] each)."""
        self.n_crossings = _append(self._crossings, record, self.n_crossings)

    def _write_slot(self, slot: int, arrays: Mapping[str, np.ndarray]) -> None:
        for name, dataset in self._slots[slot].items():
            dataset[...] = arrays[name]

    def _write_commit(self, slot: int, next_sample: int, next_snapshot: int,
                      arrays: Mapping[str, np.ndarray], complete: int,
                      final_collisions: int) -> None:
        fields = np.zeros(len(COMMIT_FIELDS), dtype=np.int64)
        fields[_C["generation"]] = self.generation
        fields[_C["slot"]] = slot
        fields[_C["n_samples"]] = self.n_samples
        fields[_C["n_frames"]] = self.n_frames
        fields[_C["next_sample"]] = next_sample
        fields[_C["next_snapshot"]] = next_snapshot
        fields[_C["complete"]] = complete
        fields[_C["slot_crc"]] = _crc(arrays)
        fields[_C["final_collisions"]] = final_collisions
        fields[_C["n_changes"]] = self.n_changes
        fields[_C["n_crossings"]] = self.n_crossings
        fields[_C["static_crc"]] = self.static_crc
        fields[_C["commit_crc"]] = _commit_crc(fields)
        self._commit[...] = fields

    def checkpoint(self, state: Mapping[str, np.ndarray], positions: Mapping[str, np.ndarray],
                   *, next_sample: int, next_snapshot: int, complete: bool = False,
                   final_collisions: int = 0) -> None:
        """Commit a checkpoint: the engine ``state`` (``Simulation.state_dict()``) and
        the discs' ``positions`` (``x, y, vx, vy`` now) go to the free slot; then
        the commit record names it, with the rows appended so far."""
        slot = 1 - self.slot
        arrays = dict(state)
        for name in SLOT_FINAL:
            arrays[f"final_{name}"] = positions[name]
        arrays = {name: np.asarray(arrays[name]) for name in self._slots[slot]}
        self._write_slot(slot, arrays)
        self._f.flush()
        self.generation += 1
        self._write_commit(slot, next_sample, next_snapshot, arrays, int(complete),
                           final_collisions)
        self._f.flush()
        self.slot = slot

    def finish(self, state: Mapping[str, np.ndarray], final: Mapping[str, Any], *,
               next_sample: int, next_snapshot: int, stopped_by: str,
               final_collisions: int) -> None:
        """The last checkpoint (marked complete), the ``final`` group, then close
        the file and set the root attributes ``complete``, ``stopped_by`` and
        ``final_collisions`` (created with their size at the start, so this
        rewrites them in place)."""
        for name in SLOT_FINAL:
            self._final[name][...] = final[name]
        self.checkpoint(state, final, next_sample=next_sample, next_snapshot=next_snapshot,
                        complete=True, final_collisions=final_collisions)
        self.close()
        with h5py.File(self.path, "r+") as f:
            f["final"].attrs["t"] = np.float64(final["t"])
            f.attrs["complete"] = np.int8(1)  # not bool: netCDF-C drops those
            f.attrs["stopped_by"] = np.bytes_(stopped_by.ljust(16)[:16])
            f.attrs["final_collisions"] = np.int64(final_collisions)

    def close(self) -> None:
        """Close the file (it stays marked as being written if the run is not
        finished; see the module docstring)."""
        if self._f.id.valid:
            self._f.close()
