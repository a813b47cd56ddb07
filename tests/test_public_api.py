"""The package's public names: ``from granular_clock import ...``, nothing leaked,
no side effect at import, the notebook views and the notebook progress bar."""

from __future__ import annotations

import io
import json
import subprocess
import sys
import types

import pytest

import granular_clock

PUBLIC = [
    "SimulationConfig", "Species", "Partition", "Simulation", "simulate", "RunResult",
    "RunInterrupted", "open_run", "read_run", "RunData", "open_timeseries", "write_xyz",
    "write_gsd", "analyze", "analyze_signal", "ModelParams", "simulate_model", "ProgressBar",
    "UserInputError", "FileFormatError",
]


def test_all_names_resolve_and_nothing_else_is_public():
    assert set(PUBLIC) | {"__version__"} <= set(granular_clock.__all__)
    for name in granular_clock.__all__:
        assert getattr(granular_clock, name) is not None, name
    assert granular_clock.open_run is granular_clock.read_run
    assert isinstance(granular_clock.units, types.ModuleType)
    public = {name for name in dir(granular_clock) if not name.startswith("_")}
    assert public <= set(granular_clock.__all__)
    for leaked in ("Path", "hashlib", "os", "importlib", "annotations", "TYPE_CHECKING"):
        assert not hasattr(granular_clock, leaked), leaked
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        granular_clock.nope  # noqa: B018


def test_the_version_has_one_source():
    from importlib.metadata import version

    from granular_clock._version import __version__

    assert granular_clock.__version__ == __version__ == version("granular_clock")


def test_import_is_cheap_and_changes_nothing_in_the_process():
    """A fresh interpreter: importing the package sets no environment variable and
    loads none of numba, xarray, matplotlib, h5py."""
    code = (
        "import os, sys, json; before = dict(os.environ); import granular_clock; "
        "print(json.dumps({'env': dict(os.environ) == before, "
        "'mods': sorted(m for m in ('numba', 'xarray', 'matplotlib', 'h5py', 'scipy') "
        "if m in sys.modules)}))"
    )
    env = {k: v for k, v in __import__("os").environ.items() if k != "NUMBA_CACHE_DIR"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, check=True).stdout
    assert json.loads(out) == {"env": True, "mods": []}


def test_config_repr_html_shows_fields_species_and_partitions():
    config = granular_clock.SimulationConfig(
        species=(granular_clock.Species("a<b", 3, 1.0), granular_clock.Species("big", 2, 4.0)),
        W=30.0, H=20.0, gamma=0.42,
    )
    text = config._repr_html_()
    assert text.startswith("<div>") and text.endswith("</div>")
    assert "<td>0.42</td>" in text
    assert "a&lt;b" in text and "a<b" not in text  # escaped
    assert "<td>15.0</td><td>0.0</td><td>10.0</td>" in text  # the partition at W/2, up to H/2


def test_run_repr_html(tmp_path):
    from granular_clock.notebook import run_html

    config = granular_clock.SimulationConfig(
        species=(granular_clock.Species("small", 30, 1.0),), W=20.0, H=20.0,
        duration=4.0, sample_interval=1.0, seed=2,
    )
    result = granular_clock.simulate(config, out=tmp_path / "run.h5", handle_signals=False)
    run = granular_clock.open_run(tmp_path / "run.h5")
    for shown, collisions in ((run_html(result), result.collisions),
                              (run_html(run), run.attrs["final_collisions"])):
        assert f"<td>{collisions:,}</td>" in shown
        assert "<td>5 (t = 0 .. 4)</td>" in shown
        assert "<b>SimulationConfig</b>" in shown
    assert f"<td>{tmp_path / 'run.h5'}</td>" in run_html(run)


def test_progress_bar_is_tqdm_auto_and_follows_the_run(tmp_path):
    import tqdm.auto

    config = granular_clock.SimulationConfig(
        species=(granular_clock.Species("small", 30, 1.0),), W=20.0, H=20.0,
        duration=6.0, sample_interval=1.0, seed=2,
    )
    stream = io.StringIO()
    with granular_clock.ProgressBar(config, file=stream, mininterval=0) as bar:
        assert isinstance(bar.bar, tqdm.auto.tqdm)
        granular_clock.simulate(config, progress=bar, handle_signals=False)
        assert bar.bar.n == pytest.approx(6.0)
    assert "6/6" in stream.getvalue()


def test_analyze_takes_a_path_a_run_or_a_result(tmp_path, capsys):
    from granular_clock.cli import main

    config = granular_clock.SimulationConfig(
        species=(granular_clock.Species("small", 40, 1.0), granular_clock.Species("big", 8, 3.0)),
        W=30.0, H=30.0, duration=40.0, sample_interval=1.0, seed=5,
    )
    path = tmp_path / "run.h5"
    result = granular_clock.simulate(config, out=path, handle_signals=False)
    by_path = granular_clock.analyze(path)
    by_run = granular_clock.analyze(granular_clock.open_run(path))
    by_result = granular_clock.analyze(result)
    assert by_path == by_run
    by_result["run"]["path"] = str(path)
    assert json.dumps(by_result, sort_keys=True) == json.dumps(by_path, sort_keys=True)
    assert main(["analyze", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(by_path))


def test_citation_and_license_agree_with_the_package():
    """CITATION.cff names this version and the paper; the license is MIT everywhere."""
    import tomllib
    from importlib.metadata import metadata
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    citation = (root / "CITATION.cff").read_text()
    assert f"version: {granular_clock.__version__}\n" in citation
    assert "From particle segregation to the granular clock" in citation
    assert "journal: \"Physics Letters A\"" in citation and "volume: 343" in citation
    assert (root / "LICENSE").read_text().startswith("MIT License")
    project = tomllib.loads((root / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT"
    assert metadata("granular_clock")["License-Expression"] == "MIT"
