"""Figures of one run: fractions in box L against time."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def plot_n_left(
    t: np.ndarray,
    n_left: np.ndarray,
    species_names: Sequence[str],
    *,
    ax=None,
    title: str | None = None,
):
    """Plot ``n_left`` [samples, species] against ``t`` [samples]; returns the axes."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(8, 3.5), constrained_layout=True)
    for s, name in enumerate(species_names):
        ax.plot(t, n_left[:, s], lw=1.0, label=f"{name} discs")
    ax.axhline(0.5, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel(r"time $t$ [$\sqrt{\sigma_1/g}$]")
    ax.set_ylabel(r"fraction in box L, $n^L_i$")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(loc="upper right", frameon=False)
    if title:
        ax.set_title(title)
    return ax
