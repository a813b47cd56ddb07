"""Figures of measured escape rates beside the fitted model's."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def plot_rate_surfaces(table: Any, fit: Any, *, path: str | Path | None = None,
                       min_escapes: int = 5):
    """Measured escape rate per disc of each species over the compartment's
    fractions ``(n, m)`` (``sigma`` pooled), beside the fitted model's rate at each
    bin's mean state, on one logarithmic colour scale; bins with fewer than
    ``min_escapes`` escapes are left blank.  A third column shows the measured
    rate against the model's, with error bars (a good fit lies on the diagonal).
    Returns the figure (saved to ``path`` if given)."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    from granular_clock.analysis.flux_cli import model_surface
    from granular_clock.plots.style import log_axis, log_colorbar

    model = model_surface(table, fit)
    n_species = min(table.rate.shape[0], 2)
    measured = np.where(table.escapes >= min_escapes, table.rate, np.nan)[..., 0]
    predicted = np.where(table.exposure > 0, model, np.nan)[..., 0]
    values = np.concatenate([measured[np.isfinite(measured) & (measured > 0)],
                             predicted[np.isfinite(predicted) & (predicted > 0)]])
    if values.size:
        norm = LogNorm(vmin=float(values.min()), vmax=float(values.max()))
    else:
        norm = None
    fig, axes = plt.subplots(n_species, 3, figsize=(12, 3.6 * n_species),
                             constrained_layout=True, squeeze=False)
    edges = table.n_edges
    image = None
    for s in range(n_species):
        name = table.species_names[s]
        for col, (data, title) in enumerate(((measured[s], "measured"),
                                             (predicted[s], "model fitted"))):
            ax = axes[s, col]
            image = ax.pcolormesh(edges, edges, np.ma.masked_invalid(data.T), norm=norm,
                                  cmap="viridis")
            ax.set_xlabel("n (its share of the small discs)")
            ax.set_ylabel("m (its share of the big discs)")
            ax.set_title(f"{name}: {title}")
        ax = axes[s, 2]
        good = (table.escapes[s, ..., 0] >= min_escapes) & np.isfinite(predicted[s])
        ax.errorbar(predicted[s][good], table.rate[s, ..., 0][good],
                    yerr=table.error[s, ..., 0][good], fmt="o", ms=3, lw=0.8)
        if np.any(good):
            lo = float(min(predicted[s][good].min(), table.rate[s, ..., 0][good].min()))
            hi = float(max(predicted[s][good].max(), table.rate[s, ..., 0][good].max()))
            ax.plot([lo, hi], [lo, hi], color="0.5", lw=0.8, ls="--")
            log_axis(ax, "both")  # ticks 1, 2, 5 x 10^k: the default's labels overlap
        ax.set_xlabel("model rate")
        ax.set_ylabel("measured rate")
        ax.set_title(f"{name}: measured against model")
    if image is not None:
        bar = fig.colorbar(image, ax=axes[:, :2].ravel().tolist(), label="escape rate per disc")
        if norm is not None:
            log_colorbar(bar)
    fig.suptitle(f"escape rates: {int(table.escapes.sum())} escapes; fit A = {fit.A:.3g}, "
                 f"R = {fit.R:.3g}, k0 = {fit.k0:.3g}, beta = {fit.beta:.3g}")
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig
