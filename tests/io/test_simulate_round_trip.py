"""The Python API round trip: ``simulate(config, out=path)`` then
``open_timeseries(path)`` gives back exactly what the run returned."""

from __future__ import annotations

import json

import numpy as np

from granular_clock.config import SimulationConfig, Species
from granular_clock.io import open_timeseries, read_run
from granular_clock.md.run import simulate


def test_simulate_then_open_timeseries_gives_the_runs_series(tmp_path):
    config = SimulationConfig(
        species=(Species("small", 120, 1.0), Species("big", 24, 4.0)), W=60.0, H=50.0,
        gamma=0.5, duration=40.0, sample_interval=2.0, seed=4,
    )
    path = tmp_path / "run.h5"
    result = simulate(config, out=path, handle_signals=False)
    ts = result.timeseries
    ds = open_timeseries(path)
    assert ds.sizes["t"] == 21 == len(ts["t"])
    np.testing.assert_array_equal(ds["t"].values, np.arange(21) * 2.0)
    for key in ("n_left", "temperature", "mean_height", "collisions", "events"):
        np.testing.assert_array_equal(ds[key].values, ts[key], err_msg=key)
    assert list(ds["species"].values) == ["small", "big"]
    assert list(ds["kind"].values) == list(ts["event_kinds"])
    assert ds.attrs["complete"] == 1
    assert SimulationConfig.from_dict(json.loads(ds.attrs["config"])) == config
    # labels select the right column: big discs' series is column 1
    np.testing.assert_array_equal(ds["n_left"].sel(species="big").values, ts["n_left"][:, 1])
    # the in-memory view of the same run is the same dataset
    mem = result.to_xarray()
    for key in ("n_left", "temperature", "mean_height", "collisions", "events"):
        np.testing.assert_array_equal(mem[key].values, ds[key].values, err_msg=key)
    # the series is a real run: collisions grow, and the last sample is the final state
    assert np.all(np.diff(ts["collisions"]) > 0)
    final = read_run(path).final
    left = final["x"] < 0.5 * config.W
    np.testing.assert_allclose(ds["n_left"].values[-1],
                               [left[final["species"] == s].mean() for s in (0, 1)])
