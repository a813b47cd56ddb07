"""Compartment crossings: the engine's record as arrays, the crossings still
pending in a state, and the occupancy they imply.

A *crossing* is a passage of a disc's centre over a compartment boundary (the
sorted partition positions ``config.boundaries``; a centre at ``x`` is in
compartment ``c``, the number of boundaries ``b <= x``, the rule of the sampled
``occupancy``).  The engine finds each one, at its exact time, when the disc's
flight is next brought forward (``md/engine.py``); a record is ``t`` (float64),
``disc``, ``species``, ``from``, ``to`` (int64), one row a crossing, sorted by time.

Since every flight is a straight line in ``x`` (gravity acts in ``y``), the
crossings up to any time follow from the state: those recorded, and those
since each disc's last event ([`pending_crossings`][granular_clock.md.crossings.pending_crossings]).
Replaying them from the compartments at the start gives the occupancy at every later time
([`replay_occupancy`][granular_clock.md.crossings.replay_occupancy]).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: The keys of a crossing record, in the order of the run file's datasets.
CROSSING_KEYS = ("t", "disc", "species", "from", "to")


def empty_record() -> dict[str, np.ndarray]:
    """A record with no crossing."""
    return {k: np.zeros(0, dtype=np.float64 if k == "t" else np.int64) for k in CROSSING_KEYS}


def sort_record(record: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The record sorted by time, then disc and the compartment left (so that rows at
    one exact time come in one order however the run was cut into calls and
    sessions); stable: a disc's crossings of one flight keep their order."""
    order = np.lexsort((np.asarray(record["from"]), np.asarray(record["disc"]),
                        np.asarray(record["t"])))
    return {k: np.asarray(record[k])[order] for k in CROSSING_KEYS}


def join_records(chunks: Sequence[tuple[np.ndarray, np.ndarray]],
                 species: np.ndarray) -> dict[str, np.ndarray]:
    """The engine's drained rows (``(t [k], (disc, from, to) [k, 3])`` chunks) as one
    record sorted by time."""
    if not chunks:
        return empty_record()
    t = np.concatenate([c[0] for c in chunks])
    d = np.concatenate([c[1] for c in chunks])
    disc = d[:, 0].astype(np.int64)
    return sort_record({"t": t, "disc": disc, "species": np.asarray(species)[disc],
                        "from": d[:, 1].astype(np.int64), "to": d[:, 2].astype(np.int64)})


def concat_records(*records: dict[str, np.ndarray] | None) -> dict[str, np.ndarray]:
    """Several records as one, sorted by time (``None`` entries skipped)."""
    parts = [r for r in records if r is not None and len(r["t"])]
    if not parts:
        return empty_record()
    return sort_record({k: np.concatenate([np.asarray(r[k]) for r in parts])
                        for k in CROSSING_KEYS})


def without_rows(record: dict[str, np.ndarray],
                 rows: dict[str, np.ndarray] | None) -> dict[str, np.ndarray]:
    """``record`` without the rows equal to one of ``rows`` (same ``t`` to the bit,
    ``disc``, ``from`` and ``to``): a crossing written while it was pending and
    recorded by the engine afterwards is the same row."""
    if rows is None or not len(rows["t"]) or not len(record["t"]):
        return record
    drop = np.isin(_row_keys(record), _row_keys(rows))
    return {k: np.asarray(record[k])[~drop] for k in CROSSING_KEYS}


def _row_keys(record: dict[str, np.ndarray]) -> np.ndarray:
    """One structured value a row (``t``, ``disc``, ``from``, ``to``), for set
    membership in one sort rather than a scan a row."""
    return np.rec.fromarrays(
        [np.asarray(record["t"], dtype=np.float64)]
        + [np.asarray(record[k], dtype=np.int64) for k in ("disc", "from", "to")],
        names="t,disc,src,dst")


def rows_to_commit(recorded: dict[str, np.ndarray], pending: dict[str, np.ndarray],
                   committed_pending: dict[str, np.ndarray] | None) -> dict[str, np.ndarray]:
    """The crossing rows a commit appends so that the file's record is complete up
    to the commit's time and sorted by time across commits: the rows ``recorded``
    since the last commit and those ``pending`` now, less the rows the last commit
    wrote while they were pending (``committed_pending``; each of them is now
    either recorded or still pending).  Every row has a time after the last
    commit's and at most this one's, so the file's rows are in time order whatever
    the moments of the commits (a stopped and resumed run writes the uninterrupted
    run's rows in the same order)."""
    return sort_record(without_rows(concat_records(recorded, pending), committed_pending))


