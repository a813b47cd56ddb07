"""Cell reach: two discs that can touch are never more base cells apart than the
reach they scan, also when a disc's cell is off by round-off."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granular_clock.md.cells import build_levels, contact_reach


@pytest.mark.parametrize("ratio", [0.22, 0.99, 1.0, 1.76, 2.0, 3.0 - 1e-13, 3.0 + 1e-13])
def test_discs_in_contact_are_within_reach(ratio):
    c0 = 1.7
    sigma = ratio * c0
    k = contact_reach(sigma, c0)
    assert k >= math.ceil(ratio - 1e-15)
    rng = np.random.default_rng(7)
    x1 = rng.uniform(0.0, 50.0, 200_000)
    # centre distances up to sigma, with points on cell edges over-represented
    x1[::4] = np.round(x1[::4] / c0) * c0
    dx = sigma * rng.uniform(-1.0, 1.0, x1.size)
    dx[::3] = np.sign(dx[::3]) * sigma
    x2 = x1 + dx
    # a cell index may be one off by round-off when a centre sits on an edge
    eps = 1e-9 * c0
    c1 = np.floor((x1 - eps) / c0)
    c2 = np.floor((x2 + eps * np.sign(dx)) / c0)
    assert np.max(np.abs(c2 - c1)) <= k


def test_exact_integer_ratio_keeps_a_margin_and_default_system_is_unchanged():
    assert contact_reach(2.0, 1.0) == 3
    assert contact_reach(1.9, 1.0) == 2
    levels = build_levels(200.0, 185.0, np.array([1.0, 8.0]), cell_size=4.5)
    # c0 = 200/44: sums of radii 1, 4.5, 8 span 1, 1 and 2 cells, as ceil gives
    assert levels["reach_k"].tolist() == [[1, 1], [1, 2]]
