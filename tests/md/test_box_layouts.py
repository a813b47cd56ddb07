"""Boxes as data: compartments, windows and the vibrating floor in the engine.

- every contact of a disc with a side wall, the ceiling, a partition segment
  (faces and end points) and the moving floor, found by brute force along each
  disc's flight, is not earlier than the engine's pending event (none missed,
  none late), at many stop points of a three-compartment box with a window on a
  vibrating floor;
- the one-segment table reproduces the one-partition kernel exactly, and the
  scans limited to a base-grid column (the columns table) the scans of the whole
  tables;
- runs with windows and a vibrating floor resume bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from md_helpers import python_version

from granular_clock.config import Partition, SimulationConfig, Species
from granular_clock.md import layout
from granular_clock.md.box import box_wall_event
from granular_clock.md.geometry import (
    COL_CORNER_END,
    COL_CORNER_FIRST,
    COL_HI,
    COL_LO,
    COL_SEG_LEFT_END,
    COL_SEG_RIGHT,
)
from granular_clock.md.run import simulate
from granular_clock.md.simulation import Simulation
from granular_clock.md.walls import flat_wall_event

W, H = 60.0, 50.0
WINDOW_LAYOUT = (
    Partition(20.0, 0.0, 12.0), Partition(20.0, 16.0, H),  # a window 4 high
    Partition(40.0, 0.0, 25.0),                            # a wall of half height
)


def window_config(**changes) -> SimulationConfig:
    base = SimulationConfig(
        species=(Species("small", 150, 1.0), Species("big", 12, 3.0)),
        W=W, H=H, partitions=WINDOW_LAYOUT, floor="vibrating", floor_amplitude=0.4,
        floor_frequency=0.6, floor_restitution=0.9, alpha=0.9, initial="random",
        duration=40.0, sample_interval=1.0, seed=2)
    return base.replace(**changes)


def test_no_wall_contact_before_the_pending_event():
    """40 stop points, 162 discs: each flight sampled on 3000 points up to its
    pending event (at most 20 time units ahead).  A contact the engine missed or
    put late shows as the disc inside an object at a sample before the event; the
    margin, 1e-9 sigma1, is far above round-off and far below the depths a
    missed contact reaches (a disc at speed ~1 sinks 1e-9 in 1e-9 time units)."""
    sim = Simulation(window_config())
    worst = math.inf
    checked = 0
    for _ in range(40):
        sim.advance(sim.time + 0.37)
        pending = sim.state["fdisc"][:, layout.EV_T] - sim.time
        assert np.all(pending >= 0)
        horizon = np.minimum(pending, 20.0)
        frac = np.linspace(0.0, 1.0, 3000)
        for i in range(sim.n):
            taus = horizon[i] * frac
            c = clearances(sim, i, taus)
            before = taus < pending[i] - 1e-9
            worst = min(worst, float(c[before].min()))
            checked += 1
        gv = sim.geometry_violations()
        assert gv["overlap"] < 1e-9 and gv["outside"] < 1e-9 and gv["partition"] < 1e-9
    assert checked == 40 * sim.n
    assert worst > -1e-9, worst
    counts = sim.event_counts
    # the run exercised every kind of wall contact
    assert counts["floor"] > 100 and counts["partition"] > 50 and counts["corner"] > 0


def clearances(sim: Simulation, i: int, taus: np.ndarray) -> np.ndarray:
    """Least clearance of disc ``i`` to the walls, the segments (faces and ends)
    and the plate at the delays ``taus`` along its current flight (negative:
    overlapping)."""
    snap = sim.snapshot()
    g = sim.config.g
    r = sim.radius[i]
    x = snap["x"][i] + snap["vx"][i] * taus
    y = snap["y"][i] + snap["vy"][i] * taus - 0.5 * g * taus * taus
    cfg = sim.config
    a, w = cfg.floor_amplitude, 2 * math.pi * cfg.floor_frequency
    plate = a * np.sin(w * (sim.time + taus))
    out = np.minimum.reduce([x - r, W - r - x, H - r - y, y - r - plate])
    for p in cfg.layout:
        low = -math.inf if p.bottom == 0 else p.bottom
        dy = np.maximum(np.maximum(y - p.top, low - y), 0.0)
        out = np.minimum(out, np.hypot(x - p.x, dy) - r)
    return out


def test_one_segment_table_is_the_one_partition_kernel():
    """The default box through the tables (:func:`box_wall_event`) gives exactly
    (bit for bit) the contact of the one-partition kernel, for random flights."""
    config = SimulationConfig(W=20.0, H=15.0, partition_height=7.0,
                              species=(Species("s", 10, 1.0),))
    fp = Simulation(config).fp
    rng = np.random.default_rng(9)
    new = python_version(box_wall_event)
    old = python_version(flat_wall_event)
    for _ in range(2000):
        r = rng.uniform(0.2, 2.0)
        x = rng.uniform(r, 20.0 - r)
        y = rng.uniform(r, 15.0 - r)
        vx, vy = rng.normal(size=2) * 4
        assert new(x, y, vx, vy, r, 0.0, fp) == old(x, y, vx, vy, r, 20.0, 15.0, 7.0, 1.0)


FIVE_WINDOWS = tuple(
    p for x in (12.0, 24.0, 36.0, 48.0)
    for p in (Partition(x, 0.0, 20.0), Partition(x, 24.0, H)))


def test_column_scans_equal_the_scans_of_the_whole_tables():
    """Five compartments with windows (eight segments, eight corners) and the
    three-compartment window box: for random flights from every column of the
    base grid, the face scan that starts at the column's entries gives the very
    ``(tau, code)`` of the scan over the whole table; and every corner within the
    reach ``r + |v_x| tau`` (``tau`` up to the time to leave the column, and a
    little beyond: round-off) of a disc that passes the column's reach test is in
    the column's corner range, while most columns' ranges hold fewer corners than
    the table (what the table is for).  Breaking an index of the table by one
    fails this."""
    kernel = python_version(box_wall_event)
    rng = np.random.default_rng(4)
    for layout_ in (FIVE_WINDOWS, WINDOW_LAYOUT):
        sim = Simulation(window_config(partitions=layout_))
        fp, cols, corners = sim.fp, sim.columns, sim.corners
        c0 = float(sim.levels["c0"])
        nx = int(sim.levels["nx"])
        smaller = 0
        for cx in range(nx):
            for _ in range(40):
                r = rng.choice([0.5, 1.5])
                x = min(max((cx + rng.uniform(0.0, 1.0)) * c0, r), W - r)
                y = rng.uniform(r, H - r)
                vx, vy = rng.normal(size=2) * 3
                col = int(x / c0) if x < nx * c0 else nx - 1
                assert (kernel(x, y, vx, vy, r, 0.0, fp, None, col)
                        == kernel(x, y, vx, vy, r, 0.0, fp, None, -1))
                # the farthest a disc reaches before leaving its column, and 1 % more
                edge = (col + 1) * c0 if vx > 0 else col * c0
                reach = r + 1.01 * abs(edge - x)
                if x - reach > cols[col, COL_LO] and x + reach < cols[col, COL_HI]:
                    near = np.flatnonzero(np.abs(x - corners[:, 0]) < reach)
                    first, end = cols[col, COL_CORNER_FIRST], cols[col, COL_CORNER_END]
                    assert np.all((near >= first) & (near < end)), (cx, x, near)
                elif 0 < col < nx - 1:
                    raise AssertionError(f"reach test failed inside column {col}")
            smaller += cols[cx, COL_CORNER_END] - cols[cx, COL_CORNER_FIRST] < len(corners)
        assert smaller > nx // 2
        # the face scans' starts skip segments only behind the disc
        xs = sim.segments[:, 0]
        for cx in range(nx):
            assert np.all(xs[: int(cols[cx, COL_SEG_RIGHT])] <= cx * c0 - c0 / 2)
            assert np.all(xs[int(cols[cx, COL_SEG_LEFT_END]):] > (cx + 1) * c0 + c0 / 2)


def test_window_faces_and_hanging_corners():
    """A disc flying straight at a window passes it; one aimed at the upper
    segment hits its face (code of segment 1 from the left); one rising under the
    upper segment's bottom end meets that corner."""
    sim = Simulation(window_config(floor="thermal", floor_amplitude=None,
                                   floor_frequency=None, floor_restitution=None,
                                   g=0.0, gamma=0.5))
    kernel = python_version(box_wall_event)
    fp = sim.fp
    # through the window (centre at 14, r = 0.5: clear of 12 and 16)
    tau, code = kernel(10.0, 14.0, 1.0, 0.0, 0.5, 0.0, fp)
    assert code != 4 and code != 6 and tau == pytest.approx(
        (40.0 - 0.5 - 10.0) / 1.0)  # the next wall: the half-height one at x = 40
    tau, code = kernel(10.0, 30.0, 1.0, 0.0, 0.5, 0.0, fp)
    assert code == 4 + 2 * 1 and tau == pytest.approx(9.5)
    # sim.corners: (20, 12), (20, 16), (40, 25)
    np.testing.assert_array_equal(sim.corners, [[20.0, 12.0], [20.0, 16.0], [40.0, 25.0]])


