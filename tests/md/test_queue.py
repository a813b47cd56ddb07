"""The event queue against brute force: the root is always the disc with the
earliest event, the lowest-numbered one on equal times, after any sequence of
updates (early stops included)."""

from __future__ import annotations

import numpy as np
import pytest
from md_helpers import python_version

from granular_clock.md.queue import new_tree, tree_build, tree_update


def _expected(times: np.ndarray) -> tuple[int, float]:
    i = int(np.argmin(times))  # argmin: the first of equal minima
    return i, float(times[i])


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 17, 64, 100, 1025])
def test_root_is_the_earliest_event_after_random_updates(n):
    rng = np.random.default_rng(n)
    # few distinct values, so that ties are common
    times = rng.integers(0, 8, n).astype(float)
    tree, tree_t = new_tree(n)
    tree_build(tree, tree_t, times)
    assert (int(tree[1]), float(tree_t[1])) == _expected(times)
    for _ in range(3000):
        i = int(rng.integers(n))
        times[i] = np.inf if rng.random() < 0.05 else float(rng.integers(0, 8))
        tree_update(tree, tree_t, i, times[i])
        if np.isinf(times).all():
            assert tree_t[1] == np.inf
            continue
        assert (int(tree[1]), float(tree_t[1])) == _expected(times)


