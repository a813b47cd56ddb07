"""The exports opened by the tools that read them: gsd, freud, ASE and OVITO.

Every test reads the files written from one real run (a small box with a
window in its partition, so the partition table has two segments) with the
tool itself, nothing mocked, and compares what the tool sees with the run
file.  The GSD schema stores positions and velocities as float32, so those are
compared to within float32 rounding of the largest value (``np.spacing`` of
``float32(max |value|)``); the XYZ text keeps every digit, so those compare
exactly.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from granular_clock.cli import main
from granular_clock.config import Partition, SimulationConfig, Species
from granular_clock.io import read_run, write_gsd, write_xyz
from granular_clock.md.run import simulate


@pytest.fixture(scope="module")
def real_run(tmp_path_factory):
    """A real run with 5 snapshots: 60 small and 12 big discs, a partition with a window."""
    config = SimulationConfig(
        species=(Species("small", 60, 1.0), Species("big", 12, 3.0, mass=2.0)),
        W=40.0, H=40.0, gamma=0.5, duration=20.0, sample_interval=1.0,
        snapshot_interval=5.0, seed=3,
        partitions=(Partition(20.0, 0.0, 15.0), Partition(20.0, 18.0, 40.0)),
    )
    path = tmp_path_factory.mktemp("real") / "run.h5"
    simulate(config, out=path, handle_signals=False)
    run = read_run(path)
    assert len(run.snapshots["t"]) == 5  # t = 0, 5, 10, 15, 20
    return run


def _f32_tol(values: np.ndarray) -> float:
    return float(np.spacing(np.float32(np.max(np.abs(values)))))


def test_gsd_read_back_by_gsd(real_run, tmp_path):
    import gsd.hoomd

    path = tmp_path / "run.gsd"
    assert write_gsd(real_run, path) == 5
    config, snap, final = real_run.config, real_run.snapshots, real_run.final
    with gsd.hoomd.open(path, mode="r") as trajectory:
        assert len(trajectory) == 5
        for k, frame in enumerate(trajectory):
            assert frame.configuration.dimensions == 2
            np.testing.assert_array_equal(frame.configuration.box, [40.0, 40.0, 0, 0, 0, 0])
            assert frame.configuration.step == k
            assert frame.particles.N == config.n_discs
            assert frame.particles.types == ["small", "big"]
            np.testing.assert_array_equal(frame.particles.typeid, final["species"])
            np.testing.assert_array_equal(frame.particles.diameter, final["diameter"])
            np.testing.assert_array_equal(frame.particles.mass, final["mass"])
            position = frame.particles.position.astype(np.float64)
            offset = frame.log["granular_clock/offset"]
            np.testing.assert_array_equal(offset, [20.0, 20.0])
            np.testing.assert_allclose(position[:, 0] + offset[0], snap["x"][k], rtol=0,
                                       atol=2 * _f32_tol(snap["x"][k]))
            np.testing.assert_allclose(position[:, 1] + offset[1], snap["y"][k], rtol=0,
                                       atol=2 * _f32_tol(snap["y"][k]))
            assert not position[:, 2].any()
            # inside the HOOMD box [-L/2, L/2]
            assert np.all(np.abs(position[:, :2]) <= 20.0)
            velocity = frame.particles.velocity
            np.testing.assert_allclose(velocity[:, 0], snap["vx"][k], rtol=0,
                                       atol=_f32_tol(snap["vx"][k]))
            np.testing.assert_allclose(velocity[:, 1], snap["vy"][k], rtol=0,
                                       atol=_f32_tol(snap["vy"][k]))
            assert frame.log["granular_clock/t"][0] == snap["t"][k]
            np.testing.assert_array_equal(frame.log["granular_clock/partitions"],
                                          [[20.0, 0.0, 15.0], [20.0, 18.0, 40.0]])
            assert frame.log["granular_clock/floor_y"][0] == 0.0


def test_freud_finds_no_overlap_and_the_same_neighbours(real_run, tmp_path):
    """freud's neighbour query on the GSD frames finds exactly the pairs a
    brute-force distance table finds, and no two discs overlap by more than the
    float32 rounding of the stored positions (hard discs: the engine never lets
    them overlap).  freud's pair queries need a periodic box, so the frame's box
    is doubled (``docs/files.md``): a periodic image is then at least ``W`` away,
    far beyond ``r_max``."""
    import freud
    import gsd.hoomd

    path = tmp_path / "run.gsd"
    write_gsd(real_run, path)
    with gsd.hoomd.open(path, mode="r") as trajectory:
        for frame in trajectory:
            lx, ly = frame.configuration.box[:2]
            assert frame.configuration.dimensions == 2
            box = freud.box.Box(2 * lx, 2 * ly, is2D=True)
            points = frame.particles.position
            r_max = 3.5
            query = freud.locality.AABBQuery(box, points)
            nlist = query.query(points, {"r_max": r_max, "exclude_ii": True}).toNeighborList()
            found = {(int(i), int(j)) for i, j in nlist[:]}
            diff = points[:, None, :2].astype(np.float64) - points[None, :, :2]
            distance = np.hypot(diff[..., 0], diff[..., 1])
            np.fill_diagonal(distance, np.inf)
            # leave out pairs within float32 rounding of r_max from the comparison
            near = np.abs(distance - r_max) < 1e-4
            expected = {(int(i), int(j)) for i, j in zip(*np.nonzero(distance < r_max),
                                                         strict=True)}
            unclear = {(int(i), int(j)) for i, j in zip(*np.nonzero(near), strict=True)}
            assert found - unclear == expected - unclear
            assert len(expected) > 0
            diameter = frame.particles.diameter
            contact = (diameter[nlist[:, 0]] + diameter[nlist[:, 1]]) / 2
            assert np.all(nlist.distances >= contact - 1e-4)


def test_ase_reads_the_xyz_frames(real_run, tmp_path):
    import ase.io

    path = tmp_path / "run.xyz"
    assert write_xyz(real_run, path) == 5
    frames = ase.io.read(path, index=":")
    assert len(frames) == 5
    snap, final = real_run.snapshots, real_run.final
    names = np.array(["small", "big"])[final["species"]]
    for k, atoms in enumerate(frames):
        assert len(atoms) == real_run.config.n_discs
        np.testing.assert_array_equal(atoms.positions[:, 0], snap["x"][k])
        np.testing.assert_array_equal(atoms.positions[:, 1], snap["y"][k])
        assert list(atoms.arrays["type"]) == list(names)
        np.testing.assert_array_equal(atoms.get_masses(), final["mass"])
        np.testing.assert_allclose(atoms.get_velocities()[:, 0], snap["vx"][k], rtol=1e-15)
        np.testing.assert_allclose(atoms.get_velocities()[:, 1], snap["vy"][k], rtol=1e-15)
        np.testing.assert_array_equal(atoms.arrays["radius"], final["diameter"] / 2)
        assert atoms.info["Time"] == snap["t"][k]
        assert atoms.info["dimensions"] == 2
        assert atoms.info["floor"] == "thermal"
        np.testing.assert_array_equal(atoms.info["partitions"], [20, 0, 15, 20, 18, 40])
        np.testing.assert_array_equal(atoms.cell.lengths(), [40.0, 40.0, 1.0])
        assert not atoms.pbc.any()


def test_ovito_reads_the_xyz_frames(real_run, tmp_path):
    from ovito.io import import_file

    path = tmp_path / "run.xyz"
    write_xyz(real_run, path)
    pipeline = import_file(str(path))
    assert pipeline.num_frames == 5
    snap, final = real_run.snapshots, real_run.final
    names = np.array(["small", "big"])[final["species"]]
    for k in range(5):
        data = pipeline.compute(k)
        particles = data.particles
        types = particles.particle_types
        seen = [types.type_by_id(int(i)).name for i in np.asarray(types)]
        assert seen == list(names)
        # OVITO's own number parser is within one unit in the last place of the
        # text (seen: 1.9e-16 relative), so 2 ulp
        position = np.asarray(particles.positions)
        np.testing.assert_allclose(position[:, 0], snap["x"][k], rtol=4.5e-16, atol=0)
        np.testing.assert_allclose(position[:, 1], snap["y"][k], rtol=4.5e-16, atol=0)
        velocity = np.asarray(particles.velocities)
        np.testing.assert_allclose(velocity[:, 0], snap["vx"][k], rtol=4.5e-16, atol=0)
        np.testing.assert_allclose(np.asarray(particles["Radius"]), final["diameter"] / 2,
                                   rtol=4.5e-16, atol=0)
        assert data.attributes["Time"] == snap["t"][k]
        np.testing.assert_array_equal(np.asarray(data.cell)[:2, :2], np.diag([40.0, 40.0]))


def test_ovito_reads_the_gsd_frames_as_2d(real_run, tmp_path):
    from ovito.io import import_file

    path = tmp_path / "run.gsd"
    write_gsd(real_run, path)
    pipeline = import_file(str(path))
    assert pipeline.num_frames == 5
    names = np.array(["small", "big"])[real_run.final["species"]]
    data = pipeline.compute(2)
    assert data.cell.is2D
    types = data.particles.particle_types
    assert [types.type_by_id(int(i)).name for i in np.asarray(types)] == list(names)
    np.testing.assert_allclose(np.asarray(data.particles.positions)[:, 0] + 20.0,
                               real_run.snapshots["x"][2], rtol=0, atol=1e-5)


def test_export_gsd_command_and_json_summary(real_run, tmp_path, capsys):
    out = tmp_path / "movie.gsd"
    assert main(["export", str(real_run.path), "--format", "gsd", "--out", str(out),
                 "--every", "2", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary == {
        "path": str(out), "format": "gsd", "run": str(real_run.path), "frames": 3,
        "discs": 72, "every": 2, "t_first": 0.0, "t_last": 20.0, "from_snapshots": True,
        "bytes": out.stat().st_size,
    }
    import gsd.hoomd

    with gsd.hoomd.open(out, mode="r") as trajectory:
        assert [frame.log["granular_clock/t"][0] for frame in trajectory] == [0.0, 10.0, 20.0]
        assert [frame.configuration.step for frame in trajectory] == [0, 2, 4]
