"""Snapshots and Fig. 1: box, partition, discs to scale, the four moments."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.collections import EllipseCollection

from granular_clock.errors import UserInputError
from granular_clock.plots.snapshots import (
    GID_CORNER,
    GID_PARTITION,
    fig1_times,
    plot_fig1,
    plot_snapshot,
    snapshot_indices,
)

N_SMALL, N_BIG = 60, 12  # tests/plots/conftest.py: tiny_config


def disc_collections(ax):
    return [c for c in ax.collections if isinstance(c, EllipseCollection)]


def line_with_gid(ax, gid):
    lines = [line for line in ax.lines if line.get_gid() == gid]
    assert len(lines) == 1, f"expected one line {gid!r}, got {len(lines)}"
    return lines[0]


def test_snapshot_draws_one_circle_per_disc_to_scale(tiny_run):
    final, config = tiny_run.final, tiny_run.config
    ax = plot_snapshot(final["x"], final["y"], final["diameter"], final["species"], config,
                       time=float(final["t"]))
    small, big = disc_collections(ax)
    assert len(small.get_offsets()) == N_SMALL
    assert len(big.get_offsets()) == N_BIG
    # diameters in data units: one small disc spans 1 sigma1, a big one 4
    np.testing.assert_allclose(small.get_offsets(), np.column_stack(
        [final["x"][final["species"] == 0], final["y"][final["species"] == 0]]))
    widths = big.get_widths() if hasattr(big, "get_widths") else big._widths
    assert np.allclose(np.asarray(widths) / np.asarray(
        small.get_widths() if hasattr(small, "get_widths") else small._widths)[0], 4.0)
    assert small.get_facecolor()[0].tolist() != big.get_facecolor()[0].tolist()
    assert ax.get_aspect() == 1.0


def test_snapshot_draws_the_partition_to_half_height_with_its_corner(tiny_run):
    final, config = tiny_run.final, tiny_run.config
    ax = plot_snapshot(final["x"], final["y"], final["diameter"], final["species"], config)
    partition = line_with_gid(ax, GID_PARTITION)
    np.testing.assert_allclose(partition.get_xdata(), [config.W / 2] * 2)
    np.testing.assert_allclose(partition.get_ydata(), [0.0, config.H / 2])
    corner = line_with_gid(ax, GID_CORNER)
    np.testing.assert_allclose([corner.get_xdata()[0], corner.get_ydata()[0]],
                               [config.W / 2, config.H / 2])
    assert ax.get_xlim()[0] <= 0 and ax.get_xlim()[1] >= config.W
    assert "sigma_1" in ax.get_xlabel()


def test_fig1_has_four_snapshots_starting_from_the_segregated_state(tiny_run):
    fig = plot_fig1(tiny_run)
    boxes = [ax for ax in fig.axes if disc_collections(ax)]
    assert len(boxes) == 4
    for ax in boxes:
        assert sum(len(c.get_offsets()) for c in disc_collections(ax)) == N_SMALL + N_BIG
        line_with_gid(ax, GID_PARTITION)
    times = fig.fig1_times
    assert times[0] == 0.0
    assert times == sorted(times) and len(set(times)) == 4
    small, big = disc_collections(boxes[0])
    W = tiny_run.config.W
    assert np.all(small.get_offsets()[:, 0] < W / 2)  # (a): small discs in box L
    assert np.all(big.get_offsets()[:, 0] > W / 2)  # big discs in box R
    assert boxes[0].get_title().startswith("(a)") and boxes[3].get_title().startswith("(d)")


def test_fig1_uses_the_snapshots_closest_to_given_times(tiny_run):
    fig = plot_fig1(tiny_run, times=[0.0, 21.0, 49.0, 88.0])
    assert fig.fig1_times == [0.0, 20.0, 50.0, 90.0]


def test_fig1_times_follow_the_first_oscillation():
    t = np.arange(0.0, 4000.0, 5.0)
    small = 0.5 + 0.5 * np.cos(2 * np.pi * t / 2000.0)  # 1 at t = 0, minimum at 1000
    big = 0.5 - 0.5 * np.cos(2 * np.pi * (t - 300.0) / 2000.0)  # starts low, lags
    big[t < 300.0] = 0.0
    t_a, t_b, t_c, t_d = fig1_times(t, np.column_stack([small, big]), smooth=5.0)
    assert t_a == 0.0
    assert 0 < t_b < t_c < t_d
    assert t_c == pytest.approx(300.0 + 2000.0 / (2 * np.pi) * np.arccos(0.7), abs=10.0)
    assert t_d == pytest.approx(1300.0, abs=10.0)  # the big discs' first maximum


def test_snapshot_indices_are_distinct_when_times_are_close():
    assert snapshot_indices([0.0, 10.0, 20.0, 30.0], [0.0, 2.0, 4.0, 30.0]) == [0, 1, 2, 3]


def test_fig1_without_snapshots_tells_how_to_get_them(run_without_snapshots_path):
    from granular_clock.io import read_run

    with pytest.raises(UserInputError, match="snapshot"):
        plot_fig1(read_run(run_without_snapshots_path))
