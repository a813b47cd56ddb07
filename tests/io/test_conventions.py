"""CF conventions of a real run file, as ``simulate`` writes it: read by xarray
(h5netcdf and netCDF-C), cf_xarray and pint-xarray with the package's unit
registry, and netCDF4.  Nothing is mocked and nothing is stamped afterwards:
each reader opens the file the run wrote."""

from __future__ import annotations

import shutil

import h5py
import numpy as np
import pytest
import xarray as xr

from granular_clock.config import SimulationConfig, Species
from granular_clock.io import open_timeseries, read_run
from granular_clock.io.conventions import UNITS, cf_units, stamp_conventions
from granular_clock.md.run import simulate
from granular_clock.units import quantify, ureg

ENGINES = ("h5netcdf", "netcdf4")


@pytest.fixture(scope="module")
def run_path(tmp_path_factory):
    """A real run (two species, one name with a blank, 11 samples, 3 snapshots)."""
    config = SimulationConfig(
        species=(Species("small", 40, 1.0), Species("big grain", 8, 3.0, mass=2.0)),
        W=30.0, H=30.0, gamma=0.5, duration=10.0, sample_interval=1.0,
        snapshot_interval=5.0, seed=7,
    )
    path = tmp_path_factory.mktemp("cf") / "run.h5"
    simulate(config, out=path, handle_signals=False)
    return path


