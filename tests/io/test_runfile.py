"""Round trip and layout of the run file."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

from granular_clock import __version__
from granular_clock.config import SimulationConfig
from granular_clock.io import FORMAT, FORMAT_VERSION, read_run, write_run
from granular_clock.io.runfile import WHOLE_FILE_FORMAT_VERSION


def assert_same_array(actual, expected):
    expected = np.asarray(expected)
    assert actual.dtype == expected.dtype
    assert actual.shape == expected.shape
    assert actual.tobytes() == expected.tobytes()


def test_round_trip_restores_every_group(run_file, run_kwargs, small_config, event_kinds):
    run = read_run(run_file, load_checkpoint=True)
    assert run.path == run_file
    assert run.config == small_config
    assert run.package_version == __version__
    assert run.complete is False
    assert run.species_names == ["small", "big"]

    series = run_kwargs["timeseries"]
    for key in ("t", "n_left", "temperature", "mean_height"):
        assert_same_array(run.timeseries[key], np.asarray(series[key], dtype=np.float64))
    for key in ("collisions", "events"):
        assert_same_array(run.timeseries[key], np.asarray(series[key], dtype=np.int64))
    assert run.timeseries["event_kinds"] == event_kinds
    assert set(run.timeseries) == set(series)

    assert set(run.snapshots) == {"t", "x", "y", "vx", "vy"}
    for key, value in run_kwargs["snapshots"].items():
        assert_same_array(run.snapshots[key], value)

    final = run_kwargs["final"]
    for key in ("x", "y", "vx", "vy", "diameter", "mass"):
        assert_same_array(run.final[key], final[key])
    assert_same_array(run.final["species"], final["species"].astype(np.int32))
    assert run.final["t"] == final["t"]

    assert run.checkpoint_meta == run_kwargs["checkpoint_meta"]
    cf = {"Conventions", "title", "institution", "source", "references"}
    assert set(run.attrs) == {"created", "units", "host_note", "seeds", "elapsed", "box"} | cf
    assert run.attrs["Conventions"] == "CF-1.10"
    assert run.attrs["box"] == [[0.0, 1.5]]
    assert run.attrs["seeds"] == [1, 2, 3]
    assert run.attrs["elapsed"] == 3.5
    assert run.attrs["units"]["time"] == "sqrt(sigma1/g)"


def test_checkpoint_arrays_round_trip_bit_for_bit(run_file, run_kwargs):
    run = read_run(run_file, load_checkpoint=True)
    assert set(run.checkpoint) == set(run_kwargs["checkpoint"])
    for key, value in run_kwargs["checkpoint"].items():
        assert_same_array(run.checkpoint[key], value)
    assert run.checkpoint["rng_state"][0] == np.uint64(2**64 - 1)
    assert run.checkpoint["event_counter"][0] == np.int64(-(2**63))


def test_checkpoint_is_not_loaded_unless_asked(run_file, run_kwargs):
    run = read_run(run_file)
    assert run.checkpoint is None
    assert run.checkpoint_meta == run_kwargs["checkpoint_meta"]


def test_file_uses_the_documented_names(run_file, small_config, event_kinds):
    with h5py.File(run_file, "r") as f:
        assert f.attrs["format"] == FORMAT
        assert f.attrs["format_version"] == WHOLE_FILE_FORMAT_VERSION <= FORMAT_VERSION
        assert f.attrs["package_version"] == __version__
        assert SimulationConfig.from_json(f.attrs["config"]) == small_config
        assert not f.attrs["complete"]
        assert json.loads(f.attrs["species_names"]) == ["small", "big"]
        assert json.loads(f.attrs["units"])["energy"] == "m g sigma1"
        assert "T" in f.attrs["created"]
        for key in ("gamma", "alpha", "W", "H", "g", "seed", "floor", "duration"):
            assert f.attrs[key] == getattr(small_config, key)
        assert "partition_height" not in f.attrs  # None is not stored
        n_samples, n = 50, small_config.n_discs
        shapes = {
            "timeseries/t": (n_samples,),
            "timeseries/n_left": (n_samples, 2),
            "timeseries/temperature": (n_samples, 2),
            "timeseries/mean_height": (n_samples, 2, 2),
            "timeseries/collisions": (n_samples,),
            "timeseries/events": (n_samples, len(event_kinds)),
            "snapshots/t": (4,),
            "snapshots/x": (4, n),
            "snapshots/vy": (4, n),
            "final/x": (n,),
            "final/mass": (n,),
            "final/species": (n,),
        }
        for name, shape in shapes.items():
            assert f[name].shape == shape, name
        assert f["timeseries/collisions"].dtype == np.int64
        assert f["timeseries/events"].dtype == np.int64
        assert f["final/species"].dtype == np.int32
        assert json.loads(f["timeseries/events"].attrs["kinds"]) == event_kinds
        for name in ("timeseries/t", "timeseries/n_left", "final/x", "snapshots/x"):
            assert f[name].attrs["units"] and f[name].attrs["description"]
        assert f["final"].attrs["t"] == 50 * 5.0 - 5.0 + 1.25
        for key in ("rng_state", "queue_times"):
            assert f["checkpoint"][key].compression is None
        assert json.loads(f["checkpoint"].attrs["meta"])["n_events"] == 10**12


def test_complete_flag_and_optional_groups(tmp_path, small_config, make_run_data):
    kwargs = make_run_data(small_config)
    del kwargs["snapshots"], kwargs["checkpoint"], kwargs["checkpoint_meta"]
    path = tmp_path / "done.h5"
    write_run(path, complete=True, **{k: v for k, v in kwargs.items() if k != "complete"})
    run = read_run(path)
    assert run.complete is True
    assert run.snapshots is None
    assert run.checkpoint is None and run.checkpoint_meta is None
    with h5py.File(path, "r") as f:
        assert "snapshots" not in f and "checkpoint" not in f


def test_other_timeseries_keys_are_stored_generically(tmp_path, small_config, make_run_data):
    kwargs = make_run_data(small_config)
    energy = np.linspace(0, 1, 50)
    profile = np.arange(50 * 3, dtype=np.int16).reshape(50, 3)
    kwargs["timeseries"].update(energy=energy, profile=profile)
    path = tmp_path / "run.h5"
    write_run(path, **kwargs)
    run = read_run(path)
    assert_same_array(run.timeseries["energy"], energy)
    assert_same_array(run.timeseries["profile"], profile)
    assert "profile_dim1" not in run.timeseries


def test_empty_run_before_the_first_sample(tmp_path, small_config, make_run_data, event_kinds):
    kwargs = make_run_data(small_config, n_samples=0, n_frames=0)
    path = tmp_path / "empty.h5"
    write_run(path, **kwargs)
    run = read_run(path, load_checkpoint=True)
    assert run.timeseries["t"].shape == (0,)
    assert run.timeseries["events"].shape == (0, len(event_kinds))
    assert run.snapshots["x"].shape == (0, small_config.n_discs)


def test_rewriting_replaces_the_file(tmp_path, small_config, make_run_data):
    path = tmp_path / "run.h5"
    write_run(path, **make_run_data(small_config, n_samples=10))
    write_run(path, **make_run_data(small_config, n_samples=20))
    assert read_run(path).n_samples == 20
    assert [p.name for p in tmp_path.iterdir()] == ["run.h5"]


def test_large_checkpoint_meta_fits(tmp_path, small_config, make_run_data):
    kwargs = make_run_data(small_config)
    kwargs["checkpoint_meta"] = {"history": list(range(30000))}
    path = tmp_path / "run.h5"
    write_run(path, **kwargs)
    assert read_run(path).checkpoint_meta == kwargs["checkpoint_meta"]


def test_a_paper_sized_run_file_round_trips(tmp_path, make_run_data):
    # (its writing time is a benchmark figure, benchmarks/engine.py, not a test)
    config = SimulationConfig()
    kwargs = make_run_data(config, n_samples=100_000, n_frames=300)
    write_run(tmp_path / "big.h5", **kwargs)
    run = read_run(tmp_path / "big.h5")
    assert run.n_samples == 100_000
    np.testing.assert_array_equal(run.timeseries["t"], kwargs["timeseries"]["t"])


@pytest.mark.parametrize(
    ("change", "fragment"),
    [
        (lambda kw: kw["timeseries"].pop("t"), "must contain 't'"),
        (
            lambda kw: kw["timeseries"].update(n_left=np.zeros((50, 3))),
            "timeseries['n_left'] must have shape [sample, species] = (50, 2), got (50, 3)",
        ),
        (
            lambda kw: kw["timeseries"].update(collisions=np.zeros(50)),
            "timeseries['collisions'] must hold integers",
        ),
        (lambda kw: kw["timeseries"].pop("event_kinds"), "'events' and 'event_kinds'"),
        (lambda kw: kw["timeseries"].update(species=np.zeros(50)), "reserved for a dimension"),
        (lambda kw: kw["timeseries"].update(energy=np.zeros(49)), "sample axis first"),
        (lambda kw: kw["final"].pop("t"), "final is missing ['t']"),
        (lambda kw: kw["final"].update(x=np.zeros(3)), "final['x'] must have shape [N] = (25,)"),
        (
            lambda kw: kw["final"].update(species=np.full(25, 2)),
            "final['species'] must be species indices in [0, 2)",
        ),
        (lambda kw: kw["snapshots"].pop("vx"), "snapshots is missing ['vx']"),
        (lambda kw: kw["extra_attrs"].update(gamma=1.0), "clashes with a reserved"),
        (lambda kw: kw["extra_attrs"].update(format="mine"), "clashes with a reserved"),
        (lambda kw: kw["extra_attrs"].update(bad={1, 2}), "must be JSON-serialisable"),
        (lambda kw: kw.update(checkpoint={"a": np.array([None])}), "dtype object"),
    ],
)
def test_bad_input_is_refused_before_touching_the_file(
    tmp_path, small_config, make_run_data, change, fragment
):
    path = tmp_path / "run.h5"
    write_run(path, **make_run_data(small_config))
    before = path.read_bytes()
    kwargs = make_run_data(small_config)
    change(kwargs)
    with pytest.raises(ValueError) as info:
        write_run(path, **kwargs)
    assert fragment in str(info.value)
    assert path.read_bytes() == before
