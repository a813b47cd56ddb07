"""The event queue: a tournament tree over discs, one pending event per disc.

Leaf ``P + i`` holds disc ``i`` (``P`` the next power of two >= N); every inner
node holds the disc with the earlier event of its two children, so the root
``tree[1]`` is the next event.  Changing one disc's event costs ``log2(P)``
comparisons.  Events made stale by a partner's later collision are not removed:
each event records the partner's collision counter, and a mismatch when the event
comes up means "predict this disc again" (lazy invalidation).
"""

from __future__ import annotations

import numba
import numpy as np


def tree_size(n: int) -> int:
    """``P``, the number of leaves: the next power of two >= ``n``."""
    p = 1
    while p < n:
        p *= 2
    return p


def new_tree(n: int) -> np.ndarray:
    """An int64 tree of ``2P`` nodes with leaves ``0..n-1`` and empty (-1) padding."""
    p = tree_size(n)
    tree = np.full(2 * p, -1, dtype=np.int64)
    tree[p : p + n] = np.arange(n, dtype=np.int64)
    return tree


@numba.njit(cache=True)
def _winner(a, b, ev_t):
    if a < 0:
        return b
    if b < 0:
        return a
    return a if ev_t[a] <= ev_t[b] else b


@numba.njit(cache=True)
def tree_build(tree, ev_t):
    """Fill every inner node from the leaves (after all events are predicted)."""
    p = tree.shape[0] // 2
    for node in range(p - 1, 0, -1):
        tree[node] = _winner(tree[2 * node], tree[2 * node + 1], ev_t)


@numba.njit(cache=True)
def tree_update(tree, ev_t, i):
    """Restore the tree after disc ``i``'s event time changed."""
    p = tree.shape[0] // 2
    node = (p + i) >> 1
    while node >= 1:
        old = tree[node]
        new = _winner(tree[2 * node], tree[2 * node + 1], ev_t)
        if new == old and old != i:
            return  # this subtree's winner is unchanged: so are all above it
        tree[node] = new
        node >>= 1
