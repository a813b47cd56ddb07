"""Struct-of-arrays engine state: what it holds, how it is built and checked.

Dynamic arrays (saved in checkpoints, bit for bit), per disc ``[N]`` unless noted:

- ``x, y, vx, vy`` float64: position and velocity at the disc's own time
  ``t_local`` (float64); ``t_last`` float64: time of its last disc--disc collision
  (TC model); ``counter`` int64: velocity changes so far (event invalidation);
- ``cx, cy`` int32: base cell; ``nxt, prv`` int32: cell-list links;
  ``heads`` int32 ``[n_cells]``: first disc of each level cell;
- ``ev_t`` float64, ``ev_kind`` int32, ``ev_partner`` int32, ``ev_pcount`` int64:
  each disc's pending event; ``pair_t``, ``pair_partner``, ``pair_pcount``: its
  earliest disc--disc contact found by the last neighbour scan; ``tree`` int32
  ``[2P]``: the event queue;
- ``rng`` uint64 ``[4]``: the engine's random stream; ``counts`` int64 ``[8]``:
  event counters; ``clock`` float64 ``[1]``: current time.
"""

from __future__ import annotations

import numpy as np

from granular_clock.md.engine import EVENT_KINDS

DYNAMIC_ARRAYS: dict[str, type] = {
    "x": np.float64,
    "y": np.float64,
    "vx": np.float64,
    "vy": np.float64,
    "t_local": np.float64,
    "t_last": np.float64,
    "counter": np.int64,
    "cx": np.int32,
    "cy": np.int32,
    "nxt": np.int32,
    "prv": np.int32,
    "heads": np.int32,
    "ev_t": np.float64,
    "ev_kind": np.int32,
    "ev_partner": np.int32,
    "ev_pcount": np.int64,
    "pair_t": np.float64,
    "pair_partner": np.int32,
    "pair_pcount": np.int64,
    "tree": np.int32,
    "rng": np.uint64,
    "counts": np.int64,
    "clock": np.float64,
}


def empty_state(n: int, n_cells: int, tree_leaves: int) -> dict[str, np.ndarray]:
    """Zeroed dynamic arrays for ``n`` discs."""
    state: dict[str, np.ndarray] = {}
    for name, dtype in DYNAMIC_ARRAYS.items():
        state[name] = np.zeros(n, dtype=dtype)
    state["heads"] = np.full(n_cells, -1, dtype=np.int32)
    state["nxt"][:] = -1
    state["prv"][:] = -1
    state["t_last"][:] = -np.inf
    state["tree"] = np.full(2 * tree_leaves, -1, dtype=np.int32)
    state["rng"] = np.zeros(4, dtype=np.uint64)
    state["counts"] = np.zeros(len(EVENT_KINDS), dtype=np.int64)
    state["clock"] = np.zeros(1, dtype=np.float64)
    return state
