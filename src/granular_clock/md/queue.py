"""The event queue: a 4-ary tournament tree over discs, one pending event per disc.

The tree has ``L`` leaves (``L`` the next power of four >= N) and is stored as
a 1-based 4-ary heap: node ``k``'s children are ``4k - 2 .. 4k + 1`` (four
adjacent entries, so a level of a climb reads one or two cache lines), its
parent is ``(k + 2) >> 2``, and disc ``i``'s leaf is ``B + i`` with
``B = (L + 2) / 3`` (entry 0 is unused).  Every inner node holds the disc with
the earliest event of its children, the leftmost (lowest disc index) on equal
times, and ``tree_t`` that event's time, so the root ``tree[1]`` is the next
event.  The four children are compared as two pairs and then the two pair
winners, exactly as a binary tree would, so the queue orders events as a
binary tournament tree does, only in half the levels.  Changing one disc's
event costs at most ``log4(L)`` levels.  Events made stale by a partner's later
collision are not removed: each event records the partner's collision counter,
and a mismatch when the event comes up means "predict this disc again" (lazy
invalidation).
"""

from __future__ import annotations

import numba
import numpy as np

from granular_clock.md.branchless import select


def tree_size(n: int) -> int:
    """``L``, the number of leaves: the next power of four >= ``n``."""
    p = 1
    while p < n:
        p *= 4
    return p


def new_tree(n: int) -> tuple[np.ndarray, np.ndarray]:
    """An empty queue for ``n`` discs: ``tree`` int64 ``[B + L]`` (leaves
    ``B .. B + n - 1`` hold discs ``0..n-1``, everything else -1) and ``tree_t``
    float64 ``[B + L]`` (all ``inf``), ``B = (L + 2) / 3``."""
    p = tree_size(n)
    base = (p + 2) // 3
    tree = np.full(base + p, -1, dtype=np.int64)
    tree[base : base + n] = np.arange(n, dtype=np.int64)
    return tree, np.full(base + p, np.inf)


@numba.njit(cache=True, _nrt=False, inline="always")
def _winner(tree, tree_t, node):
    """The disc with the earliest time among ``node``'s four children (the
    leftmost on equal times) and that time."""
    c = 4 * node - 2
    # (an unsigned index skips numba's negative-index wrap-around on each load)
    u = np.uint64(c)
    t0 = tree_t[u]
    t1 = tree_t[u + np.uint64(1)]
    t2 = tree_t[u + np.uint64(2)]
    t3 = tree_t[u + np.uint64(3)]
    # which child wins is unpredictable: pick it by arithmetic on the comparisons,
    # which compiles without branches (written as selects, LLVM makes some of
    # them jumps, and then a level costs two mispredictions more often than not)
    l01 = t0 <= t1
    l23 = t2 <= t3
    a = c + (1 - np.int64(l01))
    b = c + (3 - np.int64(l23))
    ta = t0 if l01 else t1
    tb = t2 if l23 else t3
    lab = ta <= tb
    return tree[np.uint64(b + np.int64(lab) * (a - b))], (ta if lab else tb)


@numba.njit(cache=True, _nrt=False)
def tree_build(tree, tree_t, ev_t):
    """Fill the leaves' times from ``ev_t`` and every inner node from its children."""
    base = (tree.shape[0] + 2) // 4
    for k in range(base, tree.shape[0]):
        i = tree[k]
        tree_t[k] = ev_t[i] if i >= 0 else np.inf
    for node in range(base - 1, 0, -1):
        w, wt = _winner(tree, tree_t, node)
        tree[node] = w
        tree_t[node] = wt


@numba.njit(cache=True, _nrt=False)
def tree_update(tree, tree_t, i, t_i):
    """Disc ``i``'s event time is now ``t_i``: restore the tree above its leaf.

    Winners' times are kept in the tree itself, so a climb reads four adjacent
    entries a level and never the discs' data.  The climb stops once a subtree's
    winner is another, unchanged disc: nothing above it changes.
    """
    node = (tree.shape[0] + 2) // 4 + i
    tree_t[np.uint64(node)] = t_i
    while node > 1:
        node = (node + 2) >> 2
        w, wt = _winner(tree, tree_t, node)
        u = np.uint64(node)
        if w == tree[u] and w != i:
            return
        tree[u] = w
        tree_t[u] = wt


@numba.njit(cache=True, _nrt=False, inline="always")
def tree_runner_ups(tree, tree_t, levels):
    """The discs with the second and third earliest events, as far as the top
    ``levels`` levels tell; -1 where none is seen.

    The runner-up is exact unless it shares the root's subtree below those
    levels, which for a uniformly placed runner-up happens once in
    ``4**levels``; the third is exact when the three earliest sit under different
    children of the root.  Reads only the top of the tree (always in cache) and
    jumps only on the loops: a guess for prefetching, not for ordering.
    """
    i = tree[1]
    base = (tree.shape[0] + 2) // 4
    node = np.int64(1)
    best = np.inf
    second = np.inf
    r1 = np.int64(-1)
    r2 = np.int64(-1)
    for _ in range(levels):
        if node >= base:
            break
        c = 4 * node - 2
        nxt = node
        for q in range(4):
            k = c + q
            on_path = tree[k] == i
            tk = select(on_path, np.inf, tree_t[k])
            d = tree[k]
            first = tk < best
            runner = tk < second
            # a new best pushes the old one to second place
            second = select(first, best, select(runner, tk, second))
            r2 = select(first, r1, select(runner, d, r2))
            best = select(first, tk, best)
            r1 = select(first, d, r1)
            nxt = select(on_path, k, nxt)
        node = nxt
    return r1, r2
