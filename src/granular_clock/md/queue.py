"""The event queue: a tournament tree over discs, one pending event per disc.

Leaf ``P + i`` holds disc ``i`` (``P`` the next power of two >= N); every inner
node holds the disc with the earlier event of its two children, and ``tree_t``
that event's time, so the root ``tree[1]`` is the next event.  Changing one
disc's event costs at most ``log2(P)`` comparisons.  Events made stale by a
partner's later collision are not removed: each event records the partner's
collision counter, and a mismatch when the event comes up means "predict this
disc again" (lazy invalidation).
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


def new_tree(n: int) -> tuple[np.ndarray, np.ndarray]:
    """An empty queue for ``n`` discs: ``tree`` int64 ``[2P]`` (leaves ``0..n-1``,
    padding -1) and ``tree_t`` float64 ``[2P]`` (all ``inf``)."""
    p = tree_size(n)
    tree = np.full(2 * p, -1, dtype=np.int64)
    tree[p : p + n] = np.arange(n, dtype=np.int64)
    return tree, np.full(2 * p, np.inf)


@numba.njit(cache=True, _nrt=False)
def tree_build(tree, tree_t, ev_t):
    """Fill the leaves' times from ``ev_t`` and every inner node from its children."""
    p = tree.shape[0] // 2
    for k in range(p):
        i = tree[p + k]
        tree_t[p + k] = ev_t[i] if i >= 0 else np.inf
    for node in range(p - 1, 0, -1):
        a = 2 * node
        if tree_t[a] <= tree_t[a + 1]:
            tree[node] = tree[a]
            tree_t[node] = tree_t[a]
        else:
            tree[node] = tree[a + 1]
            tree_t[node] = tree_t[a + 1]


@numba.njit(cache=True, _nrt=False)
def tree_update(tree, tree_t, i, t_i):
    """Disc ``i``'s event time is now ``t_i``: restore the tree above its leaf.

    Winners' times are kept in the tree itself, so a climb reads two adjacent
    entries a level and never the discs' data.  The climb stops once a subtree's
    winner is another, unchanged disc: nothing above it changes.
    """
    p = tree.shape[0] // 2
    node = p + i
    tree_t[node] = t_i
    node >>= 1
    while node >= 1:
        a = 2 * node
        if tree_t[a] <= tree_t[a + 1]:
            w = tree[a]
            wt = tree_t[a]
        else:
            w = tree[a + 1]
            wt = tree_t[a + 1]
        if w == tree[node] and w != i:
            return
        tree[node] = w
        tree_t[node] = wt
        node >>= 1
