"""A tiny run with snapshots (and one without), shared by the figure tests."""

from __future__ import annotations

import matplotlib
import pytest

matplotlib.use("Agg")

from granular_clock.config import SimulationConfig, Species  # noqa: E402
from granular_clock.md.run import simulate  # noqa: E402

N_SMALL, N_BIG = 60, 12


def tiny_config(**changes) -> SimulationConfig:
    """60 small + 12 big discs (size ratio 4) in a 40 x 40 box, Fig. 1a start."""
    base = SimulationConfig(
        species=(Species("small", N_SMALL, 1.0), Species("big", N_BIG, 4.0)),
        W=40.0,
        H=40.0,
        gamma=0.58,
        duration=100.0,
        sample_interval=1.0,
        snapshot_interval=10.0,
        seed=5,
    )
    return base.replace(**changes)


@pytest.fixture(scope="session")
def tiny_run_path(tmp_path_factory):
    """Run file of :func:`tiny_config`: 101 samples, 11 snapshots (t = 0, 10, ..., 100)."""
    path = tmp_path_factory.mktemp("runs") / "tiny.h5"
    simulate(tiny_config(), out=path, handle_signals=False)
    return path


@pytest.fixture(scope="session")
def tiny_run(tiny_run_path):
    from granular_clock.io import read_run

    return read_run(tiny_run_path)


@pytest.fixture(scope="session")
def run_without_snapshots_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("runs") / "no_snapshots.h5"
    simulate(tiny_config(duration=10.0, snapshot_interval=None), out=path, handle_signals=False)
    return path


@pytest.fixture(autouse=True)
def _close_figures():
    import matplotlib.pyplot as plt

    yield
    plt.close("all")
