"""Engine state: the arrays it is made of, how they are allocated, saved and
checked.

Dynamic arrays, in their saved form (checkpoints; the engine goes on bit for bit
from them):

- ``fdisc`` float64 ``[N, NF]`` and ``idisc`` int64 ``[N, NI]``: per-disc data,
  columns named in ``granular_clock.md.layout`` (``FDISC_NAMES``, ``IDISC_NAMES``);
- ``heads`` int64 ``[n_cells]``: first disc of each level cell;
- ``tree`` int64 and ``tree_t`` float64 ``[B + L]``: the event queue
  ([`granular_clock.md.queue`][granular_clock.md.queue]);
- ``rng`` uint64 ``[4]``: the engine's random stream; ``counts`` int64 ``[8]``:
  event counters ([`granular_clock.md.engine.EVENT_KINDS`][granular_clock.md.engine.EVENT_KINDS]);
  ``clock`` float64 ``[1]``: current time.

In memory the per-disc data are packed instead (``granular_clock.md.layout``): the running state's
``fdisc`` and ``idisc`` are float64 and int32 views of one cache-aligned buffer (masses are the
species', counters 32-bit), and ``tree`` and ``tree_t`` strided views of one buffer of (time, disc)
pairs ([`interleaved_tree`][granular_clock.md.state.interleaved_tree]).
[`saved_state`][granular_clock.md.state.saved_state] and
[`running_state`][granular_clock.md.state.running_state] convert between the two forms;
[`check_cell_lists`][granular_clock.md.state.check_cell_lists] checks a saved state's links before
the engine follows them.
"""

from __future__ import annotations

import numpy as np

from granular_clock.md.engine import EVENT_KINDS
from granular_clock.md.layout import (
    FDISC_COLUMNS,
    IDISC_COLUMNS,
    IDISC_NAMES,
    NF,
    NI,
    NXT,
    PRV,
    ROW,
    ROW_ALIGN,
    T_LAST,
)
from granular_clock.md.queue import new_tree

DYNAMIC_ARRAYS: dict[str, type] = {
    "fdisc": np.float64,
    "idisc": np.int64,
    "heads": np.int64,
    "tree": np.int64,
    "tree_t": np.float64,
    "rng": np.uint64,
    "counts": np.int64,
    "clock": np.float64,
}


HUGE_PAGE = 2 << 20


def aligned_array(shape, dtype, fill=0) -> np.ndarray:
    """A filled array whose data start on a cache line (64 bytes).

    Arrays of at least 2 MiB start on a 2 MiB boundary instead, in an allocation
    that numpy asks the kernel to back with transparent huge pages (it does so for
    allocations of at least 4 MiB): random access to a large state then misses the
    TLB less (about +4 % at 60,000 discs, benchmarks/README.md).
    """
    dtype = np.dtype(dtype)
    nbytes = int(np.prod(shape)) * dtype.itemsize
    align = HUGE_PAGE if nbytes >= HUGE_PAGE else ROW_ALIGN
    raw = np.empty(max(nbytes + align, 2 * HUGE_PAGE + 1 if align == HUGE_PAGE else 0),
                   dtype=np.uint8)
    skip = -raw.ctypes.data % align
    out = raw[skip : skip + nbytes].view(dtype).reshape(shape)
    out[...] = fill
    return out


def packed_rows(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Zeroed per-disc rows for ``n`` discs: the views ``(fdisc, idisc)``, float64
    ``[n, ROW]`` and int32 ``[n, 2 ROW]``, of one buffer whose rows start on cache
    lines."""
    fdisc = aligned_array((n, ROW), np.float64)
    return fdisc, fdisc.view(np.int32)


def interleaved_tree(tree: np.ndarray, tree_t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The queue arrays as strided views ``(tree, tree_t)`` of one buffer holding
    each node's time and disc side by side, placed so that the four children of a
    node (``4k - 2 .. 4k + 1``: 64 bytes) fill one cache line: a level of a climb
    then reads one line instead of two to four."""
    size = tree.shape[0]
    buf = aligned_array(2 * size + 4, np.int64)
    times = buf.view(np.float64)[4::2]  # node k's time at byte 32 + 16 k
    discs = buf[5::2]
    times[:] = tree_t
    discs[:] = tree
    return discs, times


def empty_state(n: int, n_cells: int) -> dict[str, np.ndarray]:
    """Zeroed running state for ``n`` discs in ``n_cells`` level cells (no links,
    no events, never collided)."""
    fdisc, idisc = packed_rows(n)
    fdisc[:, T_LAST] = -np.inf
    idisc[:, NXT] = -1
    idisc[:, PRV] = -1
    tree, tree_t = interleaved_tree(*new_tree(n))
    return {
        "fdisc": fdisc,
        "idisc": idisc,
        "heads": aligned_array(n_cells, np.int64, -1),
        "tree": tree,
        "tree_t": tree_t,
        "rng": np.zeros(4, dtype=np.uint64),
        "counts": np.zeros(len(EVENT_KINDS), dtype=np.int64),
        "clock": np.zeros(1, dtype=np.float64),
    }


def saved_shapes(n: int, n_cells: int) -> dict[str, tuple[int, ...]]:
    """Shape of each array of a saved state."""
    size = new_tree(n)[0].shape[0]
    return {"fdisc": (n, NF), "idisc": (n, NI), "heads": (n_cells,), "tree": (size,),
            "tree_t": (size,), "rng": (4,), "counts": (len(EVENT_KINDS),), "clock": (1,)}


def check_cell_lists(saved: dict[str, np.ndarray], level_cell: np.ndarray) -> str | None:
    """What is wrong with the cell lists of a saved state, or ``None``.

    ``level_cell[i]``: the index in ``heads`` of the cell disc ``i`` must be
    listed in.  Every disc must be reached exactly once from the heads, in its
    own cell, with consistent back links, and every disc index must fit in the
    engine's 32 bits: the engine follows the links without checking them.
    """
    heads = np.asarray(saved["heads"])
    idisc = np.asarray(saved["idisc"])
    n = idisc.shape[0]
    nxt = idisc[:, IDISC_NAMES.index("nxt")]
    prv = idisc[:, IDISC_NAMES.index("prv")]
    for name, arr in (("heads", heads), ("nxt", nxt), ("prv", prv)):
        if arr.size and (arr.min() < -1 or arr.max() >= n):
            return f"cell links {name!r} point outside the discs 0..{n - 1}"
    if n >= 2**31:
        return "more discs than the engine's 32-bit indices can hold"
    seen = np.zeros(n, dtype=bool)
    for cell in np.flatnonzero(heads >= 0):
        j, before = int(heads[cell]), -1
        while j >= 0:
            if seen[j] or prv[j] != before or level_cell[j] != cell:
                return f"cell list of cell {cell} is inconsistent at disc {j}"
            seen[j] = True
            before, j = j, int(nxt[j])
    if not seen.all():
        return f"{int(n - seen.sum())} discs are in no cell list"
    return None


def saved_state(running: dict[str, np.ndarray], mass: np.ndarray) -> dict[str, np.ndarray]:
    """Copies of the running state's arrays in their saved form (``mass``: each
    disc's mass, for the ``mass`` column)."""
    out = {k: v.copy() for k, v in running.items() if k not in ("fdisc", "idisc")}
    fdisc = np.empty((running["fdisc"].shape[0], NF))
    for k, col in enumerate(FDISC_COLUMNS):
        fdisc[:, k] = mass if col is None else running["fdisc"][:, col]
    out["fdisc"] = fdisc
    out["idisc"] = running["idisc"][:, list(IDISC_COLUMNS)].astype(np.int64)
    return {k: out[k] for k in DYNAMIC_ARRAYS}


def running_state(saved: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A running state (fresh arrays) holding the saved state ``saved``, whose
    arrays must have the dtypes of [`DYNAMIC_ARRAYS`][granular_clock.md.state.DYNAMIC_ARRAYS] and
    the shapes of [`saved_shapes`][granular_clock.md.state.saved_shapes]."""
    n = saved["fdisc"].shape[0]
    fdisc, idisc = packed_rows(n)
    for k, col in enumerate(FDISC_COLUMNS):
        if col is not None:
            fdisc[:, col] = saved["fdisc"][:, k]
    # (counters wrap at 32 bits: see granular_clock.md.layout)
    idisc[:, list(IDISC_COLUMNS)] = saved["idisc"].astype(np.int32)
    out = {k: aligned_array(saved[k].shape, saved[k].dtype, saved[k])
           for k in DYNAMIC_ARRAYS if k not in ("fdisc", "idisc", "tree", "tree_t")}
    out["fdisc"] = fdisc
    out["idisc"] = idisc
    out["tree"], out["tree_t"] = interleaved_tree(saved["tree"], saved["tree_t"])
    return {k: out[k] for k in DYNAMIC_ARRAYS}