def pending_crossings(x0: np.ndarray, vx: np.ndarray, t0: np.ndarray, t: float,
                      edges: np.ndarray, species: np.ndarray) -> dict[str, np.ndarray]:
    """The crossings between each disc's stored flight ``(x0, vx)`` at its time
    ``t0`` [N] and time ``t``: those the engine records at the disc's next event.

    The arithmetic is the engine's (``x0 + vx (t - t0)`` for the position, ``t0 +
    (b - x0) / vx`` for the time), so a crossing found here is the very row the
    engine writes later.
    """
    x0 = np.asarray(x0, dtype=np.float64)
    vx = np.asarray(vx, dtype=np.float64)
    t0 = np.asarray(t0, dtype=np.float64)
    dt = t - t0
    x1 = np.where(dt != 0.0, x0 + vx * dt, x0)
    rows = []
    for e, b in enumerate(np.asarray(edges, dtype=np.float64)):
        crossed = np.flatnonzero((x0 >= b) != (x1 >= b))
        if crossed.size:
            right = (x1[crossed] > x0[crossed]).astype(np.int64)
            rows.append((t0[crossed] + (b - x0[crossed]) / vx[crossed], crossed,
                         e + 1 - right, e + right))
    if not rows:
        return empty_record()
    disc = np.concatenate([r[1] for r in rows]).astype(np.int64)
    return sort_record({"t": np.concatenate([r[0] for r in rows]), "disc": disc,
                        "species": np.asarray(species, dtype=np.int64)[disc],
                        "from": np.concatenate([r[2] for r in rows]).astype(np.int64),
                        "to": np.concatenate([r[3] for r in rows]).astype(np.int64)})


def compartment_counts(compartment: np.ndarray, species: np.ndarray, n_species: int,
                       n_compartments: int) -> np.ndarray:
    """Discs of each species in each compartment, int64 ``[S, K]``."""
    counts = np.zeros((n_species, n_compartments), dtype=np.int64)
    np.add.at(counts, (np.asarray(species, dtype=np.int64),
                       np.asarray(compartment, dtype=np.int64)), 1)
    return counts


def replay_counts(start: np.ndarray, record: dict[str, np.ndarray],
                  times: np.ndarray) -> np.ndarray:
    """Discs of each species in each compartment at each of ``times`` [k], from the
    counts ``start`` [S, K] before the first crossing and the (time-sorted)
    record: int64 ``[k, S, K]``.  A crossing at exactly a sample time counts as
    made (as the sampled occupancy, which puts a centre on a boundary to its
    right: a tie needs a crossing to its left there, once in ~1e16)."""
    times = np.asarray(times, dtype=np.float64)
    made = np.searchsorted(record["t"], times, side="right")
    return cumulative_counts(start, record)[made]


def cumulative_counts(start: np.ndarray, record: dict[str, np.ndarray]) -> np.ndarray:
    """The counts ``[S, K]`` after each crossing of the record in its order: int64
    ``[k + 1, S, K]``, row 0 the counts ``start`` before the first (only
    ``species``, ``from`` and ``to`` are read)."""
    start = np.asarray(start, dtype=np.int64)
    n_species, n_comp = start.shape
    rows = len(record["species"])
    delta = np.zeros((rows + 1, n_species, n_comp), dtype=np.int64)
    k = np.arange(1, rows + 1)
    np.add.at(delta, (k, record["species"], record["from"]), -1)
    np.add.at(delta, (k, record["species"], record["to"]), 1)
    return np.cumsum(delta, axis=0) + start[None]


def replay_occupancy(start: np.ndarray, record: dict[str, np.ndarray],
                     times: np.ndarray) -> np.ndarray:
    """[`replay_counts`][granular_clock.md.crossings.replay_counts] as fractions of each species,
    float64 ``[k, S, K]`` (the run file's ``occupancy``)."""
    counts = replay_counts(start, record, times)
    total = np.asarray(start, dtype=np.int64).sum(axis=1)
    return counts / total[None, :, None]