def test_resume_with_windows_and_a_vibrating_floor_is_bit_exact(tmp_path):
    config = window_config(duration=30.0)
    whole = simulate(config, out=tmp_path / "whole.h5")
    part = tmp_path / "part.h5"
    simulate(config.replace(duration=13.7), out=part)
    resumed = simulate(config, out=part, resume=True)
    assert resumed.collisions_this_session > 0
    for key in ("t", "n_left", "occupancy", "compartment_height", "collisions", "events"):
        np.testing.assert_array_equal(whole.timeseries[key], resumed.timeseries[key])
    for key in ("x", "y", "vx", "vy"):
        np.testing.assert_array_equal(whole.final[key], resumed.final[key])
    assert whole.timeseries["occupancy"].shape[1:] == (2, 3)
    np.testing.assert_allclose(whole.timeseries["occupancy"].sum(axis=2), 1.0)


PLATE_OFF = dict(floor_amplitude=None, floor_frequency=None, floor_restitution=None)


@pytest.mark.parametrize("floor, layout_name", [
    ("thermal", "window"), ("thermal", "compartments"),
    ("elastic", "paper"), ("elastic", "window"),
    ("vibrating", "paper"), ("vibrating", "compartments"),
])
def test_resume_is_bit_exact_for_every_floor_and_layout(tmp_path, floor, layout_name):
    """Every floor on every kind of layout (with the thermal floor on the paper's
    box in ``test_run_resume.py`` and the vibrating floor with windows above): a
    run cut at an arbitrary time and resumed ends in the very state of the
    uninterrupted run, samples included.  An elastic floor runs with elastic discs
    (``alpha = 1``: the gas does not collapse)."""
    changes = {"floor": floor, "duration": 16.0}
    if floor != "vibrating":
        changes.update(PLATE_OFF)
    if floor == "elastic":
        changes["alpha"] = 1.0
    if layout_name == "paper":
        changes["partitions"] = None
    elif layout_name == "compartments":
        changes.update(partitions=None, compartments=3, partition_height=20.0)
    config = window_config(**changes)
    whole = simulate(config, out=tmp_path / "whole.h5")
    part = tmp_path / "part.h5"
    simulate(config.replace(duration=7.3), out=part)
    resumed = simulate(config, out=part, resume=True)
    assert resumed.collisions_this_session > 0
    for key in ("t", "occupancy", "temperature", "compartment_height", "collisions", "events"):
        np.testing.assert_array_equal(whole.timeseries[key], resumed.timeseries[key])
    for key in ("x", "y", "vx", "vy"):
        np.testing.assert_array_equal(whole.final[key], resumed.final[key])
    assert len(whole.crossings["t"]) > 0
    for key, value in whole.crossings.items():
        np.testing.assert_array_equal(resumed.crossings[key], value, err_msg=key)
    k = 2 if layout_name == "paper" else 3
    assert whole.timeseries["occupancy"].shape[1:] == (2, k)


