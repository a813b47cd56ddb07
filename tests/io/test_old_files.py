"""Run files of the layouts before the CF conventions (``tests/io/data``, written
at commit 1b0b5ac by ``data/make_old_files.py``): ``format_version`` 1
(``write_run``) and 2 (a run, complete, and one killed after a checkpoint).  The
readers of today read them, give ``t`` as the index of their time series,
resume the killed one onto the uninterrupted run bit for bit, and
``stamp_conventions`` brings them to today's layout without changing a number."""

from __future__ import annotations

import gzip
import shutil
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest
import xarray as xr

from granular_clock.io import open_timeseries, read_run
from granular_clock.io.appender import read_commit_and_slot, read_live
from granular_clock.io.conventions import stamp_conventions
from granular_clock.md.run import simulate

DATA = Path(__file__).parent / "data"
NAMES = ("old_format1", "old_format2", "old_format2_killed")


def _unpack(name: str, folder: Path) -> Path:
    path = folder / f"{name}.h5"
    with gzip.open(DATA / f"{name}.h5.gz", "rb") as src, open(path, "wb") as dst:
        shutil.copyfileobj(src, dst)
    return path


def _raw(path: Path) -> dict[str, np.ndarray]:
    """The datasets of the file as h5py reads them (no package code)."""
    out = {}
    with h5py.File(path, "r", swmr=True) as f:
        rows = None
        if "checkpoint/commit" in f:
            fields = list(np.asarray(f["checkpoint/commit"][()]))
            rows = (int(fields[2]), int(fields[3]))  # n_samples, n_frames
        for group in ("timeseries", "snapshots"):
            for key in ("t", "n_left", "temperature", "events", "x", "vy"):
                if key in f[group]:
                    data = f[group][key][()]
                    if rows is not None:
                        data = data[: rows[group == "snapshots"]]
                    out[f"{group}/{key}"] = data
        for key in ("species", "diameter"):
            out[f"final/{key}"] = f["final"][key][()]
    return out


@pytest.fixture(scope="module")
def old(tmp_path_factory):
    folder = tmp_path_factory.mktemp("old")
    return {name: _unpack(name, folder) for name in NAMES}


def _read(run) -> dict[str, np.ndarray]:
    out = {f"timeseries/{k}": run.timeseries[k]
           for k in ("t", "n_left", "temperature", "events")}
    out.update({f"snapshots/{k}": run.snapshots[k] for k in ("t", "x", "vy")})
    out.update({f"final/{k}": run.final[k] for k in ("species", "diameter")})
    return out


@pytest.mark.parametrize("name", NAMES)
def test_read_run_reads_the_old_layouts(old, name):
    path = old[name]
    run = read_run(path)
    raw = _raw(path)
    got = _read(run)
    assert got.keys() == raw.keys()
    for key in raw:
        np.testing.assert_array_equal(got[key], raw[key], err_msg=key)
    assert run.complete is (name != "old_format2_killed")
    assert run.n_samples == (5 if name == "old_format2_killed" else 7)
    if name == "old_format1":
        assert run.attrs["flag"] is True and run.attrs["note"] == "format 1"
    lazy = read_run(path, load_snapshots=False).snapshots
    np.testing.assert_array_equal(lazy["x"], raw["snapshots/x"])


@pytest.mark.parametrize("name", NAMES)
def test_open_timeseries_gives_t_as_index_for_the_old_layouts(old, name):
    import cf_xarray  # noqa: F401
    import pint_xarray  # noqa: F401

    from granular_clock.units import quantify, ureg

    ds = open_timeseries(old[name])
    run = read_run(old[name])
    assert "t" in ds.indexes and "sample" not in ds.dims
    assert ds.cf.axes == {"T": ["t"]}
    assert ds["n_left"].dims == ("t", "species")
    np.testing.assert_array_equal(ds["t"].values, run.timeseries["t"])
    np.testing.assert_array_equal(ds["n_left"].values, run.timeseries["n_left"])
    q = quantify(ds)  # reduced_units, or the units of files stamped before it
    assert q["temperature"].pint.units == ureg.parse_units("m*g*sigma1")


