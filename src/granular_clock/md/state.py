"""Engine state: the arrays it is made of, how they are allocated and checked.

Dynamic arrays (saved in checkpoints, bit for bit):

- ``fdisc`` float64 ``[N, NF]`` and ``idisc`` int64 ``[N, NI]``: per-disc data,
  columns named in :mod:`granular_clock.md.layout`;
- ``heads`` int64 ``[n_cells]``: first disc of each level cell;
- ``tree`` int64 and ``tree_t`` float64 ``[B + L]``: the event queue
  (:mod:`granular_clock.md.queue`);
- ``rng`` uint64 ``[4]``: the engine's random stream; ``counts`` int64 ``[8]``:
  event counters (:data:`granular_clock.md.engine.EVENT_KINDS`); ``clock``
  float64 ``[1]``: current time.
"""

from __future__ import annotations

import numpy as np

from granular_clock.md.engine import EVENT_KINDS
from granular_clock.md.layout import NF, NI, NXT, PRV, T_LAST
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


def empty_state(n: int, n_cells: int) -> dict[str, np.ndarray]:
    """Zeroed dynamic arrays for ``n`` discs in ``n_cells`` level cells (no links,
    no events, never collided)."""
    fdisc = np.zeros((n, NF), dtype=np.float64)
    fdisc[:, T_LAST] = -np.inf
    idisc = np.zeros((n, NI), dtype=np.int64)
    idisc[:, NXT] = -1
    idisc[:, PRV] = -1
    tree, tree_t = new_tree(n)
    return {
        "fdisc": fdisc,
        "idisc": idisc,
        "heads": np.full(n_cells, -1, dtype=np.int64),
        "tree": tree,
        "tree_t": tree_t,
        "rng": np.zeros(4, dtype=np.uint64),
        "counts": np.zeros(len(EVENT_KINDS), dtype=np.int64),
        "clock": np.zeros(1, dtype=np.float64),
    }