def test_run_file_info_and_analyze_of_a_three_compartment_vibrating_box(tmp_path, capsys):
    """The run file holds the per-compartment series; ``info`` and ``analyze``
    report the compartments and the plate's Gamma and S; the xarray view has a
    ``compartment`` dimension."""
    import json

    from granular_clock.cli import main
    from granular_clock.io import open_timeseries, read_run

    config = window_config(duration=20.0)  # 21 samples (analyze needs 16)
    path = tmp_path / "k3.h5"
    result = simulate(config, out=path)
    ts = read_run(path).timeseries
    assert ts["occupancy"].shape == (21, 2, 3) and "mean_height" not in ts
    np.testing.assert_array_equal(ts["n_left"], ts["occupancy"][:, :, 0])
    assert result.to_xarray()["occupancy"].dims == ("t", "species", "compartment")
    assert open_timeseries(path)["compartment_height"].shape == (21, 2, 3)
    gamma = 0.4 * (2 * math.pi * 0.6) ** 2 / 1.0
    shaking = (2 * math.pi * 0.6 * 0.4) ** 2 / 1.0
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"Gamma = a (2 pi f)^2 / g = {gamma:.6g}" in out and "compartments    3" in out
    assert main(["analyze", str(path), "--json"]) == 0
    box = json.loads(capsys.readouterr().out)["box"]
    assert box["compartments"] == 3 and box["boundaries"] == [20.0, 40.0]
    assert box["floor_gamma"] == pytest.approx(gamma)
    assert box["floor_shaking"] == pytest.approx(shaking)