def _reference_tree(times: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """The whole queue as it must be, by brute force with numpy: the levels of the
    1-based 4-ary heap are contiguous (the root at 1, its children at 2..5, ...,
    the ``size`` leaves last, disc ``i`` at leaf ``i``), and every inner node holds
    the earliest of the leaves below it, the lowest disc number on equal times
    (``argmin`` takes the first of equal minima)."""
    leaf_t = np.full(size, np.inf)
    leaf_t[: times.size] = times
    leaf_d = np.full(size, -1)
    leaf_d[: times.size] = np.arange(times.size)
    levels_t, levels_d = [leaf_t], [leaf_d]
    span = 1  # leaves below a node of the current level
    while levels_t[0].size > 1:
        span *= 4
        blocks_t = leaf_t.reshape(-1, span)
        first = np.argmin(blocks_t, axis=1)
        rows = np.arange(blocks_t.shape[0])
        t = blocks_t[rows, first]
        d = leaf_d.reshape(-1, span)[rows, first]
        d[np.isinf(t)] = -2  # an all-inf subtree: any disc (or -1) may stand there
        levels_t.insert(0, t)
        levels_d.insert(0, d)
    return np.concatenate([[-1], *levels_d]), np.concatenate([[np.inf], *levels_t])


@pytest.mark.parametrize("path", ["compiled", "python"])
@pytest.mark.parametrize("n", [1, 5, 16, 37, 300])
def test_every_node_holds_the_earliest_event_below_it(n, path):
    """After each of a series of updates (ties and ``inf`` common), every inner node
    of the tree, not only the root, equals an independent brute-force reference:
    a climb that stops early leaves a stale node above the changed leaf even when
    the root happens to be right.  Both the compiled kernels and their Python
    functions are checked against the reference (under ``NUMBA_DISABLE_JIT=1``
    they are one function, and the reference still stands)."""
    build = tree_build if path == "compiled" else python_version(tree_build)
    update = tree_update if path == "compiled" else python_version(tree_update)
    rng = np.random.default_rng(n + 100)
    times = rng.integers(0, 6, n).astype(float)
    tree, tree_t = new_tree(n)
    base = (tree.shape[0] + 2) // 4
    size = tree.shape[0] - base

    def check():
        ref_d, ref_t = _reference_tree(times, size)
        np.testing.assert_array_equal(tree_t[1:], ref_t[1:])
        known = ref_d[1:] != -2
        np.testing.assert_array_equal(tree[1:][known], ref_d[1:][known])

    build(tree, tree_t, times)
    check()
    for _ in range(400):
        i = int(rng.integers(n))
        times[i] = np.inf if rng.random() < 0.1 else float(rng.integers(0, 6))
        update(tree, tree_t, i, times[i])
        check()


@pytest.mark.parametrize("interleaved", [False, True])
@pytest.mark.parametrize("n", [2, 5, 64, 700, 5000])
def test_runner_up_is_the_second_earliest_unless_it_shares_the_winners_subtree(n, interleaved):
    """``tree_runner_ups`` (a prefetch guess) names first the disc with the second earliest
    event whenever that disc is not below the winner's node ``levels`` levels
    down, and otherwise a disc that is not the winner; the engine's interleaved
    tree (strided views) gives the same answers."""
    from granular_clock.md.queue import tree_runner_ups
    from granular_clock.md.state import interleaved_tree

    rng = np.random.default_rng(n)
    tree, tree_t = new_tree(n)
    if interleaved:
        tree, tree_t = interleaved_tree(tree, tree_t)
    base = (tree.shape[0] + 2) // 4
    levels = 3
    exact = 0
    for _ in range(300):
        times = rng.random(n)
        tree_build(tree, tree_t, times)
        first, second = np.argsort(times)[:2] if n > 1 else (0, -1)
        got = tree_runner_ups(tree, tree_t, levels)[0]
        assert got == python_version(tree_runner_ups)(tree, tree_t, levels)[0]
        # the winner's and the runner-up's ancestors `levels` levels below the root
        depth = 0
        size = tree.shape[0] - base
        while 4**depth < size:
            depth += 1
        shift = max(depth - levels, 0)
        same = (int(first) >> (2 * shift)) == (int(second) >> (2 * shift))
        if not same:
            assert got == second
            exact += 1
        else:
            assert got != first
    # a uniformly placed runner-up shares the winner's subtree once in 4**levels
    assert exact >= 300 * (1 - 3 / 4**levels) - 15 if n >= 4**levels else exact >= 0


def test_interleaved_tree_puts_a_nodes_children_in_one_cache_line():
    from granular_clock.md.state import interleaved_tree

    tree, tree_t = interleaved_tree(*new_tree(1000))
    for node in (1, 2, 7, 300):
        c = 4 * node - 2
        start = tree_t[c:].ctypes.data
        end = tree[c + 3 :].ctypes.data + 8
        assert start % 64 == 0 and end - start == 64


def test_prefetch_changes_no_value():
    import numba

    from granular_clock.md.prefetch import prefetch, prefetch_1d

    @numba.njit
    def touch(a, b, i):
        prefetch(a, i, 1)
        prefetch(a, -5, 0)  # out of range: harmless
        prefetch_1d(b, i)
        return a[i, 1] + b[i]

    a = np.arange(12.0).reshape(6, 2)
    b = np.arange(6.0)
    assert touch(a, b, 4) == 9.0 + 4.0
    assert python_version(touch)(a, b, 4) == 9.0 + 4.0


@pytest.mark.parametrize("n", [3, 16, 700, 12000])
def test_two_runner_ups_are_the_second_and_third_when_in_other_quarters(n):
    """``tree_runner_ups`` gives the third earliest second whenever the three
    earliest sit under different children of the root (then each is its child's
    winner); never the winner."""
    from granular_clock.md.queue import tree_runner_ups

    rng = np.random.default_rng(n + 1)
    tree, tree_t = new_tree(n)
    base = (tree.shape[0] + 2) // 4
    quarter = (tree.shape[0] - base) // 4  # discs under one child of the root
    checked = 0
    for _ in range(300):
        times = rng.random(n)
        tree_build(tree, tree_t, times)
        first, second, third = np.argsort(times)[:3]
        r1, r2 = tree_runner_ups(tree, tree_t, 3)
        assert (r1, r2) == python_version(tree_runner_ups)(tree, tree_t, 3)
        assert r2 != first and (r2 != r1 or r2 == -1)
        if len({first // quarter, second // quarter, third // quarter}) == 3:
            assert (r1, r2) == (second, third)
            checked += 1
    assert checked > 20
