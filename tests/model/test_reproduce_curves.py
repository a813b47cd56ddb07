"""The two-parameter curves in ``granular-clock reproduce`` (issue 13): drawn by the full
plan only (the fold of cycles is continued value by value: minutes), not by the
quick one; the helper draws the same curves as ``model curves``."""

import numpy as np
import pytest

from granular_clock.model.continuation import all_symmetric_bifurcations
from granular_clock.reproduce import PRESETS, model_curves


def test_full_plan_draws_the_curves_and_quick_does_not():
    assert PRESETS["full"].curves == {}
    assert PRESETS["quick"].curves is None
    assert PRESETS["tiny"].curves is None


def test_model_curves_gives_the_fold_and_the_symmetric_curves():
    """R in [2.9, 3.1] (3 values), a 3 x 3 raster: the fold of cycles is found at every
    R and rises with R (as at R = 3 -> 3.1 in test_cycle_continuation); the symmetric
    Hopf curve is the closed-form one (bracketed roots, same code path: 1e-12)."""
    import matplotlib.pyplot as plt

    fig, data = model_curves(R_range=(2.9, 3.1), A_range=(1.5, 2.0), n=3, n_raster=3)
    curves = {c["kind"]: c for c in data["curves"]}
    lpc = curves["LPC"]
    assert lpc["q"] == pytest.approx([2.9, 3.0, 3.1])
    assert np.all(np.diff(lpc["A"]) > 0)
    hopf = curves["hopf-symmetric"]
    for q, A in zip(hopf["q"], hopf["A"], strict=True):
        ref = max(p.A for p in all_symmetric_bifurcations(q, 0.1) if p.kind == "hopf")
        assert A == pytest.approx(ref, abs=1e-12)
    assert "raster" not in data and data["options"]["n"] == 3
    assert fig.axes and fig.axes[0].get_lines()
    plt.close(fig)
