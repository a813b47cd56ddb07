"""Library plotting never switches matplotlib's backend (a notebook's inline
backend stays): no ``matplotlib.use`` in the package; figures saved to a path are
drawn on whatever backend is in use."""

from __future__ import annotations

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest


@pytest.fixture
def svg_backend():
    before = matplotlib.get_backend()
    plt.switch_backend("svg")  # not Agg: a switch to Agg would show
    yield "svg"
    plt.switch_backend(before)


def test_saving_a_figure_keeps_the_backend(svg_backend, tmp_path):
    from granular_clock.analysis.figure import plot_signal_analysis

    t = np.arange(400) * 0.5
    n_left = np.stack([0.5 + 0.2 * np.sin(t / 7), 0.5 - 0.2 * np.sin(t / 7)], axis=1)
    plot_signal_analysis(t, n_left, path=tmp_path / "signal.png")
    assert (tmp_path / "signal.png").stat().st_size > 0
    assert matplotlib.get_backend() == svg_backend


def test_the_package_never_calls_matplotlib_use():
    from pathlib import Path

    import granular_clock

    root = Path(granular_clock.__file__).parent
    calls = [str(p.relative_to(root)) for p in root.rglob("*.py")
             if "matplotlib.use(" in p.read_text()]
    assert calls == []