def _attrs(path):
    """Every attribute of every dataset and group (references left out)."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, item):
            out[name] = {k: np.asarray(v).tolist() for k, v in item.attrs.items()
                         if k not in ("DIMENSION_LIST", "REFERENCE_LIST")}
        f.visititems(visit)
        out["/"] = {k: np.asarray(v).tolist() for k, v in f.attrs.items()}
    return out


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


@pytest.mark.parametrize("engine", ENGINES)
def test_pint_xarray_quantifies_the_run_file(run_path, engine):
    import pint_xarray  # noqa: F401  (registers the .pint accessor)

    with xr.open_dataset(run_path, group="timeseries", engine=engine) as ds:
        raw = ds.load()
    quantified = quantify(raw)  # the reduced units of ``reduced_units``
    assert quantified["temperature"].pint.units == ureg.parse_units("m*g*sigma1")
    assert quantified["mean_height"].pint.units == ureg.sigma1
    assert quantified["n_left"].pint.units == ureg.dimensionless
    # the time in tau = sqrt(sigma1/g): the same numbers
    t = quantified["t"].pint.to("tau")
    np.testing.assert_allclose(t.pint.magnitude, raw["t"].values)
    assert raw["t"].attrs["long_name"] == "simulated time of each sample"
    with xr.open_dataset(run_path, group="snapshots", engine=engine) as snaps:
        speed = quantify(snaps.load())["vx"]
    assert speed.pint.units == ureg.parse_units("(g*sigma1)**0.5")
    assert speed.pint.to("sigma1/tau").pint.magnitude.shape == (3, 48)


@pytest.mark.parametrize("engine", ENGINES)
def test_t_is_the_index_and_cf_xarray_finds_the_time_axis(run_path, engine):
    import cf_xarray  # noqa: F401  (registers the .cf accessor)

    run = read_run(run_path)
    with xr.open_dataset(run_path, group="timeseries", engine=engine) as ds:
        ds = ds.load()
    assert ds.cf.axes == {"T": ["t"]}
    assert "t" in ds.indexes and "sample" not in ds.dims
    assert ds["n_left"].dims == ("t", "species")
    part = ds.cf.sel(T=slice(2.0, 4.0))
    np.testing.assert_array_equal(part["t"].values, [2.0, 3.0, 4.0])
    np.testing.assert_array_equal(part["n_left"].values, run.timeseries["n_left"][2:5])
    np.testing.assert_array_equal(ds["events"].sel(t=7.0).values, run.timeseries["events"][7])
    # a number in reduced units: the time axis, not a CF "time" (which needs time units)
    assert ds.cf["T"].attrs["axis"] == "T" and "standard_name" not in ds.cf["T"].attrs
    with xr.open_dataset(run_path, group="snapshots", engine=engine) as snaps:
        assert snaps.cf.axes == {"T": ["t"]}
        assert "t" in snaps.indexes and snaps["x"].dims == ("t", "disc")
        np.testing.assert_array_equal(snaps["t"].values, [0.0, 5.0, 10.0])
        np.testing.assert_array_equal(snaps["y"].sel(t=5.0).values, run.snapshots["y"][1])


def test_netcdf_c_keeps_every_root_attribute(run_path):
    """netCDF-C drops boolean attributes; the run file has none, so every root
    attribute h5py sees, netCDF-C sees too (``complete`` among them, 0/1)."""
    import netCDF4

    with h5py.File(run_path, "r") as f:
        names = set(f.attrs)
        assert not [k for k, v in f.attrs.items() if isinstance(v, bool | np.bool_)]
    with netCDF4.Dataset(run_path) as nc:
        assert set(nc.ncattrs()) == names
        assert nc.getncattr("complete") == 1
        assert nc.getncattr("Conventions") == "CF-1.10"
        assert "Lambiotte" in nc.getncattr("references")
        t = nc["timeseries"]["t"]
        assert t.getncattr("axis") == "T" and t.getncattr("units") == "1"
        assert t.getncattr("reduced_units") == "(sigma1/g)**0.5"
        assert nc["timeseries"].dimensions["t"].isunlimited()
        species = nc["final"]["species"]
        assert list(species.getncattr("flag_values")) == [0, 1]
        assert species.getncattr("flag_meanings") == "small big_grain"
        assert "units" not in species.ncattrs()  # CF: flags have no units
    with xr.open_dataset(run_path, group="final", engine="netcdf4") as final:
        run = read_run(run_path)
        np.testing.assert_array_equal(final["species"].values, run.final["species"])
    assert run.complete is True


@pytest.mark.parametrize("engine", ENGINES)
def test_species_and_diameters_in_every_snapshot(run_path, engine):
    import cf_xarray  # noqa: F401

    run = read_run(run_path)
    with xr.open_dataset(run_path, group="snapshots", engine=engine) as snaps:
        snaps = snaps.load()
    # auxiliary coordinates of every field: each frame says which disc is what
    x = snaps["x"].sel(t=10.0)
    np.testing.assert_array_equal(x["species"].values, run.final["species"])
    np.testing.assert_array_equal(x["diameter"].values, run.final["diameter"])
    assert snaps["species"].dims == ("disc",)
    assert snaps["species"].attrs["flag_meanings"] == "small big_grain"
    # CF flags: cf_xarray compares with the meanings
    assert snaps["species"].cf.is_flag_variable
    big = snaps["species"].cf == "big_grain"
    assert int(big.sum()) == 8
    np.testing.assert_array_equal(snaps["diameter"].values[big.values], 3.0)
    # the readers of the package do not take them for rows of snapshots
    assert sorted(run.snapshots) == ["t", "vx", "vy", "x", "y"]
    assert run.snapshots["x"].shape == (3, 48)
    lazy = read_run(run_path, load_snapshots=False).snapshots
    assert sorted(lazy) == ["t", "vx", "vy", "x", "y"]


def test_stamping_again_changes_nothing(run_path, tmp_path):
    path = tmp_path / "again.h5"
    shutil.copy(run_path, path)
    with h5py.File(path, "r+") as f:
        stamp_conventions(f)
    assert _attrs(path) == _attrs(run_path)


def test_round_trip_through_pint_and_netcdf_c(run_path, tmp_path):
    """quantify -> dequantify -> write with netCDF-C -> read back: the same numbers
    and the same units (and ``t`` still the time axis for cf_xarray)."""
    import cf_xarray  # noqa: F401
    import pint_xarray  # noqa: F401

    with xr.open_dataset(run_path, group="timeseries", engine="h5netcdf") as ds:
        original = ds.load()
    again = quantify(original).pint.dequantify()
    out = tmp_path / "copy.nc"
    again.to_netcdf(out, engine="netcdf4")
    with xr.open_dataset(out, engine="netcdf4") as back:
        back = back.load()
    for name in ("n_left", "temperature", "mean_height", "collisions", "events"):
        np.testing.assert_array_equal(back[name].values, original[name].values, err_msg=name)
        assert ureg.parse_units(back[name].attrs["units"]) == ureg.parse_units(
            original[name].attrs["reduced_units"]), name
    np.testing.assert_array_equal(back["t"].values, original["t"].values)
    assert back.cf.axes == {"T": ["t"]}


def test_open_timeseries_and_to_xarray_are_the_file(run_path, tmp_path):
    """The three ways to the time series give the same dataset: the file in
    xarray, ``open_timeseries`` and ``RunResult.to_xarray`` of the same run."""
    import cf_xarray  # noqa: F401

    run = read_run(run_path)
    result = simulate(run.config, handle_signals=False)  # the same run, in memory
    mem = result.to_xarray()
    ds = open_timeseries(run_path)
    with xr.open_dataset(run_path, group="timeseries", engine="h5netcdf") as raw:
        raw = raw.load()
    for other in (mem, ds):
        assert other.cf.axes == {"T": ["t"]} and "t" in other.indexes
        assert set(other.data_vars) == set(raw.data_vars)
        for name, variable in raw.variables.items():
            assert other[name].dims == variable.dims, name
            np.testing.assert_array_equal(other[name].values, variable.values, err_msg=name)
        for name in [*raw.data_vars, "t"]:
            for key in ("units", "long_name", "axis"):
                assert other[name].attrs.get(key) == raw[name].attrs.get(key), (name, key)


KILLED = """
import os, sys
from granular_clock.config import SimulationConfig, Species
from granular_clock.md.operations import Action
from granular_clock.md.run import Run
from granular_clock.md.triggers import Periodic

