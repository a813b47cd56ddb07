"""Hand-made run data (the engine is not needed to test the files)."""

from __future__ import annotations

import numpy as np
import pytest

from granular_clock.config import SimulationConfig

EVENT_KINDS = ["pair", "floor", "wall", "partition", "cell", "sample"]


def make_run_data(
    config: SimulationConfig, *, n_samples: int = 50, n_frames: int = 4, seed: int = 1
) -> dict:
    """Keyword arguments for ``write_run`` with deterministic pseudo-random arrays."""
    rng = np.random.default_rng(seed)
    n_species = len(config.species)
    n = config.n_discs
    t = np.arange(n_samples) * config.sample_interval
    species = np.repeat(np.arange(n_species), [s.count for s in config.species])
    timeseries = {
        "t": t,
        "n_left": rng.random((n_samples, n_species)),
        "temperature": rng.random((n_samples, n_species)) * 100,
        "mean_height": rng.random((n_samples, n_species, 2)) * config.H,
        "collisions": np.cumsum(rng.integers(0, 10**6, n_samples)).astype(np.int64),
        "events": np.cumsum(rng.integers(0, 1000, (n_samples, len(EVENT_KINDS))), axis=0),
        "event_kinds": list(EVENT_KINDS),
    }
    final = {
        "x": rng.random(n) * config.W,
        "y": rng.random(n) * config.H,
        "vx": rng.normal(size=n),
        "vy": rng.normal(size=n),
        "diameter": np.array([config.species[k].diameter for k in species]),
        "mass": np.array([config.species[k].mass for k in species]),
        "species": species,
        "t": (float(t[-1]) if n_samples else 0.0) + 1.25,
    }
    snapshots = {
        "t": np.arange(n_frames) * 10.0,
        "x": rng.random((n_frames, n)) * config.W,
        "y": rng.random((n_frames, n)) * config.H,
        "vx": rng.normal(size=(n_frames, n)),
        "vy": rng.normal(size=(n_frames, n)),
    }
    checkpoint = {
        "rng_state": np.array([2**64 - 1, 2**63 + 12345, 0, 7], dtype=np.uint64),
        "event_counter": np.array([-(2**63), 2**63 - 1, 42], dtype=np.int64),
        "positions": rng.random((n, 2)),
        "flags": rng.random(n) > 0.5,
        "queue_times": np.array([np.inf, -0.0, np.nan, 5e-324]),
        "step": np.int64(123456789),
        "small_ints": np.arange(6, dtype=np.int8).reshape(2, 3),
    }
    return {
        "config": config,
        "timeseries": timeseries,
        "final": final,
        "snapshots": snapshots,
        "checkpoint": checkpoint,
        "checkpoint_meta": {"wall_seconds": 61.5, "n_events": 10**12, "note": "π"},
        "complete": False,
        "extra_attrs": {
            "host_note": "test",
            "seeds": [1, 2, 3],
            "elapsed": 3.5,
            "box": np.array([[0.0, 1.5]]),
        },
    }


@pytest.fixture(name="make_run_data")
def make_run_data_fixture():
    """The :func:`make_run_data` builder (test modules cannot import conftest)."""
    return make_run_data


@pytest.fixture
def event_kinds() -> list[str]:
    return list(EVENT_KINDS)


@pytest.fixture
def small_config() -> SimulationConfig:
    return SimulationConfig(
        species=(
            {"name": "small", "count": 20, "diameter": 1.0},
            {"name": "big", "count": 5, "diameter": 4.0, "mass": 2.0},
        ),
        W=40.0,
        H=30.0,
    )


@pytest.fixture
def run_kwargs(small_config) -> dict:
    return make_run_data(small_config)


@pytest.fixture
def run_file(tmp_path, run_kwargs):
    from granular_clock.io import write_run

    path = tmp_path / "run.h5"
    write_run(path, **run_kwargs)
    return path