def test_the_killed_old_file_reads_live_and_resumes_onto_the_uninterrupted_run(old, tmp_path):
    killed = tmp_path / "killed.h5"
    shutil.copy(old["old_format2_killed"], killed)
    with h5py.File(killed, "r", swmr=True) as f:  # still marked as being written
        commit, slot = read_commit_and_slot(f, need_slot=True)
        assert commit is not None and slot is not None
        assert commit["n_samples"] == 5 and commit["n_frames"] == 2
        assert not commit["complete"]
        t = read_live(f["timeseries/t"], commit["n_samples"])
        np.testing.assert_array_equal(t, [0.0, 1.0, 2.0, 3.0, 4.0])
    config = read_run(killed).config
    simulate(config, out=killed, resume=True, handle_signals=False)
    resumed, whole = read_run(killed), read_run(old["old_format2"])
    assert resumed.complete
    for key in ("t", "n_left", "temperature", "mean_height", "events", "collisions"):
        np.testing.assert_array_equal(resumed.timeseries[key], whole.timeseries[key],
                                      err_msg=key)
    for key in ("t", "x", "y", "vx", "vy"):
        np.testing.assert_array_equal(resumed.snapshots[key], whole.snapshots[key],
                                      err_msg=key)
    for key in ("x", "y", "vx", "vy", "species"):
        np.testing.assert_array_equal(resumed.final[key], whole.final[key], err_msg=key)
    # the resumed file is of today's layout
    with xr.open_dataset(killed, group="timeseries", engine="netcdf4") as ds:
        assert "t" in ds.indexes and ds["t"].attrs["axis"] == "T"
    with h5py.File(killed, "r") as f:
        # (format_version 3: with the checksum of what defines the system)
        assert f.attrs["Conventions"] == "CF-1.10" and f.attrs["format_version"] == 3
    with xr.open_dataset(killed, group="snapshots", engine="netcdf4") as snaps:
        np.testing.assert_array_equal(snaps["species"].values, whole.final["species"])


@pytest.mark.parametrize("name", ("old_format1", "old_format2"))
def test_stamping_an_old_file_brings_it_to_the_new_layout_unchanged(old, name, tmp_path):
    import cf_xarray  # noqa: F401
    import netCDF4

    path = tmp_path / "stamped.h5"
    shutil.copy(old[name], path)
    before = _read(read_run(path))
    with netCDF4.Dataset(path) as nc:
        assert "complete" not in nc.ncattrs()  # h5py's bool: netCDF-C dropped it
    with h5py.File(path, "r+") as f:
        stamp_conventions(f)
    after = read_run(path)
    for key, value in _read(after).items():
        np.testing.assert_array_equal(value, before[key], err_msg=key)
    assert after.complete is True
    if name == "old_format1":  # a boolean extra attribute: JSON now, a bool again
        assert after.attrs["flag"] is True
    with netCDF4.Dataset(path) as nc:
        assert nc.getncattr("complete") == 1
        with h5py.File(path, "r") as f:
            assert set(nc.ncattrs()) == set(f.attrs)
    for group in ("timeseries", "snapshots"):
        with xr.open_dataset(path, group=group, engine="netcdf4") as ds:
            assert "t" in ds.indexes and ds.cf.axes == {"T": ["t"]}
            assert not {"sample", "frame"} & set(ds.dims)
    with warnings.catch_warnings():  # (no phony dimension left: /changes got one)
        warnings.simplefilter("error")
        snaps = xr.open_dataset(path, group="snapshots", engine="h5netcdf")
    with snaps:
        np.testing.assert_array_equal(snaps["x"]["diameter"].values, before["final/diameter"])


@pytest.mark.parametrize("name", NAMES)
def test_an_old_file_without_the_checksum_reads_with_one_warning(old, name, tmp_path, caplog):
    """Files of format_version 1 and 2 have no checksum of their configuration
    (``tests/io/test_integrity.py``): read, never refused, with one warning line
    naming the file, once however many times the file is opened."""
    import logging

    from granular_clock.cli import main

    path = tmp_path / f"{name}.h5"
    shutil.copy(old[name], path)
    with caplog.at_level(logging.WARNING, logger="granular_clock"):
        run = read_run(path)
        read_run(path, load_snapshots=False).snapshots["x"]
        open_timeseries(path)
        assert main(["info", str(path)]) == 0
    warned = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warned) == 1, warned
    assert str(path) in warned[0] and "checksum" in warned[0] and "\n" not in warned[0]
    assert run.n_samples == (5 if name == "old_format2_killed" else 7)