config = SimulationConfig(species=(Species("small", 40, 1.0), Species("big grain", 8, 3.0)),
                          W=30.0, H=30.0, gamma=0.5, duration=10.0, sample_interval=1.0,
                          snapshot_interval=2.0, seed=7)
run = Run(config, out=sys.argv[1], handle_signals=False)

def die(run):
    run.checkpoint()
    os._exit(9)  # no close: the file stays marked as being written

run.add(Action(die, Periodic(4.0, phase=4.0)))
run.run()
"""


def test_a_file_killed_while_written_is_self_describing(tmp_path):
    """The conventions are stamped before the file goes into SWMR mode: a file
    whose writer died has them, and xarray (SWMR read) gives ``t`` as the index
    of the committed rows."""
    import os
    import subprocess
    import sys

    import cf_xarray  # noqa: F401

    path = tmp_path / "killed.h5"
    done = subprocess.run([sys.executable, "-c", KILLED, str(path)], env={**os.environ},
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 9, done.stderr
    with pytest.raises(OSError, match="already open for write"):
        h5py.File(path, "r")
    run = read_run(path)
    assert not run.complete and run.n_samples == 5
    for group, rows, step in (("timeseries", 5, 1.0), ("snapshots", 3, 2.0)):
        with xr.open_dataset(path, group=group, engine="h5netcdf",
                             driver_kwds={"swmr": True}) as ds:
            assert ds.cf.axes == {"T": ["t"]}
            assert ds.sizes["t"] == rows
            np.testing.assert_array_equal(ds["t"].values, np.arange(rows) * step)
    ds = open_timeseries(path)
    np.testing.assert_array_equal(ds["n_left"].values, run.timeseries["n_left"])
    assert ds.attrs["complete"] == 0 and ds.attrs["Conventions"] == "CF-1.10"


def test_an_observable_of_the_user_carries_its_units(tmp_path):
    """A Python observable's units and description land in the file as CF
    attributes; units that the registry does not parse are refused before the
    run, and no file is left."""
    import pint_xarray  # noqa: F401

    from granular_clock.errors import UserInputError
    from granular_clock.md.operations import Observable
    from granular_clock.md.run import Run

    config = SimulationConfig(species=(Species("small", 30, 1.0),), W=20.0, H=20.0,
                              duration=3.0, sample_interval=1.0, seed=2)
    path = tmp_path / "obs.h5"
    run = Run(config, out=path, handle_signals=False)
    run.add_observable(Observable("kinetic", lambda sim, observed: sim.energy()["kinetic"],
                                  units="m g sigma1", description="kinetic energy"))
    result = run.run()
    with xr.open_dataset(path, group="timeseries", engine="h5netcdf") as ds:
        kinetic = ds["kinetic"].load()
    assert kinetic.dims == ("t",)
    assert kinetic.attrs["long_name"] == "kinetic energy"
    assert quantify(kinetic).pint.units == ureg.parse_units("m*g*sigma1")
    np.testing.assert_array_equal(kinetic.values, result.timeseries["kinetic"])
    assert result.to_xarray()["kinetic"].dims == ("t",)
    bad = tmp_path / "bad.h5"
    run = Run(config, out=bad, handle_signals=False)
    run.add_observable(Observable("kinetic", lambda sim, observed: 0.0, units="furlong"))
    with pytest.raises(UserInputError, match="'kinetic'.*furlong"):
        run.run()
    assert not bad.exists() and not list(tmp_path.glob(".bad.h5*"))
