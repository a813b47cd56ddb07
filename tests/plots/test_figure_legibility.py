"""Figures of the docs drawn on small synthetic data: no two tick labels (or
annotations) overlap, every legend entry stands for something drawn."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from figure_checks import empty_legend_entries, overlapping_texts
from hypothesis import example, given, settings
from hypothesis import strategies as st

from granular_clock.analysis.fluxes import RateTable, model_rate
from granular_clock.plots import style


def rate_table(bins: int = 6) -> RateTable:
    """Two species' rates over ``(n, m)`` bins: the model's law at A = 3.6, R = 5.2
    with 20 % scatter, bins with n + m > 1.3 never visited (as in a run)."""
    rng = np.random.default_rng(3)
    edges = np.linspace(0.0, 1.0, bins + 1)
    mid = 0.5 * (edges[1:] + edges[:-1])
    n, m = np.meshgrid(mid, mid, indexing="ij")
    shape = (2, bins, bins, 1)
    rate = np.empty(shape)
    for s in range(2):
        rate[s, ..., 0] = model_rate(n, m, np.full_like(n, 0.2), s, 3.6, 5.2, 0.0103)
    rate *= 1 + 0.2 * rng.standard_normal(shape)
    visited = np.broadcast_to((n + m <= 1.3)[None, ..., None], shape)
    exposure = np.where(visited, 1e4, 0.0)
    escapes = np.where(visited, 200, 0).astype(np.int64)
    rate = np.where(visited, rate, np.nan)
    mean = np.broadcast_to(n[None, ..., None], shape).copy()
    return RateTable(rate=rate, error=0.05 * rate, escapes=escapes, exposure=exposure,
                     n_edges=edges, m_edges=edges, sigma_edges=np.array([-1.0, 1.0]),
                     mean_n=mean, mean_m=np.broadcast_to(m[None, ..., None], shape).copy(),
                     mean_sigma=np.full(shape, 0.11), species_names=["small", "big"])


def test_rate_surfaces_log_tick_labels_do_not_overlap():
    from granular_clock.plots.fluxes import plot_rate_surfaces

    fit = SimpleNamespace(A=3.6, R=5.2, k0=0.0103, beta=1.8)
    fig = plot_rate_surfaces(rate_table(), fit)
    assert overlapping_texts(fig) == []


def comparison_rows(model_cycles: bool) -> list[dict]:
    """Six gammas; the fitted model homogeneous at each (no period, no lag) unless
    ``model_cycles``."""
    rows = []
    for k, g in enumerate((0.4, 0.48, 0.58, 0.7, 0.85, 0.95)):
        model = {"A_threshold": 3.0 - k * 0.1, "regime": "homogeneous", "period": None,
                 "phase_lag_cycles": None}
        if model_cycles:
            model.update(regime="periodic", period=2000.0 - 100 * k, phase_lag_cycles=-0.2)
        rows.append({"path": f"g{g}.h5", "gamma": g,
                     "fit": {"A": 4.0, "R": 6.0 - k * 0.3, "k0": 0.01, "beta": 1.8,
                             "lam": 0.25 + 0.03 * k, "escapes": 150000 + k,
                             "errors": {"A": 0.2, "R": 0.3, "lam": 0.01}},
                     "simulation": {"regime": "periodic", "period": 5000.0 / (1 + 2 * k),
                                    "phase_lag_cycles": -0.24 + 0.03 * k},
                     "model": model})
    return rows


@pytest.mark.parametrize("model_cycles", [False, True])
def test_model_comparison_has_no_empty_legend_entries(model_cycles):
    from granular_clock.analysis.bridge import plot_comparison

    fig = plot_comparison(comparison_rows(model_cycles))
    assert empty_legend_entries(fig) == []
    labels = [t.get_text() for ax in fig.axes if ax.get_legend()
              for t in ax.get_legend().get_texts()]
    # each candidate model is labelled by its kind ("model" for a row without one): an
    # entry only where it has a cycle at some gamma
    assert ("model" in labels) == model_cycles
    assert overlapping_texts(fig) == []


def two_parameter_diagram():
    """Curves in (R, A) as ``granular-clock model curves`` finds them at lam = 0.1, with
    three codimension-two points within 0.1 in R of each other."""
    R = np.linspace(0.5, 6.0, 23)
    pitch = (7 * R + 23) / 26
    upper = R >= 2.145
    curves = [
        SimpleNamespace(kind="pitchfork-symmetric", q=R.tolist(), A=pitch.tolist()),
        SimpleNamespace(kind="hopf-symmetric", q=R[upper].tolist(),
                        A=(1.462 + 0.5 * (R[upper] - 2.145)).tolist()),
        SimpleNamespace(kind="hopf-asymmetric", q=R[R >= 2.25].tolist(),
                        A=(1.47 + 0.25 * (R[R >= 2.25] - 2.25)).tolist()),
        SimpleNamespace(kind="LPC", q=R[upper].tolist(),
                        A=(1.462 + 0.249 * (R[upper] - 2.145)).tolist()),
    ]
    codim2 = [
        {"q": 2.144907, "A": 1.462090, "curves": ["hopf-symmetric", "pitchfork-symmetric"]},
        {"q": 2.145020, "A": 1.4620939, "curves": ["LPC", "vanishing cycle"]},
        {"q": 2.25, "A": 1.47, "curves": ["hopf-asymmetric", "end"]},
        {"q": 2.25, "A": 1.4808, "curves": ["asymmetric", "pitchfork-symmetric"]},
    ]
    return SimpleNamespace(raster=None, curves=curves, codim2=codim2, parameter="R",
                           fixed={"lam": 0.1})


def test_two_parameter_curves_codimension_two_labels_do_not_overlap():
    import matplotlib.pyplot as plt

    from granular_clock.plots.model import plot_two_parameter

    fig, ax = plt.subplots(figsize=(7.2, 5.0), constrained_layout=True)
    plot_two_parameter(two_parameter_diagram(), ax)
    assert overlapping_texts(fig) == []
    assert empty_legend_entries(fig) == []
    # every codimension-two point is still named on the figure
    shown = " ".join(t.get_text() for t in ax.texts)
    for name in ("hopf-symmetric/pitchfork-symmetric", "LPC/vanishing cycle",
                 "hopf-asymmetric/end"):
        assert name in shown


@pytest.mark.parametrize("lo, hi", [(0.12, 1.5), (1.3e-3, 2.2e-2), (0.3, 0.8), (1e-6, 10.0),
                                    (0.45, 0.55), (2.0, 2.5)])
def test_log_axis_ticks_stay_few_and_readable(lo, hi):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(3.0, 2.5), constrained_layout=True)
    ax.plot([lo, hi], [lo, hi], "o")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    style.log_axis(ax, "both")
    ticks = [t for t in ax.get_xticks() if lo <= t <= hi]
    assert 1 <= len(ticks) <= 6
    assert ax.get_xlim() == pytest.approx((lo, hi))
    assert overlapping_texts(fig) == []


def test_two_parameter_curves_in_lam_have_readable_log_ticks():
    """The (lam, A) plane on a log axis over the regime raster: ticks inside the range,
    none overlapping."""
    import matplotlib.pyplot as plt

    from granular_clock.plots.model import plot_two_parameter

    lam = np.geomspace(0.02, 0.5, 41)
    A = np.linspace(1.5, 2.0, 30)
    regime = np.where(A[:, None] > 1.7 + 0.1 * lam[None, :], 0, 1)
    diagram = SimpleNamespace(
        raster={"q": lam, "A": A, "regime": regime},
        curves=[SimpleNamespace(kind="hopf-symmetric", q=lam.tolist(),
                                A=(1.7 + 0.1 * lam).tolist())],
        codim2=[{"q": 0.281605, "A": 1.692308,
                 "curves": ["hopf-symmetric", "pitchfork-symmetric"]}],
        parameter="lam", fixed={"R": 3.0})
    fig, ax = plt.subplots(figsize=(6.4, 4.0), constrained_layout=True)
    plot_two_parameter(diagram, ax)
    lo, hi = ax.get_xlim()
    assert ax.get_xscale() == "log" and lo < 0.02 and hi > 0.5
    assert 2 <= len([t for t in ax.get_xticks() if lo <= t <= hi]) <= 6
    assert overlapping_texts(fig) == []
    assert empty_legend_entries(fig) == []


@settings(max_examples=300, deadline=None)
@given(lo=st.floats(1e-8, 1e8), ratio=st.floats(1.0001, 1e12),
       length=st.none() | st.floats(0.1, 20.0), max_ticks=st.integers(1, 8))
# 0.6 and 0.8 too close for both labels, no 1, 2, 3, 5 value between: one of them
@example(lo=0.6, ratio=1.34, length=0.3, max_ticks=6)
def test_log_ticks_are_few_sorted_and_inside_whenever_a_candidate_is(lo, ratio, length,
                                                                      max_ticks):
    """Any range, any axis length: at least one tick, at most ``max_ticks``, increasing,
    all inside the range unless no candidate value lies in it at all."""
    hi = lo * ratio
    ticks = style.log_ticks(lo, hi, max_ticks, length=length)
    assert 1 <= len(ticks) <= max_ticks
    assert ticks == sorted(ticks)
    inside = [t for t in ticks if lo * (1 - 1e-9) <= t <= hi * (1 + 1e-9)]
    k0, k1 = int(np.floor(np.log10(lo))), int(np.ceil(np.log10(hi)))
    candidates = [m * 10.0**k for k in range(k0, k1 + 1) for m in (1, 2, 3, 4, 5, 6, 8)]
    if any(lo * (1 - 1e-9) <= c <= hi * (1 + 1e-9) for c in candidates):
        assert inside == ticks
