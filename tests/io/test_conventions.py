"""CF conventions on a real run file: stamped with ``stamp_conventions``, then read
by xarray (h5netcdf and netCDF-C), cf_xarray and pint-xarray with the package's
unit registry.  Nothing is mocked: each reader opens the file on disk."""

from __future__ import annotations

import shutil

import h5py
import numpy as np
import pytest
import xarray as xr

from granular_clock.config import SimulationConfig, Species
from granular_clock.io import read_run
from granular_clock.io.conventions import UNITS, cf_units, stamp_conventions
from granular_clock.md.run import simulate
from granular_clock.units import ureg


@pytest.fixture(scope="module")
def run_path(tmp_path_factory):
    """A real run (two species, 3 snapshots), written by ``simulate``."""
    config = SimulationConfig(
        species=(Species("small", 40, 1.0), Species("big grain", 8, 3.0, mass=2.0)),
        W=30.0, H=30.0, gamma=0.5, duration=10.0, sample_interval=1.0,
        snapshot_interval=5.0, seed=7,
    )
    path = tmp_path_factory.mktemp("cf") / "run.h5"
    simulate(config, out=path, handle_signals=False)
    return path


def _stamped(run_path, tmp_path, **kwargs):
    path = tmp_path / "stamped.h5"
    shutil.copy(run_path, path)
    with h5py.File(path, "r+") as f:
        stamp_conventions(f, **kwargs)
    return path


def test_every_unit_of_the_layout_parses_and_means_what_it_says():
    assert ureg.Quantity(2.0, UNITS["sqrt(sigma1/g)"]).to("tau").magnitude == pytest.approx(2.0)
    assert ureg.Quantity(1.0, UNITS["sqrt(g sigma1)"]).to("sigma1/tau").magnitude == 1.0
    energy = ureg.Quantity(1.0, UNITS["m g sigma1"])
    assert energy.to("m*sigma1**2/tau**2").magnitude == pytest.approx(1.0)
    assert ureg.Quantity(1.0, UNITS["1"]).dimensionless
    # the older spelling of the files parses too (the registry's preprocessor)
    assert ureg.parse_units("sqrt(sigma1/g)") == ureg.parse_units(UNITS["sqrt(sigma1/g)"])
    with pytest.raises(ValueError, match="do not parse"):
        cf_units("furlong")


def test_pint_xarray_quantifies_the_stamped_series(run_path, tmp_path):
    import pint_xarray  # noqa: F401  (registers the .pint accessor)

    path = _stamped(run_path, tmp_path)
    with xr.open_dataset(path, group="timeseries", engine="h5netcdf", phony_dims="access") as ds:
        raw = ds.load()
    quantified = raw.pint.quantify(unit_registry=ureg)
    assert quantified["temperature"].pint.units == ureg.parse_units("m*g*sigma1")
    assert quantified["mean_height"].pint.units == ureg.sigma1
    assert quantified["n_left"].pint.units == ureg.dimensionless
    # the time in tau = sqrt(sigma1/g): the same numbers
    t = quantified["t"].pint.to("tau")
    np.testing.assert_allclose(t.pint.magnitude, raw["t"].values)
    assert raw["t"].attrs["long_name"] == "simulated time of each sample"


def test_cf_xarray_finds_the_time_axis_and_selects_on_it(run_path, tmp_path):
    import cf_xarray  # noqa: F401  (registers the .cf accessor)

    path = _stamped(run_path, tmp_path, index_time=True)
    with xr.open_dataset(path, group="timeseries", engine="h5netcdf", phony_dims="access") as ds:
        ds = ds.load()
    assert ds.cf.axes == {"T": ["t"]}
    assert "t" in ds.indexes and "sample" not in ds.dims
    part = ds.cf.sel(T=slice(2.0, 4.0))
    np.testing.assert_array_equal(part["t"].values, [2.0, 3.0, 4.0])
    run = read_run(run_path)
    np.testing.assert_array_equal(part["n_left"].values, run.timeseries["n_left"][2:5])
    assert ds.cf["T"].attrs["standard_name"] == "time"
    with xr.open_dataset(path, group="snapshots", engine="h5netcdf", phony_dims="access") as snaps:
        assert snaps.cf.axes == {"T": ["t"]}
        np.testing.assert_array_equal(snaps["t"].values, [0.0, 5.0, 10.0])
    # read_run still reads the file with t as its dimension (open_timeseries
    # selects along `sample`, so index_time stays opt-in until it does not)
    stamped = read_run(path)
    for key in ("t", "n_left", "temperature", "collisions", "events"):
        np.testing.assert_array_equal(stamped.timeseries[key], run.timeseries[key], err_msg=key)
    np.testing.assert_array_equal(stamped.snapshots["x"], run.snapshots["x"])


