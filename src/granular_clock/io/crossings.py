"""Reading the crossing record of a run file (``/crossings``, see
[`granular_clock.md.crossings`][granular_clock.md.crossings])."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from granular_clock.errors import FileFormatError
from granular_clock.md.crossings import (
    CROSSING_KEYS,
    concat_records,
    pending_crossings,
    sort_record,
)


def read_crossings(path: str | Path, *, pending: bool = True) -> dict[str, np.ndarray] | None:
    """The crossings of a run file up to its committed time, sorted by time.

    Parameters
    ----------
    path : str or Path
        A run file (complete, or being written: the committed rows are read).
    pending : bool
        For a file whose rows lack the crossings pending at the commit (one
        written before ``/crossings`` had the attribute ``pending_included``):
        add those made since each disc's last event before the committed state
        (those the engine writes at the disc's next event), so that the record is
        complete up to the committed time.  ``False``: only the rows written.
        Files with ``pending_included`` hold the whole record: both give it.

    Returns
    -------
    dict or None
        ``t`` (float64), ``disc``, ``species``, ``from``, ``to`` (int64), ``[k]``
        each; ``None`` for a file without a crossing record (one written before the
        record existed, or by [`write_run`][granular_clock.io.runfile.write_run]).
    """
    from granular_clock.config import SimulationConfig
    from granular_clock.io.appender import read_commit_and_slot
    from granular_clock.io.runfile import _decode, _open
    from granular_clock.md import layout

    path = Path(path)
    f = _open(path)
    with f:
        if "crossings" not in f:
            return None
        complete = includes_pending(f)
        try:
            commit, slot = read_commit_and_slot(f, need_slot=pending and not complete)
        except ValueError as exc:
            raise FileFormatError(f"run file '{path}': {exc}") from exc
        record = read_rows(f, 0 if commit is None else commit["n_crossings"])
        if not pending or complete or slot is None:
            return record
        config = SimulationConfig.from_json(_decode(f.attrs["config"]))
    names = layout.FDISC_NAMES
    fdisc = np.asarray(slot["fdisc"])
    species = np.asarray(slot["idisc"])[:, layout.IDISC_NAMES.index("species")]
    late = pending_crossings(fdisc[:, names.index("x")], fdisc[:, names.index("vx")],
                             fdisc[:, names.index("t_local")], float(slot["clock"][0]),
                             np.asarray(config.boundaries, dtype=np.float64), species)
    return concat_records(record, late)


def includes_pending(f: h5py.File) -> bool:
    """Whether the committed rows of an open run file's ``/crossings`` include the
    crossings pending at each commit (the attribute ``pending_included``)."""
    from granular_clock.io.appender import PENDING_INCLUDED

    return "crossings" in f and bool(f["crossings"].attrs.get(PENDING_INCLUDED, 0))


def read_rows(f: h5py.File, rows: int) -> dict[str, np.ndarray]:
    """The first ``rows`` rows of an open run file's ``/crossings`` (a file being
    written read as such), sorted by time."""
    from granular_clock.io.appender import read_live

    group = f["crossings"]
    if f.swmr_mode:
        record = {k: read_live(group[k], rows) for k in CROSSING_KEYS}
    else:
        record = {k: group[k][:rows] for k in CROSSING_KEYS}
    return sort_record({k: np.asarray(v, dtype=np.float64 if k == "t" else np.int64)
                        for k, v in record.items()})
