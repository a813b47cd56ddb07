"""Run files opened by the HDF5 and netCDF-C tools of a Linux distribution:
``h5dump`` (HDF5's own, Debian's ``hdf5-tools``: HDF5 1.10) and ``ncdump -h``
(netCDF-C, Debian's ``netcdf-bin``), older than the HDF5 that h5py carries.

A finished run file and one whose writer was killed after a checkpoint, both
written by ``simulate``, and a ``write_run`` file.  The appender bounds the
object formats to HDF5 1.10's (``granular_clock.io.appender.LIBVER``); with
``libver="latest"`` h5py 3.16 (HDF5 2.0) wrote formats these tools refuse.  A
killed file is still marked as open for writing, which only SWMR readers
accept (h5py, h5netcdf, ``read_run``); ``h5clear -s`` (hdf5-tools) clears the
mark on a copy, and then both tools read it.

Where the tools are missing the tests are skipped, unless
``GRANULAR_CLOCK_REQUIRE_HDF5_TOOLS`` (set by ``.ci/run``) or
``GRANULAR_CLOCK_REQUIRE_BROWSER`` is set: then a missing tool is a failure.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from granular_clock.io import read_run, write_run

TOOLS = ("h5dump", "ncdump", "h5clear")
_missing = [tool for tool in TOOLS if shutil.which(tool) is None]
if _missing:
    if (os.environ.get("GRANULAR_CLOCK_REQUIRE_HDF5_TOOLS")
            or os.environ.get("GRANULAR_CLOCK_REQUIRE_BROWSER")):
        raise RuntimeError(f"the HDF5 tools tests need {', '.join(_missing)} "
                           "(Debian: apt-get install hdf5-tools netcdf-bin)")
    pytest.skip(f"HDF5 tools tests skipped: {', '.join(_missing)} not installed "
                "(Debian: apt-get install hdf5-tools netcdf-bin)", allow_module_level=True)

RUN = """
import os, sys
from granular_clock.config import SimulationConfig, Species
from granular_clock.md.operations import Action
from granular_clock.md.run import Run
from granular_clock.md.triggers import Periodic

config = SimulationConfig(species=(Species("small", 40, 1.0), Species("big", 8, 3.0)),
                          W=30.0, H=30.0, gamma=0.5, duration=10.0, sample_interval=1.0,
                          snapshot_interval=2.0, seed=7)
run = Run(config, out=sys.argv[1], handle_signals=False)
if sys.argv[2] == "killed":
    def die(run):
        run.checkpoint()
        os._exit(9)  # no close: the file stays marked as being written
    run.add(Action(die, Periodic(4.0, phase=4.0)))
run.run()
"""


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tools")
    out = {}
    for kind, status in (("finished", 0), ("killed", 9)):
        path = folder / f"{kind}.h5"
        done = subprocess.run([sys.executable, "-c", RUN, str(path), kind],
                              env={**os.environ}, capture_output=True, text=True, timeout=600)
        assert done.returncode == status, done.stderr
        out[kind] = path
    return out


def _tool(*args: str) -> str:
    done = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, f"{' '.join(args)} failed: {done.stdout[-500:]}{done.stderr}"
    return done.stdout


def _h5dump_values(path, dataset: str) -> np.ndarray:
    text = _tool("h5dump", "-y", "-w", "0", "-d", dataset, str(path))
    data = text.split("DATA {", 1)[1].split("}", 1)[0]
    return np.array([float(v) for v in re.split(r"[,\s]+", data.strip()) if v])


def _check_both_tools(path, t_expected: np.ndarray) -> None:
    header = _tool("h5dump", "-H", str(path))
    for group in ("timeseries", "snapshots", "final", "checkpoint"):
        assert f'GROUP "{group}"' in header
    np.testing.assert_array_equal(_h5dump_values(path, "/timeseries/t")[: len(t_expected)],
                                  t_expected)
    cdl = _tool("ncdump", "-h", str(path))
    assert "group: timeseries {" in cdl and "group: snapshots {" in cdl
    assert re.search(r"\bt = (UNLIMITED ; // \(\d+ currently\)|\d+ ;)", cdl)
    assert re.search(r"double n_left\(t, species\) ;", cdl)
    assert ':Conventions = "CF-1.10" ;' in cdl


def test_a_finished_run_file_opens_in_h5dump_and_ncdump(files):
    path = files["finished"]
    run = read_run(path)
    assert run.complete and run.n_samples == 11
    _check_both_tools(path, run.timeseries["t"])


def test_a_killed_run_file_opens_in_h5dump_and_ncdump_once_its_mark_is_cleared(files, tmp_path):
    run = read_run(files["killed"])
    assert not run.complete and run.n_samples == 5
    copy = tmp_path / "killed.h5"
    shutil.copy(files["killed"], copy)
    _tool("h5clear", "-s", str(copy))  # clears the "open for writing" mark
    _check_both_tools(copy, run.timeseries["t"])
    # and the package reads the cleared copy as it read the killed file
    again = read_run(copy)
    np.testing.assert_array_equal(again.timeseries["n_left"], run.timeseries["n_left"])


def test_a_write_run_file_opens_in_h5dump_and_ncdump(tmp_path, run_kwargs):
    path = tmp_path / "whole.h5"
    write_run(path, **run_kwargs)
    _check_both_tools(path, np.asarray(run_kwargs["timeseries"]["t"]))