def test_netcdf_c_keeps_the_root_attributes_and_reads_every_group(run_path, tmp_path):
    """netCDF-C (through netCDF4) drops a boolean attribute: ``complete`` is int8
    after stamping, and stays; before stamping it is lost (the bug this guards)."""
    import netCDF4

    with netCDF4.Dataset(run_path) as raw:
        assert "complete" not in raw.ncattrs()  # h5py's bool: netCDF-C drops it
    path = _stamped(run_path, tmp_path)
    with netCDF4.Dataset(path) as nc:
        assert nc.getncattr("complete") == 1
        assert nc.getncattr("Conventions") == "CF-1.10"
        assert "Lambiotte" in nc.getncattr("references")
        t = nc["timeseries"]["t"]
        assert t.getncattr("axis") == "T" and t.getncattr("units") == "(sigma1/g)**0.5"
        species = nc["final"]["species"]
        assert list(species.getncattr("flag_values")) == [0, 1]
        assert species.getncattr("flag_meanings") == "small big_grain"
    with xr.open_dataset(path, group="final", engine="netcdf4") as final:
        run = read_run(run_path)
        np.testing.assert_array_equal(final["species"].values, run.final["species"])
    # the package still reads the stamped file
    stamped = read_run(path)
    assert stamped.complete is True


def test_species_and_diameters_in_every_snapshot(run_path, tmp_path):
    path = _stamped(run_path, tmp_path)
    run = read_run(run_path)
    with xr.open_dataset(path, group="snapshots", engine="h5netcdf", phony_dims="access") as snaps:
        np.testing.assert_array_equal(snaps["species"].values, run.final["species"])
        np.testing.assert_array_equal(snaps["diameter"].values, run.final["diameter"])
        assert snaps["species"].dims == ("disc",)
        assert snaps["species"].attrs["flag_meanings"] == "small big_grain"
        assert snaps["x"].dims[1] == "disc"


def test_stamping_twice_changes_nothing(run_path, tmp_path):
    path = _stamped(run_path, tmp_path, index_time=True)
    with h5py.File(path, "r") as f:
        first = {k: dict(f[k].attrs) for k in ("timeseries/t", "final/species")}
    with h5py.File(path, "r+") as f:
        stamp_conventions(f, index_time=True)
    with h5py.File(path, "r") as f:
        second = {k: dict(f[k].attrs) for k in ("timeseries/t", "final/species")}
    assert first.keys() == second.keys()
    for key in first:
        assert sorted(first[key]) == sorted(second[key])


def test_round_trip_through_pint_and_netcdf_c(run_path, tmp_path):
    """quantify -> dequantify -> write with netCDF-C -> read back: the same numbers
    and the same units (and ``t`` still the time axis for cf_xarray)."""
    import cf_xarray  # noqa: F401
    import pint_xarray  # noqa: F401

    path = _stamped(run_path, tmp_path, index_time=True)
    with xr.open_dataset(path, group="timeseries", engine="h5netcdf", phony_dims="access") as ds:
        original = ds.load()
    again = original.pint.quantify(unit_registry=ureg).pint.dequantify()
    out = tmp_path / "copy.nc"
    again.to_netcdf(out, engine="netcdf4")
    with xr.open_dataset(out, engine="netcdf4") as back:
        back = back.load()
    for name in ("n_left", "temperature", "mean_height", "collisions", "events"):
        np.testing.assert_array_equal(back[name].values, original[name].values, err_msg=name)
        assert ureg.parse_units(back[name].attrs["units"]) == ureg.parse_units(
            original[name].attrs["units"]), name
    np.testing.assert_array_equal(back["t"].values, original["t"].values)
    assert back.cf.axes == {"T": ["t"]}
