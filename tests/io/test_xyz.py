"""Extended-XYZ export, checked by parsing the file back."""

from __future__ import annotations

import re

import numpy as np
import pytest

from granular_clock.config import SimulationConfig
from granular_clock.io import read_run, write_run, write_xyz


def parse_extxyz(path):
    """Frames of an extended-XYZ file: (comment fields, columns as a list of rows)."""
    lines = path.read_text().splitlines()
    frames, i = [], 0
    while i < len(lines):
        n = int(lines[i])
        fields = dict(re.findall(r'(\w+)=("[^"]*"|\S+)', lines[i + 1]))
        rows = [line.split() for line in lines[i + 2 : i + 2 + n]]
        assert all(len(row) == 12 for row in rows)  # type, pos 3, velo 3, momenta 3, mass, radius
        frames.append((fields, rows))
        i += 2 + n
    return frames


def test_snapshots_become_frames(run_file, run_kwargs, small_config):
    run = read_run(run_file)
    out = run_file.with_suffix(".xyz")
    assert write_xyz(run, out) == 4
    frames = parse_extxyz(out)
    assert len(frames) == 4
    snap = run_kwargs["snapshots"]
    final = run_kwargs["final"]
    for k, (fields, rows) in enumerate(frames):
        assert fields["Lattice"] == '"40.0 0 0 0 30.0 0 0 0 1"'
        assert fields["Properties"] == (
            "type:S:1:pos:R:3:velo:R:3:momenta:R:3:masses:R:1:radius:R:1")
        assert fields["pbc"] == '"F F F"'
        assert fields["dimensions"] == "2"
        assert fields["floor"] == "thermal"
        assert float(fields["floor_y"]) == 0.0
        # the default layout: one partition at W/2 up to H/2
        assert fields["partitions"] == '"20.0 0.0 15.0"'
        assert float(fields["Time"]) == snap["t"][k]
        assert len(rows) == small_config.n_discs
        names = [row[0] for row in rows]
        assert names == ["small"] * 20 + ["big"] * 5
        numbers = np.array([[float(v) for v in row[1:]] for row in rows])
        np.testing.assert_array_equal(numbers[:, 0], snap["x"][k])  # exact: repr round-trips
        np.testing.assert_array_equal(numbers[:, 1], snap["y"][k])
        np.testing.assert_array_equal(numbers[:, 3], snap["vx"][k])
        np.testing.assert_array_equal(numbers[:, 4], snap["vy"][k])
        assert not numbers[:, [2, 5]].any()  # z and velocity z are 0
        np.testing.assert_array_equal(numbers[:, 6], final["mass"] * snap["vx"][k])
        np.testing.assert_array_equal(numbers[:, 7], final["mass"] * snap["vy"][k])
        assert not numbers[:, 8].any()
        np.testing.assert_array_equal(numbers[:, 9], final["mass"])
        np.testing.assert_array_equal(numbers[:, 10], final["diameter"] / 2)


def test_every_keeps_one_snapshot_in_k(run_file, run_kwargs):
    out = run_file.with_suffix(".xyz")
    assert write_xyz(read_run(run_file), out, every=3) == 2
    times = [float(fields["Time"]) for fields, _ in parse_extxyz(out)]
    assert times == list(run_kwargs["snapshots"]["t"][::3])


def test_final_state_when_there_are_no_snapshots(tmp_path, make_run_data):
    config = SimulationConfig(
        species=({"name": "tiny grain", "count": 3, "diameter": 1.0},), W=10.0, H=10.0
    )
    kwargs = make_run_data(config)
    del kwargs["snapshots"]
    write_run(tmp_path / "run.h5", **kwargs)
    out = tmp_path / "run.xyz"
    assert write_xyz(read_run(tmp_path / "run.h5"), out) == 1
    [(fields, rows)] = parse_extxyz(out)
    assert float(fields["Time"]) == kwargs["final"]["t"]
    assert [row[0] for row in rows] == ["tiny_grain"] * 3  # no whitespace in a column
    assert [float(row[1]) for row in rows] == list(kwargs["final"]["x"])


@pytest.mark.parametrize("every", [0, -1, 1.5])
def test_every_must_be_positive(run_file, every):
    with pytest.raises(ValueError, match="every must be a positive integer"):
        write_xyz(read_run(run_file), run_file.with_suffix(".xyz"), every=every)


def test_vibrating_floor_height_in_every_frame(tmp_path, make_run_data):
    """``floor_y`` is the plate's height ``a sin(2 pi f t)`` at each frame's time."""
    config = SimulationConfig(
        species=({"name": "s", "count": 4, "diameter": 1.0},), W=10.0, H=10.0,
        floor="vibrating", floor_amplitude=0.5, floor_frequency=0.3,
    )
    write_run(tmp_path / "run.h5", **make_run_data(config, n_frames=3))
    out = tmp_path / "run.xyz"
    write_xyz(read_run(tmp_path / "run.h5"), out)
    for fields, _ in parse_extxyz(out):
        t = float(fields["Time"])
        assert fields["floor"] == "vibrating"
        assert float(fields["floor_y"]) == 0.5 * np.sin(2 * np.pi * 0.3 * t)
