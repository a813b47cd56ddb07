"""Figures 2a and 2b from synthetic tables and signals, and from the model."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from granular_clock.plots import paper


def sweep_table() -> pd.DataFrame:
    gammas = [0.3, 0.45, 0.58, 0.7, 0.9, 1.2]
    regimes = ["asymmetric", "periodic", "periodic", "periodic", "homogeneous", "homogeneous"]
    return pd.DataFrame({
        "gamma": gammas,
        "seed": range(6),
        "regime": regimes,
        "asymmetry_small": [0.4, 0.2, 0.18, 0.12, 0.03, 0.02],
        "asymmetry_big": [0.45, 0.25, 0.2, 0.14, 0.05, 0.04],
        "oscillation_small": [None, 0.3, 0.25, 0.15, None, None],
        "oscillation_big": [None, 0.35, 0.3, 0.2, None, None],
    })


def test_fig2a_bifurcation_plots_both_amplitudes_of_both_species():
    ax = paper.plot_fig2a_bifurcation(sweep_table())
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert sum("oscillation" in label for label in labels) == 2
    assert sum("A_{asym}" in label for label in labels) == 2
    assert "gamma" in ax.get_xlabel()
    xs = {float(x) for line in ax.lines for x in np.atleast_1d(line.get_xdata())}
    assert {0.3, 0.58, 1.2} <= xs


def test_fig2a_spectrum_marks_the_main_peak_of_a_clock_signal():
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 100000.0, 5.0)
    period = 4000.0
    small = 0.5 + 0.3 * np.sin(2 * np.pi * t / period) + 0.02 * rng.normal(size=t.size)
    big = 0.5 + 0.3 * np.sin(2 * np.pi * (t - 500.0) / period) + 0.04 * rng.normal(size=t.size)
    ax, summary = paper.plot_fig2a_spectrum(t, np.column_stack([small, big]),
                                            species_names=["small", "big"], gamma=0.48,
                                            collisions=5 * 10**8)
    assert ax.get_yscale() == "log"
    assert summary["small"]["peak_period"] == pytest.approx(period, rel=0.05)
    assert summary["big"]["peak_period"] == pytest.approx(period, rel=0.05)
    peaks = [line for line in ax.lines if line.get_marker() == "v"]
    assert len(peaks) == 2  # one main-peak marker per species (legend proxies excluded)
    assert "0.48" in ax.get_title() and "10^{8}" in ax.get_title()


def test_fig2b_shows_simulation_beside_the_model():
    t = np.arange(0.0, 1000.0, 5.0)
    n_left = np.column_stack([0.5 + 0.3 * np.cos(t / 200), 0.5 - 0.3 * np.cos(t / 200)])
    model_run = paper.model_fig2b(t_end=200.0)
    fig = paper.plot_fig2b(t, n_left, model_run)
    ax_sim, ax_model = fig.axes[:2]
    assert len(ax_sim.get_lines()) >= 2 and len(ax_model.get_lines()) >= 2
    assert "0.58" in ax_sim.get_title()
    assert all(v in ax_model.get_title() for v in ("0.1", "R = 3", "1.67"))
    # the model oscillates at A = 1.67 (periodic regime): n spans most of [0, 1].
    # Regression value: amplitude_n = 0.363 (ptp 0.73) is the package's own
    # measurement (docs/model.md); the trajectory itself is checked against an
    # independent integration in tests/model/test_cli_success.py.
    assert np.ptp(model_run.n[model_run.t > 100]) > 0.5


def test_fig3_draws_the_model_bifurcation_and_phase_diagrams():
    fig = paper.plot_fig3(bifurcation={"n_A": 6, "locate_transition": False},
                          phase={"n_R": 6, "n_A": 6, "t_end": 600.0, "window": 200.0})
    ax_bif, ax_phase = fig.axes[:2]
    assert ax_bif.get_title().startswith("(a)") and r"\lambda = 0.1" in ax_bif.get_title()
    assert "R = 3" in ax_bif.get_title()
    assert ax_phase.get_title().startswith("(b)")
    assert len(ax_bif.get_lines()) > 0 and len(ax_phase.get_images()) == 1
    bifurcation, phase = fig.diagrams
    assert bifurcation.R == 3.0 and bifurcation.lam == 0.1 and phase.lam == 0.1