def test_cluster_summary_counts_moves_of_the_fullest_compartment():
    """Three compartments, a cluster in 0 then 2 then 2: one move, mostly 2."""
    from granular_clock.analysis.commands import cluster_summary

    occ = np.array([[[0.8, 0.1, 0.1]], [[0.2, 0.1, 0.7]], [[0.1, 0.1, 0.8]]])
    out = cluster_summary([0.0, 1.0, 2.0], occ, ["s"])["s"]
    assert out["moves"] == 1 and out["mostly"] == 2 and out["moves_per_time"] == 0.5
    assert out["mean_share"] == pytest.approx((0.8 + 0.7 + 0.8) / 3)


def test_snapshot_draws_every_segment_its_corners_and_the_floor_where_it_is():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from granular_clock.plots.snapshots import (
        GID_CORNER,
        GID_FLOOR,
        GID_PARTITION,
        draw_box,
    )

    config = window_config()
    fig, ax = plt.subplots()
    draw_box(ax, config, t=0.3)
    by_gid = {}
    for line in ax.lines:
        by_gid.setdefault(line.get_gid(), []).append(line)
    assert sorted(float(line.get_xdata()[0]) for line in by_gid[GID_PARTITION]) == [
        20.0, 20.0, 40.0]
    corners = sorted((float(c.get_xdata()[0]), float(c.get_ydata()[0]))
                     for c in by_gid[GID_CORNER])
    assert corners == [(20.0, 12.0), (20.0, 16.0), (40.0, 25.0)]
    level = 0.4 * math.sin(2 * math.pi * 0.6 * 0.3)
    np.testing.assert_allclose(by_gid[GID_FLOOR][0].get_ydata(), [level, level])
    assert [t.get_text() for t in ax.texts] == ["0", "1", "2"]
    plt.close(fig)
