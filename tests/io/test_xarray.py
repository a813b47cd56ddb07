"""The time series open in xarray with named dimensions and coordinates."""

from __future__ import annotations

import numpy as np
import xarray as xr

from granular_clock.io import open_timeseries, write_run


def test_plain_xarray_gives_named_dimensions(run_file, run_kwargs, event_kinds):
    series = run_kwargs["timeseries"]
    with xr.open_dataset(run_file, group="timeseries", engine="h5netcdf") as ds:
        assert ds["n_left"].dims == ("t", "species")
        assert ds["temperature"].dims == ("t", "species")
        assert ds["mean_height"].dims == ("t", "species", "side")
        assert ds["collisions"].dims == ("t",)
        assert ds["events"].dims == ("t", "kind")
        assert "t" in ds.indexes and ds["t"].dims == ("t",)
        assert list(ds["species"].values) == ["small", "big"]
        assert list(ds["side"].values) == ["L", "R"]
        assert list(ds["kind"].values) == event_kinds
        np.testing.assert_array_equal(ds["t"].values, series["t"])
        np.testing.assert_array_equal(ds["mean_height"].values, series["mean_height"])
        np.testing.assert_array_equal(ds["events"].values, series["events"])
        # CF stamp: a number ("1") in the reduced unit of ``reduced_units`` (pint syntax)
        assert ds["t"].attrs["units"] == "1"
        assert ds["t"].attrs["reduced_units"] == "(sigma1/g)**0.5"


def test_open_timeseries_selects_by_label(run_file, run_kwargs):
    series = run_kwargs["timeseries"]
    ds = open_timeseries(run_file)
    np.testing.assert_array_equal(
        ds["mean_height"].sel(species="big", side="R").values, series["mean_height"][:, 1, 1]
    )
    np.testing.assert_array_equal(ds["events"].sel(kind="floor").values, series["events"][:, 1])
    assert ds["collisions"].dtype == np.int64
    assert ds.attrs["format"] == "granular_clock.run"
    assert ds.attrs["complete"] == 0
    assert ds.attrs["gamma"] == run_kwargs["config"].gamma


def test_snapshots_and_final_open_too(run_file, run_kwargs):
    with xr.open_dataset(run_file, group="snapshots", engine="h5netcdf") as ds:
        assert ds["x"].dims == ("t", "disc")
        assert "t" in ds.indexes
        np.testing.assert_array_equal(ds["species"].values, run_kwargs["final"]["species"])
        np.testing.assert_array_equal(ds["vy"].values, run_kwargs["snapshots"]["vy"])
    with xr.open_dataset(run_file, group="final", engine="h5netcdf") as ds:
        assert ds["species"].dims == ("disc",)
        np.testing.assert_array_equal(ds["x"].values, run_kwargs["final"]["x"])


def test_extra_series_and_empty_runs_open(tmp_path, small_config, make_run_data):
    kwargs = make_run_data(small_config, n_samples=0, n_frames=0)
    kwargs["timeseries"]["profile"] = np.zeros((0, 3))
    path = tmp_path / "run.h5"
    write_run(path, **kwargs)
    ds = open_timeseries(path)
    assert ds.sizes["t"] == 0
    assert ds["profile"].dims == ("t", "profile_dim1")


def test_open_run_works_in_with_and_gives_its_time_series_to_xarray(run_file, run_kwargs):
    """``with open_run(p) as run:`` and ``run.to_xarray()``: the dataset of
    :func:`open_timeseries` (dimensions, coordinates, values, CF attributes),
    made from the rows in memory; no file handle is held meanwhile."""
    import h5py

    from granular_clock import open_run

    with open_run(run_file) as run:
        ds = run.to_xarray()
        with h5py.File(run_file, "r+"):  # refused if the reader had kept it open
            pass
    ref = open_timeseries(run_file)
    assert dict(ds.sizes) == dict(ref.sizes)
    assert set(ds.data_vars) == set(ref.data_vars)
    assert set(ds.coords) == set(ref.coords)
    for name in [*ref.data_vars, *ref.coords]:
        assert ds[name].dims == ref[name].dims, name
        np.testing.assert_array_equal(ds[name].values, ref[name].values, err_msg=name)
        for key in ("units", "long_name", "axis"):
            assert ds[name].attrs.get(key) == ref[name].attrs.get(key), (name, key)
    assert "t" in ds.indexes
    np.testing.assert_array_equal(ds["n_left"].sel(species="big").values,
                                  run_kwargs["timeseries"]["n_left"][:, 1])
    assert ds.attrs["config"] == run.config.to_json()
    assert ds.attrs["complete"] == 0


def test_to_xarray_of_a_run_read_lazily_and_of_an_empty_run(tmp_path, small_config,
                                                            make_run_data):
    from granular_clock.io import read_run

    kwargs = make_run_data(small_config, n_samples=0, n_frames=0)
    kwargs["timeseries"]["profile"] = np.zeros((0, 3))
    path = tmp_path / "run.h5"
    write_run(path, **kwargs)
    with read_run(path, load_snapshots=False) as run:
        ds = run.to_xarray()
    assert ds.sizes["t"] == 0
    assert ds["profile"].dims == ("t", "profile_dim1")
    assert list(ds["kind"].values) == kwargs["timeseries"]["event_kinds"]
