"""The event queue against brute force: the root is always the disc with the
earliest event, the lowest-numbered one on equal times, after any sequence of
updates (early stops included)."""

from __future__ import annotations

import numpy as np
import pytest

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


def test_the_compiled_and_python_paths_agree():
    rng = np.random.default_rng(3)
    n = 37
    times = rng.random(n)
    compiled = new_tree(n)
    python = new_tree(n)
    tree_build(*compiled, times)
    tree_build.py_func(*python, times)
    for _ in range(500):
        i = int(rng.integers(n))
        t = float(rng.random())
        tree_update(*compiled, i, t)
        tree_update.py_func(*python, i, t)
        np.testing.assert_array_equal(compiled[0], python[0])
        np.testing.assert_array_equal(compiled[1], python[1])
