"""The studies' figures (studies/_figures.py) drawn on synthetic records: tick labels
that do not overlap, units as mathtext in the package's reduced units, no empty legend
entries."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest
from figure_checks import empty_legend_entries, overlapping_texts

from granular_clock.plots import style

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "studies"))
import _figures  # noqa: E402

GAMMAS = (1.5, 1.0, 0.85, 0.7, 0.6, 0.5, 0.35, 0.2, 0.12)


def _t(n: int = 800, dt: float = 5.0) -> np.ndarray:
    return dt * np.arange(1, n + 1)


def eggers():
    rng = np.random.default_rng(1)
    rows = [{"gamma": g, "epsilon": float(min(0.5, 0.03 + 0.5 * max(0.0, 1 - g) ** 0.5))}
            for g in GAMMAS]
    t = _t()
    traces = {g: (t, np.clip(0.45 - (1 - min(g, 1)) * t / t[-1] + 0.02 * rng.normal(size=t.size),
                             0, 1)) for g in GAMMAS[::2]}
    return _figures.eggers_figure(rows, traces, N=300, hole=(15.0, 19.0), alpha=0.8)


def three():
    rng = np.random.default_rng(2)
    rows = [{"direction": "down", "gamma": g, "fullest_share": 1 - 0.6 * min(g, 1)}
            for g in GAMMAS]
    rows += [{"direction": "up", "gamma": g, "fullest_share": 1 - 0.55 * min(g, 1)}
             for g in GAMMAS[-2::-1]]
    t = _t(3400, 10.0)
    first = np.clip(0.33 + 0.6 * np.sin(np.pi * t / t[-1]) + 0.02 * rng.normal(size=t.size), 0, 1)
    occ = np.column_stack([first, (1 - first) / 2, (1 - first) / 2])
    return _figures.three_compartments_figure(rows, t, occ, N=450, windows=(15.0, 19.0),
                                              alpha=0.8)


def vibrating():
    t = _t(2000)
    occ = np.empty((t.size, 2, 2))
    occ[:, 0, 0] = 0.5 + 0.3 * np.sin(2 * np.pi * t / 2000)
    occ[:, 1, 0] = 0.5 + 0.35 * np.sin(2 * np.pi * t / 2000 + 0.8)
    occ[:, :, 1] = 1 - occ[:, :, 0]
    amplitudes = (0.3, 0.45, 0.6, 0.8)
    cal = [75.0, 140.0, 235.0, 400.0]
    slope, icpt = np.polyfit(np.log(amplitudes), np.log(cal), 1)
    return _figures.vibrating_figure({"t": t, "occupancy": occ}, {"t": t, "occupancy": occ},
                                     species=["small", "big"], gamma=0.58, a_star=0.329,
                                     frequency=3.0, floor_gamma=117.0, amplitudes=amplitudes,
                                     calibration=cal, slope=slope, intercept=icpt,
                                     thermal_floor_temperature=79.5, layer=5.0)


def gluing():
    """Two branches of cycles whose period grows like ln(1/delta) near the saddle."""
    def branch(k, sign):
        d = np.geomspace(0.3, 0.03, 25)
        T = 20 + k * 49.6 * np.log(1 / d)
        A = 1.6117 + sign * 0.01 * d ** 1.1
        return A, T, d, np.full(d.size, k)

    big, small = branch(2, -1), branch(1, 1)
    fit_big = {"slope": 99.2, "A_star": 1.61164, "K": -0.01}
    fit_small = {"slope": 49.7, "A_star": 1.61171, "K": 0.01}
    return _figures.gluing_figure(big, small, fit_big, fit_small, per=49.6, nu=0.1,
                                  fold_A=1.6108, R=3.0, lam=0.1)


FIGURES = {"eggers_box": eggers, "three_compartments": three,
           "vibrating_vs_thermal": vibrating, "model_gluing": gluing}
#: the figures of simulations (a time axis in sqrt(sigma_1/g)); the model's are in its own
#: time unit
SIMULATIONS = {"eggers_box", "three_compartments", "vibrating_vs_thermal"}


@pytest.mark.parametrize("name", sorted(FIGURES))
def test_study_figure_tick_labels_do_not_overlap(name):
    fig = FIGURES[name]()
    assert overlapping_texts(fig) == []
    assert empty_legend_entries(fig) == []


def _labels(fig) -> list[str]:
    out = [fig._suptitle.get_text()] if fig._suptitle is not None else []
    for ax in fig.axes:
        out += [ax.get_xlabel(), ax.get_ylabel(), ax.get_title()]
        if ax.get_legend() is not None:
            out += [t.get_text() for t in ax.get_legend().get_texts()]
    return [s for s in out if s]


@pytest.mark.parametrize("name", sorted(FIGURES))
def test_study_figure_units_are_mathtext_reduced_units(name):
    fig = FIGURES[name]()
    labels = _labels(fig)
    # plain-text units and symbols: sqrt(sigma1/g), [sigma1], gamma = ..., alpha = ...,
    # ln(1/delta), delta^(1 + nu), lam = ..., 1/lu+1/ls
    for plain in (r"sqrt\(", r"sigma1", r"\[sigma", r"(?<!\\)\b(gamma|alpha|Gamma) =",
                  r"(?<!\\)\b(delta|nu|lam|lu|ls)\b"):
        assert not [s for s in labels if re.search(plain, s)], (plain, labels)
    if name not in SIMULATIONS:
        return
    time_axes = [ax for ax in fig.axes if ax.get_xlabel().startswith(r"$t")]
    assert time_axes, labels
    assert all(ax.get_xlabel().startswith(style.TIME) for ax in time_axes)
