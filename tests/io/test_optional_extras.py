"""Without an optional extra, the command that needs it says which extra to install,
in one line with exit status 2 (never a traceback)."""

from __future__ import annotations

import sys

import h5py  # noqa: F401  (imported before the extras are hidden)
import pytest

from granular_clock.cli import main
from granular_clock.errors import UserInputError
from granular_clock.io import write_run


@pytest.fixture
def run_file(tmp_path, make_run_data, small_config):
    path = tmp_path / "run.h5"
    write_run(path, **make_run_data(small_config, n_samples=5, n_frames=2))
    return path


def test_gsd_export_without_the_gsd_extra(run_file, monkeypatch, capsys):
    for name in [m for m in sys.modules if m == "gsd" or m.startswith("gsd.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "gsd", None)  # import gsd raises ImportError
    status = main(["export", str(run_file), "--format", "gsd", "--out",
                   str(run_file.with_suffix(".gsd"))])
    err = capsys.readouterr().err
    assert status == 2
    assert len(err.strip().splitlines()) == 1, err
    assert "granular_clock[gsd]" in err and "Traceback" not in err
    assert not run_file.with_suffix(".gsd").exists()


def test_dask_scheduler_without_the_dask_extra(monkeypatch):
    from granular_clock.analysis.sweep import _executor

    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(UserInputError, match=r"granular_clock\[dask\]"):
        _executor("tcp://127.0.0.1:8786", None, 2)
